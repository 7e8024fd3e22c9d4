# SPDX-License-Identifier: BSD-3-Clause
"""Errors from C codes: ``MwError`` carries ``.code`` and ``.name``;
``MwValueError`` is also a ``ValueError`` so callers can catch either."""
from __future__ import annotations

import numbers
from typing import Any, Optional

import numpy as np

from ._ffi import ffi, lib


class MwError(Exception):
    """A libmwidth call failed; ``code`` is the negative MW_* code."""

    def __init__(self, code: int, message: str) -> None:
        self.code = code
        self.name = ffi.string(lib.mw_error_name(code)).decode()
        super().__init__(message)


class MwValueError(MwError, ValueError):
    """An argument is outside its valid range (MW_EINVAL / MW_ERANGE)."""


def new_param_error() -> Any:
    return ffi.new("mw_param_error *")


def check(rc: int, what: str, perr: Optional[Any] = None) -> int:
    """Raise for a negative code; the message names the parameter and its range
    as the C *_check() functions reported it."""
    if rc >= 0:
        return rc
    msg = ffi.string(lib.mw_strerror(rc)).decode()
    if perr is not None and perr.field != ffi.NULL:
        buf = ffi.new("char[256]")
        lib.mw_param_error_format(perr, buf, 256)
        msg = ffi.string(buf).decode()
    full = f"{what}: {msg}"
    if rc in (lib.MW_EINVAL, lib.MW_ERANGE):
        raise MwValueError(rc, full)
    raise MwError(rc, full)


def as_float(name: str, v: Any) -> float:
    """A real number, or TypeError naming the parameter."""
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(v).__name__}")
    return float(v)


def as_int(name: str, v: Any) -> int:
    """An integer (numpy integers too), or TypeError naming the parameter."""
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(v).__name__}")
    return int(v)


def cutoff(f0: Optional[float], w0: Optional[float]) -> tuple[float, float]:
    """(f0, w0) for C: exactly one given, the other 0."""
    if (f0 is None) == (w0 is None):
        raise ValueError("give the filter cut-off as exactly one of f0 [Hz] or w0 [rad/s]")
    return (as_float("f0", f0), 0.0) if f0 is not None else (0.0, as_float("w0", w0))


def as_array(name: str, v: Any, kind: str = "f") -> Any:
    """A numpy array of reals (kind "f", float) or integers (kind "i", C int;
    integral floats accepted), or TypeError naming the parameter."""
    a = np.asarray(v)
    if a.dtype == bool or a.dtype.kind not in ("iu" if kind == "i" else "iuf"):
        if kind == "i" and a.dtype.kind == "f" and np.all(np.isfinite(a)) and np.all(a == np.round(a)):
            return a.astype(np.intc)
        what = "an integer" if kind == "i" else "a real number"
        raise TypeError(f"{name} must be {what} or an array of them, got {a.dtype}")
    return a.astype(np.intc if kind == "i" else float)
