# SPDX-License-Identifier: BSD-3-Clause
"""Filter benchmark: the law-style step with a Butterworth order 2 (mw_filter)
next to a bare biquad recurrence, eq. 4 with H a second-order section.

tests/bench/filter_timing.c times, alternately on the same input and compiled
with the same flags, (a) the force law's structure (a local copy of the state,
D(z), the inline mw__filter_step of lib/core/filter_step.h, times M, the law's
saturation test) and (b) the same arithmetic with coefficients and state in
local variables; it checks that both give the same forces bit for bit. The law
fixes n per case in mw_law_run; the filter's goal row does the same with (kind,
section count). Goal (issue 10): within 1.3x of the bare biquad.

The program is built here if missing or older than its sources (against
$MW_BUILD_DIR/libmwidth.a, which `make bench` builds), so this module needs no
line in bench.mk.
"""
from __future__ import annotations

import json
import os
import shlex
import statistics
import subprocess
from pathlib import Path

SAMPLES = 200_000
REPS = 101


def _root() -> Path:
    return Path(os.environ.get("MW_ROOT", Path(__file__).resolve().parents[2]))


def _binary() -> Path:
    root = _root()
    build = Path(os.environ.get("MW_BUILD_DIR", root / "build"))
    exe = build / "bench" / "filter_timing"
    lib = build / "libmwidth.a"
    srcs = [root / "tests/bench/filter_timing.c", root / "tests/bench/print_json.h", root / "lib/core/filter_step.h",
            root / "lib/include/mwidth/filter.h", lib]
    if not lib.exists():
        raise FileNotFoundError(f"{lib} not built: run `make lib` (or `make bench`)")
    if not exe.exists() or exe.stat().st_mtime < max(p.stat().st_mtime for p in srcs):
        exe.parent.mkdir(parents=True, exist_ok=True)
        cc = os.environ.get("CC", "cc")
        cflags = shlex.split(os.environ.get("CFLAGS", "-O2 -g"))
        cmd = [cc, *cflags, "-std=c99", "-pedantic", "-Wall", "-Wextra", "-Werror",
               "-D_POSIX_C_SOURCE=200809L", f"-I{root / 'lib/include'}", f"-I{root / 'lib/core'}",
               str(srcs[0]), "-o", str(exe), str(lib), "-llapacke", "-lm"]
        subprocess.run(cmd, check=True)
    return exe


def run() -> list[dict]:
    out = subprocess.run([str(_binary()), str(SAMPLES), str(REPS)], check=True, capture_output=True, text=True)
    d = json.loads(out.stdout)
    med = {k: statistics.median(v) for k, v in d.items() if isinstance(v, list)}
    n = f"median of {d['reps']} x {d['samples']:.0e} samples"
    return [
        {"what": f"law-style step, butter order 2, (kind, sections) fixed per case as mw_law_run fixes n, {n}",
         "ours": med["law_fixed"], "baseline": med["bare"],
         "baseline_name": "bare biquad recurrence, state in registers", "unit": "ns/sample",
         "goal": "<= 1.3x baseline"},
        {"what": f"law-style step, butter order 2, kind and sections read at run time, {n}",
         "ours": med["law"], "baseline": med["bare"],
         "baseline_name": "bare biquad recurrence", "unit": "ns/sample", "goal": ""},
        {"what": f"law-style step, cascade n = 2 through mw_filter, fixed per case, {n}",
         "ours": med["law_fixed_cascade"], "baseline": med["bare_cascade"],
         "baseline_name": "bare eq. 3 recurrence, n = 2", "unit": "ns/sample", "goal": "<= 1.3x baseline"},
        {"what": f"mw_filter_step called per sample (library call), butter order 2, {n}",
         "ours": med["lib_step"], "baseline": med["bare"],
         "baseline_name": "bare biquad recurrence", "unit": "ns/sample", "goal": ""},
    ]
