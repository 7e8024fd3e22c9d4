# SPDX-License-Identifier: BSD-3-Clause
"""Benchmark of the python-control baseline's correctness (protocol: run() ->
list of dicts): how often its stability boundaries are wrong, so that a user
reading the speed rows knows what the baseline gives.

On CASES random cases (seeded; m 0.01-5 kg, b 0.01-5 N s/m, n 0-4, f0 5-100 Hz
below 0.45/T, T 1e-4-1e-2 s, delay 0-2, half with an environment me 0.01-1 kg,
be 0.1-10 N s/m, ke 10-1000 N/m) both ours (mwidth.stability_bounds) and
python-control (baselines.control_pair) give (M_min, M_max). Each of the
2*CASES values is judged by the same direct check (baselines.check_bound):
numpy's closed-loop pole radius, from the characteristic polynomial built in
baselines.py, must be < 1 at (1 - 1e-3) B and > 1 at (1 + 1e-3) B. An
exception from python-control counts as wrong."""
from __future__ import annotations

import math
import warnings

import numpy as np

import baselines as B

CASES = 50
SEED = 12
REL = 1e-3


def cases(rng: np.random.Generator, k: int) -> list[dict]:
    out = []
    for _ in range(k):
        T = float(10 ** rng.uniform(-4, -2))
        env = bool(rng.random() < 0.5)
        out.append(dict(
            m=float(10 ** rng.uniform(-2, math.log10(5))), b=float(10 ** rng.uniform(-2, math.log10(5))),
            me=float(10 ** rng.uniform(-2, 0)) if env else 0.0, be=float(10 ** rng.uniform(-1, 1)) if env else 0.0,
            ke=float(10 ** rng.uniform(1, 3)) if env else 0.0, T=T, n=int(rng.integers(0, 5)),
            w0=2 * math.pi * min(float(rng.uniform(5, 100)), 0.45 / T), delay=int(rng.integers(0, 3))))
    return out


def run() -> list[dict]:
    from mwidth import Controller, Device, Environment, Filter, stability_bounds
    warnings.simplefilter("ignore")
    rng = np.random.default_rng(SEED)
    ours_ok = base_ok = bounds = 0
    cases_wrong = 0
    worst = 1.0
    for c in cases(rng, CASES):
        r = stability_bounds(Device(c["m"], c["b"]),
                             Controller(c["T"], Filter.cascade(c["n"], w0=c["w0"]), c["delay"]),
                             Environment(c["me"], c["be"], c["ke"]))
        N, D = B.loop_polys(**c)
        try:
            lo, hi = B.control_pair(**c)
        except Exception:          # e.g. minreal or margins failing: no answer
            lo = hi = float("nan")
        wrong_here = False
        for mine, theirs in ((r.M_min, lo), (r.M_max, hi)):
            bounds += 1
            ours_ok += B.check_bound(mine, N, D, REL)
            good = bool(np.isfinite(theirs)) and B.check_bound(float(theirs), N, D, REL)
            base_ok += good
            if not good:
                wrong_here = True
                if np.isfinite(theirs) and theirs != 0 and mine != 0 and math.isfinite(mine):
                    q = abs(float(theirs) / mine)
                    worst = max(worst, q, 1.0 / q)
        cases_wrong += wrong_here
    note = (f"python-control wrong in {cases_wrong} of {CASES} cases ({bounds - base_ok} of {bounds} bounds), "
            f"off by up to a factor {worst:.3g}; ours confirmed {ours_ok} of {bounds}")
    return [{"what": f"stability bounds confirmed by numpy closed-loop pole radius (+-{REL:g}), "
                     f"{CASES} random cases, seed {SEED}",
             "ours": 100.0 * ours_ok / bounds, "baseline": max(100.0 * base_ok / bounds, 1e-9),
             "baseline_name": "python-control c2d + minreal + stability_margins", "unit": "% right",
             "goal": ">= 1x baseline", "note": note,
             "counts": {"bounds": bounds, "ours_right": ours_ok, "baseline_right": base_ok,
                        "baseline_cases_wrong": cases_wrong, "worst_factor": worst}}]


if __name__ == "__main__":
    for row in run():
        print(row)
