# SPDX-License-Identifier: BSD-3-Clause
"""cffi out-of-line API-mode build of ``mwidth._mwidth`` from the lib/ sources.

The extension compiles the very C files that make up libmwidth (no second
implementation, no dlopen of an unknown copy) and includes the real public
header. The cdef is generated from that header by ``_cdef.py`` (declarations
as written, constants taken from the compiler), so there is no second copy of
the API to drift.
The sources are found beside the package: in a checkout ``../../lib``, in an
unpacked sdist ``../lib`` (setup.py copies them in), one folder per layer as
``lib/layers.mk`` lists them (the Makefile reads the same list). VERSION must
agree with ``lib/include/mwidth/version.h`` (``make`` regenerates it), else
mw_version() would name another version than the package.
"""
from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
from pathlib import Path

from cffi import FFI

HERE = Path(__file__).resolve().parent
ROOT = next((r for r in (HERE.parent, HERE.parent.parent) if (r / "lib" / "include" / "mwidth.h").is_file()), None)
if ROOT is None:
    raise RuntimeError(f"libmwidth sources not found in {HERE.parent}/lib or {HERE.parent.parent}/lib: "
                       "build from a checkout or from the sdist")
LIB = ROOT / "lib"


def _check_version() -> None:
    want = (ROOT / "VERSION").read_text().strip()
    m = re.search(r'#define MW_VERSION_STRING "([^"]*)"', (LIB / "include/mwidth/version.h").read_text())
    if not m or m.group(1) != want:
        raise RuntimeError(f"lib/include/mwidth/version.h says {m.group(1) if m else '?'}, VERSION says {want}: "
                           "run make to regenerate version.h")


_check_version()


def _layers() -> list[Path]:
    # the one list of the source folders, lowest layer first: lib/layers.mk
    m = re.search(r"^MW_LAYERS\s*:=(.*)$", (LIB / "layers.mk").read_text(), re.M)
    if not m or not m.group(1).split():
        raise RuntimeError(f"{LIB / 'layers.mk'}: no MW_LAYERS line")
    return [LIB / name for name in m.group(1).split()]


LAYERS = _layers()


def _pkg(flag: str, name: str, prefix: str, fallback: list[str]) -> list[str]:
    """pkg-config's FLAG for NAME, the values of its PREFIX tokens (-l, -I, -L)"""
    if shutil.which("pkg-config"):
        r = subprocess.run(["pkg-config", flag, name], capture_output=True, text=True)
        if r.returncode == 0 and r.stdout.strip():
            return [t[len(prefix):] for t in r.stdout.split() if t.startswith(prefix)]
    return fallback


LAPACKE_MISSING = ("libmwidth needs LAPACKE (lapacke.h and liblapacke) to build: install liblapacke-dev "
                   "(Debian, Ubuntu), lapack-devel (Fedora) or lapack (Homebrew; then set PKG_CONFIG_PATH="
                   "$(brew --prefix lapack)/lib/pkgconfig)")


def _check_lapacke(include_dirs: list[str]) -> None:
    """lapacke.h must preprocess before anything compiles: one line naming the
    packages, not a compiler error minutes into the build"""
    cc = (os.environ.get("CC") or "cc").split()
    args = cc + [f"-I{d}" for d in include_dirs] + ["-E", "-x", "c", "-"]
    try:
        r = subprocess.run(args, input="#include <lapacke.h>\n", capture_output=True, text=True)
        ok = r.returncode == 0
    except OSError:
        ok = False
    if not ok:
        raise RuntimeError(LAPACKE_MISSING)


LAPACKE_INCLUDE = _pkg("--cflags-only-I", "lapacke", "-I", [])
_check_lapacke(LAPACKE_INCLUDE)


def _load_cdef():
    # by path: cffi runs this file outside the package (no `import mwidth`)
    spec = importlib.util.spec_from_file_location("_mwidth_cdef", HERE / "_cdef.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


ffi = FFI()
ffi.cdef(_load_cdef().cdef(LIB / "include"))
ffi.set_source(
    "mwidth._mwidth",
    '#include "mwidth.h"',
    sources=[os.path.relpath(p, Path.cwd()) for d in LAYERS for p in sorted(d.glob("*.c"))],
    include_dirs=[str(LIB / "include")] + [str(d) for d in LAYERS] + LAPACKE_INCLUDE,
    library_dirs=_pkg("--libs-only-L", "lapacke", "-L", []),
    libraries=_pkg("--libs-only-l", "lapacke", "-l", ["lapacke"]) + ["m", "pthread"],
    extra_compile_args=["-std=c99", "-D_POSIX_C_SOURCE=200809L", "-O2", "-Wall", "-Wextra"],
)

if __name__ == "__main__":
    ffi.compile(verbose=True)
