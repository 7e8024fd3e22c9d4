# SPDX-License-Identifier: BSD-3-Clause
"""The daemon's instability detector (monitor.h, mw_watch_step): ns per
sample next to the force law's mw_law_step (n = 2, the daemon's default
filter) in the same rounds, on the same 2 Hz, 20 mm input
(tests/bench/watch_timing.c, built by tests/bench/bench.mk). No goal: the
row states the detector's cost per cycle beside the law's (under callgrind,
143 instructions per sample against the law's 58 at n = 2).
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

from timing import Stats, row

SAMPLES = 200_000
REPS = 21


def run() -> list[dict]:
    exe = Path(os.environ.get("MW_BUILD_DIR", "build")) / "bench" / "watch_timing"
    if not exe.exists():
        raise FileNotFoundError(f"{exe} not built: run `make bench` (tests/bench/bench.mk builds it)")
    out = subprocess.run([str(exe), str(SAMPLES), str(REPS)], check=True, capture_output=True, text=True)
    d = json.loads(out.stdout)
    return [row(f"mw_watch_step (detector), median of {d['reps']} rounds x {d['samples']:.0e} samples",
                Stats(tuple(d["watch"])), Stats(tuple(d["law"])), "mw_law_step, n = 2, same rounds",
                "ns/sample")]
