# SPDX-License-Identifier: BSD-3-Clause
"""The live instability detector of mwidth-rtd (monitor.h's mw_watch), for a
recorded or simulated run.

``watch_config(device, controller, renderer)`` is the C derivation
``mw_watch_config_for`` the daemon calls in its prepare step, so the
thresholds here are the daemon's: T, F_max and the wall's K from the law,
delta, c, b and m from the device, F_noise = delta ||C||_1 from the renderer.
``replay(xq, F, cfg)`` feeds the samples one at a time, as the daemon's loop
does (x_q [m] and the law's force F [N], the actuator applying -F), and
returns the first sample at which a rule tripped and the rule's name
("rumble", "energy", "divergence", "saturation"), or (None, None). SI units.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike

from ._ffi import ffi, lib
from .controller import Controller
from .errors import check, new_param_error
from .law import _renderer_fields
from .presets import Device
from .renderer import Renderer

__all__ = ["WatchConfig", "watch_config", "replay", "daemon_watch", "stored_energy"]

_FIELDS = ("T", "delta", "c", "b", "F_max", "K", "F_noise", "f_human", "rumble_factor", "rumble_cycles",
           "energy_cycles", "hyst_counts", "div_window_s", "div_windows", "div_growth", "sat_window_s",
           "sat_fraction", "sat_windows", "sigma_min", "m", "sat_alt_s")


@dataclass(frozen=True)
class WatchConfig:
    """The detector's configuration (monitor.h, mw_watch_config); rumble_on
    is False when the quantizer alone can saturate the force (F_noise >= F_max)."""
    T: float
    delta: float
    c: float
    b: float
    F_max: float
    K: float
    F_noise: float
    f_human: float
    rumble_factor: float
    rumble_cycles: int
    energy_cycles: int
    hyst_counts: float
    div_window_s: float
    div_windows: int
    div_growth: float
    sat_window_s: float
    sat_fraction: float
    sat_windows: int
    sigma_min: float
    m: float
    sat_alt_s: float

    @property
    def rumble_on(self) -> bool:
        return self.F_noise < self.F_max

    def to_c(self) -> Any:
        cfg = ffi.new("mw_watch_config *")
        for k in _FIELDS:
            setattr(cfg, k, getattr(self, k))
        perr = new_param_error()
        check(lib.mw_watch_config_check(cfg, perr), "watch", perr)
        return cfg


def watch_config(device: Device, controller: Controller, renderer: Optional[Renderer] = None) -> WatchConfig:
    """mw_watch_config_for for this loop: the controller's T, F_max and filter,
    the renderer (default the controller's mass M alone), the device's delta,
    c, b."""
    if not isinstance(device, Device):
        raise TypeError(f"device must be an mwidth.Device, got {type(device).__name__}")
    law = _law_config(controller, renderer)
    cfg = ffi.new("mw_watch_config *")
    perr = new_param_error()
    check(lib.mw_watch_config_for(cfg, law, device.to_c(), perr), "watch_config", perr)
    return WatchConfig(**{k: getattr(cfg, k) for k in _FIELDS})


def _law_config(controller: Controller, renderer: Optional[Renderer]) -> Any:
    """the daemon's mw_law_config for this controller and renderer"""
    if not isinstance(controller, Controller):
        raise TypeError(f"controller must be an mwidth.Controller, got {type(controller).__name__}")
    law = ffi.new("mw_law_config *")
    lib.mw_law_config_default(law)
    controller.fill_law(law)
    if renderer is not None:
        if not isinstance(renderer, Renderer):
            raise TypeError(f"renderer must be an mwidth.Renderer, got {type(renderer).__name__}")
        if renderer.kind == "direct":
            law.M = renderer.M
            _renderer_fields(law, "direct", renderer.K, renderer.B, 0.0, 0.0, 0.0)
        else:
            _renderer_fields(law, "indirect", 0.0, 0.0, renderer.Mp, renderer.Kc, renderer.Bc)
    return law


def stored_energy(xq: ArrayLike, controller: Controller, renderer: Optional[Renderer] = None) -> np.ndarray:
    """The renderer's stored energy after each sample [J] (law.h's
    mw_law_stored_energy: a coupling's spring and proxy, a wall's spring),
    of the daemon's law run on x_q [m] from rest at its first sample, as the
    daemon starts it. For ``replay(..., stored=)``."""
    x = np.ascontiguousarray(xq, dtype=np.float64).ravel()
    law = ffi.new("mw_law *")
    perr = new_param_error()
    check(lib.mw_law_init(law, _law_config(controller, renderer), perr), "law", perr)
    out = np.zeros(x.size)
    if x.size:
        lib.mw_law_reset(law, float(x[0]))
    step, energy = lib.mw_law_step, lib.mw_law_stored_energy
    for k, a in enumerate(x.tolist()):
        step(law, a)
        out[k] = energy(law)
    return out


def replay(xq: ArrayLike, F: ArrayLike, cfg: WatchConfig,
           saturated: Optional[ArrayLike] = None,
           stored: Optional[ArrayLike] = None) -> tuple[Optional[int], Optional[str]]:
    """The sample index at which the detector trips on this record, and the
    rule; (None, None) if it never does. xq [m], F [N] (the law's force),
    saturated: per sample, whether F was clipped at +-F_max (default
    |F| >= F_max); stored: the renderer's stored energy after each sample [J]
    (``stored_energy``, mw_watch_step_stored), default the configuration's
    wall spring 1/2 K (x_q - x_q[0])^2 (mw_watch_step)."""
    x = np.ascontiguousarray(xq, dtype=np.float64).ravel()
    f = np.ascontiguousarray(F, dtype=np.float64).ravel()
    if x.size != f.size:
        raise ValueError(f"xq and F must have the same length, got {x.size} and {f.size}")
    s = (np.abs(f) >= cfg.F_max) if saturated is None else np.asarray(saturated, dtype=bool).ravel()
    if s.size != x.size:
        raise ValueError(f"saturated must have the length of xq, got {s.size} and {x.size}")
    e = None if stored is None else np.ascontiguousarray(stored, dtype=np.float64).ravel()
    if e is not None and e.size != x.size:
        raise ValueError(f"stored must have the length of xq, got {e.size} and {x.size}")
    w = ffi.new("mw_watch *")
    perr = new_param_error()
    check(lib.mw_watch_init(w, cfg.to_c(), perr), "watch", perr)
    if e is None:
        step = lib.mw_watch_step
        rows: Any = zip(x.tolist(), f.tolist(), s.tolist())
    else:
        step = lib.mw_watch_step_stored
        rows = zip(x.tolist(), f.tolist(), s.tolist(), e.tolist())
    for k, row in enumerate(rows):
        why = step(w, row[0], row[1], 1 if row[2] else 0, *row[3:])
        if why != lib.MW_WHY_NONE:
            return k, ffi.string(lib.mw_unstable_why_name(why)).decode()
    return None, None


def daemon_watch(result: Any, device: Device, controller: Controller,
                 renderer: Optional[Renderer] = None) -> tuple[Optional[int], Optional[str]]:
    """replay() of a SimResult (mwidth.simulate) with the daemon's
    configuration: the law's force is -F_a (F_act = -F, no delay), its stored
    energy that of the daemon's law on the same x_q (stored_energy)."""
    return replay(result.xq, -np.asarray(result.F_a), watch_config(device, controller, renderer),
                  result.saturated, stored_energy(result.xq, controller, renderer))
