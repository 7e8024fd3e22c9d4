# SPDX-License-Identifier: BSD-3-Clause
"""Stability boundary of direct virtual-mass rendering, eqs. (14)-(22): the
stable range (M_min, M_max) [kg] for the discrete (eq. 22, exact ZOH) or the
continuous (eq. 15) loop model, by the C library (stability.h).

Every function takes ``(device, controller, env=None)``: an mwidth.Device
(m [kg], b [N*s/m]), an mwidth.Controller (T [s], filter, delay [samples])
and an mwidth.Environment (me [kg], be [N*s/m], ke [N/m]; default none).
The keyword forms of earlier releases (m=, b=, me=, be=, ke=, T=, n=, f0=,
w0=, delay=) still work, with a DeprecationWarning (controller.py)."""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .controller import Controller, c_structs, legacy_keywords  # noqa: F401  (c_structs: its old home)
from .errors import as_array, as_int, check, new_param_error
from .presets import Device, Environment
from . import renderer as _r

MODELS = {"discrete": 0, "continuous": 1}


@dataclass(frozen=True)
class Bounds:
    """The stable virtual-mass range of the mass renderer (eq. 21).

    Floats for one loop, numpy arrays of the broadcast shape for arrays of
    parameters.

    Parameters
    ----------
    M_min : float or numpy.ndarray
        Lower end [kg] (-inf if unbounded).
    M_max : float or numpy.ndarray
        Upper end [kg] (+inf if unbounded).
    omega_star_neg : float or numpy.ndarray
        Phase-crossover frequency [rad/s] limiting `M_min` (nan if none).
    omega_star_pos : float or numpy.ndarray
        Phase-crossover frequency [rad/s] limiting `M_max` (nan if none).
    model : {"discrete", "continuous"}
        The loop model.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> b = mwidth.stability_bounds(mwidth.device("phantom-l2"), ctl)
    >>> round(b.M_min, 4), round(b.M_max, 4)
    (-0.0951, 0.7249)
    """
    M_min: Any
    M_max: Any
    omega_star_neg: Any
    omega_star_pos: Any
    model: str

    def as_dict(self) -> dict[str, Any]:
        """The bounds as a dict for JSON answers.

        Returns
        -------
        dict
            "M_min", "M_max", "omega_star_pos", "omega_star_neg", "model".

        Examples
        --------
        >>> mwidth.Bounds(-0.1, 0.2, 50.0, 80.0, "discrete").as_dict()["M_max"]
        0.2
        """
        return {"M_min": self.M_min, "M_max": self.M_max, "omega_star_pos": self.omega_star_pos,
                "omega_star_neg": self.omega_star_neg, "model": self.model}


def model_code(model: str) -> int:
    if model not in MODELS:
        raise ValueError(f"model must be one of {', '.join(MODELS)}, got {model!r}")
    return MODELS[model]


METHODS = {"default": 0, "crossings": 1, "poles": 2}
_SCALAR_FN = {"default": "mw_stability_bounds", "crossings": "mw_stability_bounds_crossings",
              "poles": "mw_stability_bounds_poles"}
_GRID_FLOAT = ("m", "b", "me", "be", "ke", "T")
_PLAIN = (float, int, type(None))


def _grid_keywords(**kw: Any) -> Bounds:
    return _bounds_grid(**kw)


