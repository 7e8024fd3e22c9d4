# SPDX-License-Identifier: BSD-3-Clause
"""Errors from C codes: ``MwError`` carries ``.code`` and ``.name``;
``MwValueError`` is also a ``ValueError`` so callers can catch either."""
from __future__ import annotations

import math
import numbers
from typing import Any, Optional

import numpy as np

from ._ffi import ffi, lib


class MwError(Exception):
    """A libmwidth call failed with a negative MW_* code.

    Parameters
    ----------
    code : int
        The negative MW_* code the C call returned (< 0); kept as ``code``,
        its name (e.g. ``"MW_ERANGE"``) as ``name``.
    message : str
        What failed, naming the parameter and its range where C reports one.

    See Also
    --------
    MwValueError : The subclass for a value out of its range.

    Examples
    --------
    >>> try:
    ...     mwidth.Controller(T=2.0)
    ... except mwidth.MwError as e:
    ...     print(e.name, e.code < 0)
    MW_EINVAL True
    """

    def __init__(self, code: int, message: str) -> None:
        self.code = code
        self.name = ffi.string(lib.mw_error_name(code)).decode()
        super().__init__(message)


class MwValueError(MwError, ValueError):
    """An argument is outside its valid range (MW_EINVAL / MW_ERANGE).

    Also a `ValueError`, so that callers can catch either.

    Parameters
    ----------
    code : int
        The negative MW_* code, MW_EINVAL or MW_ERANGE.
    message : str
        What failed, naming the parameter and its range.

    Examples
    --------
    >>> try:
    ...     mwidth.Controller(T=2.0)
    ... except ValueError as e:
    ...     print(type(e).__name__, e.name)
    MwValueError MW_EINVAL
    """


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
    """A real number, or TypeError naming the parameter (bool, complex, str
    and other types); ValueError for an integer beyond the double range."""
    if type(v) is float:
        return v
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(v).__name__}")
    try:
        return float(v)
    except OverflowError:
        raise ValueError(f"{name} must be a real number within the double range (|{name}| < 1.8e308), "
                         f"got an integer of {_digits(v)} digits") from None


def as_finite(name: str, v: Any, unit: str = "") -> float:
    """as_float, and ValueError naming the parameter for NaN or an infinity."""
    x = as_float(name, v)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite{' [' + unit + ']' if unit else ''}, got {x}")
    return x


def as_int(name: str, v: Any, lo: int = -2**31, hi: int = 2**31 - 1) -> int:
    """An integer (numpy integers too), or TypeError naming the parameter;
    ValueError outside [lo, hi] (by default a C int's range)."""
    if isinstance(v, bool) or not isinstance(v, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {type(v).__name__}")
    i = int(v)
    if not lo <= i <= hi:
        got = i if abs(i) < 10**20 else f"an integer of {_digits(i)} digits"
        raise ValueError(f"{name} must be an integer in [{lo}, {hi}], got {got}")
    return i


def _digits(v: Any) -> int:
    """The number of decimal digits of an integer (estimated from its bits past
    the 4300 digits str() converts)."""
    i = abs(int(v))
    return len(str(i)) if i.bit_length() < 14000 else int(i.bit_length() * 0.3010299956639812) + 1


def cutoff(f0: Optional[float], w0: Optional[float]) -> tuple[float, float]:
    """(f0, w0) for C: exactly one given, the other 0."""
    if (f0 is None) == (w0 is None):
        raise ValueError("give the filter cut-off as exactly one of f0 [Hz] or w0 [rad/s]")
    return (as_float("f0", f0), 0.0) if f0 is not None else (0.0, as_float("w0", w0))


def as_array(name: str, v: Any, kind: str = "f") -> Any:
    """A numpy array of reals (kind "f", float) or integers (kind "i", C int;
    integral floats accepted), or TypeError naming the parameter; an element
    that is no number, or an integer beyond the double range, is named
    (``name[i]``)."""
    try:
        a = np.asarray(v)
    except (ValueError, OverflowError) as e:   # ragged nesting, too many dimensions
        raise ValueError(f"{name} must be a number or a rectangular array of numbers: {e}") from None
    if a.dtype == object:
        flat = [as_int(f"{name}[{i}]", x) if kind == "i" else as_float(f"{name}[{i}]", x)
                for i, x in enumerate(a.ravel())]
        a = np.array(flat, dtype=np.intc if kind == "i" else float).reshape(a.shape)
    if a.dtype == bool or a.dtype.kind not in ("iu" if kind == "i" else "iuf"):
        if kind == "i" and a.dtype.kind == "f" and np.all(np.isfinite(a)) and np.all(a == np.round(a)):
            return a.astype(np.intc)
        what = "an integer" if kind == "i" else "a real number"
        raise TypeError(f"{name} must be {what} or an array of them, got {a.dtype}")
    return a.astype(np.intc if kind == "i" else float)
