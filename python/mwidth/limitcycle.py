"""Quantization limit cycles by describing function (Sec. V-A, eqs. 26-28)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .errors import as_float, check, new_param_error
from .stability import c_structs, model_code


def describing_function(A: ArrayLike) -> NDArray[np.float64]:
    """N(A) of eq. (26), A > 0 in quantization intervals (elementwise)."""
    a = np.atleast_1d(np.asarray(A, dtype=float))
    out = np.empty_like(a)
    v = ffi.new("double *")
    perr = new_param_error()
    for i, x in enumerate(a.ravel()):
        check(lib.mw_describing_function(float(x), v, perr), "describing_function", perr)
        out.flat[i] = v[0]
    return out.reshape(np.shape(A))


@dataclass(frozen=True)
class LimitCycle:
    """Predicted stable quantization limit cycle (eq. 27): frequency [Hz],
    amplitude [m] and A [quantization intervals]; nan when none."""
    limit_cycle: bool
    loop_stable: bool
    frequency_hz: float
    amplitude_m: float
    A: float
    model: str

    def as_dict(self) -> dict[str, Any]:
        return {"limit_cycle": self.limit_cycle, "frequency_hz": self.frequency_hz,
                "amplitude_m": self.amplitude_m, "model": self.model}


def limit_cycle(*, M: float, delta: float, m: float, b: float, me: float = 0.0, be: float = 0.0,
                ke: float = 0.0, T: float, n: int, f0: Optional[float] = None,
                w0: Optional[float] = None, delay: int = 0, model: str = "continuous") -> LimitCycle:
    """Eqs. (27)-(28) for virtual mass M [kg] and encoder resolution delta [m].
    model="continuous" (default) is the paper's Sec. V-A (Lbar(jw), eq. 23);
    model="discrete" balances the sampled loop, quantizer before the law, on
    Lbar(e^{jwT}) of eq. (22): it matches the hybrid simulation within 5 % in
    frequency and 10 % in amplitude (tests/test_sim_sweep.py)."""
    dev, env, loop = c_structs(m=m, b=b, me=me, be=be, ke=ke, T=T, n=n, f0=f0, w0=w0, delay=delay)
    out = ffi.new("mw_limit_cycle *")
    perr = new_param_error()
    check(lib.mw_limit_cycle_predict(dev, env, loop, model_code(model), as_float("M", M),
                                     as_float("delta", delta), out, perr), "limit_cycle", perr)
    return LimitCycle(bool(out.exists), bool(out.loop_stable), out.frequency_hz, out.amplitude_m, out.A, model)
