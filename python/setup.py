# SPDX-License-Identifier: BSD-3-Clause
"""setup.py: the parts of the build pyproject.toml cannot say.

- the cffi out-of-line API-mode extension (mwidth/_build.py), compiled from
  the C sources of lib/;
- the version, read from the repository's VERSION file;
- the sdist: it must build from a clean unpack anywhere, so it carries
  BUNDLED (the C library's sources, VERSION, LICENSE), copied into the
  release tree from the repository (or, when an sdist is re-made from an
  unpacked sdist, from there);
- the wheel tag: the extension uses only the stable ABI (cffi builds it with
  Py_LIMITED_API), so the wheel is cp39-abi3, for every CPython >= 3.9.
"""
from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.sdist import sdist

HERE = Path(__file__).resolve().parent
# a checkout has python/ beside lib/; an unpacked sdist has lib/ inside
SRC = HERE if (HERE / "lib" / "include" / "mwidth.h").is_file() else HERE.parent
# lib/'s source folders, one per layer, as lib/layers.mk lists them (the
# extension's build reads the same list)
LAYERS = re.search(r"^MW_LAYERS\s*:=(.*)$", (SRC / "lib" / "layers.mk").read_text(), re.M).group(1).split()
BUNDLED = (["VERSION", "LICENSE", "lib/layers.mk"] + [f"lib/{layer}/*.[ch]" for layer in LAYERS]
           + ["lib/include/*.h", "lib/include/mwidth/*.h"])


def bundled_files() -> list[Path]:
    out = []
    for pattern in BUNDLED:
        found = sorted(SRC.glob(pattern))
        if not found:
            raise RuntimeError(f"mwidth sdist: nothing matches {pattern} under {SRC}")
        out += found
    return out


class Sdist(sdist):
    def make_release_tree(self, base_dir, files):
        # cffi adds the extension's sources to the file list as ../lib/*/*.c,
        # which would be copied beside the release tree (python/lib/); they
        # go into it below instead
        inside = [f for f in files if not os.path.isabs(f) and not os.path.normpath(f).startswith("..")]
        super().make_release_tree(base_dir, inside)
        for f in bundled_files():
            dest = Path(base_dir) / f.relative_to(SRC)
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, dest)


setup(
    version=(SRC / "VERSION").read_text().strip(),
    cffi_modules=["mwidth/_build.py:ffi"],
    cmdclass={"sdist": Sdist},
    options={"bdist_wheel": {"py_limited_api": "cp39"}},
)
