# SPDX-License-Identifier: BSD-3-Clause
"""The nonlinear hybrid model of Fig. 1(b): the exact per-sample plant
(``Plant``, C ``mw_plant``) and the closed loop with the library's own force
law (``simulate``, C ``mw_simulate``). SI units; numpy arrays out.

Sign convention (plant.h): positive forces push in +x and the actuator applies
F_act = -F, F = M H^n D x_q the law's output, so M > 0 adds mass (eq. 40).
``simulate(device, controller, env=...)`` takes the values of controller.py.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .controller import Controller, legacy_keywords
from .errors import as_array, as_finite, as_float, as_int, check, new_param_error
from .law import _renderer_fields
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
        """State x0 [m], v0 [m/s], finite (ValueError naming the one that is not)."""
        lib.mw_plant_reset(self._p, as_finite("x0", x0, "m"), as_finite("v0", v0, "m/s"))

    def advance(self, F_act: float, F_ext: float = 0.0) -> bool:
        """One period T with F_act, F_ext [N] held; False once |x| or |v| exceeded
        its bound (the state is kept); ValueError for a non-finite force."""
        rc = lib.mw_plant_advance(self._p, as_float("F_act", F_act), as_float("F_ext", F_ext))
        if rc == lib.MW_EINVAL:
            raise ValueError(f"F_act and F_ext must be finite, got {F_act}, {F_ext}")
        return rc == 0

    def run(self, F_act: ArrayLike, F_ext: Optional[ArrayLike] = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Open-loop: x, v [m, m/s] at the end of each sample for force arrays [N]."""
        fa = np.ascontiguousarray(as_array("F_act", F_act))
        fe = np.zeros_like(fa) if F_ext is None else np.broadcast_to(as_array("F_ext", F_ext), fa.shape)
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


@dataclass(frozen=True)
class Impulse:
    """Rectangular force pulse: area [N*s], width [s] >= T, from t_start [s]."""
    area: float
    width: float
    t_start: float = 0.0


@dataclass(frozen=True)
class Chirp:
    """Linear chirp amplitude*sin(2 pi (f_start t + (f_end-f_start) t^2/(2 duration)))
    [N] from t_start [s] for duration [s]; f_start, f_end [Hz] below Nyquist."""
    f_start: float
    f_end: float
    duration: float
    amplitude: float
    t_start: float = 0.0


@dataclass
class SimResult:
    """Per-sample outputs of ``simulate`` (length = samples computed).

    t [s], x true position [m], xq what the law read [m], v [m/s], F_a the
    actuator force held over the sample [N], F_e the external force [N], flags
    (bit 1 saturated, bit 2 stuck, bit 4 the law's fault latched: the law
    gives 0 N from there, and the daemon stops on it); ``diverged_at`` is the first sample index
    whose state broke the |x|/|v| bound, or None."""
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    xq: NDArray[np.float64]
    v: NDArray[np.float64]
    F_a: NDArray[np.float64]
    F_e: NDArray[np.float64]
    flags: NDArray[np.uint8]
    diverged_at: Optional[int]

    @property
    def saturated(self) -> NDArray[np.bool_]:
        return (self.flags & int(lib.MW_SIM_SATURATED)) != 0

    @property
    def stuck(self) -> NDArray[np.bool_]:
        return (self.flags & int(lib.MW_SIM_STUCK)) != 0

    @property
    def law_fault(self) -> NDArray[np.bool_]:
        return (self.flags & int(lib.MW_SIM_LAW_FAULT)) != 0


_SIM_DEFAULTS = {"T": 1e-3, "n": 2}
# the longest run simulate() allocates: 1e8 samples, 4.9 GB of output arrays
MAX_SAMPLES = 10**8


