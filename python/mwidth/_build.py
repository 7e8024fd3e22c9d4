"""cffi out-of-line API-mode build of ``mwidth._mwidth`` from the lib/ sources.

The extension compiles the very C files that make up libmwidth (no second
implementation, no dlopen of an unknown copy) and includes the real public
header, so any drift between ``cdef/*.h`` and ``lib/include`` fails at build time.
"""
from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

from cffi import FFI

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
LIB = ROOT / "lib"
if not (LIB / "include" / "mwidth.h").is_file():
    raise RuntimeError(f"libmwidth sources not found at {LIB}: build from a checkout")


def _pkg_libs(name: str, fallback: list[str]) -> list[str]:
    if shutil.which("pkg-config"):
        r = subprocess.run(["pkg-config", "--libs-only-l", name], capture_output=True, text=True)
        if r.returncode == 0 and r.stdout.strip():
            return [t[2:] for t in r.stdout.split() if t.startswith("-l")]
    return fallback


ffi = FFI()
ffi.cdef("\n".join(p.read_text() for p in sorted((HERE / "cdef").glob("*.h"))))
ffi.set_source(
    "mwidth._mwidth",
    '#include "mwidth.h"',
    sources=[os.path.relpath(p, Path.cwd()) for p in sorted(LIB.glob("*.c"))],
    include_dirs=[str(LIB / "include"), str(LIB)],
    libraries=_pkg_libs("lapacke", ["lapacke"]) + ["m", "pthread"],
    extra_compile_args=["-std=c99", "-D_POSIX_C_SOURCE=200809L", "-O2", "-Wall", "-Wextra"],
)

if __name__ == "__main__":
    ffi.compile(verbose=True)
