# SPDX-License-Identifier: BSD-3-Clause
"""The force law F = M H(z)^n D(z) x_q (eq. 4), H(z)^n or any Filter, and the
encoder quantizer."""
from __future__ import annotations

import threading
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .errors import as_array, as_finite, as_float, as_int, check, cutoff, new_param_error
from .filter import Filter


def quantize(x: ArrayLike, delta: float) -> NDArray[np.float64]:
    """Quantize positions as an incremental encoder does: x_q = delta floor(x/delta).

    floor is what an incremental encoder does; D(z) removes its constant
    -delta/2 bias, so eq. (26) applies (see quantize.h).

    Parameters
    ----------
    x : array_like
        Positions [m], finite, whose counts x/delta fit in int32.
    delta : float
        Encoder resolution [m/count], finite, > 0.

    Returns
    -------
    numpy.ndarray
        x_q [m], of the shape of `x`.

    Raises
    ------
    ValueError
        `delta` is not a finite value > 0, or an x cannot be quantized.
    TypeError
        `x` or `delta` is not real.

    Examples
    --------
    >>> mwidth.quantize([0.0, 1.2e-4, -1e-5], 5e-5)
    array([ 0.e+00,  1.e-04, -5.e-05])
    """
    d = as_float("delta", delta)
    xa = np.ascontiguousarray(as_array("x", x))
    out = np.empty_like(xa)
    bad = ffi.new("size_t *")
    rc = lib.mw_quantize_array(ffi.from_buffer("double[]", xa), ffi.from_buffer("double[]", out, require_writable=True),
                               xa.size, d, bad)
    if rc == lib.MW_EINVAL and not (d > 0 and np.isfinite(d)):
        raise ValueError(f"delta must be a finite encoder resolution > 0 m, got {d}")
    if rc < 0:
        raise ValueError(f"x[{bad[0]}] = {xa.flat[bad[0]]} cannot be quantized with delta = {d} m "
                         f"({ffi.string(lib.mw_strerror(rc)).decode()}; counts must fit in int32)")
    return out


def _renderer_fields(cfg: Any, renderer: str, K: float, B: float, Mp: float, Kc: float, Bc: float) -> None:
    """Puts the renderer (law.h) into an mw_law_config: "direct" with the wall
    K [N/m], B [N*s/m], or "indirect" with the proxy Mp [kg] and the coupling
    Kc [N/m], Bc [N*s/m]; the C check names a bad field."""
    kinds = {"direct": lib.MW_RENDERER_DIRECT, "indirect": lib.MW_RENDERER_INDIRECT}
    if renderer not in kinds:
        raise ValueError(f"renderer must be 'direct' or 'indirect', got {renderer!r}")
    cfg.renderer = kinds[renderer]
    cfg.K, cfg.B = as_float("K", K), as_float("B", B)
    cfg.Mp, cfg.Kc, cfg.Bc = as_float("Mp", Mp), as_float("Kc", Kc), as_float("Bc", Bc)