@legacy_keywords(defaults=_SIM_DEFAULTS)
def sim_config(device: Device, controller: Controller, env: Optional[Environment] = None, *,
               F_act_max: Optional[float] = None, quantize: bool = True, x0: float = 0.0,
               v0: float = 0.0, excitation: Any = None, x_max: float = 0.0,
               v_max: float = 0.0, renderer: str = "direct", K: float = 0.0, B: float = 0.0,
               Mp: float = 0.0, Kc: float = 0.0, Bc: float = 0.0) -> tuple[Any, Any]:
    """The C mw_sim_config (and the array it references, to keep alive);
    renderer, K, B, Mp, Kc, Bc as ForceLaw's (the controller's M is the
    direct renderer's mass term)."""
    env = Environment() if env is None else env
    cfg = ffi.new("mw_sim_config *")
    lib.mw_sim_config_default(cfg)
    cfg.plant = _plant_config(device, env, controller.T,
                              controller.F_max if F_act_max is None else F_act_max, x_max, v_max)[0]
    controller.fill_law(cfg.law)
    r = controller.renderer
    if r is not None:      # the controller's renderer (Controller(..., renderer=...)), given once
        if renderer != "direct" or any((K, B, Mp, Kc, Bc)):
            raise ValueError("give the renderer once: in the Controller (renderer=) or as the "
                             "keywords renderer, K, B, Mp, Kc, Bc")
        renderer, K, B, Mp, Kc, Bc = r.kind, r.K, r.B, r.Mp, r.Kc, r.Bc
    _renderer_fields(cfg.law, renderer, K, B, Mp, Kc, Bc)
    cfg.delay = controller.delay
    cfg.quantize = 1 if quantize else 0
    cfg.x0 = as_float("x0", x0)
    cfg.v0 = as_float("v0", v0)
    keep = None
    e = excitation
    if e is None:
        cfg.exc.kind = lib.MW_EXC_NONE
    elif isinstance(e, Impulse):
        cfg.exc.kind = lib.MW_EXC_IMPULSE
        cfg.exc.area, cfg.exc.width = as_float("area", e.area), as_float("width", e.width)
        cfg.exc.t_start = as_float("t_start", e.t_start)
    elif isinstance(e, Chirp):
        cfg.exc.kind = lib.MW_EXC_CHIRP
        cfg.exc.f_start, cfg.exc.f_end = as_float("f_start", e.f_start), as_float("f_end", e.f_end)
        cfg.exc.duration, cfg.exc.amplitude = as_float("duration", e.duration), as_float("amplitude", e.amplitude)
        cfg.exc.t_start = as_float("t_start", e.t_start)
    else:
        keep = np.ascontiguousarray(as_array("e", e)).ravel()
        cfg.exc.kind = lib.MW_EXC_ARRAY
        cfg.exc.samples = ffi.from_buffer("double[]", keep)
        cfg.exc.n_samples = keep.size
    return cfg, keep


@legacy_keywords(defaults=_SIM_DEFAULTS)
def simulate(device: Device, controller: Controller, env: Optional[Environment] = None, *,
             duration: Optional[float] = None, samples: Optional[int] = None, **kw: Any) -> SimResult:
    """Closed-loop run of the hybrid model (simulate.h) with the library's own
    force law: the device (m, b, c, delta), the controller (T, filter, delay,
    M, F_max), the environment, and ``sim_config``'s keywords: renderer, K, B,
    Mp, Kc, Bc (ForceLaw's), F_act_max
    (default F_max), quantize (False: the law reads the true x, the linear
    hybrid model), x0 [m], v0 [m/s], excitation: ``Impulse``, ``Chirp`` or an
    array of F_ext [N] per sample; for ``samples`` samples or ``duration`` [s].
    A diverging run stops and returns what it computed."""
    T = controller.T
    if (duration is None) == (samples is None):
        raise ValueError("give exactly one of duration [s] or samples")
    if samples is not None:
        N = as_int("samples", samples, 1, MAX_SAMPLES)
    else:
        d = as_finite("duration", duration, "s")
        if not T <= d <= MAX_SAMPLES * T:   # the run's arrays: 49 bytes a sample, allocated here
            raise ValueError(f"duration must be in [T, {MAX_SAMPLES:.0e} T] = [{T:g}, {MAX_SAMPLES * T:g}] s "
                             f"(at most {MAX_SAMPLES:.0e} samples), got {d:g}")
        N = max(1, int(round(d / T)))
    cfg, keep = sim_config(device, controller, env, **kw)
    arrs = {k: np.empty(N) for k in ("t", "x", "xq", "v", "F_a", "F_e")}
    flags = np.empty(N, dtype=np.uint8)
    out = ffi.new("mw_sim_out *")
    for k, a in arrs.items():
        setattr(out, k, ffi.from_buffer("double[]", a, require_writable=True))
    out.flags = ffi.from_buffer("unsigned char[]", flags, require_writable=True)
    done = ffi.new("size_t *")
    perr = new_param_error()
    rc = lib.mw_simulate(cfg, N, out, done, perr)
    del keep
    if rc == lib.MW_EDIVERGED:
        k = int(done[0])
        return SimResult(**{n_: a[:k] for n_, a in arrs.items()}, flags=flags[:k], diverged_at=k)
    check(rc, "simulate", perr)
    return SimResult(**arrs, flags=flags, diverged_at=None)