@legacy_keywords(arrays=_grid_keywords)
def stability_bounds(device: Device, controller: Controller, env: Optional[Environment] = None,
                     *, vary: Optional[str] = None, model: str = "discrete", method: str = "default",
                     threads: int = 0) -> Any:
    """The stable range of the virtual mass M [kg] (eq. 21), or of a renderer's parameter.

    With a renderer (Controller(..., renderer=...)) or ``vary`` given ("K",
    "B", "M"; "Kc", "Bc", "Mp" of the indirect renderer; default "M"): an
    mwidth.Range, the stable range of that parameter with the others fixed
    (eq. 21 with C(z), the discrete model only; method "default" is crossings
    confirmed by poles; no renderer: the mass renderer of mass controller.M).
    Without either, the mass renderer's Bounds, as below.
    method: "default" (crossings confirmed by poles, the daemon's gate),
    "crossings" (way b: M_i = -1/Lbar(w_i) at the phase crossovers) or "poles"
    (way a: pole radius / real part root); model "discrete" or "continuous".

    Array form: the fields m, b of the device, me, be, ke of the environment
    and T, delay of the controller may be numpy arrays (or sequences), and the
    controller may be an array (or sequence) of Controllers (other filters,
    orders, cut-offs per element): they broadcast like a ufunc and the fields of the result are arrays of the
    broadcast shape. The whole grid is one C call (mw_stability_bounds_grid)
    on ``threads`` threads (0: one per online CPU), with the GIL released;
    for a sos filter one call per element. (Deprecated keyword form: n, f0,
    w0 may be arrays too, for the cascade.)

    Parameters
    ----------
    device : Device
        The robot (m [kg], b [N*s/m]; arrays in the array form).
    controller : Controller or array_like of Controller
        T [s], filter, delay [samples], and the renderer if any.
    env : Environment, optional
        The coupled environment (me [kg], be [N*s/m], ke [N/m]); default
        none.
    vary : {"K", "B", "M", "Kc", "Bc", "Mp"}, optional
        The renderer's parameter whose range is asked (default "M" when a
        renderer is given).
    model : {"discrete", "continuous"}, default "discrete"
        The loop model: eq. 22 (exact ZOH) or eq. 15; a renderer's range
        is discrete only.
    method : {"default", "crossings", "poles"}, default "default"
        How the range is found (see above).
    threads : int, default 0
        Threads of the array form, 0..256 (0: one per online CPU).

    Returns
    -------
    Bounds or Range
        `Bounds` for the mass renderer without `vary`; `Range` of the
        varied parameter otherwise.

    Raises
    ------
    ValueError
        A value is outside its range (named), `model` or `method` is
        unknown, or the arrays do not broadcast.
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> b = mwidth.stability_bounds(mwidth.device("phantom-l2"), ctl, env=mwidth.environment("soft"))
    >>> round(b.M_min, 4), round(b.M_max, 4)
    (-0.1843, 1.5127)
    """
    if isinstance(controller, Controller) and (vary is not None or controller.renderer is not None):
        return _renderer_bounds(device, controller, env, vary, model, method)
    if method not in METHODS:
        raise ValueError(f"method must be default, crossings or poles, got {method!r}")
    code = model_code(model)
    env = Environment() if env is None else env
    if (not isinstance(controller, Controller) or controller.is_array or isinstance(device.m, np.ndarray)
            or isinstance(device.b, np.ndarray)
            or any(isinstance(getattr(env, k), np.ndarray) for k in ("me", "be", "ke"))):
        return _bounds_values_grid(device, controller, env, model, method, threads)
    dev, e, loop = c_structs(device, controller, env, checked=False)
    out = ffi.new("mw_bounds *")
    perr = new_param_error()
    check(getattr(lib, _SCALAR_FN[method])(dev, e, loop, code, out, perr), "stability_bounds", perr)
    return Bounds(out.M_min, out.M_max, out.omega_star_neg, out.omega_star_pos, model)


def _renderer_bounds(device: Device, controller: Controller, env: Optional[Environment],
                     vary: Optional[str], model: str, method: str) -> "_r.Range":
    _r.discrete_only("stability_bounds", model)
    if method not in ("default", "auto", "crossings", "poles"):
        raise ValueError(f"method must be default, crossings or poles, got {method!r}")
    r = controller.rendering()
    vary = "M" if vary is None else vary
    _r.check_vary(r, vary)
    return _r.bounds(device, controller, r, vary, env, "auto" if method == "default" else method)


