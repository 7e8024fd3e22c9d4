# SPDX-License-Identifier: BSD-3-Clause
"""The labelled corpus of the instability monitor (tests/test_monitor_corpus.py).

Each run is drawn from a seeded RNG over the factors that decide a loop's
stability and what a detector sees: the device preset (the Phantom and the
Table III devices), the environment preset, the renderer (the mass term M of
either sign, the wall K, B of either sign, the indirect coupling Kc, Bc, Mp),
the low-pass (cascade, Butterworth, Bessel), Coulomb friction c in [0, 0.5] N,
the force limit F_max (10 or 1000 N) and the excitation (impulse, chirp,
shake = a sinusoid, hold = a held force, push = a short force above F_max,
and the tap on a rigid environment at M = 0).

Label. The varied parameter's stable range from the library's analysis at
the sim backend's delay, 0 samples (mwidth.renderer_bounds), cross-checked by
the closed loop's spectral radius (mwidth.renderer_radius, a second method).
A value within 2 % of a bound (relative to max(|bound|, the parameter's
scale)) is left out, and so is an unstable value whose growth rate
sigma = ln(radius)/T is below SIGMA_MIN: it cannot grow measurably within a
run. Every label is confirmed by a long simulation of the linear hybrid plant
(no quantizer, no friction) from a velocity kick: the velocity envelope of the
last fifth against the first fifth (confirm()).

The replay's plant is the full hybrid model (quantizer, Coulomb friction,
F_max), not the linear one, so an unstable label is also checked on that
plant (settles()): the run's own force followed by a quiet tail as long as
confirm()'s. An unstable run that comes to rest there is left out and
counted, in one of two classes: 'held_at_F_max', at rest with the force
clipped one way (a runaway, K below -ke, arrested by the saturated force
against the environment's spring: a stable equilibrium of the saturated
loop), and 'friction_holds', at rest at the tail's end after never moving
faster than V_LIMIT (friction and the quantizer's dead band stop
it: with the law's force below c the runaway never develops). A run that
stops only after moving faster than a person does is kept: violent, however
it ends.

Size. The excitation's amplitude is scaled by a linear pilot run of the
stable configuration (the run itself, or for an unstable run its twin just
inside the bound) so that the peak excursion is a drawn share of the half
workspace (stable runs: up to 0.9 of it, i.e. 4.5 cm on a 10 cm workspace).
SI units throughout: m, s, N, kg, N/m, N*s/m.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np

import mwidth as mw

T = 1e-3
SIGMA_MIN = 2.0          # [1/s] slowest growth kept: an e-fold within 0.5 s
BAND = 0.02              # relative exclusion band around a bound
DEVICES = ("phantom-l2", "medium", "small")
ENVS = ("none", "soft", "medium", "rigid")
EXCITATIONS = ("impulse", "chirp", "shake", "hold", "push")


@dataclass
class Run:
    """One labelled run: everything needed to simulate and replay it."""
    index: int
    device: str
    dev: mw.Device
    env_name: str
    renderer: mw.Renderer
    vary: str
    filt: mw.Filter
    F_max: float
    exc: str
    duration: float
    label: str = ""                    # "stable" / "unstable"
    bound: float = math.nan            # the bound crossed (unstable) or the nearest (stable)
    sigma: float = math.nan            # ln(radius)/T [1/s]
    twin: Optional[mw.Renderer] = None # stable twin just inside the bound (unstable runs)
    force: Any = None                  # F_ext per sample [N]
    note: str = ""

    @property
    def env(self) -> mw.Environment:
        return mw.environment(self.env_name)

    def controller(self, renderer: Optional[mw.Renderer] = None) -> mw.Controller:
        r = self.renderer if renderer is None else renderer
        return mw.Controller(T=T, filter=self.filt, delay=0, M=r.M if r.kind == "direct" else 0.0,
                             F_max=self.F_max)

    def sim_kw(self, renderer: Optional[mw.Renderer] = None) -> dict[str, Any]:
        r = self.renderer if renderer is None else renderer
        if r.kind == "direct":
            return {"renderer": "direct", "K": r.K, "B": r.B}
        return {"renderer": "indirect", "Mp": r.Mp, "Kc": r.Kc, "Bc": r.Bc}

    def describe(self) -> str:
        r = self.renderer
        p = r.value(self.vary)
        return (f"#{self.index} {self.label} {self.device}/{self.env_name} {r.kind} {r.param_name(self.vary)}="
                f"{p:.4g} (bound {self.bound:.4g}, sigma {self.sigma:.3g}/s) {self.filt.kind} "
                f"c={self.dev.c:.3g} F_max={self.F_max:g} {self.exc}{' ' + self.note if self.note else ''}")


def _scale(vary: str, dev: mw.Device) -> float:
    """The varied parameter's own scale, for the relative band when a bound is 0."""
    return {"M": dev.m, "Mp": dev.m, "K": dev.m * (2 * math.pi * 5.0) ** 2, "Kc": dev.m * (2 * math.pi * 5.0) ** 2,
            "B": max(dev.b, 0.05), "Bc": max(dev.b, 0.05)}[vary]


