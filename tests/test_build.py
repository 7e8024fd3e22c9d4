"""The C library as shipped: exported symbols, SONAME, install layout and an
embedding program built through pkg-config against the installed copy."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest


def run(cmd, **kw) -> str:
    return subprocess.run(cmd, check=True, capture_output=True, text=True, **kw).stdout


def test_only_mw_symbols_exported(built_lib: Path) -> None:
    so = built_lib / "libmwidth.so.0.1.0"
    syms = [line.split()[-1] for line in run(["nm", "-D", "--defined-only", str(so)]).splitlines()]
    assert syms, "no exported symbols"
    assert [s for s in syms if not s.startswith("mw_")] == []
    for needed in ("mw_law_init", "mw_law_step", "mw_law_run", "mw_norm_l1", "mw_noise_free_mass",
                   "mw_strerror", "mw_quantize"):
        assert needed in syms
    # internal helpers stay hidden
    assert "mw__check_range" not in syms


def test_soname(built_lib: Path) -> None:
    dyn = run(["readelf", "-d", str(built_lib / "libmwidth.so.0.1.0")])
    assert "Library soname: [libmwidth.so.0]" in dyn


@pytest.mark.parametrize("static", [False, True])
def test_embedding_example_via_pkg_config(root: Path, tmp_path: Path, static: bool) -> None:
    dest = tmp_path / "dest"
    run(["make", "-s", "install", "PREFIX=/usr/local", f"DESTDIR={dest}"], cwd=root)
    pcdir = dest / "usr/local/lib/pkgconfig"
    assert (pcdir / "mwidth.pc").is_file()
    assert (dest / "usr/local/include/mwidth/law.h").is_file()
    assert os.readlink(dest / "usr/local/lib/libmwidth.so.0") == "libmwidth.so.0.1.0"
    env = dict(os.environ, PKG_CONFIG_PATH=str(pcdir), PKG_CONFIG_SYSROOT_DIR=str(dest))
    flags = run(["pkg-config", "--cflags", "--libs"] + (["--static"] if static else []) + ["mwidth"],
                env=env).split()
    exe = tmp_path / "render_mass"
    src = root / "lib/examples/render_mass.c"
    if static:
        # link the archive itself: -Wl,-Bstatic for libmwidth only
        libs = [f for f in flags if not f.startswith("-lmwidth")]
        cmd = ["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", str(src), "-o", str(exe),
               *libs[:1], str(dest / "usr/local/lib/libmwidth.a"), *libs]
    else:
        cmd = ["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", str(src), "-o", str(exe), *flags]
    run(cmd)
    out = run([str(exe)], env=dict(os.environ, LD_LIBRARY_PATH=str(dest / "usr/local/lib")))
    lines = out.splitlines()
    assert lines[0].startswith("t = 0.000 s") and "F = +0.0000 N" in lines[0]   # reset: no kick
    assert lines[-1] == "libmwidth 0.1.0: status 0x0"
    if not static:
        ldd = run(["ldd", str(exe)], env=dict(os.environ, LD_LIBRARY_PATH=str(dest / "usr/local/lib")))
        assert "libmwidth.so.0 =>" in ldd
