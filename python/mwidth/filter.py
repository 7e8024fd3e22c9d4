# SPDX-License-Identifier: BSD-3-Clause
"""The control path's low-pass filter as one value, the library's mw_filter.

``Filter.cascade(n, f0)`` is the paper's H(z)^n of eq. (3), n identical
first-order sections (1 - a) z / (z - a), a = exp(-w0 T); ``Filter.butter``
and ``Filter.bessel`` are the digital filters ``scipy.signal.butter(N, f0,
fs=1/T)`` and ``scipy.signal.bessel(N, f0, norm='phase', fs=1/T)`` design
(bilinear transform pre-warped at f0, unit DC gain, scipy's section pairing);
``Filter.sos(rows)`` takes user sections (b0 b1 b2 a0 a1 a2 per row), and
on an instance ``f.sos(T)`` returns its sections for ``scipy.signal.sosfilt``.

A Filter holds a kind, an order and a cut-off; the sample period T [s] is
given to each method, which designs the filter in C (lib/model/filter.c) for that T:
the cut-off's range (1e-4/T <= w0 < pi/T) is checked there. SI units: f0 [Hz],
w0 [rad/s], T [s].
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .errors import MwValueError, as_array, as_float, as_int, check, cutoff, new_param_error

KINDS = ("cascade", "butter", "bessel", "sos")
_KIND_C = {"cascade": lib.MW_FILTER_CASCADE, "butter": lib.MW_FILTER_BUTTER,
           "bessel": lib.MW_FILTER_BESSEL, "sos": lib.MW_FILTER_SOS}
_CUTOFF_FIELDS = ("f0", "w0", "T")

Row = tuple[float, float, float, float, float, float]


class _ClassOrInstance:
    """A method that is one function on the class and another on an instance:
    Filter.sos(rows) builds a filter, f.sos(T) returns f's sections."""

    def __init__(self, on_class: str, on_instance: str) -> None:
        self.on_class, self.on_instance = on_class, on_instance

    def __get__(self, obj: Any, cls: Any = None) -> Any:
        if obj is None:
            return getattr(cls, self.on_class)
        return getattr(obj, self.on_instance)


