# SPDX-License-Identifier: BSD-3-Clause
"""Benchmarks of the analysis engine (protocol: run() -> list of dicts).

1. One stability boundary pair (M_min, M_max) of the discrete loop (eq. 22,
   medium device and environment, n = 2, f0 = 25 Hz, 1 kHz, one sample delay)
   with mwidth.stability_bounds, against python-control's path for the same
   case: c2d(zoh) of G(s), product with D(z) H(z)^n z^-k, minreal, and
   stability_margins(returnall=True) of L and -L (smallest gain margin each).
2. The whole Fig. 6 grid, 3 orders x 4 sample rates x 100 cut-offs (positive
   M uncoupled boundaries), against python-control on a 12-case slice of it,
   scaled to 1200 cases.
3. The design-region PNG of `mwidth analyze` (Phantom l2, n = 2): boundary
   curves on 240 cut-offs (stability over the four preset environments,
   eq. 37, the eq. 40 accuracy edges by bisection) drawn with fill_between,
   against the former 40 x 161 (f0, M) mask grid drawn with contourf (built
   here from the same library calls). Goal: <= 2 s for the PNG.
4. One boundary pair from Python, median over 200 random cases (the
   2000-case generator of tests/stability_oracle.py: m 0.01-5 kg, b 0.01-5
   N s/m, n 0-4, f0 5-100 Hz, T 1e-4-1e-2 s, delay 0-2, preset environments),
   against one numpy.roots call on a random degree-8 polynomial, interleaved
   (7 rounds of 200 cases x 10 calls each way), median of the rounds, spread
   in the note. Goal: < 1x.
5. The tail: p99 of the per-case cost over the 2000-case set (fallbacks
   included) against its median. Goal: <= 4x.
6. A grid of 1e5 boundaries in one array call on all cores against the same
   1e5 loops solved vectorised by numpy: batched numpy.linalg.eigvals of the
   stacked companion matrices of each loop's crossing polynomial
   (baselines.crossing_polys / eig_bounds: LAPACK geev over a (B, k, k)
   stack per degree; the polynomials built before timing, not counted), both
   as the time of 1e6, interleaved in 5 rounds. Before timing, the baseline's
   bounds are compared with ours on all 1e5 elements: at least 95 % must
   agree to 1e-4 relative (the rest: ill-conditioned coefficient forms, see
   the row's note). Also ours on 1 core against that baseline (numpy's loop
   over the stack runs on one core), and ours on 1 core against all cores
   (scaling)."""
from __future__ import annotations

import math
import statistics
import time
from typing import Any

import numpy as np

from baselines import control_pair, crossing_polys, eig_bounds, group_by_degree
from timing import Stats

CASE = dict(m=0.2, b=0.15, me=0.2, be=5.0, ke=500.0, T=1e-3, n=2, w0=2 * math.pi * 25.0, delay=1)


def _values(c: dict[str, Any]) -> tuple[Any, Any, Any]:
    """(Device, Controller, Environment) of a case dict, built before any timing."""
    from mwidth import Controller, Device, Environment, Filter
    return (Device(c["m"], c["b"]),
            Controller(c["T"], Filter.cascade(c["n"], c.get("f0"), w0=c.get("w0")), c.get("delay", 0)),
            Environment(c.get("me", 0.0), c.get("be", 0.0), c.get("ke", 0.0)))


def _median_time(fn, repeat: int, inner: int = 1) -> float:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(inner):
            fn()
        ts.append((time.perf_counter() - t) / inner)
    return statistics.median(ts)


def _grid_png(path: str) -> None:
    """The former design-region figure: masks on a 40 x 161 (f0, M) grid, contourf."""
    from mwidth import (Controller, Device, Environment, Filter, device, environment, environment_names,
                        noise_free_mass, stability_bounds)
    from mwidth.commands.analyze import accurate
    from mwidth.figures import pyplot
    d = device("phantom-l2")
    f0s = np.geomspace(2.0, 200.0, 40)
    envs = [environment(e) for e in environment_names()]
    stab = [(max(r.M_min for r in rs), min(r.M_max for r in rs))
            for rs in ([stability_bounds(Device(m=d.m, b=d.b), Controller(1e-3, Filter.cascade(2, float(f))),
                                         env=Environment(me=e.me, be=e.be, ke=e.ke))
                        for e in envs] for f in f0s)]
    Ms = np.linspace(-2 * d.m, 20 * d.m, 161)
    S = np.array([(Ms > lo) & (Ms < hi) for lo, hi in stab])
    N = np.array([np.abs(Ms) <= noise_free_mass(Device(m=1.0, b=0.0, c=d.c, delta=d.delta),
                                                Controller(1e-3, Filter.cascade(2, float(f)))) for f in f0s])
    A = np.array([accurate(Ms, f=5.0, tol=0.1, m=d.m, b=d.b, T=1e-3, n=2, f0=float(f), delay=0) for f in f0s])
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 5))
    X, Y = np.meshgrid(f0s, Ms / d.m, indexing="ij")
    for mask, col in ((S, "#cde"), (S & N, "#9c9"), (S & N & A, "#3a3")):
        ax.contourf(X, Y, mask.astype(float), levels=[0.5, 1.5], colors=[col])
    ax.set_xscale("log")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _curves_png(path: str) -> None:
    from mwidth import device
    from mwidth.commands.analyze import design_region, plot_design
    d = device("phantom-l2")
    plot_design(design_region(d, T=1e-3, n=2, delay=0, f_acc=5.0, tol=0.1), path, d, 25.0, "bench")


