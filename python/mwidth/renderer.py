# SPDX-License-Identifier: BSD-3-Clause
"""Z-Width: the renderer as a value (renderer.h) and the analyses' renderer
side. A controller carries its renderer, ``Controller(T, filter, delay,
renderer=Renderer.direct(K=..., B=..., M=...))``, and every analysis of
stability.py, passivity.py, norm.py, accuracy.py and limitcycle.py answers
for it; the ``renderer_*`` functions here are their deprecated forms of one
release (the same results, with a DeprecationWarning).

``Renderer.direct(K, B, M)`` renders F = K x_q + B (1 - z^-1)/T x_q + M H D x_q
(Colgate and Schenkel's virtual wall plus the eq. 4 mass term with the
controller's filter); ``Renderer.indirect(Mp, Kc, Bc)`` a virtual coupling
Kc, Bc to a proxy mass Mp integrated by semi-implicit Euler. Each analysis
varies one parameter with the others fixed: ``vary`` is "K", "B" or "M" for
the direct renderer and the same letters for Kc, Bc and Mp of the indirect
one ("Kc", "Bc", "Mp" are accepted too). SI units: K, Kc [N/m], B, Bc
[N*s/m], M, Mp [kg], w [rad/s].

The loop model is the exact discrete one (eq. 22); the device's free
translation (ke = 0, and no spring holding it) is one closed-loop
eigenvalue at exactly 1, excluded as renderer.h says.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .controller import Controller, c_structs, deprecated_alias
from .errors import as_array, as_float, check, new_param_error
from .presets import Device, Environment

KINDS = ("direct", "indirect")


def j(x: float) -> Optional[float]:
    """A float for JSON: None (null) for an unbounded or missing value."""
    return None if not math.isfinite(x) else x
_VARY = {"M": 0, "K": 1, "B": 2, "Mp": 0, "Kc": 1, "Bc": 2}
_METHODS = {"auto": 0, "crossings": 1, "poles": 2}


@dataclass(frozen=True)
class Renderer:
    """The renderer: the map from the quantized position x_q to force.

    Built with `direct` or `indirect`; given to an analysis as
    ``Controller(..., renderer=...)``.

    Parameters
    ----------
    kind : {"direct", "indirect"}, default "direct"
        "direct" uses `K`, `B`, `M`; "indirect" uses `Mp`, `Kc`, `Bc`.
    K : float, default 0.0
        Spring [N/m] on x_q (direct), |K| <= 1e9.
    B : float, default 0.0
        Damper [N*s/m] on the backward difference (direct), |B| <= 1e9.
    M : float, default 0.0
        Mass [kg] of the eq. 4 term (direct), |M| <= 1000.
    Mp : float, default 1.0
        Proxy mass [kg] (indirect), in (0, 1000].
    Kc : float, default 1000.0
        Coupling stiffness [N/m] (indirect), in (0, 1e9].
    Bc : float, default 0.0
        Coupling damping [N*s/m] (indirect), 0..1e9.

    Raises
    ------
    ValueError
        `kind` is unknown or a parameter is out of its range (named).
    TypeError
        A parameter is not a real number.

    Examples
    --------
    >>> mwidth.Renderer.indirect(Mp=0.2, Kc=500.0).as_dict()
    {'kind': 'indirect', 'Mp': 0.2, 'Kc': 500.0, 'Bc': 0.0}
    """

    kind: str = "direct"
    K: float = 0.0
    B: float = 0.0
    M: float = 0.0
    Mp: float = 1.0
    Kc: float = 1000.0
    Bc: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind must be 'direct' or 'indirect', got {self.kind!r}")
        for name in ("K", "B", "M", "Mp", "Kc", "Bc"):
            object.__setattr__(self, name, as_float(name, getattr(self, name)))
        perr = new_param_error()
        check(lib.mw_renderer_check(self.to_c(), perr), "renderer", perr)

    @classmethod
    def direct(cls, K: float = 0.0, B: float = 0.0, M: float = 0.0) -> "Renderer":
        """The direct renderer: a spring and damper on x_q and the mass term of eq. 4.

        F = K x_q + B (1 - z^-1)/T x_q + M H D x_q (Colgate and Schenkel's
        virtual wall plus the eq. 4 mass term with the controller's filter).

        Parameters
        ----------
        K : float, default 0.0
            Spring [N/m] on x_q, |K| <= 1e9.
        B : float, default 0.0
            Damper [N*s/m] on the backward difference, |B| <= 1e9.
        M : float, default 0.0
            Virtual mass [kg], |M| <= 1000.

        Returns
        -------
        Renderer
            The direct renderer.

        Raises
        ------
        ValueError
            A parameter is out of its range (named).
        TypeError
            A parameter is not a real number.

        Examples
        --------
        >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1,
        ...                         renderer=mwidth.Renderer.direct(K=50.0))
        >>> r = mwidth.stability_bounds(mwidth.device("phantom-l2"), ctl, vary="K")
        >>> round(r.min, 1), round(r.max, 1), r.given_ok
        (0.0, 86.7, True)
        """
        return cls("direct", K=K, B=B, M=M)

    @classmethod
    def indirect(cls, Mp: float, Kc: float, Bc: float = 0.0) -> "Renderer":
        """The indirect renderer: a virtual coupling to a proxy mass.

        The proxy is integrated by semi-implicit Euler (renderer.h).

        Parameters
        ----------
        Mp : float
            Proxy mass [kg], in (0, 1000].
        Kc : float
            Coupling stiffness [N/m], in (0, 1e9].
        Bc : float, default 0.0
            Coupling damping [N*s/m], 0..1e9.

        Returns
        -------
        Renderer
            The indirect renderer.

        Raises
        ------
        ValueError
            A parameter is out of its range (named).
        TypeError
            A parameter is not a real number.

        Examples
        --------
        >>> mwidth.Renderer.indirect(Mp=0.2, Kc=500.0, Bc=1.0).kind
        'indirect'
        """
        return cls("indirect", Mp=Mp, Kc=Kc, Bc=Bc)

    def to_c(self) -> Any:
        """The C mw_renderer of these values.

        Returns
        -------
        cffi.FFI.CData
            A new ``mw_renderer *``.

        Examples
        --------
        >>> mwidth.Renderer.direct(K=100.0).to_c().K
        100.0
        """
        r = ffi.new("mw_renderer *")
        r.kind = lib.MW_RENDERER_INDIRECT if self.kind == "indirect" else lib.MW_RENDERER_DIRECT
        r.K, r.B, r.M, r.Mp, r.Kc, r.Bc = self.K, self.B, self.M, self.Mp, self.Kc, self.Bc
        return r

    def param_name(self, vary: str) -> str:
        """The CLI's name of the varied parameter for this renderer's kind.

        Parameters
        ----------
        vary : {"K", "B", "M", "Kc", "Bc", "Mp"}
            The parameter varied (K, B, M name Kc, Bc, Mp of the indirect
            renderer).

        Returns
        -------
        str
            K, B, M (direct) or Kc, Bc, Mp (indirect).

        Raises
        ------
        ValueError
            `vary` is none of these.

        Examples
        --------
        >>> mwidth.Renderer.indirect(Mp=0.2, Kc=500.0).param_name("K")
        'Kc'
        """
        return ffi.string(lib.mw_vary_name(self.to_c().kind, _vary(vary))).decode()

    def value(self, vary: str) -> float:
        """The renderer's own value of the varied parameter.

        Parameters
        ----------
        vary : {"K", "B", "M", "Kc", "Bc", "Mp"}
            The parameter, as for `param_name`.

        Returns
        -------
        float
            Its value in its unit (N/m, N*s/m or kg).

        Raises
        ------
        ValueError
            `vary` is none of these.

        Examples
        --------
        >>> mwidth.Renderer.indirect(Mp=0.2, Kc=500.0).value("K")
        500.0
        """
        return float(getattr(self, self.param_name(vary)))

    def as_dict(self) -> dict[str, Any]:
        """The renderer as a dict for JSON answers.

        Returns
        -------
        dict
            "kind" and its parameters: K, B, M (direct) or Mp, Kc, Bc.

        Examples
        --------
        >>> mwidth.Renderer.direct(K=100.0).as_dict()
        {'kind': 'direct', 'K': 100.0, 'B': 0.0, 'M': 0.0}
        """
        if self.kind == "direct":
            return {"kind": "direct", "K": self.K, "B": self.B, "M": self.M}
        return {"kind": "indirect", "Mp": self.Mp, "Kc": self.Kc, "Bc": self.Bc}


@dataclass(frozen=True)
class Range:
    """A range of a renderer's varied parameter, stable or passive.

    Parameters
    ----------
    vary : str
        The parameter's name: K, B, M or Kc, Bc, Mp.
    min : float
        Lower end in the parameter's unit (N/m, N*s/m, kg); -inf if
        unbounded, nan if the given value lies in no range.
    max : float
        Upper end, likewise (+inf if unbounded).
    omega_min : float
        Frequency [rad/s] limiting the lower end (nan if none).
    omega_max : float
        Frequency [rad/s] limiting the upper end (nan if none).
    given_ok : bool
        Whether the renderer's own value is inside.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> r = mwidth.stability_bounds(mwidth.device("phantom-l2"), ctl, vary="M")
    >>> r.vary, r.given_ok
    ('M', True)
    """
    vary: str
    min: float
    max: float
    omega_min: float
    omega_max: float
    given_ok: bool

    def as_dict(self) -> dict[str, Any]:
        """The range as a dict for JSON answers (null for an unbounded end).

        Returns
        -------
        dict
            "vary", "min", "max", "omega_min", "omega_max", "given_ok".

        Examples
        --------
        >>> r = mwidth.Range("K", 0.0, float("inf"), float("nan"), float("nan"), True)
        >>> r.as_dict()["max"] is None
        True
        """
        return {"vary": self.vary, "min": j(self.min), "max": j(self.max),
                "omega_min": j(self.omega_min), "omega_max": j(self.omega_max), "given_ok": self.given_ok}


def _vary(vary: str) -> int:
    if vary not in _VARY:
        raise ValueError(f"vary must be one of K, B, M (or Kc, Bc, Mp), got {vary!r}")
    return _VARY[vary]


def _range(r: Renderer, vary: str, out: Any) -> Range:
    return Range(r.param_name(vary), out.min, out.max, out.omega_min, out.omega_max, bool(out.given_ok))


def _renderer(r: Any) -> Renderer:
    if not isinstance(r, Renderer):
        raise TypeError(f"renderer must be an mwidth.Renderer, got {type(r).__name__}")
    return r


def discrete_only(what: str, model: Optional[str]) -> None:
    """The renderer analyses use the exact discrete loop (eq. 22 with C(z))."""
    if model not in (None, "discrete"):
        raise ValueError(f"{what}: model must be 'discrete' for a renderer other than the mass "
                         f"renderer (eq. 22 with C(z)), got {model!r}")


def check_vary(renderer: Renderer, vary: str) -> None:
    """vary names a parameter of this renderer kind (K, B, M; Kc, Bc, Mp)."""
    _vary(vary)
    if vary in ("Kc", "Bc", "Mp") and renderer.kind != "indirect":
        raise ValueError(f"vary must be K, B or M for the direct renderer, got {vary!r}")


def bounds(device: Device, controller: Controller, renderer: Renderer, vary: str = "M",
           env: Optional[Environment] = None, method: str = "auto") -> Range:
    """The stable range of the varied parameter, the others fixed (eq. 21 with C(z)),
    around the renderer's own value; method "auto" (crossings confirmed by poles),
    "crossings" or "poles"."""
    r = _renderer(renderer)
    if method not in _METHODS:
        raise ValueError(f"method must be one of {', '.join(_METHODS)}, got {method!r}")
    dev, e, loop = c_structs(device, controller, env)
    out = ffi.new("mw_range *")
    perr = new_param_error()
    check(lib.mw_renderer_bounds(dev, e, loop, r.to_c(), _vary(vary), _METHODS[method], out, perr),
          "stability_bounds", perr)
    return _range(r, vary, out)


def passivity(device: Device, controller: Controller, renderer: Renderer, vary: str = "M") -> Range:
    """The passive range of the varied parameter for the device's damping b
    (eq. 11 with C(z)); for K + B without delay, 0 <= K and b > K T/2 + |B|."""
    r = _renderer(renderer)
    loop = controller.to_c()
    out = ffi.new("mw_range *")
    perr = new_param_error()
    check(lib.mw_renderer_passivity(device.b, loop, r.to_c(), _vary(vary), out, perr),
          "passivity_bounds", perr)
    return _range(r, vary, out)


@dataclass(frozen=True)
class Noise:
    """The quantization noise condition of a renderer (eqs. 34-37 generalised).

    Parameters
    ----------
    l1 : float
        ||C||_1 [N/m], the truncated sum (the rest below `tail`).
    tail : float
        Bound [N/m] of the rest of the sum, >= 0.
    force : float
        The worst quantization force (delta/2) (l1 + tail) [N].
    c : float
        The device's Coulomb friction [N].
    noise_free : bool
        Whether the friction dissipates it (force <= c).

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> n = mwidth.noise(mwidth.device("phantom-l2"), ctl)
    >>> n.noise_free, round(n.force, 4)
    (True, 0.0901)
    """
    l1: float
    tail: float
    force: float
    c: float
    noise_free: bool

    @property
    def margin(self) -> float:
        """The friction left over, c - (delta/2) (l1 + tail) [N]; > 0 is noise-free.

        Returns
        -------
        float
            The margin [N].

        Examples
        --------
        >>> mwidth.Noise(l1=100.0, tail=0.0, force=0.005, c=0.02, noise_free=True).margin
        0.015
        """
        return self.c - self.force

    def as_dict(self) -> dict[str, Any]:
        """The condition as a dict for JSON answers.

        Returns
        -------
        dict
            "l1", "tail", "quantization_force", "c", "noise_free", "margin".

        Examples
        --------
        >>> mwidth.Noise(100.0, 0.0, 0.005, 0.02, True).as_dict()["quantization_force"]
        0.005
        """
        return {"l1": self.l1, "tail": self.tail, "quantization_force": self.force, "c": self.c,
                "noise_free": self.noise_free, "margin": self.margin}


def noise(device: Device, controller: Controller, renderer: Renderer, rel_tol: float = 1e-12) -> Noise:
    """The noise condition (delta/2) ||C||_1 <= c with the norm's upper end."""
    r = _renderer(renderer)
    loop = controller.to_c()
    l1, tail = ffi.new("double *"), ffi.new("double *")
    perr = new_param_error()
    check(lib.mw_renderer_norm_l1(loop, r.to_c(), as_float("rel_tol", rel_tol), l1, tail, perr),
          "noise", perr)
    force = 0.5 * device.delta * (l1[0] + tail[0])
    return Noise(l1[0], tail[0], force, device.c, force <= device.c)