def _bounds_values_grid(device: Device, ctl: Any, env: Environment, model: str, method: str,
                        threads: int) -> Bounds:
    """The array form on values (ctl a Controller or an array of them): one C
    grid call for designed filters (the grid carries kind, order and cut-off
    per element); element by element when a filter is user sections, which
    have no grid form."""
    grid = dict(m=device.m, b=device.b, me=env.me, be=env.be, ke=env.ke)
    if isinstance(ctl, Controller):
        ctls = None
        grid.update(T=ctl.T, delay=ctl.delay)
        sos = ctl.filter.kind == "sos"
        if not sos:
            f = ctl.filter
            filt = dict(n=f.order, f0=f.f0, w0=f.w0, kind=f._c_kind())
    else:
        ctls = np.asarray(ctl, dtype=object)
        flat = ctls.ravel()
        if not all(isinstance(c, Controller) and not c.is_array and c.renderer is None for c in flat):
            raise TypeError("controller must be an mwidth.Controller or an array of Controllers "
                            "with scalar T and delay and no renderer=")
        per = lambda fn, dt: np.array([fn(c) for c in flat], dtype=dt).reshape(ctls.shape)  # noqa: E731
        grid.update(T=per(lambda c: c.T, float), delay=per(lambda c: c.delay, np.intc))
        sos = any(c.filter.kind == "sos" for c in flat)
        if not sos:
            filt = dict(n=per(lambda c: c.filter.order, np.intc), w0=per(lambda c: c.filter._w(), float),
                        kind=per(lambda c: c.filter._c_kind(), np.intc))
    if not sos:
        return _bounds_grid(**grid, **filt, model=model, method=method, threads=threads)
    arrays = {**grid, "ctl": ctl if ctls is None else ctls}
    try:
        shaped = np.broadcast_arrays(*(np.asarray(v, dtype=object if k == "ctl" else None)
                                       for k, v in arrays.items()))
    except ValueError as exc:
        raise ValueError(f"stability_bounds: the parameter arrays do not broadcast together "
                         f"({', '.join(f'{k}: {np.shape(v)}' for k, v in arrays.items())})") from exc
    shape = shaped[0].shape
    res = np.empty(shape + (4,))
    for i in np.ndindex(shape):
        v = {k: a[i] for k, a in zip(arrays, shaped)}
        c = v["ctl"]
        b = stability_bounds(Device(float(v["m"]), float(v["b"]), device.c, device.delta),
                             replace(c, T=float(v["T"]), delay=int(v["delay"])) if ctls is None else c,
                             Environment(float(v["me"]), float(v["be"]), float(v["ke"])),
                             model=model, method=method)
        res[i] = (b.M_min, b.M_max, b.omega_star_neg, b.omega_star_pos)
    return Bounds(res[..., 0].copy(), res[..., 1].copy(), res[..., 2].copy(), res[..., 3].copy(), model)