def _with(r: mw.Renderer, vary: str, p: float) -> mw.Renderer:
    name = r.param_name(vary)
    return dataclasses.replace(r, **{name: p})


def _filter(rng: np.random.Generator) -> mw.Filter:
    kind = rng.choice(["cascade", "butter", "bessel"])
    f0 = float(rng.choice([15.0, 25.0, 40.0]))
    if kind == "cascade":
        return mw.Filter.cascade(int(rng.integers(1, 4)), f0)
    return getattr(mw.Filter, str(kind))(int(rng.integers(2, 5)), f0)


def _renderer(rng: np.random.Generator, dev: mw.Device) -> tuple[mw.Renderer, str]:
    kind = rng.choice(["M", "M", "M", "K", "B", "indirect"])
    if kind == "M":
        return mw.Renderer.direct(M=float(rng.uniform(-0.5, 1.0) * dev.m)), "M"
    if kind == "K":
        return mw.Renderer.direct(K=float(rng.uniform(-50, 200)), M=float(rng.uniform(0, 0.5) * dev.m)), "K"
    if kind == "B":
        return mw.Renderer.direct(B=float(rng.uniform(-0.5, 1.0) * dev.b), M=0.0), "B"
    r = mw.Renderer.indirect(Mp=float(rng.uniform(0.5, 3.0) * dev.m), Kc=float(rng.uniform(50, 500)),
                             Bc=float(rng.uniform(0.0, 2.0)))
    return r, str(rng.choice(["Kc", "Bc", "Mp"]))


def _vary_code(r: mw.Renderer, vary: str) -> str:
    return {"Kc": "K", "Bc": "B", "Mp": "M"}.get(vary, vary)


def stable_range(run: Run, r: mw.Renderer) -> mw.Range:
    return mw.stability_bounds(run.dev, run.controller(r).with_renderer(r), run.env, vary=_vary_code(r, run.vary))


def radius(run: Run, r: mw.Renderer) -> float:
    """The closed loop's spectral radius; a zero renderer is the passive
    device (radius of a vanishing mass term, 1e-9 kg)."""
    if r.kind == "direct" and r.K == 0.0 and r.B == 0.0 and r.M == 0.0:
        r = mw.Renderer.direct(M=1e-9)
    return float(mw.closed_loop_radius(run.dev, run.controller(r).with_renderer(r), run.env))


