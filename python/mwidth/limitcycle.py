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
    """N(A) of eq. (26), A > 0 in quantization intervals (elementwise)."""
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
    """One solution of eq. (27), Lbar(w) M N(A) = -1: amplitude A [quantization
    intervals] and [m], the phase crossover frequency [Hz] and its critical gain
    M_i [kg] (N(A) = M_i / M), and whether Loeb's criterion says stable."""
    A: float
    amplitude_m: float
    frequency_hz: float
    M_i: float
    stable: bool

    def as_dict(self) -> dict[str, Any]:
        return {"A": self.A, "amplitude_m": self.amplitude_m, "frequency_hz": self.frequency_hz,
                "M_i": self.M_i, "stable": self.stable}


@dataclass(frozen=True)
class LimitCycle:
    """Predicted stable quantization limit cycle (eq. 27): frequency [Hz],
    amplitude [m] and A [quantization intervals] of the small-amplitude (A < 1)
    cycle at the crossover limiting stability, nan when none; ``intersections``
    lists every solution of eq. 27 up to A_max (see limit_cycles)."""
    limit_cycle: bool
    loop_stable: bool
    frequency_hz: float
    amplitude_m: float
    A: float
    model: str
    intersections: tuple[Intersection, ...] = ()

    def as_dict(self) -> dict[str, Any]:
        return {"limit_cycle": self.limit_cycle, "frequency_hz": self.frequency_hz,
                "amplitude_m": self.amplitude_m, "model": self.model,
                "intersections": [i.as_dict() for i in self.intersections]}


@legacy_keywords()
def limit_cycles(device: Device, controller: Controller, env: Optional[Environment] = None,
                 *, model: str = "continuous", A_max: float = 20.0) -> list[Intersection]:
    """Every intersection of eq. (27) at M = controller.M [kg] and the encoder
    resolution device.delta [m], with A <= A_max [intervals] (1..200) on every
    phase crossover of the loop model (mw_limit_cycles, noise.h): the A < 1 branch
    where N(A) = 2/(pi A) falls, and the roots on A >= 1 where N rises above 1
    (to 1.12 at A = 1.24) and then tends to 1; stable by Loeb's criterion when the
    describing gain M N(A) moves the critical pole pair back inside as A grows.
    The mass renderer's only."""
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
    """Eqs. (27)-(28) for virtual mass controller.M [kg] and encoder resolution
    device.delta [m]. model="continuous" (default) is the paper's Sec. V-A
    (Lbar(jw), eq. 23); model="discrete" balances the sampled loop, quantizer
    before the law, on Lbar(e^{jwT}) of eq. (22). Against the hybrid simulation
    on a random set (tests/test_claims.py) its frequency is off by median 2 %,
    p90 13 %, its amplitude by median 11 %, p90 49 %; within 5 % and 10 % in
    43 % of cases. With a renderer (Controller(..., renderer=...)): the
    discrete model only (the loop with C(z)), and no list of intersections."""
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
