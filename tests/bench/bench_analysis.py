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
   here from the same library calls). Goal: <= 2 s for the PNG."""
from __future__ import annotations

import math
import statistics
import time
from typing import Any

import numpy as np

CASE = dict(m=0.2, b=0.15, me=0.2, be=5.0, ke=500.0, T=1e-3, n=2, w0=2 * math.pi * 25.0, delay=1)


def _median_time(fn, repeat: int, inner: int = 1) -> float:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(inner):
            fn()
        ts.append((time.perf_counter() - t) / inner)
    return statistics.median(ts)


def _control_pair(m, b, me, be, ke, T, n, w0, delay) -> tuple[float, float]:
    import control as ct
    Gz = ct.c2d(ct.tf([1.0], [m + me, b + be, ke]), T, "zoh")
    z = ct.tf([1.0, 0.0], [1.0], T)
    a = math.exp(-w0 * T)
    L = Gz * (z - 1) ** 2 / (T * z) ** 2 * ((1 - a) * z / (z - a)) ** n
    for _ in range(delay):
        L = L / z
    L = ct.minreal(L, verbose=False)
    gp = min(ct.stability_margins(L, returnall=True)[0])
    gn = min(ct.stability_margins(-L, returnall=True)[0])
    return -gn, gp


def _grid_png(path: str) -> None:
    """The former design-region figure: masks on a 40 x 161 (f0, M) grid, contourf."""
    from mwidth import device, environment, environment_names, noise_free_mass, stability_bounds
    from mwidth.commands.analyze import accurate
    from mwidth.figures import pyplot
    d = device("phantom-l2")
    f0s = np.geomspace(2.0, 200.0, 40)
    envs = [environment(e) for e in environment_names()]
    stab = [(max(r.M_min for r in rs), min(r.M_max for r in rs))
            for rs in ([stability_bounds(m=d.m, b=d.b, me=e.me, be=e.be, ke=e.ke, T=1e-3, n=2, f0=float(f))
                        for e in envs] for f in f0s)]
    Ms = np.linspace(-2 * d.m, 20 * d.m, 161)
    S = np.array([(Ms > lo) & (Ms < hi) for lo, hi in stab])
    N = np.array([np.abs(Ms) <= noise_free_mass(d.c, d.delta, 1e-3, f0=float(f), n=2) for f in f0s])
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


def run() -> list[dict[str, Any]]:
    import warnings
    from mwidth.stability import stability_bounds
    warnings.simplefilter("ignore")
    ours = _median_time(lambda: stability_bounds(**CASE), repeat=7, inner=200)
    base = _median_time(lambda: _control_pair(**CASE), repeat=5, inner=3)
    r = stability_bounds(**CASE)
    lo, hi = _control_pair(**CASE)
    assert abs(r.M_max / hi - 1) < 1e-6 and abs(r.M_min / lo - 1) < 1e-6, (r, lo, hi)

    f0 = np.geomspace(1.0, 200.0, 100)
    rates = (500.0, 1000.0, 2000.0, 4000.0)

    def grid() -> None:
        for n in (1, 2, 3):
            for rate in rates:
                for f in f0:
                    stability_bounds(m=0.2, b=0.15, T=1.0 / rate, n=n, f0=float(f))

    ours_grid = _median_time(grid, repeat=3)

    def slice12() -> None:
        for n in (1, 2, 3):
            for rate in rates:
                _control_pair(m=0.2, b=0.15, me=0.0, be=0.0, ke=0.0, T=1.0 / rate, n=n,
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
        {"what": "Fig. 6 grid: 3 orders x 4 rates x 100 cut-offs (1200 boundaries)",
         "ours": ours_grid, "baseline": base_grid,
         "baseline_name": "python-control stability_margins (12-case slice x 100)",
         "unit": "s", "goal": "<= 1 s"},
        {"what": "design-region PNG of mwidth analyze (boundary curves on 240 cut-offs)",
         "ours": ours_png, "baseline": base_png,
         "baseline_name": "the former 40 x 161 mask grid with contourf",
         "unit": "s", "goal": "<= 2 s"},
    ]


if __name__ == "__main__":
    for row in run():
        print(row)