def _spread(xs: list[float]) -> str:
    return f"median of {len(xs)} rounds, spread {min(xs):.3g}..{max(xs):.3g}"


def _random_cases(count: int, seed: int) -> list[dict[str, Any]]:
    import os
    import sys
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    from stability_oracle import random_cases
    return random_cases(count, seed)


def _boundary_rows() -> list[dict[str, Any]]:
    import os
    import warnings
    from mwidth.stability import stability_bounds
    warnings.simplefilter("ignore", DeprecationWarning)    # the keyword form of the array call
    rng = np.random.default_rng(8)
    cases = _random_cases(2000, 2000)
    values = [_values(c) for c in cases]
    sub_values = values[:200]
    polys = [rng.standard_normal(9) for _ in range(200)]
    inner = 10

    def per_call(fn, items) -> float:
        ts = []
        for it in items:
            t = time.perf_counter()
            for _ in range(inner):
                fn(it)
            ts.append((time.perf_counter() - t) / inner)
        return statistics.median(ts)

    ours_r, base_r = [], []
    for _ in range(7):                                 # interleaved rounds
        ours_r.append(per_call(lambda v: stability_bounds(*v), sub_values))
        base_r.append(per_call(np.roots, polys))
    ratio = [a / b for a, b in zip(ours_r, base_r)]
    # the tail over the 2000-case set: per case the median of 3 calls
    each = []
    for v in values:
        t3 = []
        for _ in range(3):
            t = time.perf_counter()
            stability_bounds(*v)
            t3.append(time.perf_counter() - t)
        each.append(statistics.median(t3))
    each.sort()
    med, p99 = statistics.median(each), each[int(0.99 * len(each))]
    # the grid: 1e5 boundaries, parameters broadcast over a 2000-case x 50-f0 array
    arr = {k: np.array([c[k] for c in cases])[:, None] for k in cases[0] if k != "f0"}
    f0 = np.array([c["f0"] for c in cases])[:, None] * np.linspace(0.5, 1.0, 50)[None, :]
    count = f0.size
    # the baseline: the same loops as crossing polynomials, grouped by degree (set-up, untimed)
    groups = group_by_degree(crossing_polys(cases, f0))
    ref = stability_bounds(f0=f0, threads=0, **arr)
    lo_b, hi_b = eig_bounds(groups, count)

    def _rel(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            e = np.where((a == b), 0.0, np.abs(a / b - 1.0))
        return np.nan_to_num(e, nan=np.inf)
    err = np.maximum(_rel(lo_b, np.asarray(ref.M_min, float).ravel()),
                     _rel(hi_b, np.asarray(ref.M_max, float).ravel()))
    TOL = 1e-4
    agree = float(np.mean(err <= TOL))
    slow = np.repeat([c["T"] >= 1e-3 for c in cases], f0.shape[1])       # T >= 1 ms: well conditioned
    agree_slow = float(np.mean(err[slow] <= TOL))
    if agree < 0.95 or agree_slow < 0.999:
        raise AssertionError(f"eigvals baseline agrees with stability_bounds on only {100 * agree:.1f} % "
                             f"of the {count} elements ({100 * agree_slow:.2f} % at T >= 1 ms) to "
                             f"{TOL:g} relative")

    util: list[float] = []

    def grid(threads: int) -> float:
        import resource
        r0 = resource.getrusage(resource.RUSAGE_SELF)
        t = time.perf_counter()
        stability_bounds(f0=f0, threads=threads, **arr)
        wall = time.perf_counter() - t
        r1 = resource.getrusage(resource.RUSAGE_SELF)
        if threads == 0:
            util.append((r1.ru_utime - r0.ru_utime + r1.ru_stime - r0.ru_stime) / wall)
        return wall

    def eig_batch() -> float:
        t = time.perf_counter()
        eig_bounds(groups, count)
        return time.perf_counter() - t

    g2, g1, rl = [], [], []
    for r in range(5):                                 # interleaved, the order rotating
        for j in range(3):
            k = (j + r) % 3
            if k == 0:
                g2.append(grid(0) / count * 1e6)
            elif k == 1:
                g1.append(grid(1) / count * 1e6)
            else:
                rl.append(eig_batch() / count * 1e6)
    cores = os.cpu_count() or 1
    load = os.getloadavg()[0]
    return [
        {"what": "one boundary pair from Python, median over 200 random cases (2000-case generator), "
                 "per call", "ours": statistics.median(ours_r) * 1e6,
         "baseline": statistics.median(base_r) * 1e6,
         "baseline_name": "one numpy.roots call on a degree-8 polynomial, same process, interleaved",
         "unit": "us", "goal": "< 1x baseline",
         "note": f"ratio per round {min(ratio):.2f}..{max(ratio):.2f}; {_spread([x * 1e6 for x in ours_r])} us"},
        {"what": "boundary pair tail: p99 over the 2000-case set (fallbacks included) vs its median",
         "ours": p99 * 1e6, "baseline": med * 1e6, "baseline_name": "median of the same set",
         "unit": "us", "goal": "<= 4x baseline", "note": f"max {each[-1] * 1e6:.0f} us"},
        {"what": f"1e6 boundaries as a grid, one array call on all {cores} cores "
                 f"(measured on {count:.0e}, scaled to 1e6; load {load:.1f})",
         "ours": statistics.median(g2), "baseline": statistics.median(rl),
         "baseline_name": "the same loops by batched numpy.linalg.eigvals of the stacked companion matrices "
                          "of their crossing polynomials, one stack per degree, 1 core (polynomials built "
                          "before timing, not counted)",
         "unit": "s", "goal": "<= 0.4x baseline",
         "spread": {"ours": Stats(tuple(g2)).spread, "baseline": Stats(tuple(rl)).spread},
         "note": f"{_spread(g2)} s; baseline {_spread(rl)} s; same loops, same answer: the baseline's "
                 f"bounds agree with ours to {TOL:g} relative on {100 * agree:.1f} % of the {count:.0e} "
                 f"(asserted >= 95 %) and on {100 * agree_slow:.2f} % of those at T >= 1 ms (asserted "
                 f">= 99.9 %); the others are at T < 1 ms, mostly M_min, whose crossing lies near z = 1, "
                 f"where the baseline's double-precision coefficients lose or move it"},
        {"what": "the same 1e6 boundaries, ours on 1 core (threads=1) against the same baseline",
         "ours": statistics.median(g1), "baseline": statistics.median(rl),
         "baseline_name": "batched numpy.linalg.eigvals, as above, 1 core",
         "unit": "s", "goal": "", "spread": {"ours": Stats(tuple(g1)).spread, "baseline": Stats(tuple(rl)).spread}, "note": "core for core: numpy's loop over the stack is single-threaded"},
        {"what": f"the same grid on all {cores} cores vs 1 core (scaling)",
         "ours": statistics.median(g2), "baseline": statistics.median(g1),
         "baseline_name": "1 core (threads=1)", "unit": "s per 1e6", "goal": "",
         "note": f"speed-up {statistics.median(g1) / statistics.median(g2):.2f}x, CPU time / wall time "
                 f"{statistics.median(util):.2f} on all cores (what the other processes left); "
                 f"1 core {_spread(g1)} s"},
    ]


def run() -> list[dict[str, Any]]:
    import warnings
    from mwidth.stability import stability_bounds
    warnings.simplefilter("ignore")
    case = _values(CASE)
    ours = _median_time(lambda: stability_bounds(*case), repeat=7, inner=200)
    base = _median_time(lambda: control_pair(**CASE), repeat=5, inner=3)
    r = stability_bounds(*case)
    lo, hi = control_pair(**CASE)
    assert abs(r.M_max / hi - 1) < 1e-6 and abs(r.M_min / lo - 1) < 1e-6, (r, lo, hi)

    f0 = np.geomspace(1.0, 200.0, 100)
    rates = (500.0, 1000.0, 2000.0, 4000.0)

    def grid() -> None:
        from mwidth.figures import fig06
        fig06.data(f0=f0, orders=(1, 2, 3), rates=rates)

    ours_grid = _median_time(grid, repeat=3)

    def slice12() -> None:
        for n in (1, 2, 3):
            for rate in rates:
                control_pair(m=0.2, b=0.15, me=0.0, be=0.0, ke=0.0, T=1.0 / rate, n=n,
                              w0=2 * math.pi * 25.0, delay=0)

    base_grid = _median_time(slice12, repeat=1) * 100.0
    import os
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        png = os.path.join(tmp, "d.png")
        _curves_png(png)                                   # warm-up: imports, first figure
        ours_png = _median_time(lambda: _curves_png(png), repeat=3)
        base_png = _median_time(lambda: _grid_png(png), repeat=3)
    return [
        {"what": "one stability boundary pair (M_min, M_max), discrete eq. 22, coupled, n = 2, delay 1",
         "ours": ours * 1e6, "baseline": base * 1e6, "baseline_name": "python-control c2d + minreal + stability_margins",
         "unit": "us", "goal": "<= 200 us and >= 100x faster than baseline"},
        {"what": "Fig. 6 grid: 3 orders x 4 rates x 100 cut-offs (1200 boundaries, one array call)",
         "ours": ours_grid, "baseline": base_grid,
         "baseline_name": "python-control stability_margins (12-case slice x 100)",
         "unit": "s", "goal": "<= 1 s"},
        {"what": "design-region PNG of mwidth analyze (boundary curves on 240 cut-offs)",
         "ours": ours_png, "baseline": base_png,
         "baseline_name": "the former 40 x 161 mask grid with contourf",
         "unit": "s", "goal": "<= 2 s"},
    ] + _boundary_rows()


if __name__ == "__main__":
    for row in run():
        print(row)