@dataclass(frozen=True)
class Filter:
    """The control path's low-pass filter, the library's mw_filter.

    Built with the classmethods `cascade`, `butter`, `bessel` and `sos`;
    the fields are checked on construction (the cut-off against Nyquist
    only once a method gives the sample period T [s]).

    Parameters
    ----------
    kind : {"cascade", "butter", "bessel", "sos"}
        The filter family.
    order : int
        The order: cascade 0..8, the others 1..8; for sos the degree of the
        sections' product.
    f0 : float, optional
        Cut-off [Hz], 1e-4/(2 pi T) <= f0 < 1/(2 T); exactly one of `f0`
        and `w0` (neither for sos, nor for the cascade of order 0).
    w0 : float, optional
        Cut-off [rad/s], 1e-4/T <= w0 < pi/T, in place of `f0`.
    sections : tuple of tuple of float, optional
        The rows b0 b1 b2 a0 a1 a2 of a sos filter (1..4 rows); None for
        the other kinds.

    Raises
    ------
    ValueError
        A field is outside its range (the message names it and the range).
    TypeError
        A field has the wrong type.

    Examples
    --------
    >>> f = mwidth.Filter.cascade(2, 30.0)
    >>> f.kind, f.order, f.f0
    ('cascade', 2, 30.0)
    """

    kind: str
    order: int
    f0: Optional[float] = None
    w0: Optional[float] = None
    sections: Optional[tuple[Row, ...]] = None

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {', '.join(KINDS)}, got {self.kind!r}")
        as_int("order", self.order)
        if self.kind == "sos":
            if self.sections is None or self.f0 is not None or self.w0 is not None:
                raise ValueError("a sos filter is given by its sections, without f0 or w0")
        elif self.kind == "cascade" and self.order == 0 and self.f0 is None and self.w0 is None:
            pass                     # no filter: the cut-off would not be used
        else:
            if self.sections is not None:
                raise ValueError(f"a {self.kind} filter takes no sections")
            f0, w0 = cutoff(self.f0, self.w0)
            w = 2.0 * math.pi * f0 if f0 else w0
            if not (math.isfinite(w) and w > 0.0):
                name = "f0" if f0 else "w0"
                raise ValueError(f"{name} must be a finite cut-off > 0 {'Hz' if f0 else 'rad/s'}, got {f0 or w0}")
        if self.kind == "cascade" and type(self.order) is int and 0 <= self.order <= lib.MW_FILTER_MAX_ORDER:
            return                   # nothing else C could refuse before T is known
        # order, kind and sections do not depend on T: check them now, at a T
        # that puts the cut-off mid-band (w T = 1) where that is possible
        T_ref = 1e-3 if self.kind == "sos" or self._w() == 0.0 else min(max(1.0 / self._w(), 1e-6), 1.0)
        try:
            self._c(T_ref)
        except MwValueError as exc:
            if getattr(exc, "field", None) not in _CUTOFF_FIELDS:
                raise

    # ---- constructors -----------------------------------------------------
    @classmethod
    def cascade(cls, n: int, f0: Optional[float] = None, *, w0: Optional[float] = None) -> "Filter":
        """The paper's H(z)^n of eq. (3): n identical first-order sections.

        Parameters
        ----------
        n : int
            Number of sections, 0..8 (0: no filter; the cut-off may then be
            left out).
        f0 : float, optional
            Cut-off [Hz], > 0 and below Nyquist of the T it is used at;
            exactly one of `f0` and `w0`.
        w0 : float, optional
            Cut-off [rad/s], keyword-only, in place of `f0`.

        Returns
        -------
        Filter
            The cascade (1 - a) z / (z - a) to the n, a = exp(-w0 T).

        Raises
        ------
        ValueError
            `n` is outside 0..8, or not exactly one cut-off is given.
        TypeError
            `n` is not an integer.

        Examples
        --------
        >>> f = mwidth.Filter.cascade(2, 30.0)
        >>> round(f.pole_radius(1e-3), 6)
        0.828204
        """
        n = as_int("n", n)
        if n == 0 and f0 is None and w0 is None:
            return cls("cascade", 0)
        return cls("cascade", n, *_cut(f0, w0))

    @classmethod
    def butter(cls, order: int, f0: Optional[float] = None, *, w0: Optional[float] = None) -> "Filter":
        """A digital Butterworth low-pass, as ``scipy.signal.butter(order, f0, fs=1/T)``.

        Parameters
        ----------
        order : int
            Filter order, 1..8.
        f0 : float, optional
            Cut-off [Hz], > 0 and below Nyquist of the T it is used at;
            exactly one of `f0` and `w0`.
        w0 : float, optional
            Cut-off [rad/s], keyword-only, in place of `f0`.

        Returns
        -------
        Filter
            The Butterworth filter (designed in C for each T).

        Raises
        ------
        ValueError
            `order` is outside 1..8, or not exactly one cut-off is given.
        TypeError
            `order` is not an integer.

        Examples
        --------
        >>> f = mwidth.Filter.butter(2, 30.0)
        >>> f.sos(1e-3).shape
        (1, 6)
        """
        return cls("butter", as_int("order", order), *_cut(f0, w0))

    @classmethod
    def bessel(cls, order: int, f0: Optional[float] = None, *, w0: Optional[float] = None) -> "Filter":
        """A digital Bessel low-pass, as ``scipy.signal.bessel(order, f0, norm='phase', fs=1/T)``.

        Parameters
        ----------
        order : int
            Filter order, 1..8.
        f0 : float, optional
            Cut-off [Hz], > 0 and below Nyquist of the T it is used at;
            exactly one of `f0` and `w0`.
        w0 : float, optional
            Cut-off [rad/s], keyword-only, in place of `f0`.

        Returns
        -------
        Filter
            The Bessel filter (designed in C for each T).

        Raises
        ------
        ValueError
            `order` is outside 1..8, or not exactly one cut-off is given.
        TypeError
            `order` is not an integer.

        Examples
        --------
        >>> f = mwidth.Filter.bessel(3, 30.0)
        >>> f.sos(1e-3).shape
        (2, 6)
        """
        return cls("bessel", as_int("order", order), *_cut(f0, w0))

    @classmethod
    def _from_sos(cls, sections: ArrayLike) -> "Filter":
        """A filter of user second-order sections (on an instance: its sections).

        ``Filter.sos(sections)`` builds the filter; on an instance,
        ``f.sos(T)`` is ``f.sos_coefficients(T)``: the rows for
        ``scipy.signal.sosfilt``.

        Parameters
        ----------
        sections : array_like, shape (n_sections, 6)
            1..4 rows b0 b1 b2 a0 a1 a2 (as scipy's ``output='sos'``). Each
            row is divided by its a0; the sections must be stable (|pole| <=
            1 - 1e-6) and their product a unit-DC-gain low-pass (within 1e-9;
            numbers given to fewer digits, as numpy prints them, within what
            their rounding explains, then normalised: filter.h,
            MW_FILTER_DC_ROUND_MAX).

        Returns
        -------
        Filter
            The sos filter; its order is the degree of the sections' product.

        Raises
        ------
        ValueError
            The shape is wrong, the sections are unstable or not a unit-DC
            low-pass, or ``sections[i][j]`` is an integer beyond the double
            range.
        TypeError
            A coefficient is not a real number (bool, complex, str).

        Examples
        --------
        >>> rows = mwidth.Filter.butter(2, 30.0).sos(1e-3)
        >>> mwidth.Filter.sos(rows).order
        2
        """
        rows = _rows(sections)
        # the order is the degree of the product, as C counts it (filter.h)
        order = int(_init_c("sos", 0, None, None, rows, 1e-3).order)
        return cls("sos", order, sections=rows)  # type: ignore[arg-type]

    # ``Filter.sos(rows)`` constructs, ``f.sos(T)`` gives f's sections (below)
    sos = _ClassOrInstance("_from_sos", "sos_coefficients")

    # ---- the C value --------------------------------------------------------
    def _c_kind(self) -> int:
        """The mw_filter_kind of this filter."""
        return _KIND_C[self.kind]

    def _w(self) -> float:
        if self.f0 is None and self.w0 is None:
            return 0.0
        return 2.0 * math.pi * self.f0 if self.f0 is not None else float(self.w0)  # type: ignore[arg-type]

    def _c(self, T: float) -> Any:
        """The mw_filter designed for sample period T [s]."""
        f = _init_c(self.kind, self.order, self.f0, self.w0, self.sections, T)
        if self.kind == "sos" and f.order != self.order:
            raise ValueError(f"order must be the sections' degree {f.order}, got {self.order}")
        return f

    # ---- what the filter is -------------------------------------------------
    def sos_coefficients(self, T: float) -> NDArray[np.float64]:
        """The filter's sections at sample period T, for ``scipy.signal.sosfilt``.

        A cascade gives its n first-order rows (1-a) 0 0 1 -a 0 (one unity
        row for n = 0), on which sosfilt does eq. (3)'s arithmetic, bit for
        bit the law's (the C value pairs them into biquads, whose
        1 - 2a + a^2 loses digits at low w0 T).

        Parameters
        ----------
        T : float
            Sample period [s], 1e-6..1; the cut-off must be below 1/(2 T).

        Returns
        -------
        numpy.ndarray, shape (rows, 6)
            Rows b0 b1 b2 1 a1 a2.

        Raises
        ------
        ValueError
            `T` or the cut-off at `T` is out of range.

        Examples
        --------
        >>> mwidth.Filter.cascade(2, 30.0).sos_coefficients(1e-3).round(4)
        array([[ 0.1718,  0.    ,  0.    ,  1.    , -0.8282,  0.    ],
               [ 0.1718,  0.    ,  0.    ,  1.    , -0.8282,  0.    ]])
        """
        f = self._c(T)
        if self.kind == "cascade":
            if f.order == 0:
                return np.array([[1.0, 0.0, 0.0, 1.0, 0.0, 0.0]])
            return np.array([[f.b, 0.0, 0.0, 1.0, -f.a, 0.0]] * f.order)
        return np.array([[f.sos[i][j] for j in range(6)] for i in range(f.n_sections)])

    def polynomials(self, T: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The transfer function's coefficients at sample period T.

        Parameters
        ----------
        T : float
            Sample period [s], 1e-6..1; the cut-off must be below 1/(2 T).

        Returns
        -------
        num, den : numpy.ndarray
            H = sum num[k] z^-k / sum den[k] z^-k, both of length order + 1.

        Raises
        ------
        ValueError
            `T` or the cut-off at `T` is out of range.

        Examples
        --------
        >>> num, den = mwidth.Filter.cascade(1, 30.0).polynomials(1e-3)
        >>> num.round(4), den.round(4)
        (array([0.1718, 0.    ]), array([ 1.    , -0.8282]))
        """
        f = self._c(T)
        num = ffi.new("double[]", lib.MW_FILTER_MAX_ORDER + 1)
        den = ffi.new("double[]", lib.MW_FILTER_MAX_ORDER + 1)
        n = lib.mw_filter_polynomials(f, num, den)
        return np.array(ffi.unpack(num, n + 1)), np.array(ffi.unpack(den, n + 1))

    def tf(self, T: float) -> Any:
        """The filter as a python-control TransferFunction with dt = T.

        Parameters
        ----------
        T : float
            Sample period [s], 1e-6..1; the cut-off must be below 1/(2 T).

        Returns
        -------
        control.TransferFunction
            H(z), discrete with dt = `T`.

        Raises
        ------
        ValueError
            `T` or the cut-off at `T` is out of range.

        Examples
        --------
        >>> H = mwidth.Filter.cascade(2, 30.0).tf(1e-3)
        >>> round(float(H.dcgain()), 9)
        1.0
        """
        import control
        num, den = self.polynomials(T)
        # equal lengths: coefficients in z^-1 are those of z^order in z
        return control.TransferFunction(num, den, T)

    def freqresp(self, w: ArrayLike, T: float) -> NDArray[np.complex128]:
        """The frequency response H(e^{j w T}).

        Parameters
        ----------
        w : array_like
            Angular frequencies [rad/s], >= 0.
        T : float
            Sample period [s], 1e-6..1; the cut-off must be below 1/(2 T).

        Returns
        -------
        numpy.ndarray of complex
            H at each w, of the shape of `w`.

        Raises
        ------
        ValueError
            `T`, the cut-off or a frequency is out of range.

        Examples
        --------
        >>> H = mwidth.Filter.cascade(1, 30.0).freqresp([0.0, 2 * np.pi * 30.0], 1e-3)
        >>> np.abs(H).round(3)
        array([1.   , 0.708])
        """
        f = self._c(T)
        wa = np.ascontiguousarray(as_array("w", w))
        re, im = np.empty_like(wa), np.empty_like(wa)
        perr = new_param_error()
        check(lib.mw_filter_response(f, ffi.from_buffer("double[]", wa),
                                     ffi.from_buffer("double[]", re, require_writable=True),
                                     ffi.from_buffer("double[]", im, require_writable=True), wa.size, perr),
              "Filter.freqresp", perr)
        return re + 1j * im

    def impulse(self, n: int, T: float) -> NDArray[np.float64]:
        """The first n samples of the impulse response, from rest.

        Parameters
        ----------
        n : int
            Number of samples, >= 0.
        T : float
            Sample period [s], 1e-6..1; the cut-off must be below 1/(2 T).

        Returns
        -------
        numpy.ndarray
            h[0], ..., h[n-1].

        Raises
        ------
        ValueError
            `n` < 0, or `T` or the cut-off at `T` is out of range.
        TypeError
            `n` is not an integer.

        Examples
        --------
        >>> mwidth.Filter.cascade(1, 30.0).impulse(3, 1e-3).round(4)
        array([0.1718, 0.1423, 0.1178])
        """
        n = as_int("n", n)
        if n < 0:
            raise ValueError(f"n must be a number of samples >= 0, got {n}")
        f = self._c(T)
        h = np.empty(n)
        lib.mw_filter_impulse(f, ffi.from_buffer("double[]", h, require_writable=True), n)
        return h

    def filter(self, u: ArrayLike, T: float) -> NDArray[np.float64]:
        """The filter run on u from rest, with the law's per-sample arithmetic.

        Parameters
        ----------
        u : array_like
            The input samples.
        T : float
            Sample period [s], 1e-6..1; the cut-off must be below 1/(2 T).

        Returns
        -------
        numpy.ndarray
            The output, of the shape of `u`.

        Raises
        ------
        ValueError
            `T` or the cut-off at `T` is out of range.
        TypeError
            `u` holds something other than real numbers.

        Examples
        --------
        >>> mwidth.Filter.cascade(1, 30.0).filter([1.0, 1.0, 1.0], 1e-3).round(4)
        array([0.1718, 0.3141, 0.4319])
        """
        f = self._c(T)
        ua = np.ascontiguousarray(as_array("u", u))
        y = np.empty_like(ua)
        s = ffi.new("mw_filter_state *")
        lib.mw_filter_reset(f, s, 0.0)
        lib.mw_filter_run(f, s, ffi.from_buffer("double[]", ua),
                          ffi.from_buffer("double[]", y, require_writable=True), ua.size)
        return y

    def pole_radius(self, T: float) -> float:
        """The largest pole magnitude at sample period T.

        Parameters
        ----------
        T : float
            Sample period [s], 1e-6..1; the cut-off must be below 1/(2 T).

        Returns
        -------
        float
            max |pole| (< 1): the impulse response decays as
            k^(order-1) radius^k.

        Raises
        ------
        ValueError
            `T` or the cut-off at `T` is out of range.

        Examples
        --------
        >>> round(mwidth.Filter.cascade(2, 30.0).pole_radius(1e-3), 4)
        0.8282
        """
        return float(lib.mw_filter_pole_radius(self._c(T)))

    def as_dict(self) -> dict[str, Any]:
        """The filter as a dict for JSON answers.

        Returns
        -------
        dict
            "kind", "order", and "f0" or "w0" (sos: "sections").

        Examples
        --------
        >>> mwidth.Filter.cascade(2, 30.0).as_dict()
        {'kind': 'cascade', 'order': 2, 'f0': 30.0}
        """
        d: dict[str, Any] = {"kind": self.kind, "order": self.order}
        if self.kind == "sos":
            d["sections"] = [list(r) for r in self.sections or ()]
        elif self.f0 is not None:
            d["f0"] = self.f0
        elif self.w0 is not None:
            d["w0"] = self.w0
        return d


def _init_c(kind: str, order: int, f0: Optional[float], w0: Optional[float],
            sections: Optional[tuple[Row, ...]], T: float) -> Any:
    """mw_filter_init / mw_filter_init_sos; MwValueError naming the field (its
    ``field`` attribute holds C's name) for a refused filter."""
    T = as_float("T", T)
    f = ffi.new("mw_filter *")
    perr = new_param_error()
    if kind == "sos":
        flat = np.ascontiguousarray(np.array(sections, dtype=np.float64).ravel())
        rc = lib.mw_filter_init_sos(f, ffi.from_buffer("double[]", flat), len(sections or ()), T, perr)
    else:
        # the cascade of order 0 is unity whatever its cut-off: one mid-band
        c0, c1 = (0.0, 1.0 / T) if kind == "cascade" and order == 0 and f0 is None and w0 is None \
            else cutoff(f0, w0)
        rc = lib.mw_filter_init(f, _KIND_C[kind], order, c0, c1, T, perr)
    try:
        check(rc, f"Filter.{kind}", perr)
    except MwValueError as exc:
        field = ffi.string(perr.field).decode() if perr.field != ffi.NULL else None
        msg = str(exc)
        if kind == "cascade" and field == "order":
            msg = msg.replace(": order must", ": n (the number of sections) must", 1)
        err = MwValueError(rc, msg)
        err.field = field  # type: ignore[attr-defined]
        raise err from None
    return f


def _rows(sections: Any) -> tuple[Row, ...]:
    """The rows of Filter.sos as floats: a real numpy array, or a sequence of
    1..4 sequences of 6 real numbers (walked here, not by numpy, so that an
    odd element is named and deep nesting costs nothing)."""
    shape_msg = (f"sections must be an array of shape (n_sections, 6) with n_sections in "
                 f"[1, {lib.MW_FILTER_MAX_SECTIONS}]")
    if isinstance(sections, np.ndarray):
        if sections.dtype == bool or sections.dtype.kind not in "iuf":
            raise TypeError(f"sections must hold real numbers, got dtype {sections.dtype}")
        if sections.ndim != 2 or sections.shape[1] != 6 or \
                not 1 <= sections.shape[0] <= lib.MW_FILTER_MAX_SECTIONS:
            raise ValueError(f"{shape_msg}, got shape {sections.shape}")
        sections = sections.tolist()
    if isinstance(sections, (str, bytes)) or not isinstance(sections, (list, tuple)):
        raise TypeError(f"sections must be a list of rows of 6 numbers, got {type(sections).__name__}")
    if not 1 <= len(sections) <= lib.MW_FILTER_MAX_SECTIONS:
        raise ValueError(f"{shape_msg}, got {len(sections)} rows")
    rows = []
    for i, r in enumerate(sections):
        if isinstance(r, np.ndarray):
            r = r.tolist()
        if not isinstance(r, (list, tuple)) or len(r) != 6:
            what = f"{len(r)} elements" if isinstance(r, (list, tuple)) else type(r).__name__
            raise ValueError(f"{shape_msg}: row {i} must be 6 numbers b0 b1 b2 a0 a1 a2, got {what}")
        rows.append(tuple(as_float(f"sections[{i}][{j}]", v) for j, v in enumerate(r)))
    return tuple(rows)  # type: ignore[return-value]


def _cut(f0: Optional[float], w0: Optional[float]) -> tuple[Optional[float], Optional[float]]:
    f, w = cutoff(f0, w0)
    return (f, None) if f0 is not None else (None, w)
