# SPDX-License-Identifier: BSD-3-Clause
"""Direct or indirect mass rendering, side by side (the paper's open question,
Sec. VIII): one added mass, rendered by the direct law (Renderer.direct(M),
eq. 4) and by a virtual coupling to a proxy of that mass
(Renderer.indirect(Mp = M, Kc, Bc)), each judged by the same engine
(renderer.py): the stable range over the environments (eq. 21 with C(z),
discrete model, the controller's delay), the noise condition (eqs. 34-37
generalised), the effective mass and damping of the device alone (eq. 40),
and an impulse run of the hybrid plant (Fig. 1(b): friction, encoder) per
environment, classified by the library's detector (mw_classify, Sec. VII)
and watched by the daemon's instability detector (monitor.h's mw_watch as
mwidth-rtd configures it, mwidth.monitor): a run is stable when it stays
bounded, is not classified unstable and the daemon would not stop it (a
saturating force that faults the law later and leaves a quiet end is not
stable).

The coupling rule (when Kc, Bc are not given): for each Bc = f b, f = 0.05,
0.10, ..., 0.95 (b the device's damping), the passive range of Kc (eq. 11
with the indirect C(z), delay included) from Kc -> 0 up gives the passive
limit Kc_pass(Bc); Bc is the one whose limit is largest (resolution 0.05 b),
and Kc = (1 - margin) Kc_pass(Bc). Given Bc alone, Kc = (1 - margin)
Kc_pass(Bc); given Kc alone, Bc is the rule's. SI units throughout: kg,
N*s/m, N/m, N, m, s, Hz where named.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Optional, Sequence

import numpy as np

from .controller import Controller
from .errors import MwError, as_float
from .experiments import classify
from .filter import Filter
from .accuracy import effective_impedance
from .norm import noise, noise_free_mass
from .passivity import passivity_bounds
from .presets import Device, Environment
from .renderer import Renderer
from .stability import stability_bounds
from .sim import Impulse, simulate
from ._ffi import ffi, lib
from .errors import check, new_param_error

#: fractions of the device's damping b the rule tries for Bc
BC_FRACTIONS = tuple(round(0.05 * i, 2) for i in range(1, 20))
#: the frequencies [Hz] of the effective mass and damping
FREQS_HZ = (1.0, 3.0, 10.0, 30.0)
#: the impulse of the simulated confirmation (Fig. 17's: 0.02 N*s over 2 ms at 10 ms) and the run [s]
IMPULSE = Impulse(0.02, 2e-3, 0.01)
DURATION = 3.0
#: the project's defaults (gate.h): margin, and the controller T = 1 ms, n = 2, f0 = 30 Hz, delay 1
MARGIN = float(lib.MW_DEFAULT_MARGIN)
#: relative tolerance on E_M against m + M for "accurate"
ACCURACY_TOL = 0.1


def default_controller() -> Controller:
    """The daemon's controller (gate.h): T = 1 ms, cascade n = 2 at 30 Hz, delay 1 sample."""
    return Controller(float(lib.MW_DEFAULT_PERIOD_US) * 1e-6,
                      Filter.cascade(int(lib.MW_DEFAULT_N), float(lib.MW_DEFAULT_F0_HZ)),
                      int(lib.MW_DEFAULT_DELAY))


class NoPassiveCoupling(ValueError):
    """The rule finds no passive coupling (b = 0, Bc >= b, or a proxy too light for any Kc)."""


@dataclass(frozen=True)
class Coupling:
    """The virtual coupling used: Kc [N/m], Bc [N*s/m], the passive limit
    Kc_pass [N/m] at that Bc (nan if Bc admits no passive Kc), how each was
    chosen ("rule" or "given"), and whether (Kc, Bc) is passive (eq. 11)."""
    Kc: float
    Bc: float
    Kc_pass: float
    Kc_source: str
    Bc_source: str
    passive: bool

    def as_dict(self) -> dict[str, Any]:
        return {"Kc": self.Kc, "Bc": self.Bc, "Kc_passive_limit": self.Kc_pass,
                "Kc_source": self.Kc_source, "Bc_source": self.Bc_source, "passive": self.passive}


