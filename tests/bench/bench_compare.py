# SPDX-License-Identifier: BSD-3-Clause
"""Benchmark: `mwidth compare` for the Phantom (phantom-l2, added mass = m,
the four preset environments, both renderers with the coupling rule, eight
simulated 3 s runs), a new process each time as a user runs it, against
`mwidth analyze --no-png --json` (the design report of the same device) in
new processes, timed interleaved (tests/bench/timing.py). Goal: under 2 s."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from timing import interleaved, row

ROUNDS = 5
MW = [sys.executable, "-m", "mwidth"]
COMPARE = MW + ["compare", "--device", "phantom-l2", "--added-mass", "0.094", "--json"]
ANALYZE = MW + ["analyze", "--no-png", "--json"]


def _run(argv: list[str]) -> str:
    r = subprocess.run(argv, capture_output=True, text=True, env=os.environ | {"OPENBLAS_NUM_THREADS": "1"},
                       cwd=Path(os.environ.get("MW_ROOT", ".")))
    assert r.returncode == 0, r.stderr
    return r.stdout


def run() -> list[dict]:
    out = json.loads(_run(COMPARE))
    assert out["indirect"]["applicable"] and len(out["direct"]["simulation"]) == 4
    st = interleaved({"compare": lambda: _run(COMPARE), "analyze": lambda: _run(ANALYZE)}, reps=ROUNDS)
    return [row("mwidth compare --device phantom-l2 --added-mass 0.094 (4 envs, both renderers, 8 runs of 3 s), "
                "a new process: wall s", st["compare"], st["analyze"], "mwidth analyze --no-png --json (new process)",
                "s", goal="<= 2 s")]
