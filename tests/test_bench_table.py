# SPDX-License-Identifier: BSD-3-Clause
"""scripts/bench.py: reading goals, checking rows, and one table from every
bench_*.py module, including one that fails (no timing is asserted here)."""
from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
_spec = importlib.util.spec_from_file_location("bench_script", ROOT / "scripts/bench.py")
assert _spec and _spec.loader
bench = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(bench)


@pytest.mark.parametrize("goal, ours, baseline, want", [
    ("<= 2x baseline", 3.9, 2.0, True),       # ratio 1.95
    ("<= 2x baseline", 4.1, 2.0, False),      # ratio 2.05
    ("<= 2x baseline and <= 20 ns", 19.0, 10.0, True),
    ("<= 2x baseline and <= 20 ns", 21.0, 20.0, False),   # ratio fine, 21 ns > 20 ns
    (">= 1x baseline", 225.0, 259.0, False),  # slower than the baseline
    (">= 1x baseline", 259.0, 225.0, True),
    ("< 0.5x baseline", 1.0, 2.0, False),     # ratio exactly 0.5
    ("<= 200 us and >= 100x faster than baseline", 168.0, 1.864e5, True),   # 1110x faster
    (">= 100x faster than baseline", 168.0, 1.0e4, False),                  # 60x faster
    ("<= 2x slower than baseline", 1.0, 1.0, None),  # not in the grammar
    ("", 1.0, 1.0, None),                     # informative row
    ("fast enough", 1.0, 1.0, None),          # not readable: no verdict
])
def test_goal_met(goal: str, ours: float, baseline: float, want: object) -> None:
    assert bench.goal_met(goal, ours, baseline) is want


def test_check_row() -> None:
    row = {"what": "x", "ours": 2.0, "baseline": 1.0, "baseline_name": "b", "unit": "ns", "goal": ""}
    assert bench.check_row(row) == ""
    assert "lacks goal" in bench.check_row({k: v for k, v in row.items() if k != "goal"})
    assert "not a finite positive number" in bench.check_row(dict(row, ours=float("nan")))
    assert "not a finite positive number" in bench.check_row(dict(row, baseline=0.0))


def test_one_table_from_all_modules(tmp_path: Path) -> None:
    (tmp_path / "bench_a.py").write_text(
        "def run():\n    return [{'what': 'thing', 'ours': 3.0, 'baseline': 2.0, 'baseline_name': 'ref',"
        " 'unit': 'ns', 'goal': '<= 1.2x baseline'}]\n")
    (tmp_path / "bench_b.py").write_text("def run():\n    raise RuntimeError('no device')\n")
    (tmp_path / "not_a_bench.py").write_text("raise SystemExit('must not be imported')\n")
    (tmp_path / "bench_c.py").write_text(
        "from timing import Stats, row\n"
        "def run():\n    return [row('timed', Stats((1.0, 2.0, 2.0, 2.0, 3.0)), Stats((4.0,) * 5), 'four', 's',"
        " goal='<= 1x baseline')]\n")
    out = tmp_path / "RESULTS.md"
    js = tmp_path / "r.json"
    p = subprocess.run([sys.executable, str(ROOT / "scripts/bench.py"), "--dir", str(tmp_path), "--out", str(out),
                        "--json", str(js)], capture_output=True, text=True, env={k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"})
    assert p.returncode == 1                       # a failing module fails the run ...
    text = out.read_text()
    assert text == p.stdout.rstrip("\n") + "\n"    # ... after printing and writing the table
    rows = [line for line in text.splitlines() if line.startswith("| ") and "---" not in line]
    assert rows[0] == "| what | ours | baseline | ratio | spread | goal | met? |"
    assert rows[1] == "| thing | 3 ns | 2 ns (ref) | 1.50x | — | <= 1.2x baseline | **NO** |"
    assert rows[2] == "| bench_b | ERROR: RuntimeError: no device | | | | | NO |"
    # medians 2 s and 4 s; p10 = 1.4, p90 = 2.6 of (1, 2, 2, 2, 3): spread 1.2/2 = 60 %
    assert rows[3] == "| timed | 2 s | 4 s (four) | 0.50x | 60 % / 0 % | <= 1x baseline | yes |"
    assert bench._ratio(168.0 / 1.864e5) == "0.0009x" and bench._ratio(21211.07) == "2.1e+04x"
    assert len(rows) == 4
    for key in ("cpu", "cores", "kernel", "date", "load average 1/5/15 min"):
        assert f"- **{key}**: " in text
    assert "OPENBLAS_NUM_THREADS=1" in text        # set by bench.py for every module
    # the JSON has the same rows, with ratio and verdict, and the load
    data = json.loads(js.read_text())
    assert [r["what"] for r in data["rows"]] == ["thing", "bench_b", "timed"]
    assert data["rows"][0]["ratio"] == 1.5 and data["rows"][0]["met"] is False
    assert data["rows"][2]["samples"]["ours"] == [1.0, 2.0, 2.0, 2.0, 3.0] and data["rows"][2]["met"] is True
    assert "error" in data["rows"][1]
    assert len(data["load"]["before"]) == 3 and len(data["load"]["after"]) == 3


def test_interleaved_timing_takes_turns() -> None:
    """timing.interleaved: every candidate once per round, order rotating,
    warm-up rounds dropped, times per call; fewer than 5 rounds refused."""
    sys.path.insert(0, str(ROOT / "tests/bench"))
    import timing
    calls: list[str] = []
    st = timing.interleaved({"a": lambda: calls.append("a"), "b": (lambda: calls.append("b"), 3)},
                            reps=5, warmup=1)
    assert len(st["a"].times) == 5 and len(st["b"].times) == 5
    assert calls.count("a") == 6 and calls.count("b") == 18
    assert calls[:4] == ["a", "b", "b", "b"] and calls[4:8] == ["b", "b", "b", "a"]   # rotated
    s = timing.Stats((1.0, 2.0, 3.0, 4.0, 10.0))
    assert s.median == 3.0 and s.quantile(0.5) == 3.0 and abs(s.quantile(0.9) - 7.6) < 1e-12
    with pytest.raises(ValueError, match="at least 5"):
        timing.interleaved([lambda: None], reps=4)