def _excitation(rng: np.random.Generator, kind: str, dev: mw.Device, n: int, t0: float) -> tuple[np.ndarray, str]:
    """The force's shape (peak 1 N before sizing) and a note."""
    t = np.arange(n) * T
    f = np.zeros(n)
    on = t >= t0
    if kind == "impulse":
        w = float(rng.uniform(0.005, 0.03))
        f[(t >= t0) & (t < t0 + w)] = 1.0
        return f, f"w={w * 1e3:.0f}ms"
    if kind == "chirp":
        f1, f2, D = float(rng.uniform(0.3, 1.0)), float(rng.uniform(3.0, 8.0)), float(rng.uniform(3.0, 5.0))
        tp = t - t0
        ph = 2 * np.pi * (f1 * tp + (f2 - f1) * tp ** 2 / (2 * D))
        f[on & (tp < D)] = np.sin(ph[on & (tp < D)])
        return f, f"{f1:.2g}-{f2:.2g}Hz/{D:.2g}s"
    if kind == "shake":
        fr = float(rng.uniform(0.5, 8.0))
        f[on] = np.sin(2 * np.pi * fr * (t[on] - t0))
        return f, f"{fr:.2g}Hz"
    # hold / push: a held force with smooth (20 ms) ramps, for a drawn time
    hold = float(rng.uniform(0.3, 2.0)) if kind == "hold" else float(rng.uniform(0.1, 0.3))
    ramp = np.clip((t - t0) / 0.02, 0, 1) * np.clip((t0 + hold - t) / 0.02, 0, 1)
    f = ramp
    return f, f"{hold:.2g}s"


def _peak(run: Run, r: mw.Renderer, force: np.ndarray) -> float:
    """Peak |x| of the linear model (no quantizer, no friction) for this force."""
    lin = mw.Device(run.dev.m, run.dev.b, 0.0, run.dev.delta)
    res = mw.simulate(lin, run.controller(r), run.env, samples=force.size, excitation=force,
                      quantize=False, F_act_max=1e9, **run.sim_kw(r))
    if res.diverged_at is not None:
        return math.inf
    return float(np.max(np.abs(res.x)))


V_LIMIT = 1.5           # [m/s] fastest legitimate motion, below the daemon's v_max = 2 m/s


def motion(run: Run, r: mw.Renderer, force: np.ndarray) -> tuple[float, float]:
    """Peak |x| [m] and peak |v| [m/s] of the full hybrid model (quantizer,
    friction, F_max) for this force."""
    res = mw.simulate(run.dev, run.controller(r), run.env, samples=force.size, excitation=force, **run.sim_kw(r))
    if res.diverged_at is not None:
        return math.inf, math.inf
    return float(np.max(np.abs(res.x))), float(np.max(np.abs(res.v)))


def size(run: Run, pilot: mw.Renderer, shape: np.ndarray, A: float, lim: float) -> Optional[float]:
    """The amplitude [N] near A whose stable pilot run moves at least 10
    encoder counts, at most lim [m] and at most V_LIMIT; None if none is
    found in 12 steps."""
    for _ in range(12):
        x, v = motion(run, pilot, A * shape)
        over = max(x / lim, v / V_LIMIT)
        if over > 1.0:
            A *= 0.8 / over if math.isfinite(over) else 0.3
        elif x < 10 * run.dev.delta:
            A *= 2.0
        else:
            return A
    return None


def confirm(run: Run, r: Optional[mw.Renderer] = None, sigma: Optional[float] = None) -> str:
    """The label of the linear hybrid loop from a long simulation after a
    velocity kick: 'unstable' if the velocity envelope of the last fifth is
    10x the first fifth's (or the run diverges), 'stable' if below 0.5x."""
    r = run.renderer if r is None else r
    s = run.sigma if sigma is None else sigma
    dur = min(max(4.0, 4.0 / max(abs(s), 1e-3)), 200.0)
    lin = mw.Device(run.dev.m, run.dev.b, 0.0, run.dev.delta)
    ctl = mw.Controller(T=T, filter=run.filt, delay=0, M=r.M if r.kind == "direct" else 0.0, F_max=1e9)
    res = mw.simulate(lin, ctl, run.env, duration=dur, quantize=False, v0=1e-3, F_act_max=1e9,
                      x_max=1e6, v_max=1e6, **run.sim_kw(r))
    if res.diverged_at is not None:
        return "unstable"
    v = np.abs(res.v)
    k = v.size // 5
    a, b = v[:k].max(), v[-k:].max()
    if b > 10 * a:
        return "unstable"
    if b < 0.5 * a:
        return "stable"
    return "undecided"