class ForceLaw:
    """The direct virtual-mass rendering law of eq. (4), the library's mw_law.

    A new law is unprimed: its first sample primes the history, so it starts
    at 0 N wherever the device rests. ``reset(x0)`` primes at x0 explicitly.
    A non-finite input latches a fault (0 N out) until ``reset``.

    ``renderer="direct"`` adds the wall K [N/m] (on x - x0, x0 the rest
    position of ``reset``) and B [N*s/m] (on the backward difference);
    ``renderer="indirect"`` renders a virtual coupling Kc [N/m], Bc [N*s/m]
    to a proxy mass Mp [kg] instead (law.h).

    Threads: a ForceLaw is one loop's state and is not shared between threads
    at once. The C step runs without the GIL, so two overlapping calls would
    corrupt the history; ``reset``, ``step``, ``run`` and ``set_M`` take a
    non-blocking lock and raise RuntimeError when another thread is inside
    one of them. Handing a law to another thread between calls is fine.

    Parameters
    ----------
    M : float
        Virtual mass [kg], either sign, |M| <= 1000 (keyword-only, as all).
    n : int, optional
        Number of first-order low-pass sections, 0..8 (or give `filter`).
    T : float, default 1e-3
        Sample period [s], 1e-6..1.
    f0 : float, optional
        Cut-off [Hz] below Nyquist 1/(2 T); exactly one of `f0` and `w0`
        with `n`.
    w0 : float, optional
        Cut-off [rad/s] below pi/T, in place of `f0`.
    F_max : float, default 10.0
        Force limit [N], > 0.
    filter : Filter, optional
        In place of `n`, `f0`, `w0`: any Filter (designed for `T` here),
        rendering F = M H(z) D(z) x_q.
    renderer : {"direct", "indirect"}, default "direct"
        The renderer kind.
    K : float, default 0.0
        Wall stiffness [N/m] (direct), on x - x0, |K| <= 1e9.
    B : float, default 0.0
        Wall damping [N*s/m] (direct), on the backward difference,
        |B| <= 1e9.
    Mp : float, default 0.0
        Proxy mass [kg] (indirect), in (0, 1000] there.
    Kc : float, default 0.0
        Coupling stiffness [N/m] (indirect), in (0, 1e9] there.
    Bc : float, default 0.0
        Coupling damping [N*s/m] (indirect), 0..1e9.

    Raises
    ------
    ValueError
        A parameter is outside its range (named), or `filter` is given with
        `n`, `f0` or `w0`.
    TypeError
        Neither `n` nor `filter` is given, or a value has the wrong type.

    Examples
    --------
    >>> law = mwidth.ForceLaw(M=0.05, n=2, f0=30.0, T=1e-3)
    >>> law.reset(0.0)
    >>> [round(law.step(x), 4) for x in (0.0, 1e-4, 2e-4)]
    [0.0, 0.1476, 0.2444]
    """

    def __init__(self, *, M: float, n: Optional[int] = None, T: float = 1e-3,
                 f0: Optional[float] = None, w0: Optional[float] = None, F_max: float = 10.0,
                 filter: Optional[Filter] = None, renderer: str = "direct", K: float = 0.0,
                 B: float = 0.0, Mp: float = 0.0, Kc: float = 0.0, Bc: float = 0.0) -> None:
        cfg = ffi.new("mw_law_config *")
        _renderer_fields(cfg, renderer, K, B, Mp, Kc, Bc)
        cfg.M = as_float("M", M)
        cfg.T = as_float("T", T)
        cfg.F_max = as_float("F_max", F_max)
        if filter is not None:
            if not isinstance(filter, Filter):
                raise TypeError(f"filter must be an mwidth.Filter, got {type(filter).__name__}")
            given = [k for k, v in (("n", n), ("f0", f0), ("w0", w0)) if v is not None]
            if given:
                raise ValueError(f"{', '.join(given)} must not be given with filter "
                                 "(the filter's order and cut-off count)")
            cfg.filter = filter._c(cfg.T)[0]    # n = f0 = w0 = 0
        else:
            if n is None:
                raise TypeError("ForceLaw needs n (0..8 sections) or filter")
            cfg.n = as_int("n", n)
            cfg.f0, cfg.w0 = cutoff(f0, w0)
        self._law = ffi.new("mw_law *")
        self._busy = threading.Lock()   # overlapping use from two threads (class docstring)
        perr = new_param_error()
        check(lib.mw_law_init(self._law, cfg, perr), "ForceLaw", perr)
        self.M, self.T, self.F_max = cfg.M, cfg.T, cfg.F_max
        self.filter = filter
        if filter is not None:
            self.n, self.w0 = None, (float(cfg.filter.w0) or None)
        else:
            self.n = cfg.n
            w = ffi.new("double *")
            lib.mw_cutoff_w0(cfg.f0, cfg.w0, cfg.T, w, ffi.NULL)
            self.w0 = float(w[0])

    def reset(self, x0: float = 0.0) -> None:
        """Prime the history at x0 with the device at rest (0 N out); clears a fault.

        Parameters
        ----------
        x0 : float, default 0.0
            Rest position [m], finite.

        Raises
        ------
        ValueError
            `x0` is not finite.
        RuntimeError
            Another thread is inside this law.

        Examples
        --------
        >>> law = mwidth.ForceLaw(M=0.05, n=2, f0=30.0)
        >>> law.reset(1e-3)
        >>> law.step(1e-3)
        0.0
        """
        x = as_finite("x0", x0, "m")
        self._enter("reset")
        try:
            lib.mw_law_reset(self._law, x)
        finally:
            self._busy.release()

    def _enter(self, what: str) -> None:
        if not self._busy.acquire(blocking=False):
            raise RuntimeError(f"ForceLaw.{what}: this law is in use by another thread "
                               "(a ForceLaw is not shared between threads at once)")

    def step(self, xq: float) -> float:
        """One sample: the force from the quantized position.

        Parameters
        ----------
        xq : float
            Quantized position [m]; a non-finite one latches a fault.

        Returns
        -------
        float
            Force F [N], within +-F_max (0 N while a fault is latched).

        Raises
        ------
        TypeError
            `xq` is not a real number.
        RuntimeError
            Another thread is inside this law.

        Examples
        --------
        >>> law = mwidth.ForceLaw(M=0.05, n=2, f0=30.0)
        >>> law.step(0.0), round(law.step(1e-4), 4)
        (0.0, 0.1476)
        """
        x = as_float("xq", xq)
        self._enter("step")
        try:
            return float(lib.mw_law_step(self._law, x))
        finally:
            self._busy.release()

    def run(self, xq: ArrayLike) -> NDArray[np.float64]:
        """The forces for an array of quantized positions, in one C call.

        Bit-identical to calling `step` on each element.

        Parameters
        ----------
        xq : array_like
            Quantized positions [m].

        Returns
        -------
        numpy.ndarray
            Forces [N], of the shape of `xq`.

        Raises
        ------
        TypeError
            `xq` holds something other than real numbers.
        RuntimeError
            Another thread is inside this law.

        Examples
        --------
        >>> law = mwidth.ForceLaw(M=0.05, n=2, f0=30.0)
        >>> law.run([0.0, 1e-4, 2e-4]).round(4)
        array([0.    , 0.1476, 0.2444])
        """
        xa = np.ascontiguousarray(as_array("xq", xq), dtype=np.float64)
        out = np.empty_like(xa)
        self._enter("run")
        try:
            lib.mw_law_run(self._law, ffi.from_buffer("double[]", xa),
                           ffi.from_buffer("double[]", out, require_writable=True), xa.size)
        finally:
            self._busy.release()
        return out

    def set_M(self, M: float) -> None:
        """Change the virtual mass, keeping the filter state.

        Parameters
        ----------
        M : float
            Virtual mass [kg], |M| <= 1000.

        Raises
        ------
        ValueError
            `M` is out of range.
        RuntimeError
            Another thread is inside this law.

        Examples
        --------
        >>> law = mwidth.ForceLaw(M=0.05, n=2, f0=30.0)
        >>> law.set_M(-0.02)
        >>> law.M
        -0.02
        """
        perr = new_param_error()
        m = as_float("M", M)
        self._enter("set_M")
        try:
            check(lib.mw_law_set_M(self._law, m, perr), "ForceLaw.set_M", perr)
        finally:
            self._busy.release()
        self.M = m

    @property
    def status(self) -> int:
        """The law's MW_LAW_* status bits.

        Returns
        -------
        int
            1 saturated (last sample), 2 fault latched, 4 unprimed.

        Examples
        --------
        >>> mwidth.ForceLaw(M=0.05, n=2, f0=30.0).status
        4
        """
        return int(lib.mw_law_status(self._law))

    @property
    def saturated(self) -> bool:
        """Whether the last output was clipped to +-F_max.

        Returns
        -------
        bool
            True if saturated.

        Examples
        --------
        >>> law = mwidth.ForceLaw(M=1.0, n=0, f0=30.0, F_max=1.0)
        >>> _ = law.run([0.0, 0.0, 1.0])
        >>> law.saturated
        True
        """
        return bool(self.status & lib.MW_LAW_SATURATED)

    @property
    def faulted(self) -> bool:
        """Whether a fault is latched: the output is 0 N until reset().

        Returns
        -------
        bool
            True after a non-finite input, until `reset`.

        Examples
        --------
        >>> law = mwidth.ForceLaw(M=0.05, n=2, f0=30.0)
        >>> law.step(float("nan")), law.faulted
        (0.0, True)
        """
        return bool(self.status & lib.MW_LAW_FAULT)

    @property
    def saturations(self) -> int:
        """The number of saturated samples since construction.

        Returns
        -------
        int
            The count.

        Examples
        --------
        >>> law = mwidth.ForceLaw(M=1.0, n=0, f0=30.0, F_max=1.0)
        >>> _ = law.run([0.0, 0.0, 1.0, 2.0])
        >>> law.saturations
        1
        """
        return int(lib.mw_law_saturations(self._law))

    def __repr__(self) -> str:
        if self.filter is not None:
            return f"ForceLaw(M={self.M}, filter={self.filter!r}, T={self.T}, F_max={self.F_max})"
        return f"ForceLaw(M={self.M}, n={self.n}, w0={self.w0}, T={self.T}, F_max={self.F_max})"