def _bounds_grid(*, m, b, me=0.0, be=0.0, ke=0.0, T, n, f0=None, w0=None, delay=0,
                 model="discrete", method="default", threads=0, kind: int = 0) -> Bounds:
    """The grid call; kind (mw_filter_kind, an array or one for all): the
    filter of order n at the cut-off, MW_FILTER_CASCADE, _BUTTER or _BESSEL."""
    if method not in METHODS:
        raise ValueError(f"method must be default, crossings or poles, got {method!r}")
    model_code(model)
    if (f0 is None) == (w0 is None) and not (f0 is None and w0 is None and np.all(np.asarray(n) == 0)):
        raise ValueError("give the filter cut-off as exactly one of f0 [Hz] or w0 [rad/s]")
    threads = as_int("threads", threads)
    if not 0 <= threads <= 256:
        raise ValueError(f"threads must be in [0, 256] (0: one per online CPU), got {threads}")
    vals = {k: as_array(k, v, "f") for k, v in zip(_GRID_FLOAT, (m, b, me, be, ke, T))}
    vals["n"] = as_array("n", n, "i")
    vals["delay"] = as_array("delay", delay, "i")
    if np.any(np.asarray(kind) != 0):
        vals["kind"] = as_array("kind", kind, "i")
    cut = "w0" if w0 is not None else "f0"
    vals[cut] = as_array(cut, w0 if w0 is not None else (f0 if f0 is not None else 0.0), "f")
    try:
        shaped = np.broadcast_arrays(*vals.values())
    except ValueError as e:
        raise ValueError(f"stability_bounds: the parameter arrays do not broadcast together "
                         f"({', '.join(f'{k}: {np.shape(v)}' for k, v in vals.items())})") from e
    shape = shaped[0].shape
    flat = {k: np.ascontiguousarray(a.ravel()) for k, a in zip(vals, shaped)}
    Tf = flat["T"]
    if cut == "f0":
        f = flat["f0"]
        hi = 0.5 / np.where(Tf > 0, Tf, np.nan)
        lo = 1e-4 / (2 * np.pi * np.where(Tf > 0, Tf, np.nan))
        bad = (flat["n"] > 0) & ~((f >= lo) & (f < hi))
        if np.any(bad):
            i = int(np.argmax(bad))
            raise ValueError(f"stability_bounds: f0 must be in [{lo[i]:g}, {hi[i]:g}) Hz "
                             f"(1e-4/(2 pi T) to 1/(2T), T = {Tf[i]:g} s), got {f[i]:g} at index {i}")
        flat["w0"] = np.where(flat["n"] > 0, 2 * np.pi * f, 0.0)
    count = int(Tf.size)
    g = ffi.new("mw_bounds_grid *")
    keep = []
    g.count = count
    for k in ("m", "b", "me", "be", "ke", "T", "w0"):
        buf = ffi.from_buffer("double[]", flat[k])
        keep.append(buf)
        setattr(g, k, buf)
    for k in ("n", "delay", "kind"):
        if k not in flat:
            continue
        buf = ffi.from_buffer("int[]", flat[k])
        keep.append(buf)
        setattr(g, k, buf)
    res = np.empty((count, 4))
    out = ffi.cast("mw_bounds *", ffi.from_buffer("double[]", res, require_writable=True))
    index, used = ffi.new("size_t *"), ffi.new("int *")
    perr = new_param_error()
    rc = lib.mw_stability_bounds_grid(g, model_code(model), METHODS[method], threads, out,
                                      index, used, perr)
    if rc < 0:
        check(rc, f"stability_bounds (element {int(index[0])} of the broadcast grid)", perr)
    r = res.reshape(shape + (4,))
    return Bounds(r[..., 0].copy(), r[..., 1].copy(), r[..., 2].copy(), r[..., 3].copy(), model)


@legacy_keywords(lead=1)
def loop_response(w: ArrayLike, device: Device, controller: Controller,
                  env: Optional[Environment] = None, *, model: str = "discrete") -> NDArray[np.complex128]:
    """The loop gain per unit mass, Lbar = L/M [1/kg] (eq. 24), at frequencies w.

    Discrete at z = exp(j w T) (eq. 22), continuous at s = j w (eq. 15).
    With a renderer (Controller(..., renderer=...)): the loop gain itself,
    L = C(z) G(z) z^-delay [1] at z = exp(j w T), w in (0, pi/T] (discrete
    only; G the exact ZOH plant of eq. 9): the loop is stable while the
    closed loop 1 + L has no root outside the unit circle.

    Parameters
    ----------
    w : array_like
        Angular frequencies [rad/s], >= 0 (in (0, pi/T] with a renderer).
    device : Device
        The robot.
    controller : Controller
        T [s], filter, delay [samples], and the renderer if any.
    env : Environment, optional
        The coupled environment; default none.
    model : {"discrete", "continuous"}, default "discrete"
        The loop model (discrete only with a renderer).

    Returns
    -------
    numpy.ndarray of complex
        Lbar [1/kg] (with a renderer L [1]), of the shape of `w`.

    Raises
    ------
    ValueError
        A value or a frequency is out of range, or `model` is unknown.
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> L = mwidth.loop_response([10.0, 100.0], mwidth.device("phantom-l2"), ctl)
    >>> np.abs(L).round(2)
    array([10.51,  8.3 ])
    """
    if controller.renderer is not None:
        _r.discrete_only("loop_response", model)
        wa = np.asarray(w, dtype=float)
        C = _r.response(controller, controller.rendering(), wa)
        num, den = plant_zoh(device, controller, env)
        z = np.exp(1j * wa * controller.T)
        return C * (np.polyval(num, z) / np.polyval(den, z)) * z ** (-controller.delay)
    dev, e, loop = c_structs(device, controller, env)
    wa = np.ascontiguousarray(np.atleast_1d(as_array("w", w)).ravel())
    re, im = np.empty_like(wa), np.empty_like(wa)
    perr = new_param_error()
    check(lib.mw_loop_response(dev, e, loop, model_code(model), ffi.from_buffer("double[]", wa),
                               ffi.from_buffer("double[]", re, require_writable=True),
                               ffi.from_buffer("double[]", im, require_writable=True), len(wa), perr),
          "loop_response", perr)
    return (re + 1j * im).reshape(np.shape(w))