def impedance(device: Device, controller: Controller, renderer: Renderer, w: ArrayLike,
              env: Optional[Environment] = None) -> NDArray[np.complex128]:
    """Z(jw) [N*s/m] of the closed loop, eq. 40 with C(z), at w [rad/s] > 0."""
    r = _renderer(renderer)
    dev, e, loop = c_structs(device, controller, env)
    wa = np.ascontiguousarray(np.atleast_1d(as_array("w", w)).ravel())
    re, im = np.empty_like(wa), np.empty_like(wa)
    perr = new_param_error()
    check(lib.mw_renderer_impedance(dev, e, loop, r.to_c(), ffi.from_buffer("double[]", wa),
                                    ffi.from_buffer("double[]", re, require_writable=True),
                                    ffi.from_buffer("double[]", im, require_writable=True), len(wa), perr),
          "closed_loop_impedance", perr)
    return (re + 1j * im).reshape(np.shape(w))


def response(controller: Controller, renderer: Renderer, w: ArrayLike) -> NDArray[np.complex128]:
    """C(e^{jwT}) [N/m] at w [rad/s] in (0, pi/T]."""
    r = _renderer(renderer)
    loop = controller.to_c()
    wa = np.ascontiguousarray(np.atleast_1d(as_array("w", w)).ravel())
    re, im = np.empty_like(wa), np.empty_like(wa)
    perr = new_param_error()
    check(lib.mw_renderer_response(loop, r.to_c(), ffi.from_buffer("double[]", wa),
                                   ffi.from_buffer("double[]", re, require_writable=True),
                                   ffi.from_buffer("double[]", im, require_writable=True), len(wa), perr),
          "loop_response", perr)
    return (re + 1j * im).reshape(np.shape(w))


