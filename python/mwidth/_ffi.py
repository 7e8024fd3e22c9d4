# SPDX-License-Identifier: BSD-3-Clause
"""The compiled extension; refuses to load a build of another version."""
from __future__ import annotations

from ._mwidth import ffi, lib

from ._version import __version__  # noqa: E402

_built = ffi.string(lib.mw_version()).decode()
# the installed metadata and the compiled library both come from VERSION;
# they differ only when a stale extension sits beside newer Python files
if _built != __version__:
    raise ImportError(f"mwidth {__version__} found C library {_built}: reinstall with 'pip install ./python'")

__all__ = ["ffi", "lib"]