def generate(n_stable: int = 70, n_unstable: int = 70, seed: int = 18, workspace: float = 0.10,
             duration: float = 4.0, max_tries: int = 4000) -> tuple[list[Run], dict[str, int]]:
    """Draws runs until n_stable and n_unstable are labelled; returns them and
    the counts left out ('band': within 2 % of a bound, 'slow': unstable but
    sigma < SIGMA_MIN, 'size': no excitation fits the workspace,
    'unmeasurable': unstable, but the hybrid run (quantizer, friction,
    saturation) never departs from its stable twin by MEASURABLE counts,
    'bounded': it does, but never by GROWN counts within the run: friction
    and the quantizer hold it in a limit cycle of a few counts;
    'held_at_F_max' and 'friction_holds': the hybrid plant brings it to rest,
    settles())."""
    rng = np.random.default_rng(seed)
    runs: list[Run] = []
    out = {"band": 0, "slow": 0, "size": 0, "unmeasurable": 0, "bounded": 0, "held_at_F_max": 0,
           "friction_holds": 0}
    half = workspace / 2
    n = int(round(duration / T))
    # the case first: a tap on a rigid environment at M = 0 (stable by construction)
    taps = 0
    tries = 0
    while (sum(r.label == "stable" for r in runs) < n_stable or
           sum(r.label == "unstable" for r in runs) < n_unstable) and tries < max_tries:
        tries += 1
        want = "stable" if sum(r.label == "stable" for r in runs) < n_stable and (
            rng.random() < 0.5 or sum(r.label == "unstable" for r in runs) >= n_unstable) else "unstable"
        dname = str(rng.choice(DEVICES, p=[0.5, 0.25, 0.25]))
        d = mw.device(dname)
        dev = mw.Device(d.m, d.b, float(rng.uniform(0.0, 0.5)), d.delta)
        env_name = str(rng.choice(ENVS))
        exc = str(rng.choice(EXCITATIONS))
        if taps < 4:
            r0, vary, env_name, exc = mw.Renderer.direct(M=0.0), "M", "rigid", "impulse"
        else:
            r0, vary = _renderer(rng, dev)
        run = Run(len(runs), dname, dev, env_name, r0, vary, _filter(rng),
                  float(rng.choice([10.0, 1000.0])), exc, duration)
        try:
            rg = stable_range(run, r0)
        except mw.MwError:
            continue
        if not rg.given_ok:
            continue
        scale = _scale(vary, dev)
        p0 = r0.value(_vary_code(r0, vary))
        if taps < 4:
            p = 0.0
            want = "stable"
        elif want == "stable":
            lo = rg.min if math.isfinite(rg.min) else p0 - 3 * scale
            hi = rg.max if math.isfinite(rg.max) else p0 + 3 * scale
            p = float(rng.uniform(lo, hi))
        else:
            sides = [b for b in (rg.min, rg.max) if math.isfinite(b)]
            if not sides:
                continue
            b = float(rng.choice(sides))
            sgn = 1.0 if b == rg.max else -1.0
            u = float(np.exp(rng.uniform(np.log(0.03), np.log(1.0))))
            p = b + sgn * u * max(abs(b), scale)
        try:
            r = _with(r0, vary, p)
            rg_p = stable_range(run, r) if want == "stable" else rg
        except (mw.MwError, ValueError):
            continue
        near = min((abs(p - b) / max(abs(b), scale) for b in (rg.min, rg.max) if math.isfinite(b)),
                   default=math.inf)
        if near <= BAND:
            out["band"] += 1
            continue
        try:
            rad = radius(run, r)
        except mw.MwError:
            continue
        label = "stable" if (rg.min < p < rg.max) else "unstable"
        if (rad < 1.0) != (label == "stable"):
            raise AssertionError(f"the bounds and the radius disagree on {run.describe()} p={p}")
        run.renderer, run.label, run.sigma = r, label, math.log(rad) / T
        run.bound = min((b for b in (rg.min, rg.max) if math.isfinite(b)), key=lambda b: abs(p - b))
        if label == "unstable" and run.sigma < SIGMA_MIN:
            out["slow"] += 1
            continue
        if label == "unstable":
            sgn = 1.0 if run.bound == rg.max else -1.0
            run.twin = _with(r0, vary, run.bound - sgn * BAND * max(abs(run.bound), scale))
        del rg_p
        # excitation, sized by the stable configuration's linear pilot
        t0 = float(rng.uniform(0.2, 0.5))
        shape, note = _excitation(rng, exc, dev, n, t0)
        pilot = run.renderer if label == "stable" else run.twin
        pk = _peak(run, pilot, shape)
        if not math.isfinite(pk) or pk <= 0:
            out["size"] += 1
            continue
        lim = (float(rng.uniform(0.2, 0.9)) if label == "stable" else float(rng.uniform(0.05, 0.5))) * half
        A = lim / pk
        if taps < 4:
            A = float(rng.uniform(0.5, 2.0))           # a person's tap: 0.5-2 N for 5-30 ms
            taps += 1
        elif exc == "push":
            A = 1.2 * run.F_max if run.F_max <= 10 else A
        A = size(run, pilot, shape, A, lim)
        if A is None:
            out["size"] += 1
            continue
        run.force = A * shape
        run.note = f"{note} A={A:.3g}N"
        if label == "unstable":
            o = outcome(run)
            w = round(WINDOW_S / T)
            if o.t_m is not None and o.end == o.res.t.size and o.end > 2 * w and \
                    float(np.max(o.d[o.end - w:o.end])) > 2.0 * float(np.max(o.d[:o.end - w])):
                # still growing at its end (the growth took off late, after a
                # bounded drift from its twin): the requirement's window cannot
                # be judged on it, so the run goes on, unforced, for 2 windows
                run.force = np.concatenate([run.force, np.zeros(2 * w)])
                o = outcome(run)
            if o.t_m is None:
                out["unmeasurable"] += 1    # the hybrid run never leaves its twin by MEASURABLE counts
                continue
            if float(np.max(o.d[:o.end])) < GROWN * run.dev.delta:
                out["bounded"] += 1         # friction and the quantizer hold it in a small limit cycle
                continue
            why = settles(run, o)
            if why is not None:
                out[why] += 1               # the replay's own plant brings it to rest
                continue
        run.index = len(runs)
        runs.append(run)
    return runs, out