def radius(device: Device, controller: Controller, renderer: Renderer,
           env: Optional[Environment] = None) -> float:
    """The closed loop's spectral radius (< 1 stable; the free translation excluded)."""
    r = _renderer(renderer)
    dev, e, loop = c_structs(device, controller, env)
    out = ffi.new("double *")
    perr = new_param_error()
    check(lib.mw_renderer_radius(dev, e, loop, r.to_c(), out, perr), "closed_loop_radius", perr)
    return float(out[0])


@dataclass(frozen=True)
class RendererLimitCycle:
    """Deprecated: the result of renderer_limit_cycle; use limit_cycle's LimitCycle.

    The describing-function prediction (eqs. 27-28 with C(z)): amplitude A
    [quantization intervals], A delta [m], omega [rad/s] and f [Hz]; nan if
    none. limit_cycle answers with an mwidth.LimitCycle for every renderer.
    """
    exists: bool
    loop_stable: bool
    A: float
    amplitude_m: float
    omega: float
    frequency_hz: float

    def as_dict(self) -> dict[str, Any]:
        """Deprecated with RendererLimitCycle: use LimitCycle.as_dict."""
        return {"exists": self.exists, "loop_stable": self.loop_stable, "A": j(self.A),
                "amplitude_m": j(self.amplitude_m), "omega": j(self.omega), "frequency_hz": j(self.frequency_hz)}


