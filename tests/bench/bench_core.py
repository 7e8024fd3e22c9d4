"""Core benchmark: the force law F = M H(z)^n D(z) x_q of eq. 4.

1. ns per mw_law_step for n = 0..4 (median and max over 101 repetitions of
   2*10^5 samples, the law and the baseline alternating, so that load from
   other processes falls on both alike), next to a bare hand-written recurrence of the same arithmetic
   compiled in the same build (tests/bench/law_timing.c, built by
   tests/bench/bench.mk; it checks that both give the same forces bit for bit).
   Goal: <= 2x the bare recurrence, and <= 20 ns at n = 3.
2. ForceLaw.run on 10^6 samples (one C call) next to scipy.signal.lfilter of
   the same transfer function M (1-a)^n (1 - z^-1)^2 / (T^2 (1 - a z^-1)^n),
   built here from eqs. 2-3; the outputs are compared before timing, and the
   two are timed in turns (median of 15 rounds). Goal: at least the
   throughput of lfilter.
"""
from __future__ import annotations

import json
import os
import statistics
import subprocess
import time
from pathlib import Path

import numpy as np

SAMPLES = 1_000_000     # ForceLaw.run vs lfilter
SAMPLES_C = 200_000     # per repetition of the C timing
REPS_C = 101
REPS_PY = 15


def _law_timing() -> dict:
    exe = Path(os.environ.get("MW_BUILD_DIR", "build")) / "bench" / "law_timing"
    if not exe.exists():
        raise FileNotFoundError(f"{exe} not built: run `make bench` (tests/bench/bench.mk builds it)")
    out = subprocess.run([str(exe), str(SAMPLES_C), str(REPS_C)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def _interleaved(fns: list, reps: int) -> list[float]:
    """median wall time [s] of each fn over reps rounds, the fns taking turns
    within each round (after one warm-up round), so that load from other
    processes falls on all of them alike."""
    times: list[list[float]] = [[] for _ in fns]
    for r in range(reps + 1):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn()
            if r:
                times[i].append(time.perf_counter() - t0)
    return [statistics.median(t) for t in times]


def _step_rows() -> list[dict]:
    data = _law_timing()
    rows = []
    for n in range(5):
        d = data["n"][str(n)]
        goal = "<= 2x baseline" + (" and <= 20 ns" if n == 3 else "")
        rows.append({"what": f"mw_law_step, n = {n}, median of {data['reps']} x {data['samples']:.0e} samples",
                     "ours": statistics.median(d["law"]), "baseline": statistics.median(d["bare"]),
                     "baseline_name": "bare recurrence, n fixed, state in registers", "unit": "ns/sample",
                     "goal": goal})
    for n in range(5):
        d = data["n"][str(n)]
        rows.append({"what": f"mw_law_step, n = {n}, max of {data['reps']}",
                     "ours": max(d["law"]), "baseline": max(d["bare"]),
                     "baseline_name": "bare recurrence, max", "unit": "ns/sample", "goal": ""})
    d = data["n"]["3"]
    rows.append({"what": f"mw_law_run (batch), n = 3, median of {data['reps']}",
                 "ours": statistics.median(d["run"]), "baseline": statistics.median(d["bare"]),
                 "baseline_name": "bare recurrence, same build", "unit": "ns/sample", "goal": ""})
    return rows


def _run_vs_lfilter(n: int = 3) -> dict:
    import scipy.signal
    import mwidth

    M, f0, T, delta = 0.3, 25.0, 1e-3, 52.5e-6
    t = np.arange(SAMPLES) * T
    x = delta * np.floor(0.02 * np.sin(2 * np.pi * 2.0 * t) / delta)   # x[0] = 0: both start at rest
    a = np.exp(-2 * np.pi * f0 * T)
    b_coef = M * (1 - a) ** n / T**2 * np.array([1.0, -2.0, 1.0])
    a_coef = np.poly(np.full(n, a)) if n else np.array([1.0])

    def ours() -> np.ndarray:
        return mwidth.ForceLaw(M=M, n=n, f0=f0, T=T, F_max=1e6).run(x)

    def ref() -> np.ndarray:
        return scipy.signal.lfilter(b_coef, a_coef, x)

    F, G = ours(), ref()
    scale = float(np.max(np.abs(G)))
    if not np.allclose(F, G, rtol=1e-9, atol=1e-9 * scale):
        raise AssertionError(f"ForceLaw.run and lfilter differ by {np.max(np.abs(F - G)):.3g} N")
    t_ours, t_ref = _interleaved([ours, ref], REPS_PY)
    return {"what": f"ForceLaw.run, n = {n}, 10^6 samples, median of {REPS_PY}",
            "ours": SAMPLES / t_ours / 1e6, "baseline": SAMPLES / t_ref / 1e6,
            "baseline_name": "scipy.signal.lfilter, same H", "unit": "Msample/s", "goal": ">= 1x baseline"}


def run() -> list[dict]:
    return _step_rows() + [_run_vs_lfilter()]
