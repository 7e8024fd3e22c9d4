# SPDX-License-Identifier: BSD-3-Clause
"""Quantization limit cycles by describing function (Sec. V-A, eqs. 26-28)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .controller import Controller, c_structs, legacy_keywords
from .errors import as_array, as_float, check, new_param_error
from .presets import Device, Environment
from .stability import model_code
from . import renderer as _r


def describing_function(A: ArrayLike) -> NDArray[np.float64]:
    """The quantizer's describing function N(A) of eq. (26), elementwise.

    Parameters
    ----------
    A : array_like
        Amplitudes [quantization intervals], > 0.

    Returns
    -------
    numpy.ndarray
        N(A) [1], of the shape of `A`.

    Raises
    ------
    ValueError
        An amplitude is not > 0.
    TypeError
        `A` holds something other than real numbers.

    Examples
    --------
    >>> mwidth.describing_function([0.25, 1.24, 10.0]).round(4)
    array([2.5465, 1.1206, 0.9882])
    """
    a = np.atleast_1d(as_array("A", A))
    out = np.empty_like(a)
    v = ffi.new("double *")
    perr = new_param_error()
    for i, x in enumerate(a.ravel()):
        check(lib.mw_describing_function(float(x), v, perr), "describing_function", perr)
        out.flat[i] = v[0]
    return out.reshape(np.shape(A))


@dataclass(frozen=True)
class Intersection:
    """One solution of eq. (27), Lbar(w) M N(A) = -1.

    Parameters
    ----------
    A : float
        Amplitude [quantization intervals].
    amplitude_m : float
        Amplitude A delta [m].
    frequency_hz : float
        The phase crossover frequency [Hz].
    M_i : float
        Its critical gain [kg] (N(A) = M_i / M).
    stable : bool
        Whether Loeb's criterion says the cycle is stable.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> i = mwidth.limit_cycles(mwidth.device("phantom-l2"), ctl)[0]
    >>> round(i.frequency_hz, 2), round(i.M_i, 4), i.stable
    (59.75, 0.4834, True)
    """
    A: float
    amplitude_m: float
    frequency_hz: float
    M_i: float
    stable: bool

    def as_dict(self) -> dict[str, Any]:
        """The intersection as a dict for JSON answers.

        Returns
        -------
        dict
            "A", "amplitude_m", "frequency_hz", "M_i", "stable".

        Examples
        --------
        >>> mwidth.Intersection(0.5, 2.6e-5, 60.0, 0.48, True).as_dict()["M_i"]
        0.48
        """
        return {"A": self.A, "amplitude_m": self.amplitude_m, "frequency_hz": self.frequency_hz,
                "M_i": self.M_i, "stable": self.stable}


@dataclass(frozen=True)
class LimitCycle:
    """The predicted stable quantization limit cycle of eq. (27).

    The small-amplitude (A < 1) cycle at the crossover limiting stability;
    nan fields when there is none.

    Parameters
    ----------
    limit_cycle : bool
        Whether a stable limit cycle is predicted.
    loop_stable : bool
        Whether the linear loop is stable at M.
    frequency_hz : float
        Its frequency [Hz] (nan if none).
    amplitude_m : float
        Its amplitude [m] (nan if none).
    A : float
        Its amplitude [quantization intervals] (nan if none).
    model : {"continuous", "discrete"}
        The loop model.
    intersections : tuple of Intersection, default ()
        Every solution of eq. 27 up to A_max (see `limit_cycles`).

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> lc = mwidth.limit_cycle(mwidth.device("phantom-l2"), ctl)
    >>> lc.limit_cycle, round(lc.frequency_hz, 1), f"{lc.amplitude_m:.2e}"
    (True, 59.8, '3.46e-06')
    """
    limit_cycle: bool
    loop_stable: bool
    frequency_hz: float
    amplitude_m: float
    A: float
    model: str
    intersections: tuple[Intersection, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        """The prediction as a dict for JSON answers.

        Returns
        -------
        dict
            "limit_cycle", "frequency_hz", "amplitude_m", "model",
            "intersections" (a list of their dicts).

        Examples
        --------
        >>> lc = mwidth.LimitCycle(False, True, float("nan"), float("nan"), float("nan"), "continuous")
        >>> lc.as_dict()["intersections"]
        []
        """
        return {"limit_cycle": self.limit_cycle, "frequency_hz": self.frequency_hz,
                "amplitude_m": self.amplitude_m, "model": self.model,
                "intersections": [i.as_dict() for i in self.intersections]}


@legacy_keywords()
def limit_cycles(device: Device, controller: Controller, env: Optional[Environment] = None,
                 *, model: str = "continuous", A_max: float = 20.0) -> list[Intersection]:
    """Every intersection of eq. (27) of the mass renderer's loop, up to A_max.

    At M = controller.M [kg] and the encoder resolution device.delta [m],
    with A <= A_max [intervals] (1..200) on every
    phase crossover of the loop model (mw_limit_cycles, noise.h): the A < 1 branch
    where N(A) = 2/(pi A) falls, and the roots on A >= 1 where N rises above 1
    (to 1.12 at A = 1.24) and then tends to 1; stable by Loeb's criterion when the
    describing gain M N(A) moves the critical pole pair back inside as A grows.
    The mass renderer's only.

    Parameters
    ----------
    device : Device
        The robot; its delta [m] enters.
    controller : Controller
        T [s], filter, delay [samples], M [kg]; the mass renderer.
    env : Environment, optional
        The coupled environment; default none.
    model : {"continuous", "discrete"}, default "continuous"
        The loop model.
    A_max : float, default 20.0
        Largest amplitude [quantization intervals], 1..200.

    Returns
    -------
    list of Intersection
        The solutions, by crossover.

    Raises
    ------
    ValueError
        The renderer is not the mass renderer, or a value is out of range.
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> [round(i.A, 4) for i in mwidth.limit_cycles(mwidth.device("phantom-l2"), ctl)]
    [0.0659, 0.0004]
    """
    if not controller.mass_renderer:
        raise ValueError("limit_cycles: the mass renderer's (K = B = 0, direct); limit_cycle answers "
                         "for any renderer")
    dev, e, loop = c_structs(device, controller, env)
    Mf, dl, Am = controller.M, device.delta, as_float("A_max", A_max)
    cnt = ffi.new("int *")
    perr = new_param_error()
    check(lib.mw_limit_cycles(dev, e, loop, model_code(model), Mf, dl, Am, ffi.NULL, 0, cnt, perr),
          "limit_cycles", perr)
    k = int(cnt[0])
    out = ffi.new("mw_lc_branch[]", max(k, 1))
    check(lib.mw_limit_cycles(dev, e, loop, model_code(model), Mf, dl, Am, out, k, cnt, perr),
          "limit_cycles", perr)
    return [Intersection(float(o.A), float(o.amplitude_m), float(o.frequency_hz), float(o.M_i), bool(o.stable))
            for o in (out[i] for i in range(min(k, int(cnt[0]))))]


@legacy_keywords()
def limit_cycle(device: Device, controller: Controller, env: Optional[Environment] = None,
                *, model: Optional[str] = None) -> LimitCycle:
    """The quantization limit cycle predicted by eqs. (27)-(28).

    For virtual mass controller.M [kg] and encoder resolution device.delta
    [m]. model="continuous" (default) is the paper's Sec. V-A
    (Lbar(jw), eq. 23); model="discrete" balances the sampled loop, quantizer
    before the law, on Lbar(e^{jwT}) of eq. (22). Against the hybrid simulation
    on a random set (tests/test_claims.py) its frequency is off by median 2 %,
    p90 13 %, its amplitude by median 11 %, p90 49 %; within 5 % and 10 % in
    43 % of cases. With a renderer (Controller(..., renderer=...)): the
    discrete model only (the loop with C(z)), and no list of intersections.

    Parameters
    ----------
    device : Device
        The robot; its delta [m] enters.
    controller : Controller
        T [s], filter, delay [samples], M [kg], and the renderer if any.
    env : Environment, optional
        The coupled environment; default none.
    model : {"continuous", "discrete"}, optional
        The loop model; default "continuous" ("discrete" with a renderer).

    Returns
    -------
    LimitCycle
        The prediction, and every intersection (the mass renderer).

    Raises
    ------
    ValueError
        A value is out of range, or `model` is unknown.
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> lc = mwidth.limit_cycle(mwidth.device("phantom-l2"), ctl)
    >>> lc.limit_cycle, round(lc.frequency_hz, 1)
    (True, 59.8)
    """
    if controller.renderer is not None:
        _r.discrete_only("limit_cycle", model)
        rl = _r.limit_cycle(device, controller, controller.rendering(), env)
        return LimitCycle(rl.exists, rl.loop_stable, rl.frequency_hz, rl.amplitude_m, rl.A, "discrete")
    model = "continuous" if model is None else model
    dev, e, loop = c_structs(device, controller, env)
    out = ffi.new("mw_limit_cycle *")
    perr = new_param_error()
    check(lib.mw_limit_cycle_predict(dev, e, loop, model_code(model), controller.M, device.delta, out, perr),
          "limit_cycle", perr)
    every = limit_cycles(device, controller, env, model=model)
    return LimitCycle(bool(out.exists), bool(out.loop_stable), out.frequency_hz, out.amplitude_m, out.A, model,
                      tuple(every))
