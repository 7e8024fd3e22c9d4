# SPDX-License-Identifier: BSD-3-Clause
"""Benchmark: wake-up latency of the mwidth-rtd loop (sim backend: read counts,
mw_law_step, plant advance, log record) against cyclictest (rt-tests) with the
same period (1 ms), SCHED_FIFO priority (80), mlockall and one thread, measured
in the same run, alternating in ROUNDS chunks so that both see the same
background load; the percentiles are of all rounds merged, the spread of
each is (p90 - p10) / median of the rounds' own values. Both report 1 us histogram bins; the
percentiles are computed from the bins the same way for both. Duration per
program: MWIDTH_BENCH_SECONDS (default 20 s, so the module stays under 60 s).
Also the locked memory (VmLck of /proc/PID/status, read half-way through each
run) of both programs, and the worst round's p99 ratio (the goal holds in
every round, not only for the merged histogram)."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from pathlib import Path

from timing import Stats

ROOT = Path(__file__).resolve().parents[2]
PERIOD_US = 1000
PRIORITY = 80
ROUNDS = 5                 # >= 5: the spread is over the rounds' own percentiles


def _bins(text: str) -> tuple[dict[int, int], int, int]:
    """1 us bins from '# Histogram' rows (cyclictest: 'bin count', ours the same),
    the overflow count and the max latency [us]."""
    bins: dict[int, int] = {}
    for line in text.splitlines():
        m = re.match(r"^(\d{6}) (\d+)", line)
        if m and int(m.group(2)):
            bins[int(m.group(1))] = bins.get(int(m.group(1)), 0) + int(m.group(2))
    ovf = re.search(r"# Histogram Overflows: (\d+)", text)
    mx = re.search(r"# Max Latencies: (\d+)", text)
    return bins, int(ovf.group(1)) if ovf else 0, int(mx.group(1)) if mx else -1


def _merge(parts: list[tuple[dict[int, int], int, int]]) -> tuple[dict[int, int], int, int]:
    bins: dict[int, int] = {}
    for b, _, _ in parts:
        for k, v in b.items():
            bins[k] = bins.get(k, 0) + v
    return bins, sum(p[1] for p in parts), max(p[2] for p in parts)


def _percentile(bins: dict[int, int], overflow: int, q: float) -> float:
    total = sum(bins.values()) + overflow
    need = max(1, int(q * total + 0.999999))
    acc = 0
    for b in sorted(bins):
        acc += bins[b]
        if acc >= need:
            return float(b)
    return float("inf")


LOCKED: dict[str, list[float]] = {"ours": [], "baseline": []}


def _run_sampling(name: str, argv: list[str], seconds: float, key: str) -> str:
    """Runs argv for about `seconds`, reads its VmLck [MB] half-way, returns stdout."""
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(seconds / 2)
    try:
        status = Path(f"/proc/{p.pid}/status").read_text()
        m = re.search(r"^VmLck:\s+(\d+) kB", status, re.M)
        if m:
            LOCKED[key].append(int(m.group(1)) / 1024.0)
    except OSError:
        pass
    out, err = p.communicate(timeout=seconds + 30)
    if p.returncode != 0:
        raise RuntimeError(f"{name} failed: {err.strip()}")
    return out


def _ours(seconds: float) -> str:
    subprocess.run(["make", "-s", "build/mwidth-rtd"], cwd=ROOT, check=True)
    return _run_sampling("mwidth-rtd", [str(ROOT / "build/mwidth-rtd"), "--duration", str(seconds), "--histogram",
                                        "--priority", str(PRIORITY), "--period-us", str(PERIOD_US), "-M", "0.03",
                                        "--set", "daemon.histogram_us=10000",
                                        "--set", "daemon.overrun_fault_us=10000000",
                                        "--set", "daemon.overrun_max_consecutive=1000000"], seconds, "ours")


def _cyclictest(seconds: float) -> str:
    exe = shutil.which("cyclictest")
    if exe is None:
        raise RuntimeError("cyclictest not installed (Debian package rt-tests)")
    loops = int(seconds * 1e6 / PERIOD_US)
    return _run_sampling("cyclictest", [exe, "-q", "-m", "-t1", f"-p{PRIORITY}", f"-i{PERIOD_US}", f"-l{loops}",
                                        "-h10000"], seconds, "baseline")


def run() -> list[dict]:
    seconds = float(os.environ.get("MWIDTH_BENCH_SECONDS", "20"))
    chunk = seconds / ROUNDS
    t_out, o_out = [], []
    for _ in range(ROUNDS):
        t_out.append(_bins(_cyclictest(chunk)))
        o_out.append(_bins(_ours(chunk)))
    theirs, ours = _merge(t_out), _merge(o_out)
    rows = []
    for name, q in (("p50", 0.5), ("p99", 0.99), ("p99.9", 0.999)):
        o, t = _percentile(ours[0], ours[1], q), _percentile(theirs[0], theirs[1], q)
        per_o = Stats(tuple(max(_percentile(b, ov, q), 1e-9) for b, ov, _ in o_out))
        per_t = Stats(tuple(max(_percentile(b, ov, q), 1e-9) for b, ov, _ in t_out))
        rows.append({"what": f"mwidth-rtd wake-up latency {name}, T = 1 ms, SCHED_FIFO {PRIORITY}, sim backend",
                     "ours": o, "baseline": t, "baseline_name": "cyclictest -t1 -m (same period, priority)",
                     "unit": "us", "goal": "<= 1.2x baseline" if name == "p99.9" else "",
                     "ratio": o / t if t > 0 else float("nan"), "rounds": ROUNDS,
                     "spread": {"ours": per_o.spread, "baseline": per_t.spread},
                     "samples": {"ours": list(per_o.times), "baseline": list(per_t.times)}})
    worst = max(_percentile(bo, oo, 0.99) / max(_percentile(bt, ot, 0.99), 1e-9)
                for (bo, oo, _), (bt, ot, _) in zip(o_out, t_out))
    rows.append({"what": f"mwidth-rtd wake-up latency p99, worst of {ROUNDS} rounds (ratio per round)",
                 "ours": worst, "baseline": 1.0, "baseline_name": "cyclictest's p99 in the same round",
                 "unit": "x", "goal": "<= 1.2x in every round", "ratio": worst, "rounds": ROUNDS})
    if LOCKED["ours"] and LOCKED["baseline"]:
        lo, lt = max(LOCKED["ours"]), max(LOCKED["baseline"])
        rows.append({"what": "mwidth-rtd locked memory (VmLck half-way through each run, largest)",
                     "ours": lo, "baseline": lt, "baseline_name": "cyclictest -t1 -m (same run)",
                     "unit": "MB", "goal": "<= 16 MB (absolute)", "ratio": lo / lt if lt > 0 else float("nan"),
                     "rounds": ROUNDS})
    rows.append({"what": f"mwidth-rtd wake-up latency max, T = 1 ms, SCHED_FIFO {PRIORITY}, sim backend",
                 "ours": float(ours[2]), "baseline": float(theirs[2]),
                 "baseline_name": "cyclictest -t1 -m (same period, priority)", "unit": "us", "goal": "",
                 "ratio": ours[2] / theirs[2] if theirs[2] > 0 else float("nan")})
    return rows


if __name__ == "__main__":
    for row in run():
        print(f"{row['what']}: ours {row['ours']:g} {row['unit']}, {row['baseline_name']} "
              f"{row['baseline']:g} {row['unit']}, ratio {row['ratio']:.2f} (goal {row['goal'] or 'none'})")
