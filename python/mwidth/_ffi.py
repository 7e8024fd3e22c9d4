"""The compiled extension; refuses to load a build of another version."""
from __future__ import annotations

from ._mwidth import ffi, lib

_built = ffi.string(lib.mw_version()).decode()
from . import __version__  # noqa: E402

if _built != __version__:
    raise ImportError(f"mwidth {__version__} found C library {_built}: reinstall with 'pip install ./python'")

__all__ = ["ffi", "lib"]