@legacy_keywords()
def loop_polynomials(device: Device, controller: Controller, env: Optional[Environment] = None,
                     *, model: str = "discrete") -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """The loop gain per unit mass, Lbar = L/M [1/kg], as polynomials.

    DESCENDING coefficients in z (discrete, eq. 22, delay included,
    delay_s = 0) or in s (continuous, eq. 15, times exp(-s delay_s),
    delay_s = T/2 + delay*T), with the z = 1 (s = 0) cancellation already
    made.

    Parameters
    ----------
    device : Device
        The robot.
    controller : Controller
        T [s], filter, delay [samples].
    env : Environment, optional
        The coupled environment; default none.
    model : {"discrete", "continuous"}, default "discrete"
        The loop model.

    Returns
    -------
    num : numpy.ndarray
        Numerator coefficients, descending.
    den : numpy.ndarray
        Denominator coefficients, descending.
    delay_s : float
        The continuous model's delay [s] (0 for the discrete one).

    Raises
    ------
    ValueError
        A value is out of range, or `model` is unknown.
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> num, den, delay_s = mwidth.loop_polynomials(mwidth.device("phantom-l2"), ctl)
    >>> len(num), len(den), delay_s
    (3, 5, 0.0)
    """
    dev, e, loop = c_structs(device, controller, env)
    size = lib.MW_POLY_MAX_DEGREE + 1
    num, den = ffi.new("double[]", size), ffi.new("double[]", size)
    nd, dd, ds = ffi.new("int *"), ffi.new("int *"), ffi.new("double *")
    perr = new_param_error()
    check(lib.mw_loop_polynomials(dev, e, loop, model_code(model), num, nd, den, dd, ds, perr),
          "loop_polynomials", perr)
    return (np.array([num[j] for j in range(nd[0], -1, -1)]),
            np.array([den[j] for j in range(dd[0], -1, -1)]), float(ds[0]))