def passive_kc_limit(device: Device, controller: Controller, Mp: float, Bc: float) -> float:
    """The largest Kc [N/m] for which the coupling (Kc, Bc) to a proxy Mp [kg]
    is passive (eq. 11), the top of the passive range from Kc -> 0; nan if even
    a vanishing Kc is not passive (Bc >= b, or b = 0)."""
    seed = 1e-9 * max(device.b, 1e-9) / controller.T
    r = passivity_bounds(device, controller.with_renderer(Renderer.indirect(Mp, seed, Bc)), vary="Kc")
    return r.max if r.given_ok else math.nan


def coupling_rule(device: Device, controller: Controller, Mp: float, *, margin: float = MARGIN,
                  Kc: Optional[float] = None, Bc: Optional[float] = None) -> Coupling:
    """The coupling of the module's rule (above), with Kc or Bc [N/m, N*s/m] as given if given."""
    if Bc is None:
        best = (-math.inf, math.nan)
        for f in BC_FRACTIONS:
            k = passive_kc_limit(device, controller, Mp, f * device.b)
            if math.isfinite(k) and k > best[0]:
                best = (k, f * device.b)
        k_pass, bc, bc_src = (best if math.isfinite(best[0]) else (math.nan, 0.0)) + ("rule",)
    else:
        bc, bc_src = as_float("Bc", Bc), "given"
        k_pass = passive_kc_limit(device, controller, Mp, bc)
    if Kc is None:
        if not math.isfinite(k_pass):
            raise NoPassiveCoupling(f"no passive virtual coupling to a proxy of {Mp:g} kg exists for this device "
                                    f"(b = {device.b:g} N*s/m, Bc = {bc:g} N*s/m): give Kc")
        kc, kc_src = (1.0 - margin) * k_pass, "rule"
    else:
        kc, kc_src = as_float("Kc", Kc), "given"
    p = passivity_bounds(device, controller.with_renderer(Renderer.indirect(Mp, kc, bc)), vary="Kc")
    return Coupling(kc, bc, k_pass, kc_src, bc_src, bool(p.given_ok))


def _range(device: Device, controller: Controller, r: Renderer, env: Environment,
           reference: Renderer) -> tuple[float, float, bool]:
    """(min, max, given stable) of the renderer's mass parameter in env; the
    range of the reference renderer when the given value is unstable there."""
    rg = stability_bounds(device, controller.with_renderer(r), env, vary="M")
    if not (math.isnan(rg.min) or math.isnan(rg.max)):
        return rg.min, rg.max, rg.given_ok
    ref = stability_bounds(device, controller.with_renderer(reference), env, vary="M")
    return (ref.min, ref.max, False) if ref.given_ok else (math.nan, math.nan, False)


def _stable(device: Device, controller: Controller, r: Renderer, envs: Sequence[tuple[str, Environment]],
            reference: Renderer, margin: float) -> dict[str, Any]:
    per = []
    for name, e in envs:
        lo, hi, ok = _range(device, controller, r, e, reference)
        per.append({"env": name, "min": lo, "max": hi, "stable": ok})
    los = [p["min"] for p in per]
    his = [p["max"] for p in per]
    if any(math.isnan(x) for x in los + his):
        lo = hi = math.nan
    else:
        lo, hi = max(los), min(his)
    a_lo = lo + margin * abs(lo) if math.isfinite(lo) else lo
    a_hi = hi - margin * abs(hi) if math.isfinite(hi) else hi
    M = r.M if r.kind == "direct" else r.Mp
    return {"vary": "M" if r.kind == "direct" else "Mp", "min": lo, "max": hi,
            "allowed_min": a_lo, "allowed_max": a_hi,
            "stable": all(p["stable"] for p in per),
            "inside": bool(all(p["stable"] for p in per) and a_lo <= M <= a_hi), "per_env": per}


