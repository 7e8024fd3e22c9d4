# SPDX-License-Identifier: BSD-3-Clause
"""Multi-DOF benchmark: the n-axis law (law_n.h) and the multibody simulator.

1. ns per sample of mw_law_n_step at n = m = 3 (x = J q_q, three channels,
   tau = J^T F, a new Jacobian every sample) next to three mw_law_step calls
   on the same Cartesian positions, alternating within each of 101 rounds of
   2*10^5 samples (tests/bench/law_n_timing.c, built by tests/bench/bench.mk).
   Goal: <= 2x the three 1-DOF steps (the mapping, x = J q and J^T F, is 18
   multiplies and 12 adds beside three law steps of ~10 ns each).
2. mdof_simulate of the Phantom (3 DOF, RK4, 10 substeps) under the law, in
   samples per second of simulated loop, next to the 1-DOF mw_simulate
   (exact matrix exponential, plant.h) for the same number of samples:
   informative.
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

from timing import Stats, interleaved, row

SAMPLES_C = 200_000
REPS_C = 101


def _law_n_rows() -> list[dict]:
    exe = Path(os.environ.get("MW_BUILD_DIR", "build")) / "bench" / "law_n_timing"
    if not exe.exists():
        raise FileNotFoundError(f"{exe} not built: run `make bench` (tests/bench/bench.mk builds it)")
    out = subprocess.run([str(exe), str(SAMPLES_C), str(REPS_C)], check=True, capture_output=True, text=True)
    d = json.loads(out.stdout)
    reps = f"{d['reps']} rounds x {d['samples']:.0e} samples"
    return [row(f"mw_law_n_step, n = m = 3 (J given each step), median of {reps}", Stats(tuple(d["law_n3"])),
                Stats(tuple(d["three_law"])), "3 x mw_law_step, same rounds", "ns/sample",
                goal="<= 2x baseline")]


def _sim_rows() -> list[dict]:
    import mwidth
    from mwidth.mdof_sim import mdof_simulate, sim_device
    N = 20_000
    ctrl = mwidth.Controller(T=1e-3)
    dev = sim_device("phantom-3dof")
    one = mwidth.Device(m=0.09, b=1e-3, c=0.01)

    def mdof() -> None:
        mdof_simulate(dev, ctrl, q0=(0.2, 0.3, -0.1), qd0=(0.1, 0.0, 0.0), mu=0.1, samples=N, B=1e-4,
                      c=2e-3, delta=1.4e-4)

    def single() -> None:
        mwidth.simulate(one, ctrl, samples=N, v0=0.01)

    t = interleaved({"mdof": mdof, "one": single}, reps=7)
    return [row(f"mdof_simulate, Phantom 3 DOF, RK4 x 10 substeps, {N} samples", t["mdof"], t["one"],
                "mwidth.simulate (1 DOF, exact ZOH), same samples", "ksample/s", scale=N / 1e3,
                invert=True)]


def run() -> list[dict]:
    return _law_n_rows() + _sim_rows()