@legacy_keywords()
def loop_tf(device: Device, controller: Controller, env: Optional[Environment] = None,
            *, model: str = "discrete", pade: int = 6) -> Any:
    """The loop gain per unit mass, Lbar = L/M [1/kg], as a python-control TransferFunction.

    Discrete with dt = T (exact, eq. 22); continuous (eq. 15) with the delay
    exp(-s (T/2 + delay T)) as a [pade/pade] Pade approximant (pade = 0:
    rational part only). M L is the loop of eq. (14):
    ``control.stability_margins(loop_tf(...))`` gives M_max as the gain
    margin.

    Parameters
    ----------
    device : Device
        The robot.
    controller : Controller
        T [s], filter, delay [samples].
    env : Environment, optional
        The coupled environment; default none.
    model : {"discrete", "continuous"}, default "discrete"
        The loop model.
    pade : int, default 6
        Order of the Pade approximant of the continuous delay, 0..10.

    Returns
    -------
    control.TransferFunction
        Lbar, discrete with dt = T or continuous.

    Raises
    ------
    ValueError
        `pade` is outside 0..10, or a value is out of range.
    ImportError
        python-control is not installed.

    Examples
    --------
    >>> import control
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> gm = control.stability_margins(mwidth.loop_tf(mwidth.device("phantom-l2"), ctl))[0]
    >>> round(float(gm), 4)
    0.7249
    """
    try:
        import control as ct
    except ImportError as e:   # optional dependency
        raise ImportError("loop_tf needs python-control: pip install control") from e
    pade = as_int("pade", pade)
    if not 0 <= pade <= 10:
        raise ValueError(f"pade must be in [0, 10], got {pade}")
    num, den, delay_s = loop_polynomials(device, controller, env, model=model)
    if model == "discrete":
        return ct.tf(num, den, controller.T)
    L = ct.tf(num, den)
    if pade and delay_s > 0:
        pn, pd = ct.pade(delay_s, pade)
        L = L * ct.tf(pn, pd)
    return L


@legacy_keywords(positional=("M",))
def closed_loop_radius(device: Device, controller: Controller, env: Optional[Environment] = None,
                       *, model: str = "discrete") -> float:
    """The closed loop's pole radius (discrete) or largest pole real part (continuous).

    At M = controller.M [kg]. Discrete: the closed-loop pole radius (< 1
    stable); continuous: the largest pole real part [1/s] (< 0 stable; delay
    as a Pade approximant). (Deprecated form: closed_loop_radius(M, m=...,
    ...).) With a renderer (Controller(..., renderer=...)): the discrete
    closed loop's spectral radius with C(z), the free translation excluded
    (renderer.h).

    Parameters
    ----------
    device : Device
        The robot.
    controller : Controller
        T [s], filter, delay [samples], M [kg], and the renderer if any.
    env : Environment, optional
        The coupled environment; default none.
    model : {"discrete", "continuous"}, default "discrete"
        The loop model (discrete only with a renderer).

    Returns
    -------
    float
        The pole radius [1] or the largest real part [1/s].

    Raises
    ------
    ValueError
        A value is out of range, or `model` is unknown.
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> round(mwidth.closed_loop_radius(mwidth.device("phantom-l2"), ctl), 4)
    0.9991
    """
    if controller.renderer is not None:
        _r.discrete_only("closed_loop_radius", model)
        return _r.radius(device, controller, controller.rendering(), env)
    dev, e, loop = c_structs(device, controller, env)
    out = ffi.new("double *")
    perr = new_param_error()
    check(lib.mw_closed_loop_radius(dev, e, loop, model_code(model), controller.M, out, perr),
          "closed_loop_radius", perr)
    return float(out[0])


@legacy_keywords(defaults={"n": 0})
def plant_zoh(device: Device, controller: Controller, env: Optional[Environment] = None
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact ZOH equivalent G(z) of eq. (9) at T = controller.T, before any
    cancellation: (num, den) as descending coefficient arrays [n1, n0], [1, d1, d0]."""
    dev, e, _ = c_structs(device, controller, env)
    num, den = ffi.new("double[2]"), ffi.new("double[2]")
    perr = new_param_error()
    check(lib.mw_plant_zoh(dev, e, controller.T, num, den, perr), "plant_zoh", perr)
    return np.array([num[1], num[0]]), np.array([1.0, den[1], den[0]])


@legacy_keywords(takes=("device", "env"), defaults={"b": 0.0})
def natural_frequency(device: Device, env: Environment) -> tuple[float, float]:
    """(omega_n [rad/s], zeta) of the coupled plant, eqs. (17)-(18)."""
    Mt = device.m + env.me
    k = env.ke
    if not (Mt > 0 and k > 0):
        raise ValueError(f"ke must be > 0 N/m and m + me > 0 kg, got ke = {k}, m + me = {Mt}")
    return math.sqrt(k / Mt), (device.b + env.be) / (2 * math.sqrt(k * Mt))