def _accuracy(device: Device, controller: Controller, r: Renderer, M: float, tol: float) -> dict[str, Any]:
    w = 2.0 * np.pi * np.asarray(FREQS_HZ)
    eff = effective_impedance(w, device, controller.with_renderer(r))
    em, ed = eff["EM"], eff["ED"]
    ideal = device.m + M
    rows = [{"freq_hz": f, "effective_mass": float(a), "effective_damping": float(d),
             "mass_error": float((a - ideal) / ideal)} for f, a, d in zip(FREQS_HZ, em, ed)]
    upto = None
    for row in rows:
        if abs(row["mass_error"]) > tol:
            break
        upto = row["freq_hz"]
    return {"ideal_mass": ideal, "tolerance": tol, "accurate_up_to_hz": upto, "at": rows}


def _noise(device: Device, controller: Controller, r: Renderer) -> dict[str, Any]:
    try:
        return noise(device, controller.with_renderer(r)).as_dict()
    except MwError as e:        # C unstable on its own (a proxy ringing against a held device)
        return {"l1": None, "tail": None, "quantization_force": None, "c": device.c, "noise_free": False,
                "margin": None, "reason": " ".join(str(e).split())}


def daemon_monitor(result: Any, device: Device, controller: Controller,
                   renderer: Optional[Renderer] = None) -> Optional[str]:
    """The rule ("rumble", "energy", "divergence", "saturation") for which
    mwidth-rtd's instability detector (monitor.h's mw_watch, configured as the
    daemon configures it: mw_watch_config_for with its default [safety]
    settings, fed x_q and the law's force -F_a sample by sample) would stop
    this run, or None."""
    from .monitor import daemon_watch
    return daemon_watch(result, device, controller, renderer)[1]


def _simulation(device: Device, controller: Controller, r: Renderer, envs: Sequence[tuple[str, Environment]],
                linear: dict[str, Any], F_max: float) -> list[dict[str, Any]]:
    out = []
    end = IMPULSE.t_start + IMPULSE.width
    for (name, e), lin in zip(envs, linear["per_env"]):
        if r.kind == "direct":
            ctl = replace(controller, M=r.M, F_max=F_max)
            res = simulate(device, ctl, e, excitation=IMPULSE, duration=DURATION, quantize=True)
        else:
            ctl = replace(controller, M=0.0, F_max=F_max)
            res = simulate(device, ctl, e, excitation=IMPULSE,
                           duration=DURATION, quantize=True, renderer="indirect", Mp=r.Mp, Kc=r.Kc, Bc=r.Bc)
        cls = classify(res, impulse_end=end, quantum=device.delta)
        stop = daemon_monitor(res, device, ctl, r)
        if stop is None and res.law_fault.any():
            stop = "law fault"      # a state that overflowed (a diverging proxy): the daemon's MW_EFAULT
        after = res.t >= end
        bounded = res.diverged_at is None
        stable = bounded and cls.cls != "unstable" and stop is None
        out.append({"env": name, "class": cls.cls, "daemon_stop": stop, "bounded": bounded, "stable": stable,
                    "linear_stable": lin["stable"], "agrees": stable == lin["stable"],
                    "x_peak": float(np.abs(res.x[after]).max()) if after.any() else 0.0,
                    "F_peak": float(np.abs(res.F_a).max()),
                    "saturated_samples": int(res.saturated.sum())})
    return out


