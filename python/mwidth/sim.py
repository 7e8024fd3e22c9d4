"""The nonlinear hybrid model of Fig. 1(b): the exact per-sample plant
(``Plant``, C ``mw_plant``) and the closed loop with the library's own force
law (``simulate``, C ``mw_simulate``). SI units; numpy arrays out.

Sign convention (plant.h): positive forces push in +x and the actuator applies
F_act = -F, F = M H^n D x_q the law's output, so M > 0 adds mass (eq. 40).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .errors import MwError, as_float, as_int, check, cutoff, new_param_error
from .presets import Device, Environment


def _plant_config(dev: Device, env: Environment, T: float, F_act_max: float,
                  x_max: float = 0.0, v_max: float = 0.0) -> Any:
    cfg = ffi.new("mw_plant_config *")
    cfg.dev = {"m": as_float("m", dev.m), "b": as_float("b", dev.b),
               "c": as_float("c", dev.c), "delta": as_float("delta", dev.delta)}
    cfg.env = {"me": as_float("me", env.me), "be": as_float("be", env.be), "ke": as_float("ke", env.ke)}
    cfg.T = as_float("T", T)
    cfg.F_act_max = as_float("F_act_max", F_act_max)
    cfg.x_max = as_float("x_max", x_max)
    cfg.v_max = as_float("v_max", v_max)
    return cfg


class Plant:
    """Per-sample plant, eqs. (1), (8) with Karnopp friction (plant.h).

    Keyword-only, SI: m [kg] > 0, b [N*s/m] >= 0, c [N] >= 0 Coulomb friction,
    delta [m/count] > 0 encoder, me [kg], be [N*s/m], ke [N/m] >= 0 rigidly
    coupled environment, T [s] the period one ``advance`` integrates,
    F_act_max [N] > 0 actuator limit, x_max [m] / v_max [m/s] divergence bounds
    (0: 1 m, 100 m/s).
    """

    def __init__(self, *, m: float, b: float, c: float = 0.0, delta: float = 52.5e-6,
                 me: float = 0.0, be: float = 0.0, ke: float = 0.0, T: float = 1e-3,
                 F_act_max: float = 10.0, x_max: float = 0.0, v_max: float = 0.0) -> None:
        self._cfg = _plant_config(Device(m, b, c, delta), Environment(me, be, ke), T, F_act_max, x_max, v_max)
        self._p = ffi.new("mw_plant *")
        perr = new_param_error()
        check(lib.mw_plant_init(self._p, self._cfg, perr), "Plant", perr)
        self.T = float(T)

    def reset(self, x0: float = 0.0, v0: float = 0.0) -> None:
        """State x0 [m], v0 [m/s]."""
        lib.mw_plant_reset(self._p, as_float("x0", x0), as_float("v0", v0))

    def advance(self, F_act: float, F_ext: float = 0.0) -> bool:
        """One period T with F_act, F_ext [N] held; False once |x| or |v| exceeded
        its bound (the state is kept); ValueError for a non-finite force."""
        rc = lib.mw_plant_advance(self._p, as_float("F_act", F_act), as_float("F_ext", F_ext))
        if rc == lib.MW_EINVAL:
            raise ValueError(f"F_act and F_ext must be finite, got {F_act}, {F_ext}")
        return rc == 0

    def run(self, F_act: ArrayLike, F_ext: Optional[ArrayLike] = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Open-loop: x, v [m, m/s] at the end of each sample for force arrays [N]."""
        fa = np.ascontiguousarray(F_act, dtype=np.float64)
        fe = np.zeros_like(fa) if F_ext is None else np.broadcast_to(np.asarray(F_ext, dtype=np.float64), fa.shape)
        x = np.empty_like(fa)
        v = np.empty_like(fa)
        for i in range(fa.size):
            self.advance(float(fa.flat[i]), float(fe.flat[i]))
            x.flat[i], v.flat[i] = self.x, self.v
        return x, v

    @property
    def x(self) -> float:
        """True position [m]."""
        return float(lib.mw_plant_position(self._p))

    @property
    def v(self) -> float:
        """Velocity [m/s]."""
        return float(lib.mw_plant_velocity(self._p))

    @property
    def counts(self) -> int:
        """Encoder count floor(x/delta)."""
        return int(lib.mw_plant_counts(self._p))

    @property
    def stuck(self) -> bool:
        """Static friction holds the body."""
        return bool(lib.mw_plant_stuck(self._p))

    @property
    def clipped(self) -> bool:
        """The last F_act was clipped to +-F_act_max."""
        return bool(lib.mw_plant_clipped(self._p))

    @property
    def events(self) -> int:
        """Friction events (stops, breakaways) since reset."""
        return int(lib.mw_plant_events(self._p))