def settles(run: Run, o: "Outcome") -> Optional[str]:
    """Whether the full hybrid plant (the replay's: quantizer, friction,
    F_max) brings an unstable run to rest: the run's force, then a quiet tail
    as long as confirm()'s run; at rest = no velocity over the last fifth.
    'held_at_F_max' if the force is then clipped one way; 'friction_holds'
    if it never moved faster than V_LIMIT (a motion a person makes); else None (it grew,
    or it ran faster than a person moves before it stopped: that is a fault
    however it ends)."""
    dur = min(max(4.0, 4.0 / max(abs(run.sigma), 1e-3)), 200.0)
    n = run.force.size + int(round(dur / T))
    f = np.zeros(n)
    f[:run.force.size] = run.force
    res = mw.simulate(run.dev, run.controller(), run.env, samples=n, excitation=f, **run.sim_kw())
    if res.diverged_at is not None:
        return None
    k = n // 5
    if float(np.max(np.abs(res.v[-k:]))) > 0.0:
        return None
    F = -np.asarray(res.F_a[-k:])
    if np.all(np.asarray(res.saturated[-k:])) and (np.all(F > 0) or np.all(F < 0)):
        return "held_at_F_max"
    if float(np.max(np.abs(res.v))) <= V_LIMIT:
        return "friction_holds"
    return None


WINDOW_S = 0.5           # [s] an unstable run must be caught within this after its growth is measurable
MEASURABLE = 3           # [counts] the growth is measurable once the run leaves its twin by this much
GROWN = 20               # [counts] an unstable hybrid run that never leaves its twin by this much stays bounded
V_MAX = 2.0              # [m/s] the daemon's default safety.v_max: its EJUMP