def compare(device: Device, envs: Sequence[Any], added_mass: float, controller: Optional[Controller] = None,
            Kc: Optional[float] = None, Bc: Optional[float] = None, *, margin: float = MARGIN,
            F_max: float = 10.0, accuracy_tol: float = ACCURACY_TOL, simulate_runs: bool = True
            ) -> dict[str, Any]:
    """{"direct": {...}, "indirect": {...}} for one added mass [kg] (see the
    module docstring). ``envs``: Environment values or (name, Environment)
    pairs; ``controller`` default the daemon's (default_controller()); Kc
    [N/m] > 0, Bc [N*s/m] >= 0 override the coupling rule; ``margin`` in [0,
    0.99] shrinks the stable range as the preflight gate does and the coupling
    below its passive limit. The indirect side is {"applicable": False,
    "reason": ...} for added_mass <= 0: a proxy mass must be positive, so a
    virtual coupling cannot render mass compensation; and when the rule
    finds no passive coupling (b = 0, or a proxy too light), with the reason."""
    if not isinstance(device, Device):
        raise TypeError(f"device must be an mwidth.Device, got {type(device).__name__}")
    ctl = default_controller() if controller is None else controller
    if not isinstance(ctl, Controller):
        raise TypeError(f"controller must be an mwidth.Controller, got {type(ctl).__name__}")
    M = as_float("added_mass", added_mass)
    if not (math.isfinite(M) and abs(M) <= 1000.0):
        raise ValueError(f"added_mass must be in [-1000, 1000] kg, got {added_mass}")
    margin = as_float("margin", margin)
    if not 0.0 <= margin <= 0.99:
        raise ValueError(f"margin must be in [0, 0.99], got {margin}")
    named = [(e if isinstance(e, tuple) else (f"{e.me:g}:{e.be:g}:{e.ke:g}", e)) for e in envs]
    if not named:
        raise ValueError("envs must hold at least one environment")
    for _, e in named:
        if not isinstance(e, Environment):
            raise TypeError(f"envs must hold mwidth.Environment values, got {type(e).__name__}")
    if Kc is not None and not (math.isfinite(as_float("Kc", Kc)) and 0.0 < Kc <= 1e9):
        raise ValueError(f"Kc must be in (0, 1e9] N/m, got {Kc}")
    if Bc is not None and not (math.isfinite(as_float("Bc", Bc)) and 0.0 <= Bc <= 1e9):
        raise ValueError(f"Bc must be in [0, 1e9] N*s/m, got {Bc}")

    def side(r: Renderer, ref: Renderer) -> dict[str, Any]:
        st = _stable(device, ctl, r, named, ref, margin)
        d = {"applicable": True, "renderer": r.as_dict(), "stable_range": st,
             "noise": _noise(device, ctl, r), "accuracy": _accuracy(device, ctl, r, M, accuracy_tol)}
        if simulate_runs:
            d["simulation"] = _simulation(device, ctl, r, named, st, F_max)
        return d

    direct = side(Renderer.direct(M=M), Renderer.direct())
    p = passivity_bounds(device, ctl.with_renderer(Renderer.direct(M=M)), vary="M")
    direct["passive_range"] = {"vary": "M", "min": p.min, "max": p.max, "inside": bool(p.given_ok)}
    direct["noise"]["noise_free_limit"] = noise_free_mass(device, ctl)
    if M <= 0.0:
        indirect: dict[str, Any] = {
            "applicable": False,
            "reason": f"the proxy mass Mp = added mass = {M:g} kg must be > 0: a virtual coupling to a "
                      "proxy renders only positive mass, never mass compensation (M <= 0)"}
    else:
        try:
            c: Optional[Coupling] = coupling_rule(device, ctl, M, margin=margin, Kc=Kc, Bc=Bc)
        except NoPassiveCoupling as e:
            c, indirect = None, {"applicable": False, "reason": str(e)}
        if c is not None:
            indirect = side(Renderer.indirect(M, c.Kc, c.Bc), Renderer.indirect(1000.0, c.Kc, c.Bc))
            indirect["coupling"] = c.as_dict()
            indirect["coupling_resonance_hz"] = math.sqrt(c.Kc / M) / (2.0 * math.pi)
    return {"model": "discrete", "device": {"m": device.m, "b": device.b, "c": device.c, "delta": device.delta},
            "controller": ctl.as_dict(), "envs": [n for n, _ in named], "added_mass": M, "margin": margin,
            "direct": direct, "indirect": indirect}