def limit_cycle(device: Device, controller: Controller, renderer: Renderer,
                env: Optional[Environment] = None) -> RendererLimitCycle:
    """The quantization limit cycle of the loop with C(z), at the device's delta."""
    r = _renderer(renderer)
    dev, e, loop = c_structs(device, controller, env)
    out = ffi.new("mw_limit_cycle *")
    perr = new_param_error()
    check(lib.mw_renderer_limit_cycle(dev, e, loop, r.to_c(), device.delta, out, perr),
          "limit_cycle", perr)
    return RendererLimitCycle(bool(out.exists), bool(out.loop_stable), out.A, out.amplitude_m,
                              out.omega, out.frequency_hz)


# ---- the names of the previous release (deprecated for one release) --------

@deprecated_alias("stability_bounds(device, controller, env, vary=...)")
def renderer_bounds(device: Device, controller: Controller, renderer: Renderer, vary: str = "M",
                    env: Optional[Environment] = None, method: str = "auto") -> Range:
    """The same result: the stable range of the varied parameter, an mwidth.Range."""
    return bounds(device, controller, renderer, vary, env, method)


@deprecated_alias("passivity_bounds(device, controller, vary=...)")
def renderer_passivity(device: Device, controller: Controller, renderer: Renderer,
                       vary: str = "M") -> Range:
    """The same result: the passive range of the varied parameter, an mwidth.Range."""
    return passivity(device, controller, renderer, vary)


