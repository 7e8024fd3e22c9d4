# SPDX-License-Identifier: BSD-3-Clause
"""The package version: the installed distribution's metadata, which the build
takes from the repository's VERSION file (setup.py); the version compiled into
the C library (mw_version()) when mwidth runs uninstalled from a source tree."""
from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__: str = version("mwidth")
except PackageNotFoundError:  # a source tree on sys.path, not installed
    from ._mwidth import ffi as _ffi, lib as _lib

    __version__ = _ffi.string(_lib.mw_version()).decode()
