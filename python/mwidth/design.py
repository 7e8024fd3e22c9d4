# SPDX-License-Identifier: BSD-3-Clause
"""The three-way trade-off of the paper (stability, noise, accuracy) solved:
the filter that renders a virtual mass M most accurately, robust to parameter
uncertainty (``mwidth design``).

The problem. Over the filter family (cascade, butter, bessel), its order and
its cut-off f0, maximise the **accurate band**: the highest frequency f such
that at every frequency up to f the effective mass Im Z / w of the rendered
impedance (eq. 40, continuous model, on the device alone) is within
``tolerance`` of m + M; subject to
  * M inside the stable range of every listed environment with the relative
    margin: (1 - margin) M_min < M < (1 - margin) M_max (discrete model of
    eq. 22, with the delay; the daemon's preflight gate applies the same rule);
  * |M| <= (1 - noise_margin) times the noise-free bound 2c / (delta ||D H||_1)
    (eq. 37, for the filter; noise_margin defaults to margin, so that an error
    in the identified friction meets the same 10 % as one in the stable range);
  * for M < 0 and ``passive_below`` given: the rendered mass passive (eq. 11,
    b > M R(w)) at every frequency below passive_below Hz.
With ``uncertainty`` u every device and environment parameter ranges over
[(1 - u) p, (1 + u) p] (m, b, c of the device; me, be, ke of each environment;
delta is exact): the stability constraint holds at the worst case over the
box's vertices plus a sampled interior (32 vertices + ``samples`` points per
environment), the band is the worst case over the (m, b) vertices plus
``samples`` interior points, and eq. 37 and eq. 11 are linear in c and b, so
their worst case is the box's lower end, exactly. The worst point is reported.

The search, per family and order, over f0 in [f0_lo, 0.45/T], f0_lo by
default 0.5 Hz, raised to the law's lowest cut-off 1.01e-4/(2 pi T) and lowered
to 0.45/T / 100 where T asks for it (T = 1e-6 s: 16.1 Hz; T = 1 s: 4.5 mHz):
  * the noise constraint: the f0 where |M| meets eq. 37, by a safeguarded
    secant in log f0 to 1e-5 relative (eq. 37 falls as f0 rises: ||D H||_1
    grows with the cut-off);
  * stability: one threaded C grid call (mw_stability_bounds_grid, the array
    form of stability_bounds, with the filter kind) per family over orders x
    worst-case points x a log grid of ``points`` cut-offs (crossings method);
    each change of feasibility between two grid cut-offs below the noise edge
    is then bisected with the gate's method (crossings confirmed by poles),
    vectorised: 8 cut-offs per round, one grid call per round, to 1e-4
    relative in f0;
  * passivity (when asked): eq. 11 on 400 frequencies per decade from
    0.01 Hz to passive_below, its worst frequency refined on 64 more, at the
    stable, noise-free grid cut-offs; each change bisected to 1e-4;
  * the band (on 40 frequencies per decade from 0.01 Hz to 1/(2T), the first
    violation refined on 64 frequencies: 1e-3 relative) at 6 feasible grid
    cut-offs per order and at every edge; an interior best refined by golden
    section between its sampled neighbours. Every reported design is then
    checked with the gate's method.
Resolution: the grid step is (0.45/T / f0_lo)^(1/(points-1)) in f0 (2.7 %
for the default 256 points at T = 1 ms); the answer sits on a bisected edge or
a golden-section maximum, so halving the step moves it by well under 1 %
(``convergence``: measured in tests/test_design.py).

When nothing is feasible the Design says so (feasible False) with the
nearest feasible M (the largest |M| of the sign asked that any evaluated
design allows) and the constraint that blocks M there.
SI units: kg, N*s/m, N/m, s, Hz.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Optional, Sequence

import numpy as np

from ._ffi import ffi, lib
from .controller import Controller, c_structs
from .errors import check, new_param_error
from .filter import Filter
from .norm import noise_free_mass
from .passivity import passivity_rhs
from .presets import Device, Environment, environment, environment_names
from .stability import _bounds_grid, model_code

FAMILIES = ("cascade", "butter", "bessel")
_KIND = {"cascade": int(lib.MW_FILTER_CASCADE), "butter": int(lib.MW_FILTER_BUTTER),
         "bessel": int(lib.MW_FILTER_BESSEL)}
_SECTIONS = 8            # cut-offs per vectorised bisection round
_REL_TOL = 1e-4          # bisection tolerance of the stable edges, relative in f0
_NOISE_TOL = 1e-5        # and of the noise edge
_BAND_PER_DECADE = 40    # effective-mass frequencies per decade
_BAND_F_LO = 0.01        # Hz, the lowest frequency the band is checked from
_F0_HI = 0.45            # times 1/T: the highest cut-off searched
_BAND_REFINE = 64        # frequencies of the one refinement of the band's edge
_BAND_SAMPLES = 6        # feasible grid cut-offs per order where the band is sampled (and every edge)
CONSTRAINTS = ("stability", "noise", "passivity")
_CONTINUOUS = model_code("continuous")   # eq. 40's model, as `mwidth accuracy`


@dataclass(frozen=True)
class Candidate:
    """One evaluated design: filter, accurate band [Hz] (worst case), the
    allowed M range [kg] (stable for every environment and worst-case point,
    margin applied), the noise-free bound [kg] (eq. 37, worst c), the passive
    |M| limit [kg] (eq. 11 below passive_below; inf when not asked), the
    relative slack of each constraint (limit / |M| - 1; >= 0 feasible) and the
    active one (the smallest slack)."""
    filter: Filter
    band_hz: float
    M_allowed: tuple[float, float]
    noise_free_M: float
    passive_M: float
    slack: dict[str, float]
    feasible: bool

    @property
    def active_constraint(self) -> str:
        return min(self.slack, key=lambda k: self.slack[k])

    def as_dict(self) -> dict[str, Any]:
        return {"filter": self.filter.as_dict(), "band_hz": self.band_hz,
                "M_allowed": list(self.M_allowed), "noise_free_M": self.noise_free_M,
                "passive_M": self.passive_M, "active_constraint": self.active_constraint,
                "slack": dict(self.slack), "feasible": self.feasible}


@dataclass(frozen=True)
class Design:
    """The answer of `design`: the best filter, the Pareto set and what the search did.

    Parameters
    ----------
    device : Device
        The robot designed for.
    envs : tuple of Environment
        The environments.
    M : float
        The virtual mass [kg].
    T : float
        Sample period [s].
    delay : int
        The loop delay [samples].
    margin : float
        The relative stability margin.
    tolerance : float
        The relative effective-mass tolerance of the band.
    uncertainty : float
        The relative parameter uncertainty u.
    passive_below : float or None
        The passivity frequency [Hz] (M < 0), or None.
    feasible : bool
        Whether any design meets every constraint.
    best : Candidate or None
        The widest-band feasible design, None when nothing is feasible.
    pareto : tuple of Candidate
        The feasible candidates no other beats in band, noise margin and
        stability margin together, by band.
    per_filter : tuple of tuple
        (family, order, the best candidate of each, feasible or None).
    nearest_M : float or None
        When infeasible: the nearest feasible M [kg].
    blocking_constraint : str or None
        When infeasible: the constraint that blocks M there.
    worst_point : dict
        The parameters where each constraint of `best` is tightest.
    resolution : dict
        The search's grid and tolerances.
    evaluations : dict
        The search's counts of evaluations.
    candidates : tuple of Candidate, default ()
        Every evaluated design.
    env_names : tuple of str or None, default ()
        The environments' preset names (None for a custom one).
    noise_margin : float, default 0.0
        The relative margin of the noise-free bound.

    Examples
    --------
    >>> d = mwidth.design(mwidth.device("phantom-l2"), [mwidth.environment("soft")], 0.05,
    ...                   families=("cascade",), orders=(2,), points=16)
    >>> d.feasible, d.best.filter.kind, round(d.best.band_hz, 1)
    (True, 'cascade', 8.9)
    """
    device: Device
    envs: tuple[Environment, ...]
    M: float
    T: float
    delay: int
    margin: float
    tolerance: float
    uncertainty: float
    passive_below: Optional[float]
    feasible: bool
    best: Optional[Candidate]
    pareto: tuple[Candidate, ...]
    per_filter: tuple[tuple[str, int, Optional[Candidate]], ...]
    nearest_M: Optional[float]
    blocking_constraint: Optional[str]
    worst_point: dict[str, Any]
    resolution: dict[str, Any]
    evaluations: dict[str, Any]
    candidates: tuple[Candidate, ...] = field(default=(), repr=False)
    env_names: tuple[Optional[str], ...] = field(default=())
    noise_margin: float = 0.0

    @property
    def controller(self) -> Controller:
        """The Controller of the best design at M.

        Returns
        -------
        Controller
            T, the best filter, the delay and M.

        Raises
        ------
        ValueError
            No design is feasible.

        Examples
        --------
        >>> d = mwidth.design(mwidth.device("phantom-l2"), [mwidth.environment("soft")], 0.05,
        ...                   families=("cascade",), orders=(2,), points=16)
        >>> round(d.controller.filter.f0, 2)
        31.58
        """
        if self.best is None:
            raise ValueError(f"no feasible design for M = {self.M} kg (nearest feasible M: "
                             f"{self.nearest_M} kg, blocked by {self.blocking_constraint})")
        return Controller(self.T, self.best.filter, self.delay, M=self.M)

    def as_dict(self) -> dict[str, Any]:
        """The JSON contract of ``mwidth design --json`` (without "schema").

        Returns
        -------
        dict
            "feasible", "M", "best", "pareto", "nearest_feasible_M",
            "blocking_constraint", "worst_point", "resolution",
            "evaluations", "problem".

        Examples
        --------
        >>> d = mwidth.design(mwidth.device("phantom-l2"), [mwidth.environment("soft")], 0.05,
        ...                   families=("cascade",), orders=(2,), points=16)
        >>> d.as_dict()["best"]["filter"]["order"]
        2
        """
        return {"feasible": self.feasible, "M": self.M,
                "best": self.best.as_dict() if self.best else None,
                "pareto": [c.as_dict() for c in self.pareto],
                "nearest_feasible_M": self.nearest_M if not self.feasible else self.M,
                "blocking_constraint": self.blocking_constraint,
                "worst_point": self.worst_point, "resolution": self.resolution,
                "evaluations": self.evaluations,
                "problem": {"T": self.T, "delay": self.delay, "margin": self.margin,
                            "noise_margin": self.noise_margin,
                            "tolerance": self.tolerance, "uncertainty": self.uncertainty,
                            "passive_below": self.passive_below,
                            "device": {k: getattr(self.device, k) for k in ("m", "b", "c", "delta")},
                            "envs": [{"me": e.me, "be": e.be, "ke": e.ke} for e in self.envs]}}

    def to_ini(self, device_name: Optional[str] = None, workspace_m: Optional[float] = None) -> str:
        """The daemon's configuration of the best design (``mwidth-rtd -c FILE``).

        [daemon] period_us, [law] the mass renderer (direct, K = B = 0) with
        M / filter / n / f0, [device] (the preset named, else custom m b c
        delta), [preflight] the environments that are presets (the gate
        knows no others), the margin and the delay.

        Parameters
        ----------
        device_name : str, optional
            The device preset to name; None: a custom device of the values.
        workspace_m : float, optional
            The workspace half-width [m], > 0 (the daemon needs it for a
            custom device).

        Returns
        -------
        str
            The INI text.

        Raises
        ------
        ValueError
            No design is feasible, or T is not a whole number of
            microseconds in [50, 100000] us.

        Examples
        --------
        >>> d = mwidth.design(mwidth.device("phantom-l2"), [mwidth.environment("soft")], 0.05,
        ...                   families=("cascade",), orders=(2,), points=16)
        >>> "period_us = 1000" in d.to_ini("phantom-l2").splitlines()
        True
        """
        if self.best is None:
            raise ValueError(f"no feasible design for M = {self.M} kg: nothing to configure")
        period_us = self.T * 1e6
        if abs(period_us - round(period_us)) > 1e-6 or not 50 <= round(period_us) <= 100000:
            raise ValueError(f"T must be a whole number of microseconds in [50, 100000] us for the "
                             f"daemon, got {self.T} s")
        f = self.best.filter
        names = [n for n in self.env_names if n]
        lines = ["; mwidth design: the widest accurate band for M = %r kg" % self.M,
                 "; band %.6g Hz, M allowed [%.6g, %.6g] kg, noise-free |M| <= %.6g kg, active: %s"
                 % (self.best.band_hz, *self.best.M_allowed, self.best.noise_free_M,
                    self.best.active_constraint),
                 "[daemon]", f"period_us = {int(round(period_us))}", "",
                 "[law]", "; the mass law (no wall): what the design analysed",
                 "renderer = direct", "K = 0", "B = 0", f"M = {self.M!r}", f"filter = {f.kind}",
                 f"n = {f.order}", f"f0 = {f.f0!r}", "", "[device]"]
        if device_name:
            lines.append(f"preset = {device_name}")
        else:
            d = self.device
            lines += ["preset = custom", f"m = {d.m!r}", f"b = {d.b!r}", f"c = {d.c!r}",
                      f"delta = {d.delta!r}"]
        if workspace_m is not None:
            lines.append(f"workspace_m = {float(workspace_m)!r}")
        lines += ["", "[preflight]"]
        if len(names) < len(self.envs):
            lines.append("; environments given as me:be:ke are not presets: the gate checks the others")
        if not names:
            lines.append("; (the gate needs one environment: none, the robot uncoupled)")
        lines += [f"envs = {','.join(names) if names else 'none'}", f"margin = {self.margin!r}",
                  f"delay = {self.delay}", ""]
        return "\n".join(lines)


# ---- the worst-case points ------------------------------------------------------

def _box(center: Sequence[float], u: float, samples: int, rng: np.random.Generator) -> np.ndarray:
    """Vertices of the box center * [1 - u, 1 + u] (parameters at 0 stay 0) and
    ``samples`` uniform interior points, rows of parameters; the center first."""
    c = np.asarray(center, dtype=float)
    if u == 0.0:
        return c[None, :]
    verts = np.array(list(itertools.product((1.0 - u, 1.0 + u), repeat=c.size))) * c
    inner = (1.0 + u * rng.uniform(-1.0, 1.0, size=(samples, c.size))) * c
    return np.unique(np.vstack([c[None, :], verts, inner]), axis=0)


# ---- the constraint functions ------------------------------------------------------

class _Problem:
    def __init__(self, device: Device, envs: Sequence[Environment], M: float, tolerance: float,
                 T: float, delay: int, margin: float, uncertainty: float,
                 passive_below: Optional[float], samples: int, seed: int, noise_margin: float = 0.0) -> None:
        self.device, self.envs, self.M, self.tol = device, tuple(envs), M, tolerance
        self.T, self.delay, self.margin, self.u = T, delay, margin, uncertainty
        self.noise_k = 1.0 - noise_margin      # |M| <= noise_k * eq. 37
        self.passive_below = passive_below
        rng = np.random.default_rng(seed)
        d = device
        pts, env_of = [], []
        for j, e in enumerate(self.envs):
            p = _box([d.m, d.b, e.me, e.be, e.ke], uncertainty, samples, rng)
            pts.append(p)
            env_of += [j] * len(p)
        self.stab_pts = np.vstack(pts)                 # rows m b me be ke
        self.stab_env = np.array(env_of)
        self.dev_pts = _box([d.m, d.b], uncertainty, samples, rng)   # rows m b
        self.c_worst = d.c * (1.0 - uncertainty)
        self.b_worst = d.b * (1.0 - uncertainty)
        n_dec = math.log10(0.5 / T / _BAND_F_LO)
        self.freqs = np.logspace(math.log10(_BAND_F_LO), math.log10(0.5 / T),
                                 max(2, int(math.ceil(n_dec * _BAND_PER_DECADE)) + 1))
        self._ctl: dict[tuple[str, int, float], Controller] = {}
        if passive_below is not None:      # eq. 11 on 400 frequencies per decade up to passive_below
            n_p = max(2, int(math.ceil(math.log10(passive_below / _BAND_F_LO) * 400)) + 1)
            self._w_pass = 2 * math.pi * np.geomspace(min(_BAND_F_LO, passive_below / 10), passive_below, n_p)
        # the device points as checked C structs, for the eq. 40 calls
        self._dev_c = [c_structs(Device(m, b, d.c, d.delta), Controller(T, Filter.cascade(0), delay))[:2]
                       for m, b in self.dev_pts]
        self.n_stab = 0          # stability elements evaluated
        self.n_band = 0          # effective-mass curves evaluated

    # stability: allowed range over every environment and worst-case point
    def stability(self, kind: str, orders: np.ndarray, f0: np.ndarray, method: str = "default"
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """orders, f0 of one shape S: (lo, hi, argmax-lo point, argmin-hi point) of shape S."""
        P = self.stab_pts
        sh = (len(P),) + (1,) * f0.ndim
        r = _bounds_grid(m=P[:, 0].reshape(sh), b=P[:, 1].reshape(sh), me=P[:, 2].reshape(sh),
                         be=P[:, 3].reshape(sh), ke=P[:, 4].reshape(sh), T=self.T,
                         n=orders[None], f0=f0[None], delay=self.delay, kind=_KIND[kind],
                         method=method, threads=0 if len(P) * f0.size >= 128 else 1)
        self.n_stab += int(np.size(r.M_min))
        k = 1.0 - self.margin
        lo_all, hi_all = k * np.asarray(r.M_min), k * np.asarray(r.M_max)
        return lo_all.max(axis=0), hi_all.min(axis=0), lo_all.argmax(axis=0), hi_all.argmin(axis=0)

    def stab_ok(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        return (lo < self.M) & (self.M < hi)

    def controller(self, kind: str, order: int, f0: float) -> Controller:
        """The Controller at M of this cut-off, built once (noise, band and
        passivity are evaluated at the same cut-offs)."""
        key = (kind, order, f0)
        c = self._ctl.get(key)
        if c is None:
            c = self._ctl[key] = Controller(self.T, getattr(Filter, kind)(order, f0), self.delay, M=self.M)
        return c

    def noise(self, kind: str, order: int, f0: float) -> float:
        """Eq. 37 at the worst friction c (1 - u) (the bound is linear in c)."""
        d = self.device
        return noise_free_mass(Device(d.m, d.b, self.c_worst, d.delta), self.controller(kind, order, f0))

    def passive_limit(self, kind: str, order: int, f0: float) -> float:
        """The largest |M| of the sign of M passive below passive_below (eq. 11:
        b > M R(w)) at the worst damping b (1 - u); inf when not asked."""
        if self.passive_below is None or self.M >= 0:
            return math.inf
        ctl = self.controller(kind, order, f0)
        w = self._w_pass
        R = passivity_rhs(w, ctl)
        # the worst frequency refined between its neighbours (64 frequencies)
        j = int(np.argmax(-R))
        wl, wh = w[max(j - 1, 0)], w[min(j + 1, len(w) - 1)]
        worst = max(float(np.max(-R)), float(np.max(-passivity_rhs(np.geomspace(wl, wh, 64), ctl))))
        return self.b_worst / worst if worst > 0 else math.inf

    def band(self, kind: str, order: int, f0: float) -> tuple[float, int]:
        """(worst-case accurate band [Hz], index of the device point that gives it)."""
        ctl = self.controller(kind, order, f0)
        best, arg = math.inf, 0
        for i, (m, b) in enumerate(self.dev_pts):
            bd = self._band_one(i, float(m), ctl)
            if bd < best:
                best, arg = bd, i
        return best, arg

    def _ok(self, i: int, m: float, ctl: Controller, f: np.ndarray) -> np.ndarray:
        """|EM - (m + M)| <= tol |m + M| at frequencies f [Hz], device point i:
        accuracy.closed_loop_impedance's C call (eq. 40, continuous model) on
        the structs built once."""
        self.n_band += 1
        w = np.ascontiguousarray(2 * math.pi * f)
        re, im = np.empty_like(w), np.empty_like(w)
        dev_c, env_c = self._dev_c[i]
        perr = new_param_error()
        check(lib.mw_closed_loop_impedance(dev_c, env_c, ctl._c_loop(), _CONTINUOUS, self.M,
                                           ffi.from_buffer("double[]", w),
                                           ffi.from_buffer("double[]", re, require_writable=True),
                                           ffi.from_buffer("double[]", im, require_writable=True),
                                           len(w), perr), "closed_loop_impedance", perr)
        target = m + self.M
        return np.abs(im / w - target) <= self.tol * abs(target)

    def _band_one(self, i: int, m: float, ctl: Controller) -> float:
        dev = (i, m)
        f = self.freqs
        ok = self._ok(*dev, ctl, f)
        if ok.all():
            return float(f[-1])
        i = int(np.argmin(ok))
        if i == 0:
            return 0.0
        # the first violation between two grid frequencies: one call on 64 inside
        g = np.geomspace(float(f[i - 1]), float(f[i]), _BAND_REFINE + 2)[1:-1]
        okg = self._ok(*dev, ctl, g)
        j = int(np.argmin(okg)) if not okg.all() else len(g)
        return float(g[j - 1]) if j > 0 else float(f[i - 1])


def _noise_edge(P: _Problem, kind: str, order: int, f_lo: float, f_hi: float) -> float:
    """The largest f0 in [f_lo, f_hi] with |M| <= eq. 37, to _NOISE_TOL relative;
    f_hi if it holds there, nan if not even at f_lo. Safeguarded secant on
    g = log(eq. 37 / |M|) against log f0, started from eq. 37's low-cut-off
    slope (||D H||_1 ~ w0^2: g falls by 2 per unit of log f0): a few steps
    where bisection takes 20; eq. 37 falls as f0 rises."""
    Ma = abs(P.M)
    if Ma == 0.0:
        return f_hi

    def g(x: float) -> float:       # -inf without friction (c = 0: eq. 37 is 0)
        nf = P.noise_k * P.noise(kind, order, math.exp(x))
        return math.log(nf / Ma) if nf > 0 else -math.inf

    a, b = math.log(f_lo), math.log(f_hi)
    gb = g(b)
    if gb >= 0:
        return f_hi
    tol = math.log1p(_NOISE_TOL)
    lo: Optional[float] = None          # the largest x known with g >= 0
    hi = b                              # the smallest x known with g < 0
    xp, gp = b, gb
    x = max(b + gb / 2.0, a)
    for _ in range(60):
        gx = g(x)
        if gx >= 0:
            lo = x
        else:
            hi = x
            if x <= a:
                return math.nan
        if lo is not None and hi - lo <= tol:
            break
        xn = x - gx * (x - xp) / (gx - gp) if gx != gp else math.nan
        xp, gp = x, gx
        left = lo if lo is not None else a
        if not math.isfinite(xn):
            xn = 0.5 * (left + hi)
        if lo is not None:
            # step past the root by half the tolerance, so that the bracket closes
            xn = xn + 0.5 * tol if gx >= 0 else xn - 0.5 * tol
            xn = min(max(xn, lo + 0.25 * tol), hi - 0.25 * tol)
        else:
            xn = min(max(xn - 0.5 * tol, a), hi - 0.25 * tol)
        x = xn
    return math.exp(lo) if lo is not None else math.nan


def _passive_edge(P: _Problem, kind: str, order: int, f_ok: float, f_bad: float) -> float:
    """The passive end of [f_ok, f_bad] (either order) by bisection in log f0, to _REL_TOL."""
    while abs(math.log(f_bad / f_ok)) > math.log1p(_REL_TOL):
        mid = math.sqrt(f_ok * f_bad)
        if P.passive_limit(kind, order, mid) >= abs(P.M):
            f_ok = mid
        else:
            f_bad = mid
    return f_ok


def _stab_edges(P: _Problem, kind: str, brackets: list[tuple[int, float, float]]) -> list[float]:
    """Each (order, f_ok, f_bad) bisected, vectorised: the feasible end to _REL_TOL."""
    if not brackets:
        return []
    o = np.array([b[0] for b in brackets])
    ok = np.array([b[1] for b in brackets])
    bad = np.array([b[2] for b in brackets])
    while np.max(np.abs(np.log(bad / ok))) > math.log1p(_REL_TOL):
        t = np.arange(1, _SECTIONS + 1) / (_SECTIONS + 1)
        g = ok[:, None] * (bad / ok)[:, None] ** t[None, :]        # from the ok end to the bad
        lo, hi, _, _ = P.stability(kind, np.broadcast_to(o[:, None], g.shape), g)
        good = P.stab_ok(lo, hi)
        # the last good section before the first bad one
        first_bad = np.where(good.all(axis=1), _SECTIONS, np.argmin(good, axis=1))
        idx = np.arange(len(o))
        new_ok = np.where(first_bad > 0, g[idx, np.maximum(first_bad - 1, 0)], ok)
        new_bad = np.where(first_bad < _SECTIONS, g[idx, np.minimum(first_bad, _SECTIONS - 1)], bad)
        ok, bad = new_ok, new_bad
    return [float(x) for x in ok]


def _candidates(P: _Problem, kind: str, items: list[tuple[int, float, float]]
                ) -> list[tuple[Candidate, dict[str, Any]]]:
    """Candidates (with the worst point of each constraint) of (order, f0, band)
    triples of one family: their stability in one call (the gate's method)."""
    if not items:
        return []
    o = np.array([it[0] for it in items])
    f = np.array([it[1] for it in items])
    LO, HI, ILO, IHI = P.stability(kind, o, f)
    out = []
    Ma = abs(P.M)
    for (order, f0, bd), lo, hi, ilo, ihi in zip(items, LO, HI, ILO, IHI):
        lo, hi = float(lo), float(hi)
        nf = P.noise(kind, order, f0)
        pl = P.passive_limit(kind, order, f0)
        if P.M > 0:
            s_stab = hi / P.M - 1.0
        elif P.M < 0:
            s_stab = lo / P.M - 1.0
        else:
            s_stab = math.inf if lo < 0 < hi else -1.0
        slack = {"stability": s_stab, "noise": P.noise_k * nf / Ma - 1.0 if Ma else math.inf}
        if P.passive_below is not None and P.M < 0:
            slack["passivity"] = pl / Ma - 1.0
        feas = all(v >= 0 for v in slack.values()) and lo < P.M < hi
        ipt = int(ihi if P.M >= 0 else ilo)
        p = P.stab_pts[ipt]
        worst = {"stability": {"env": int(P.stab_env[ipt]), **{k: float(v) for k, v in
                                                                zip(("m", "b", "me", "be", "ke"), p)}},
                 "noise": {"c": P.c_worst}}
        if "passivity" in slack:
            worst["passivity"] = {"b": P.b_worst}
        out.append((Candidate(getattr(Filter, kind)(order, f0), bd, (lo, hi), nf, pl, slack, feas), worst))
    return out


def _golden(fn, a: float, b: float, tol: float = 1e-4, fa: Any = None) -> tuple[float, float]:
    """Maximum of fn on [a, b] (log scale) by golden section: (x, fn(x))."""
    g = (math.sqrt(5) - 1) / 2
    la, lb = math.log(a), math.log(b)
    x1, x2 = lb - g * (lb - la), la + g * (lb - la)
    f1, f2 = fn(math.exp(x1)), fn(math.exp(x2))
    while lb - la > tol:
        if f1 >= f2:
            lb, x2, f2 = x2, x1, f1
            x1 = lb - g * (lb - la)
            f1 = fn(math.exp(x1))
        else:
            la, x1, f1 = x1, x2, f2
            x2 = la + g * (lb - la)
            f2 = fn(math.exp(x2))
    return (math.exp(x1), f1) if f1 >= f2 else (math.exp(x2), f2)


def _pareto(cands: list[Candidate]) -> list[Candidate]:
    """The feasible candidates no other one beats (>=) in band, noise slack and
    stability slack together (and in one strictly), by band, widest first."""
    feas = [c for c in cands if c.feasible]
    if not feas:
        return []
    k = np.array([(c.band_hz, c.slack["noise"], c.slack["stability"]) for c in feas])
    ge = (k[:, None, :] >= k[None, :, :]).all(axis=2)
    gt = (k[:, None, :] > k[None, :, :]).any(axis=2)
    dominated = (ge & gt).any(axis=0)
    return sorted((c for c, d in zip(feas, dominated) if not d), key=lambda c: -c.band_hz)


def _check(name: str, v: Any, lo: float, hi: float, lo_open: bool, hi_open: bool, unit: str = "") -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, got {type(v).__name__}") from None
    ok = math.isfinite(x) and (x > lo if lo_open else x >= lo) and (x < hi if hi_open else x <= hi)
    if not ok:
        raise ValueError(f"{name} must be in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
                         f"{' ' + unit if unit else ''}, got {v}")
    return x


def design(device: Device, envs: Sequence[Environment], M: float, *, tolerance: float = 0.1,
           families: Sequence[str] = FAMILIES, orders: Sequence[int] = (1, 2, 3, 4),
           T: float = 1e-3, delay: int = 1, margin: float = 0.1, uncertainty: float = 0.0,
           passive_below: Optional[float] = None, points: int = 256, f0_lo: Optional[float] = None,
           samples: int = 16, seed: int = 14, env_names: Sequence[Optional[str]] = (),
           noise_margin: Optional[float] = None) -> Design:
    """The filter with the widest accurate band for virtual mass M, robust to uncertainty.

    The filter (family, order, cut-off f0 [Hz]) for M on `device` coupled to
    each of `envs`: the problem and the search of this module's docstring.

    Parameters
    ----------
    device : Device
        The robot.
    envs : sequence of Environment
        The environments, at least one.
    M : float
        The virtual mass [kg], -1000..1000.
    tolerance : float, default 0.1
        Relative tolerance of the effective mass in the band, in (0, 1).
    families : sequence of str, default ("cascade", "butter", "bessel")
        The filter families searched.
    orders : sequence of int, default (1, 2, 3, 4)
        The orders searched, each 1..8.
    T : float, default 1e-3
        Sample period [s], 1e-6..1.
    delay : int, default 1
        Loop delay [samples], 0..16.
    margin : float, default 0.1
        Relative stability margin, 0..0.99.
    uncertainty : float, default 0.0
        Relative uncertainty u of every device and environment parameter,
        0..0.9.
    passive_below : float, optional
        For M < 0: the frequency [Hz] in (0, 1/(2 T)] below which the
        rendered mass must be passive.
    points : int, default 256
        f0 grid points per family and order over [f0_lo, 0.45/T] Hz,
        4..10000.
    f0_lo : float, optional
        Lowest cut-off [Hz] searched, from the law's lowest 1.01e-4/(2 pi T)
        up to 0.45/T; None: the module docstring's default for T.
    samples : int, default 16
        Interior points of the uncertainty box, >= 0.
    seed : int, default 14
        Seed of those points.
    env_names : sequence of str or None, default ()
        The environments' preset names, for `Design.to_ini`.
    noise_margin : float, optional
        Relative margin of the noise-free bound, |M| <= (1 - noise_margin)
        eq. 37, 0..0.99; default `margin`.

    Returns
    -------
    Design
        The best design, the Pareto set, and what the search did.

    Raises
    ------
    ValueError
        A parameter is out of its range (named).
    TypeError
        `device` or an environment has the wrong type.

    Examples
    --------
    >>> d = mwidth.design(mwidth.device("phantom-l2"), [mwidth.environment("soft")], 0.05,
    ...                   families=("cascade",), orders=(2,), points=16)
    >>> d.feasible, round(d.best.band_hz, 1), round(d.best.filter.f0, 1)
    (True, 8.9, 31.6)
    """
    if not isinstance(device, Device):
        raise TypeError(f"device must be an mwidth.Device, got {type(device).__name__}")
    envs = tuple(envs)
    if not envs:
        raise ValueError("envs must list at least one environment")
    for e in envs:
        if not isinstance(e, Environment):
            raise TypeError(f"envs must hold mwidth.Environment values, got {type(e).__name__}")
    M = _check("M", M, -1e3, 1e3, False, False, "kg")
    tolerance = _check("tolerance", tolerance, 0.0, 1.0, True, True)
    T = _check("T", T, 1e-6, 1.0, False, False, "s")
    margin = _check("margin", margin, 0.0, 0.99, False, False)
    noise_margin = margin if noise_margin is None else _check("noise_margin", noise_margin, 0.0, 0.99, False, False)
    uncertainty = _check("uncertainty", uncertainty, 0.0, 0.9, False, False)
    if passive_below is not None:
        passive_below = _check("passive_below", passive_below, 0.0, 0.5 / T, True, False, "Hz")
    if isinstance(delay, bool) or int(delay) != delay or not 0 <= int(delay) <= 16:
        raise ValueError(f"delay must be an integer in [0, 16] samples, got {delay}")
    delay = int(delay)
    families = tuple(families)
    if not families or any(f not in FAMILIES for f in families):
        raise ValueError(f"families must be a non-empty list out of {', '.join(FAMILIES)}, got {families}")
    orders = tuple(orders)
    if not orders or any(isinstance(o, bool) or int(o) != o or not 1 <= int(o) <= 8 for o in orders):
        raise ValueError(f"orders must be a non-empty list of integers in [1, 8], got {orders}")
    orders = tuple(sorted(set(int(o) for o in orders)))
    points = int(_check("points", points, 4, 10000, False, False))
    f_hi = _F0_HI / T
    f_min = 1.01e-4 / (2 * math.pi * T)     # the law's lowest cut-off, with 1 % to spare
    if f0_lo is None:                       # a default T can always meet: the user gave no f0_lo
        f0_lo = max(f_min, min(0.5, f_hi / 100.0))
    else:
        f0_lo = _check("f0_lo", f0_lo, f_min, f_hi, False, True, f"Hz at T = {T:g} s")
    if samples < 0:
        raise ValueError(f"samples must be >= 0, got {samples}")
    P = _Problem(device, envs, M, tolerance, T, delay, margin, uncertainty, passive_below, samples, seed,
                 noise_margin)

    grid = np.geomspace(f0_lo, f_hi, points)
    oa = np.array(orders)
    cands: list[Candidate] = []
    per_filter: list[tuple[str, int, Optional[Candidate]]] = []
    for kind in families:
        # stability over the whole grid, one threaded call (way b, the crossings)
        lo, hi, _, _ = P.stability(kind, np.broadcast_to(oa[:, None], (len(oa), points)),
                                   np.broadcast_to(grid[None, :], (len(oa), points)), method="crossings")
        sok = P.stab_ok(lo, hi)
        f_noise = [_noise_edge(P, kind, o, f0_lo, f_hi) for o in orders]
        brackets, owner = [], []
        for i, o in enumerate(orders):
            if math.isnan(f_noise[i]):
                continue
            for k in range(points - 1):
                if sok[i, k] != sok[i, k + 1]:
                    a, b = (grid[k], grid[k + 1]) if sok[i, k] else (grid[k + 1], grid[k])
                    if a <= f_noise[i]:          # an edge the noise bound does not cut off
                        brackets.append((o, a, b))
                        owner.append(i)
        edges = _stab_edges(P, kind, brackets)
        # the noise edges that are stable (the gate's method), one call
        fn_ok = [i for i in range(len(orders)) if not math.isnan(f_noise[i]) and f_noise[i] < f_hi]
        stable_noise_edge: set[int] = set()
        if fn_ok:
            l2, h2, _, _ = P.stability(kind, oa[fn_ok], np.array([f_noise[i] for i in fn_ok]))
            stable_noise_edge = {i for i, s in zip(fn_ok, P.stab_ok(l2, h2)) if s}
        items: list[tuple[int, float, float]] = []
        passive = passive_below is not None and M < 0
        for i, o in enumerate(orders):
            if math.isnan(f_noise[i]):
                continue
            inside = [k for k in range(points) if sok[i, k] and grid[k] <= f_noise[i]]
            cand_f = [e for e, w in zip(edges, owner) if w == i and e <= f_noise[i]]
            if i in stable_noise_edge:
                cand_f.append(f_noise[i])
            if passive:
                # passivity on the grid, its changes between neighbours bisected
                pok = {k: P.passive_limit(kind, o, float(grid[k])) >= abs(M) for k in inside}
                for k in inside:
                    if k + 1 in pok and pok[k] != pok[k + 1]:
                        cand_f.append(_passive_edge(P, kind, o, *((grid[k], grid[k + 1]) if pok[k]
                                                                  else (grid[k + 1], grid[k]))))
                inside = [k for k in inside if pok[k]]
            # the band is smooth in f0: sampled at _BAND_SAMPLES feasible grid
            # cut-offs and every edge; the best refined between its sampled neighbours
            pick = np.unique(np.linspace(0, len(inside) - 1, min(_BAND_SAMPLES, len(inside))).round()
                             .astype(int)) if inside else []
            cand_f += [float(grid[inside[q]]) for q in pick]
            evaluated: dict[float, float] = {}
            for f in sorted(set(cand_f)):
                if P.passive_limit(kind, o, f) < abs(M):
                    continue
                evaluated[f] = P.band(kind, o, f)[0]
            if evaluated:
                fs = sorted(evaluated)
                j = max(range(len(fs)), key=lambda q: evaluated[fs[q]])
                if 0 < j < len(fs) - 1:          # an interior maximum: golden section
                    def band_at(f: float) -> float:
                        lo_x, hi_x, _, _ = P.stability(kind, np.array([o]), np.array([f]))
                        if not P.stab_ok(lo_x, hi_x)[0] or f > f_noise[i] or \
                                P.passive_limit(kind, o, f) < abs(M):
                            return -1.0
                        return P.band(kind, o, f)[0]
                    fx, bx = _golden(band_at, fs[j - 1], fs[j + 1])
                    if bx > evaluated[fs[j]]:
                        evaluated[fx] = bx
                items += [(o, f, bd) for f, bd in evaluated.items()]
        fam = [c for c, _ in _candidates(P, kind, items)]
        cands += fam
        for o in orders:
            mine = [c for c in fam if c.filter.order == o and c.feasible]
            per_filter.append((kind, o, max(mine, key=lambda c: c.band_hz) if mine else None))
    feasible_c = [c for c in cands if c.feasible]
    best = max(feasible_c, key=lambda c: c.band_hz) if feasible_c else None
    worst: dict[str, Any] = {}
    nearest, blocking = None, None
    if best is not None:
        # the worst device point of the band, and the worst points of the constraints
        f = best.filter
        bd, ib = P.band(f.kind, f.order, float(f.f0))
        best, worst = _candidates(P, f.kind, [(f.order, float(f.f0), bd)])[0]
        worst["band"] = {"m": float(P.dev_pts[ib][0]), "b": float(P.dev_pts[ib][1])}
    if best is None:
        nearest, blocking = _nearest(P, families, orders, grid)
    res = {"f0_range_hz": [f0_lo, f_hi], "f0_points": points,
           "f0_step_ratio": (f_hi / f0_lo) ** (1.0 / (points - 1)),
           "edge_rel_tol": _REL_TOL, "band_per_decade": _BAND_PER_DECADE, "band_rel_tol": 1e-4,
           "band_from_hz": _BAND_F_LO}
    evals = {"stability_elements": P.n_stab, "effective_mass_curves": P.n_band,
             "worst_case_points": {"stability": int(len(P.stab_pts)), "band": int(len(P.dev_pts))}}
    return Design(device, envs, M, T, delay, margin, tolerance, uncertainty, passive_below,
                  best is not None, best, tuple(_pareto(cands)), tuple(per_filter),
                  nearest, blocking, worst, res, evals, tuple(cands),
                  tuple(env_names) if env_names else tuple(_preset_name(e) for e in envs), noise_margin)


def _preset_name(e: Environment) -> Optional[str]:
    """The environment preset with exactly these values (the daemon's gate names them), or None."""
    for n in environment_names():
        p = environment(n)
        if (p.me, p.be, p.ke) == (e.me, e.be, e.ke):
            return n
    return None


def _nearest(P: _Problem, families: Sequence[str], orders: Sequence[int], grid: np.ndarray
             ) -> tuple[float, str]:
    """The feasible M of the sign asked closest to M, over every family, order
    and grid cut-off (refined on a 4x finer local grid), and the constraint
    that limits it there."""
    sign = 1.0 if P.M >= 0 else -1.0
    best, limit = -math.inf, "stability"
    oa = np.array(orders)
    for kind in families:
        def limits(f: np.ndarray) -> tuple[np.ndarray, ...]:
            o2 = np.broadcast_to(oa[:, None], (len(oa), f.size))
            f2 = np.broadcast_to(f[None, :], o2.shape)
            lo, hi, _, _ = P.stability(kind, o2, f2)
            stab = np.where(lo < 0, -lo, 0.0) if sign < 0 else np.where(hi > 0, hi, 0.0)
            noise = np.array([[P.noise_k * P.noise(kind, o, float(x)) for x in f] for o in orders])
            pas = np.array([[P.passive_limit(kind, o, float(x)) for x in f] for o in orders])
            return stab, noise, pas
        s, n, p = limits(grid)
        allowed = np.minimum(np.minimum(s, n), p)
        i, k = np.unravel_index(int(np.argmax(allowed)), allowed.shape)
        a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
        fine = np.geomspace(a, b, 9)
        s2, n2, p2 = limits(fine)
        allowed2 = np.minimum(np.minimum(s2, n2), p2)
        for S, N, Pp, A in ((s, n, p, allowed), (s2, n2, p2, allowed2)):
            i, k = np.unravel_index(int(np.argmax(A)), A.shape)
            if A[i, k] > best:
                best = float(A[i, k])
                limit = ["stability", "noise", "passivity"][int(np.argmin([S[i, k], N[i, k], Pp[i, k]]))]
    # strictly inside the limit (the stable range is open)
    return sign * max(best, 0.0) * (1.0 - 1e-6), limit


def convergence(d: Design, half: Design) -> dict[str, Any]:
    """How far the answer of ``d`` moves in ``half``, the same problem solved
    with the grid step halved (points 2 N - 1: the same grid and its midpoints)."""
    if d.best is None or half.best is None:
        return {"points": half.resolution["f0_points"], "feasible_half_step": half.feasible}
    b0, b1 = d.best.band_hz, half.best.band_hz
    f0, f1 = float(d.best.filter.f0), float(half.best.filter.f0)  # type: ignore[arg-type]
    return {"points": half.resolution["f0_points"], "band_hz_half_step": b1,
            "filter_half_step": half.best.filter.as_dict(),
            "band_rel_change": abs(b1 - b0) / b0 if b0 else 0.0, "f0_rel_change": abs(f1 - f0) / f0}