@dataclass
class Outcome:
    """A run through the full hybrid model (quantizer, friction, F_max), cut
    at the daemon's velocity limit (EJUMP: an encoder step above v_max T) or
    the simulator's bound; for an unstable run also its twin and
    d(t) = |x(t) - x_twin(t)|, and t_m, the first sample with d >= MEASURABLE
    counts (None if never)."""
    res: Any
    end: int                     # samples a detector may see: up to EJUMP / divergence
    ejump: Optional[int]
    d: Optional[np.ndarray] = None
    t_m: Optional[int] = None
    twin: Any = None             # the twin's hybrid run


def outcome(run: Run) -> Outcome:
    res = mw.simulate(run.dev, run.controller(), run.env, samples=run.force.size, excitation=run.force,
                      **run.sim_kw())
    counts = np.floor(res.xq / run.dev.delta + 0.5)
    jump = math.floor(V_MAX * T / run.dev.delta * (1.0 + 1e-12))
    steps = np.nonzero(np.abs(np.diff(counts)) > jump)[0]
    ejump = int(steps[0]) + 1 if steps.size else None
    end = res.t.size if res.diverged_at is None else res.diverged_at
    if ejump is not None:
        end = min(end, ejump)
    o = Outcome(res, end, ejump)
    if run.twin is not None:
        tw = mw.simulate(run.dev, run.controller(run.twin), run.env, samples=run.force.size,
                         excitation=run.force, **run.sim_kw(run.twin))
        n = min(res.x.size, tw.x.size)
        o.twin = tw
        o.d = np.abs(res.x[:n] - tw.x[:n])
        hit = np.nonzero(o.d[:end] >= MEASURABLE * run.dev.delta)[0]
        o.t_m = int(hit[0]) if hit.size else None
    return o


#: the previous daemon defaults of the windowed monitor (osc_window_s 0.5 s,
#: osc_growth 2, saturation_fraction 0.2, osc_floor_m 1 mm, osc_envelope_max_m
#: 5 mm, each window against the one before, growth needing reversals)
OLD_DAEMON = {"window_s": 0.5, "growth": 2.0, "sat_fraction": 0.2, "env_floor": 1e-3, "env_max": 5e-3}


def old_detector(run: Run, o: Outcome) -> Optional[int]:
    """The sample at which the previous daemon monitor (mw_monitor, OLD_DAEMON) stops the run."""
    from mwidth._ffi import ffi, lib
    cfg = ffi.new("mw_monitor_config *")
    lib.mw_monitor_config_default(cfg)
    cfg.det.window_s, cfg.det.growth, cfg.det.quantum = OLD_DAEMON["window_s"], OLD_DAEMON["growth"], run.dev.delta
    cfg.sat_fraction, cfg.env_floor, cfg.env_max = OLD_DAEMON["sat_fraction"], OLD_DAEMON["env_floor"], OLD_DAEMON["env_max"]
    cfg.ref_previous, cfg.require_reversals = 1, 1
    n = int(lib.mw_monitor_work_len(cfg, T))
    work = ffi.new("double[]", n)
    mon = ffi.new("mw_monitor *")
    assert lib.mw_monitor_init(mon, cfg, T, work, n, ffi.NULL) == 0
    sat = o.res.saturated
    for k in range(o.end):
        if lib.mw_monitor_step(mon, float(o.res.xq[k]), float(-o.res.F_a[k]), int(sat[k])) == lib.MW_RESP_UNSTABLE:
            return k
    return None


def new_detector(run: Run, o: Outcome) -> tuple[Optional[int], Optional[str]]:
    """The sample at which the daemon's detector (mwidth.monitor, the daemon's
    configuration) stops the run, and the rule."""
    from mwidth.monitor import replay, stored_energy, watch_config
    ctl = run.controller()
    cfg = watch_config(run.dev, ctl, run.renderer)
    xq = o.res.xq[:o.end]
    return replay(xq, -np.asarray(o.res.F_a[:o.end]), cfg, o.res.saturated[:o.end],
                  stored_energy(xq, ctl, run.renderer))
