# SPDX-License-Identifier: BSD-3-Clause
"""`mwidth design` (python/mwidth/design.py) against naively evaluating its own grid.

1. `mwidth design --device phantom-l2 --env soft,medium,rigid --M 0.2 --json`
   (3 families x 4 orders, in-process: the command's parse, search, JSON),
   against as many single stability_bounds calls, one by one from Python
   (a Controller per family, order and cut-off, one call per environment),
   as stability elements the design evaluated (its grid and its bisections,
   counted by the design itself): the single calls are timed over the
   design's grid of cut-offs and scaled to that count. Goal: <= 0.5x.
2. The same with --uncertainty 0.2, against the baseline of row 1 times the
   number of worst-case points per environment the design evaluated
   (vertices + interior samples of the box). Goal: <= 1x.
Both timed interleaved with their baseline (timing.interleaved)."""
from __future__ import annotations

import contextlib
import io
from typing import Any

import numpy as np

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

    t = interleaved({"ours": lambda: _cli([]), "base": singles}, reps=7)
    scale = nominal.evaluations["stability_elements"] / n_grid
    base = type(t["base"])(tuple(x * scale for x in t["base"].times))
    rows = [row("mwidth design, Phantom l2, 3 environments, 3 families x 4 orders, M = 0.2 kg "
                f"({nominal.evaluations['stability_elements']} stability elements)", t["ours"], base,
                "as many single stability_bounds calls one by one", "s", goal="<= 0.5x baseline",
                note=f"single calls timed on the {n_grid}-element grid, scaled x{scale:.3f}")]
    pts = robust.evaluations["worst_case_points"]["stability"] // len(envs)
    tu = interleaved({"ours": lambda: _cli(["--uncertainty", "0.2"]), "base": singles}, reps=5)
    base_u = type(tu["base"])(tuple(x * scale * pts for x in tu["base"].times))
    rows.append(row(f"mwidth design --uncertainty 0.2 (the same problem, {pts} worst-case points per "
                    f"environment, {robust.evaluations['stability_elements']} stability elements)",
                    tu["ours"], base_u, f"row above's baseline x {pts} worst-case points", "s",
                    goal="<= 1x baseline"))
    return rows