@deprecated_alias("noise(device, controller)")
def renderer_noise(device: Device, controller: Controller, renderer: Renderer,
                   rel_tol: float = 1e-12) -> Noise:
    """The same result: the noise condition, an mwidth.Noise."""
    return noise(device, controller, renderer, rel_tol)


@deprecated_alias("closed_loop_impedance(w, device, controller, env)")
def renderer_impedance(device: Device, controller: Controller, renderer: Renderer, w: ArrayLike,
                       env: Optional[Environment] = None) -> NDArray[np.complex128]:
    """The same result: Z(jw) [N*s/m] of eq. 40 with C(z)."""
    return impedance(device, controller, renderer, w, env)


@deprecated_alias("effective_impedance(w, device, controller, env)")
def effective_mass_damping(device: Device, controller: Controller, renderer: Renderer, w: ArrayLike,
                           env: Optional[Environment] = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Effective mass Im Z / w [kg] and damping Re Z [N*s/m] (Sec. VI) at w [rad/s]."""
    Z = impedance(device, controller, renderer, w, env)
    return Z.imag / np.asarray(w, dtype=float), Z.real


@deprecated_alias("loop_response(w, device, controller, env)")
def renderer_response(controller: Controller, renderer: Renderer, w: ArrayLike) -> NDArray[np.complex128]:
    """The same result: C(e^{jwT}) [N/m]."""
    return response(controller, renderer, w)


@deprecated_alias("closed_loop_radius(device, controller, env)")
def renderer_radius(device: Device, controller: Controller, renderer: Renderer,
                    env: Optional[Environment] = None) -> float:
    """The same result: the closed loop's spectral radius."""
    return radius(device, controller, renderer, env)


@deprecated_alias("limit_cycle(device, controller, env)")
def renderer_limit_cycle(device: Device, controller: Controller, renderer: Renderer,
                         env: Optional[Environment] = None) -> RendererLimitCycle:
    """The same result: the quantization limit cycle, an mwidth.RendererLimitCycle."""
    return limit_cycle(device, controller, renderer, env)
