# SPDX-License-Identifier: BSD-3-Clause
"""The C library as shipped: exported symbols, SONAME, one version everywhere,
the install layout and out-of-tree consumers of the installed copy (pkg-config
and CMake, shared and static), the packager's knobs (PREFIX/LIBDIR baked into
mwidth.pc, CFLAGS, MW_WERROR), `make clean`, and install-deps.sh's OS check."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tarfile
from contextlib import nullcontext
from pathlib import Path

import pytest

from conftest import build_lock

ROOT = Path(__file__).resolve().parent.parent
VERSION = (ROOT / "VERSION").read_text().strip()
# the ABI version (the SONAME), apart from the package version (Makefile, check-abidiff)
SOVERSION = re.search(r"^SOVERSION\s*:=\s*(\d+)$", (ROOT / "Makefile").read_text(), re.M).group(1)
# a release X.Y.Z, or X.Y.Z.devN between releases (the numbers of the next one)
VERSION_NUM = re.fullmatch(r"(\d+\.\d+\.\d+)(?:\.dev\d+)?", VERSION).group(1)
MAJOR, MINOR, PATCH = (int(x) for x in VERSION_NUM.split("."))
EXAMPLE_CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
# the tests that change build/ (its install prefix) run on one xdist worker,
# with test_core_embed.py's, and each make holds the build/ lock
pytestmark = pytest.mark.xdist_group("build-prefix")


def run(cmd, **kw) -> str:
    # a make in the repository writes the shared build/: one at a time (conftest.py)
    lock = build_lock() if "make" in cmd[:2] and Path(kw.get("cwd", ".")).resolve() == ROOT else nullcontext()
    with lock:
        p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    assert p.returncode == 0, f"{cmd}: exit {p.returncode}\n{p.stdout}\n{p.stderr}"
    return p.stdout


def make_env(**extra: str) -> dict[str, str]:
    """The environment of a packager's make: no MW_WERROR unless given."""
    env = {k: v for k, v in os.environ.items() if k not in ("MW_WERROR", "MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    env.update(extra)
    return env


def test_only_mw_symbols_exported(built_lib: Path) -> None:
    so = built_lib / f"libmwidth.so.{VERSION_NUM}"
    syms = [line.split()[-1] for line in run(["nm", "-D", "--defined-only", str(so)]).splitlines()]
    assert syms, "no exported symbols"
    assert [s for s in syms if not s.startswith("mw_")] == []
    for needed in ("mw_law_init", "mw_law_step", "mw_law_run", "mw_norm_l1", "mw_noise_free_mass",
                   "mw_strerror", "mw_quantize"):
        assert needed in syms
    # internal helpers stay hidden
    assert "mw__check_range" not in syms


def test_soname(built_lib: Path) -> None:
    dyn = run(["readelf", "-d", str(built_lib / f"libmwidth.so.{VERSION_NUM}")])
    assert f"Library soname: [libmwidth.so.{SOVERSION}]" in dyn


# ---- one version ---------------------------------------------------------------

def test_version_comes_from_one_place(built_lib: Path) -> None:
    assert re.fullmatch(r"\d+\.\d+\.\d+(\.dev\d+)?", VERSION)
    h = (ROOT / "lib/include/mwidth/version.h").read_text()
    assert re.search(rf'#define MW_VERSION_STRING "{re.escape(VERSION)}"', h)
    for name, num in (("MAJOR", MAJOR), ("MINOR", MINOR), ("PATCH", PATCH)):
        assert re.search(rf"#define MW_VERSION_{name} {num}\b", h)
    pc = (built_lib / "mwidth.pc").read_text()
    assert re.search(rf"^Version: {re.escape(VERSION)}$", pc, re.M)
    cmake = (built_lib / "cmake/mwidthConfigVersion.cmake").read_text()
    assert f'set(PACKAGE_VERSION "{VERSION_NUM}")' in cmake
    assert f"libmwidth.so.{VERSION_NUM}" in (built_lib / "cmake/mwidthConfig.cmake").read_text()
    # the Makefile reads VERSION (no number of its own) ...
    mk = (ROOT / "Makefile").read_text()
    assert "VERSION      := $(shell cat VERSION)" in mk and VERSION not in mk
    # ... and so does the Python build: no version literal in the package sources
    toml = (ROOT / "python/pyproject.toml").read_text()
    assert 'dynamic = ["version"]' in toml and not re.search(r"^version\s*=", toml, re.M)
    for py in (ROOT / "python").rglob("*.py"):
        assert not re.search(r"__version__\s*=\s*['\"]", py.read_text()), py
    # CHANGELOG: an Unreleased section above this version's
    log = (ROOT / "CHANGELOG.md").read_text()
    heads = re.findall(r"^## (\S+)", log, re.M)
    if VERSION != VERSION_NUM:      # a development version: the Unreleased section names it
        assert re.search(rf"^## Unreleased \({re.escape(VERSION)}\)$", log, re.M)
        assert heads[0] == "Unreleased" and VERSION_NUM not in heads
    else:
        assert heads[0] == "Unreleased" and VERSION in heads


def test_python_package_and_c_library_agree(root: Path) -> None:
    # the installed package (make venv): metadata from VERSION, mw_version() from version.h
    code = ("import mwidth, importlib.metadata as m; "
            "print(mwidth.__version__, m.version('mwidth'), mwidth.ffi.string(mwidth.lib.mw_version()).decode())")
    assert run([sys.executable, "-c", code]).split() == [VERSION] * 3


def test_version_header_is_regenerated_from_VERSION(tmp_path: Path) -> None:
    # the rule itself, on a copy: a new VERSION rewrites version.h and mw_version()
    work = tmp_path / "tree"
    for rel in ("Makefile", "tests/tests.mk", "lib/layers.mk", "VERSION", "lib/version.h.in",
                "lib/include/mwidth/version.h"):
        (work / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / rel, work / rel)
    (work / "VERSION").write_text("3.14.15\n")
    os.utime(work / "VERSION", (2e9, 2e9))
    run(["make", "-s", "-f", "Makefile", "lib/include/mwidth/version.h"], cwd=work, env=make_env())
    h = (work / "lib/include/mwidth/version.h").read_text()
    assert '#define MW_VERSION_STRING "3.14.15"' in h
    assert "#define MW_VERSION_MAJOR 3\n" in h and "#define MW_VERSION_MINOR 14\n" in h
    assert "#define MW_VERSION_PATCH 15\n" in h


# ---- install and consumers -------------------------------------------------------

@pytest.fixture(scope="module")
def prefix(tmp_path_factory) -> Path:
    """`make install PREFIX=<tmp>`: a prefix nobody configured the build for."""
    p = tmp_path_factory.mktemp("install") / "opt-mwidth"
    run(["make", "-s", "install", f"PREFIX={p}"], cwd=ROOT, env=make_env())
    yield p
    run(["make", "-s", "lib"], cwd=ROOT, env=make_env())   # build/ back to the default prefix


def check_example(exe: Path, *, shared: bool) -> None:
    out = run([str(exe)])
    lines = out.splitlines()
    assert lines[0].startswith("t = 0.000 s") and "F = +0.0000 N" in lines[0]   # reset: no kick
    assert lines[-1] == f"libmwidth {VERSION}: status 0x0"
    ldd = run(["ldd", str(exe)])
    assert (f"libmwidth.so.{SOVERSION} =>" in ldd) == shared, ldd
    if shared:
        assert re.search(rf"libmwidth\.so\.{SOVERSION} => \S*opt-mwidth/lib/libmwidth\.so\.{SOVERSION}", ldd), ldd


def test_install_layout(prefix: Path) -> None:
    assert os.readlink(prefix / f"lib/libmwidth.so.{SOVERSION}") == f"libmwidth.so.{VERSION_NUM}"
    assert (prefix / "include/mwidth.h").is_file() and (prefix / "include/mwidth/law.h").is_file()
    pc = (prefix / "lib/pkgconfig/mwidth.pc").read_text()
    # the prefix of this install, not the one the tree was first built for
    assert f"prefix={prefix}\n" in pc and f"libdir={prefix}/lib\n" in pc and f"includedir={prefix}/include\n" in pc
    assert "Requires.private: lapacke\n" in pc
    assert {p.name for p in (prefix / "lib/cmake/mwidth").iterdir()} == {"mwidthConfig.cmake",
                                                                       "mwidthConfigVersion.cmake"}


def test_pkg_config_static_resolves_lapacke(prefix: Path) -> None:
    env = dict(os.environ, PKG_CONFIG_PATH=str(prefix / "lib/pkgconfig"))
    static = run(["pkg-config", "--static", "--libs", "mwidth"], env=env).split()
    shared = run(["pkg-config", "--libs", "mwidth"], env=env).split()
    assert shared == [f"-L{prefix}/lib", "-lmwidth"]
    # LAPACKE's own dependencies come through Requires.private: what lapacke.pc says
    lapacke = run(["pkg-config", "--static", "--libs", "lapacke"]).split()
    for flag in lapacke + ["-lmwidth", "-lm"]:
        assert flag in static, (flag, static)
    assert static.index("-lmwidth") < static.index("-llapacke")


@pytest.mark.parametrize("static", [False, True], ids=["shared", "static"])
def test_consumer_via_pkg_config(prefix: Path, tmp_path: Path, static: bool) -> None:
    env = dict(os.environ, PKG_CONFIG_PATH=str(prefix / "lib/pkgconfig"))
    cflags = run(["pkg-config", "--cflags", "mwidth"], env=env).split()
    exe = tmp_path / "render_mass"
    src = ROOT / "lib/examples/render_mass.c"
    if static:
        # libmwidth.a, then what --static says it needs (LAPACKE, LAPACK, BLAS, libm)
        libs = run(["pkg-config", "--static", "--libs", "mwidth"], env=env).split()
        libs = [("-Wl,-Bstatic -lmwidth -Wl,-Bdynamic" if f == "-lmwidth" else f) for f in libs]
        libs = " ".join(libs).split()
    else:
        libs = run(["pkg-config", "--libs", "mwidth"], env=env).split() + [f"-Wl,-rpath,{prefix}/lib"]
    run(["cc", *EXAMPLE_CFLAGS, *cflags, str(src), "-o", str(exe), *libs])
    check_example(exe, shared=not static)


CMAKELISTS = """cmake_minimum_required(VERSION 3.13)
project(mwidth_consumer C CXX)
find_package(mwidth {want} REQUIRED COMPONENTS {component})
add_executable(render_mass {src})
target_link_libraries(render_mass PRIVATE {target})
# a C++ user (ros2_control) includes the same header
file(WRITE ${{CMAKE_BINARY_DIR}}/cxx_user.cpp
     "#include <mwidth.h>\\n#include <cstdio>\\nint main() {{ std::printf(\\"%s\\\\n\\", mw_version()); return 0; }}\\n")
add_executable(cxx_user ${{CMAKE_BINARY_DIR}}/cxx_user.cpp)
target_link_libraries(cxx_user PRIVATE {target})
"""


def cmake_consumer(tmp_path: Path, prefix_path: Path, *, static: bool, want: str) -> subprocess.CompletedProcess:
    src_dir, build = tmp_path / "src", tmp_path / "build"
    src_dir.mkdir(exist_ok=True)
    (src_dir / "CMakeLists.txt").write_text(CMAKELISTS.format(
        want=want, component="static" if static else "shared", src=ROOT / "lib/examples/render_mass.c",
        target="mwidth::mwidth_static" if static else "mwidth::mwidth"))
    shutil.rmtree(build, ignore_errors=True)
    return subprocess.run(["cmake", "-S", str(src_dir), "-B", str(build), f"-DCMAKE_PREFIX_PATH={prefix_path}",
                           "-DCMAKE_C_FLAGS=" + " ".join(EXAMPLE_CFLAGS)], capture_output=True, text=True)


@pytest.mark.parametrize("static", [False, True], ids=["shared", "static"])
def test_consumer_via_cmake_find_package(prefix: Path, tmp_path: Path, static: bool) -> None:
    cfg = cmake_consumer(tmp_path, prefix, static=static, want=f"{MAJOR}.{MINOR}")
    assert cfg.returncode == 0, cfg.stdout + cfg.stderr
    run(["cmake", "--build", str(tmp_path / "build"), "-j2"])
    check_example(tmp_path / "build/render_mass", shared=not static)
    assert run([str(tmp_path / "build/cxx_user")]).strip() == VERSION


def test_cmake_version_file_rejects_other_versions(prefix: Path, tmp_path: Path) -> None:
    ok = cmake_consumer(tmp_path, prefix, static=False, want=f"{VERSION_NUM} EXACT")
    assert ok.returncode == 0, ok.stdout + ok.stderr
    newer = f"{MAJOR}.{MINOR + 1}"            # a later minor (or, from 1.0, major) version
    bad = cmake_consumer(tmp_path, prefix, static=False, want=newer)
    assert bad.returncode != 0
    assert f"mwidth/mwidthConfig.cmake, version: {VERSION_NUM}" in bad.stderr, bad.stderr


def test_cmake_package_is_relocatable(tmp_path: Path) -> None:
    # staged with DESTDIR (as a distribution package is): the paths in
    # mwidthConfig.cmake are relative to it, so the staged copy is found as is
    dest = tmp_path / "stage"
    run(["make", "-s", "install", "PREFIX=/usr/local", f"DESTDIR={dest}"], cwd=ROOT, env=make_env())
    cfg = cmake_consumer(tmp_path, dest / "usr/local", static=True, want=VERSION_NUM)
    assert cfg.returncode == 0, cfg.stdout + cfg.stderr
    run(["cmake", "--build", str(tmp_path / "build"), "-j2", "--target", "render_mass"])
    check_example(tmp_path / "build/render_mass", shared=False)


# ---- packager's knobs -------------------------------------------------------------

def test_pc_and_cmake_files_follow_prefix_and_libdir(built_lib: Path) -> None:
    with build_lock():          # the whole test: no other make may reset the prefix meanwhile
        _pc_and_cmake_files_follow_prefix_and_libdir(built_lib)


def _pc_and_cmake_files_follow_prefix_and_libdir(built_lib: Path) -> None:
    try:
        run(["make", "-s", "lib", "PREFIX=/opt/a"], cwd=ROOT, env=make_env())
        assert "prefix=/opt/a\nlibdir=/opt/a/lib\n" in (built_lib / "mwidth.pc").read_text()
        run(["make", "-s", "lib", "PREFIX=/opt/b", "LIBDIR=/opt/b/lib/x86_64-linux-gnu"], cwd=ROOT, env=make_env())
        assert "prefix=/opt/b\nlibdir=/opt/b/lib/x86_64-linux-gnu\nincludedir=/opt/b/include\n" in \
            (built_lib / "mwidth.pc").read_text()
        cfg = (built_lib / "cmake/mwidthConfig.cmake").read_text()
        # from /opt/b/lib/x86_64-linux-gnu/cmake/mwidth: four levels up to /opt/b
        assert '"${CMAKE_CURRENT_LIST_DIR}/../../../../include"' in cfg
        # nothing changed: nothing is made again (make echoes every recipe it runs)
        out = run(["make", "--no-print-directory", "lib", "PREFIX=/opt/b", "LIBDIR=/opt/b/lib/x86_64-linux-gnu"], cwd=ROOT, env=make_env())
        assert out == "", out
    finally:
        run(["make", "-s", "lib"], cwd=ROOT, env=make_env())
    assert "prefix=/usr/local\n" in (built_lib / "mwidth.pc").read_text()


def compile_commands(*args: str, **env: str) -> list[str]:
    out = run(["make", "-n", "-B", "-f", "Makefile", "build/lib/core/law.o", *args], cwd=ROOT, env=make_env(**env))
    return [line for line in out.splitlines() if " -c lib/core/law.c " in line]


def test_werror_only_with_MW_WERROR() -> None:
    (plain,) = compile_commands()
    assert "-Werror" not in plain.split() and "-Wall" in plain.split()
    (ci,) = compile_commands(MW_WERROR="1")
    assert "-Werror" in ci.split()
    (cmdline,) = compile_commands("MW_WERROR=1")
    assert "-Werror" in cmdline.split()


def test_packager_cflags_keep_the_required_flags(tmp_path: Path) -> None:
    (cmd,) = compile_commands("CFLAGS=-Wdouble-promotion")
    flags = cmd.split()
    assert "-Wdouble-promotion" in flags and "-O2" not in flags          # CFLAGS replaced ...
    for f in ("-std=c99", "-fPIC", "-fvisibility=hidden", "-D_POSIX_C_SOURCE=200809L", "-Ilib/include"):
        assert f in flags                                                # ... the required ones stay
    # and the build goes through, warnings staying warnings
    p = subprocess.run(["make", "-s", "-j2", f"B={tmp_path}/b", "CFLAGS=-Wdouble-promotion",
                        f"{tmp_path}/b/libmwidth.a"], cwd=ROOT, env=make_env(), capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert "error" not in p.stderr


def copy_tree(dest: Path) -> None:
    """The working tree as git would commit it (tracked and new, not ignored)."""
    files = run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=ROOT).split("\0")
    for rel in filter(None, files):
        src = ROOT / rel
        if src.is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / rel, follow_symlinks=False)


@pytest.mark.slow          # a second full build of the tree, an sdist and a wheel
def test_make_clean_leaves_a_clean_tree(tmp_path: Path) -> None:
    tree = tmp_path / "tree"
    copy_tree(tree)
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-c", "init.defaultBranch=main"]
    run(git + ["init", "-q"], cwd=tree)
    run(git + ["add", "-A"], cwd=tree)
    run(git + ["commit", "-q", "-m", "tree"], cwd=tree)
    run(["nice", "make", "-s", "-j2", "lib"], cwd=tree, env=make_env())
    # the Python builds: an sdist (cffi lists ../lib/*/*.c: they must not land in
    # python/lib) and the wheel, as pip builds it
    py = ROOT / ".venv/bin/python"
    py = py if py.exists() else Path(sys.executable)
    run([str(py), "setup.py", "-q", "sdist", "-d", str(tmp_path / "dist")], cwd=tree / "python")
    run(["nice", str(py), "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation", "-w",
         str(tmp_path / "dist"), "./python"], cwd=tree)
    assert run(["git", "status", "--porcelain", "--ignored"], cwd=tree) != ""   # the builds wrote something
    assert not (tree / "python/lib").exists()
    run(["make", "-s", "clean"], cwd=tree, env=make_env())
    assert run(["git", "status", "--porcelain", "--ignored"], cwd=tree) == ""
    # the sdist carries the C sources, VERSION, LICENSE and the cdef generator
    with tarfile.open(tmp_path / f"dist/mwidth-{VERSION}.tar.gz") as tar:
        names = {n.split("/", 1)[1] for n in tar.getnames() if "/" in n}
    for f in ("VERSION", "LICENSE", "setup.py", "pyproject.toml", "lib/core/law.c", "lib/core/internal.h",
              "lib/include/mwidth.h", "lib/include/mwidth/version.h", "mwidth/_cdef.py"):
        assert f in names, f
    (whl,) = (tmp_path / "dist").glob("*.whl")
    assert re.fullmatch(rf"mwidth-{re.escape(VERSION)}-cp39-abi3-linux_x86_64\.whl", whl.name)


# ---- install-deps.sh -------------------------------------------------------------

@pytest.mark.parametrize("os_release", ["ID=fedora\nVERSION_ID=40\n", "ID=debian\nVERSION_ID=11\n", ""],
                         ids=["fedora", "debian11", "none"])
def test_install_deps_refuses_other_systems(tmp_path: Path, os_release: str) -> None:
    f = tmp_path / "os-release"
    if os_release:
        f.write_text(os_release)
    p = subprocess.run(["bash", str(ROOT / "scripts/install-deps.sh")], capture_output=True, text=True,
                       env=dict(os.environ, OS_RELEASE=str(f), PATH="/usr/bin:/bin"))
    assert p.returncode == 1 and p.stdout == ""
    assert "supported on Debian 12 (bookworm) only" in p.stderr
    for pkg in ("liblapacke-dev", "libusb-1.0-0-dev", "libgpiod-dev", "cmake"):
        assert pkg in p.stderr


@pytest.mark.parametrize("ci", [False, True], ids=["user", "ci"])
def test_install_deps_user_set_and_ci_set(tmp_path: Path, ci: bool) -> None:
    """the user's set builds and runs (the README's first command); --ci adds the
    gates' toolchains, named by the same refusal on another system"""
    f = tmp_path / "os-release"
    f.write_text("ID=fedora\nVERSION_ID=40\n")
    p = subprocess.run(["bash", str(ROOT / "scripts/install-deps.sh"), *(["--ci"] if ci else [])],
                       capture_output=True, text=True, env=dict(os.environ, OS_RELEASE=str(f), PATH="/usr/bin:/bin"))
    assert p.returncode == 1
    listed = set(p.stderr.split())
    assert {"liblapacke-dev", "libusb-1.0-0-dev", "python3-venv", "libgpiod-dev"} <= listed
    gates = {"valgrind", "qemu-system-arm", "gcc-arm-none-eabi", "umockdev", "cppcheck", "clang", "abigail-tools"}
    assert (gates <= listed) if ci else not (gates & listed)


def test_missing_lapacke_is_one_line_before_any_compile(tmp_path: Path) -> None:
    """the extension's build script checks lapacke.h first: with a compiler that
    cannot see it (-nostdinc hides every system header) it stops at once with one
    line naming the Debian, Fedora and Homebrew packages"""
    code = "import runpy; runpy.run_path('mwidth/_build.py')"
    env = dict(os.environ, CC="cc -nostdinc")
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT / "python", capture_output=True, text=True,
                       env=env, timeout=60)
    assert p.returncode != 0
    last = p.stderr.strip().splitlines()[-1]
    assert last.startswith("RuntimeError: libmwidth needs LAPACKE")
    for pkg in ("liblapacke-dev", "lapack-devel", "Homebrew"):
        assert pkg in last
    ok = subprocess.run([sys.executable, "-c", code], cwd=ROOT / "python", capture_output=True, text=True,
                        timeout=60)
    assert ok.returncode == 0, ok.stderr
