# SPDX-License-Identifier: BSD-3-Clause
"""`mwidth design` (python/mwidth/design.py) against solving its problem on its own grid.

1. `mwidth design --device phantom-l2 --env soft,medium,rigid --M 0.2 --json`
   (3 families x 4 orders, in-process: the command's parse, search, JSON),
   against the grid with the same method (baselines.design_grid): per family
   one threaded grid call of the stability bounds with method "crossings"
   over environments x orders x the design's 256 cut-offs (the call design
   makes), then eq. 37 at every stable grid point and the accurate band
   (eq. 40, the design's frequencies and refinement) at every stable,
   noise-free one; the best grid point. Both give the same filter (asserted:
   same family and order, band within 5 %). Goal: <= 0.5x.
   The same as whole processes (`python -m mwidth design ...` against a
   process running the grid), start-up and imports included: informative.
2. With --uncertainty 0.2, against the former baseline of as many single
   stability_bounds calls one by one as the design's stability elements
   (scaled from the nominal grid), times the worst-case points per
   environment. Goal: <= 1x.
All timed interleaved with their baseline (timing.interleaved).
The former baseline of row 1 (as many single stability_bounds calls one by
one as the design's stability elements) is kept as an informative row."""
from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from typing import Any

import numpy as np

import baselines
from timing import interleaved, row

ARGS = ["design", "--device", "phantom-l2", "--env", "soft,medium,rigid", "--M", "0.2", "--json"]


def _cli(extra: list[str]) -> None:
    from mwidth.cli import main
    with contextlib.redirect_stdout(io.StringIO()):
        assert main(ARGS + extra) == 0


def run() -> list[dict[str, Any]]:
    import mwidth as mw
    dev = mw.device("phantom-l2")
    envs = [mw.environment(n) for n in ("soft", "medium", "rigid")]
    nominal = mw.design(dev, envs, 0.2)
    robust = mw.design(dev, envs, 0.2, uncertainty=0.2)
    grid = np.geomspace(*nominal.resolution["f0_range_hz"], nominal.resolution["f0_points"])
    n_grid = 3 * 4 * len(grid) * len(envs)

    def singles() -> None:
        for kind in ("cascade", "butter", "bessel"):
            for o in (1, 2, 3, 4):
                for f0 in grid:
                    c = mw.Controller(1e-3, getattr(mw.Filter, kind)(o, float(f0)), 1)
                    for e in envs:
                        mw.stability_bounds(dev, c, e)

    # the grid with the same method gives the same design
    gb, gkind, gorder, gf0 = baselines.design_grid(dev, envs, 0.2, grid)
    bf = nominal.best.filter
    if (gkind, gorder) != (bf.kind, bf.order) or abs(gb / nominal.best.band_hz - 1) > 0.05:
        raise AssertionError(f"grid baseline {gkind} {gorder} {gf0:.4g} Hz band {gb:.4g} Hz vs design "
                             f"{bf.kind} {bf.order} {bf.f0:.4g} Hz band {nominal.best.band_hz:.4g} Hz")
    t = interleaved({"ours": lambda: _cli([]), "grid": lambda: baselines.design_grid(dev, envs, 0.2, grid),
                     "base": singles}, reps=7)
    scale = nominal.evaluations["stability_elements"] / n_grid
    base = type(t["base"])(tuple(x * scale for x in t["base"].times))
    what = ("mwidth design, Phantom l2, 3 environments, 3 families x 4 orders, M = 0.2 kg "
            f"({nominal.evaluations['stability_elements']} stability elements)")
    rows = [row(what, t["ours"], t["grid"],
                f"the {len(grid)}-point grid with the same method: crossings grid call, eq. 37 and the band "
                "at every feasible grid point", "s", goal="<= 0.5x baseline",
                note=f"same answer: design {bf.kind} {bf.order} at {bf.f0:.4g} Hz, band "
                     f"{nominal.best.band_hz:.4g} Hz; grid {gkind} {gorder} at {gf0:.4g} Hz, band {gb:.4g} Hz"),
            row(what + ", the former baseline", t["ours"], base,
                "as many single stability_bounds calls one by one", "s", goal="",
                note=f"informative, the weaker baseline; single calls timed on the {n_grid}-element grid, "
                     f"scaled x{scale:.3f}")]
    # whole processes: start-up, imports and the JSON included
    env = dict(os.environ)
    env["PYTHONPATH"] = os.path.dirname(os.path.abspath(__file__)) + os.pathsep + env.get("PYTHONPATH", "")
    proc_ours = [sys.executable, "-m", "mwidth"] + ARGS
    proc_grid = [sys.executable, "-c",
                 "import numpy as np, mwidth as mw, baselines\n"
                 "dev = mw.device('phantom-l2')\n"
                 "envs = [mw.environment(n) for n in ('soft', 'medium', 'rigid')]\n"
                 f"grid = np.geomspace({grid[0]!r}, {grid[-1]!r}, {len(grid)})\n"
                 "print(baselines.design_grid(dev, envs, 0.2, grid))\n"]

    def proc(cmd: list[str]):
        return lambda: subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
    tp = interleaved({"ours": proc(proc_ours), "grid": proc(proc_grid)}, reps=5)
    rows.append(row("mwidth design as above, whole processes (start-up and imports included)", tp["ours"],
                    tp["grid"], "a process running the same-method grid", "s", goal="",
                    note="informative"))
    pts = robust.evaluations["worst_case_points"]["stability"] // len(envs)
    tu = interleaved({"ours": lambda: _cli(["--uncertainty", "0.2"]), "base": singles}, reps=5)
    base_u = type(tu["base"])(tuple(x * scale * pts for x in tu["base"].times))
    rows.append(row(f"mwidth design --uncertainty 0.2 (the same problem, {pts} worst-case points per "
                    f"environment, {robust.evaluations['stability_elements']} stability elements)",
                    tu["ours"], base_u, f"the single calls of the former baseline x {pts} worst-case points", "s",
                    goal="<= 1x baseline"))
    return rows
