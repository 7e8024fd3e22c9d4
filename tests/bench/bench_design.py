# SPDX-License-Identifier: BSD-3-Clause
"""`mwidth design` (python/mwidth/design.py) against its grid evaluated with the same method.

1. `mwidth design --device phantom-l2 --env soft,medium,rigid --M 0.2 --json`
   (3 families x 4 orders, in-process: the command's parse, search, JSON),
   against as many stability elements as the design evaluated (its grid and
   its bisections, counted by the design itself) computed the fastest way the
   library has, with the same method: per family one threaded grid call
   (method "crossings", the call design makes for its grid) over the
   environments x 4 orders x a log grid of cut-offs sized to that count
   (baselines.stability_grid_call). The baseline does the stability part
   only; ours also does eq. 37, the band, the bisections and the JSON.
   Goal: <= 0.5x.
   Informative: the same as whole processes (`python -m mwidth design ...`
   against a process making those grid calls, start-up and imports
   included); against the design's problem solved on its own 256-point grid
   with the same methods and no search (baselines.design_grid: the same
   answer, asserted: same family and order, band within 5 %); and against
   the former baseline, as many single stability_bounds calls one by one.
2. With --uncertainty 0.2, against the same grid calls over the design's
   worst-case points (the box of design.py, same seed) sized to its count of
   stability elements. Goal: <= 1x.
All timed interleaved with their baseline (timing.interleaved)."""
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


def _sized_grid(lo: float, hi: float, elements: int, per_point: int) -> np.ndarray:
    """A log grid of cut-offs over [lo, hi] with elements / per_point points."""
    return np.geomspace(lo, hi, max(4, int(round(elements / per_point))))


def run() -> list[dict[str, Any]]:
    import mwidth as mw
    from mwidth.design import _box
    dev = mw.device("phantom-l2")
    envs = [mw.environment(n) for n in ("soft", "medium", "rigid")]
    nominal = mw.design(dev, envs, 0.2)
    robust = mw.design(dev, envs, 0.2, uncertainty=0.2)
    f_lo, f_hi = nominal.resolution["f0_range_hz"]
    grid = np.geomspace(f_lo, f_hi, nominal.resolution["f0_points"])
    n_grid = 3 * 4 * len(grid) * len(envs)
    n_stab = nominal.evaluations["stability_elements"]
    pts = np.array([[dev.m, dev.b, e.me, e.be, e.ke] for e in envs])
    g_n = _sized_grid(f_lo, f_hi, n_stab, 3 * 4 * len(pts))
    count_n = baselines.stability_grid_call(pts, g_n)

    def singles() -> None:
        for kind in ("cascade", "butter", "bessel"):
            for o in (1, 2, 3, 4):
                for f0 in grid:
                    c = mw.Controller(1e-3, getattr(mw.Filter, kind)(o, float(f0)), 1)
                    for e in envs:
                        mw.stability_bounds(dev, c, e)

    # the grid with the same methods gives the same design
    gb, gkind, gorder, gf0 = baselines.design_grid(dev, envs, 0.2, grid)
    bf = nominal.best.filter
    if (gkind, gorder) != (bf.kind, bf.order) or abs(gb / nominal.best.band_hz - 1) > 0.05:
        raise AssertionError(f"grid baseline {gkind} {gorder} {gf0:.4g} Hz band {gb:.4g} Hz vs design "
                             f"{bf.kind} {bf.order} {bf.f0:.4g} Hz band {nominal.best.band_hz:.4g} Hz")
    t = interleaved({"ours": lambda: _cli([]), "calls": lambda: baselines.stability_grid_call(pts, g_n),
                     "grid": lambda: baselines.design_grid(dev, envs, 0.2, grid), "base": singles}, reps=7)
    scale = n_stab / n_grid
    base = type(t["base"])(tuple(x * scale for x in t["base"].times))
    what = ("mwidth design, Phantom l2, 3 environments, 3 families x 4 orders, M = 0.2 kg "
            f"({n_stab} stability elements)")
    rows = [row(what, t["ours"], t["calls"],
                f"{count_n} stability elements by crossings grid calls, one per family ({len(g_n)} cut-offs), "
                "stability only", "s", goal="<= 0.5x baseline",
                note="the baseline evaluates the design's count of stability elements with the design's own "
                     "grid call and nothing else")]
    # whole processes: start-up, imports and the JSON included
    env = dict(os.environ)
    env["PYTHONPATH"] = os.path.dirname(os.path.abspath(__file__)) + os.pathsep + env.get("PYTHONPATH", "")
    proc_ours = [sys.executable, "-m", "mwidth"] + ARGS
    proc_calls = [sys.executable, "-c",
                  "import numpy as np, mwidth as mw, baselines\n"
                  f"pts = np.array({pts.tolist()!r})\n"
                  f"print(baselines.stability_grid_call(pts, np.geomspace({f_lo!r}, {f_hi!r}, {len(g_n)})))\n"]

    def proc(cmd: list[str]):
        return lambda: subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, env=env)
    tp = interleaved({"ours": proc(proc_ours), "calls": proc(proc_calls)}, reps=5)
    rows += [row("mwidth design as above, whole processes (start-up and imports included)", tp["ours"],
                 tp["calls"], "a process making the same crossings grid calls", "s", goal="",
                 note="informative"),
             row(what + ", against the same answer on a grid", t["ours"], t["grid"],
                 f"its problem on its {len(grid)}-point grid with the same methods, no search: crossings grid "
                 "call, eq. 37 and the band at every feasible grid point", "s", goal="",
                 note=f"informative; same answer: design {bf.kind} {bf.order} at {bf.f0:.4g} Hz, band "
                      f"{nominal.best.band_hz:.4g} Hz; grid {gkind} {gorder} at {gf0:.4g} Hz, band {gb:.4g} Hz"),
             row(what + ", the former baseline", t["ours"], base,
                 "as many single stability_bounds calls one by one", "s", goal="",
                 note=f"informative; single calls timed on the {n_grid}-element grid, scaled x{scale:.3f}")]
    # --uncertainty 0.2: the design's worst-case points (design.py's box, its default seed and samples)
    rng = np.random.default_rng(14)
    upts = np.vstack([_box([dev.m, dev.b, e.me, e.be, e.ke], 0.2, 16, rng) for e in envs])
    n_stab_u = robust.evaluations["stability_elements"]
    assert len(upts) == robust.evaluations["worst_case_points"]["stability"], len(upts)
    g_u = _sized_grid(f_lo, f_hi, n_stab_u, 3 * 4 * len(upts))
    count_u = baselines.stability_grid_call(upts, g_u)
    tu = interleaved({"ours": lambda: _cli(["--uncertainty", "0.2"]),
                      "calls": lambda: baselines.stability_grid_call(upts, g_u)}, reps=5)
    per_env = len(upts) // len(envs)
    rows.append(row(f"mwidth design --uncertainty 0.2 (the same problem, {per_env} worst-case points per "
                    f"environment, {n_stab_u} stability elements)", tu["ours"], tu["calls"],
                    f"{count_u} stability elements by crossings grid calls over the same worst-case points, "
                    "stability only", "s", goal="<= 1x baseline"))
    return rows
