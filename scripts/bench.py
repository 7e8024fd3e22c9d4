#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""bench.py: run every benchmark module tests/bench/bench_*.py and print one
markdown table of the speed figures, each next to its baseline measured in the
same run, with the machine and the date; the table is also written to --out.

Module protocol: ``run() -> list[dict]``, one dict per row with
    what           what is measured (e.g. "mw_law_step, n = 3, median of 21")
    ours           our figure (a number)
    baseline       the baseline's figure, measured side by side (a number)
    baseline_name  what the baseline is (e.g. "bare recurrence")
    unit           the unit of both figures (e.g. "ns/sample", "Msample/s")
    goal           a short string: clauses joined by " and ", each one of
                   "<= Kx baseline", ">= Kx baseline" (on ratio = ours/baseline),
                   ">= Kx faster than baseline" (on baseline/ours, for times)
                   or "<= V", ">= V" (on ours, in the row's unit; a unit may
                   follow V); "<", ">" work too; "" for a row that only informs
optional keys: "met" (bool, for a goal this script cannot read), "note",
"failed" (a string: a check the row depends on failed, e.g. a state that
must be exactly zero was not; shown as FAILED, the script exits 1),
"spread" ({"ours": q, "baseline": q}: (p90 - p10) / median of the rounds,
shown as a column), "rounds" and anything else JSON can hold (kept in the
JSON file). tests/bench/timing.py times candidates interleaved and makes
such rows. Modules find the build directory in $MW_BUILD_DIR (default
build/) and the repository root in $MW_ROOT. A module that raises, or
returns a malformed row, gives an ERROR row and makes the script exit 1
after printing. The table states the machine load before and after the run
and is also written as JSON (--json) so that a script can compare runs.
"""
from __future__ import annotations

import os

# one BLAS thread for ours and the baselines alike, set before anything loads
# numpy (OpenBLAS reads it once, at load): a thread pool on a shared 2-core
# machine only adds start-up time and cycles to small problems
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import datetime as _dt  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import platform  # noqa: E402
import re  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import traceback  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any, Optional  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
BENCH_DIR = ROOT / "tests" / "bench"
KEYS = ("what", "ours", "baseline", "baseline_name", "unit", "goal")
_CLAUSE = re.compile(r"^\s*(<=|>=|<|>)\s*([0-9.eE+-]+)\s*(x\s+baseline|[^\s].*)?\s*$")


def goal_met(goal: str, ours: float, baseline: float) -> Optional[bool]:
    """True/False if every clause of ``goal`` can be read, None otherwise
    (and for an empty goal)."""
    if not goal.strip():
        return None
    ok = True
    for clause in goal.split(" and "):
        m = _CLAUSE.match(clause)
        if not m:
            return None
        op, num, rest = m.group(1), float(m.group(2)), (m.group(3) or "").strip()
        if re.match(r"x\s+faster\b", rest):
            value = baseline / ours
        elif re.match(r"x(\s+baseline)?$", rest):
            value = ours / baseline
        elif rest.startswith("x"):
            return None
        else:
            value = ours
        ok = ok and {"<=": value <= num, ">=": value >= num, "<": value < num, ">": value > num}[op]
    return ok


def _absolute(clause: str) -> bool:
    """A clause on our figure alone ("<= 200 us"), not on the ratio to the baseline."""
    m = _CLAUSE.match(clause)
    return bool(m) and not (m.group(3) or "").strip().startswith("x")


def goal_text(goal: str) -> str:
    """The goal as the table shows it: absolute clauses marked so that no one
    reads them as a comparison with the baseline."""
    if not goal.strip():
        return "—"
    return " and ".join(c.strip() + (" (absolute)" if _absolute(c) and "absolute" not in c else "")
                        for c in goal.split(" and "))


def _fmt(v: float) -> str:
    return f"{v:.3g}" if abs(v) < 1e4 else f"{v:.4g}"


def _ratio(q: float) -> str:
    return f"{q:.2f}x" if 0.01 <= q < 1e4 else f"{q:.2g}x"


def machine() -> dict[str, str]:
    """CPU model, cores, kernel, toolchain and library versions of this run."""
    cpu = platform.processor() or "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    info = {
        "cpu": cpu,
        "cores": str(os.cpu_count()),
        "kernel": f"{platform.system()} {platform.release()} ({platform.version()})",
        "python": platform.python_version(),
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
    }
    for mod in ("numpy", "scipy"):
        try:
            info[mod] = __import__(mod).__version__
        except ImportError:
            pass
    try:
        info["cc"] = subprocess.run([os.environ.get("CC", "cc"), "--version"], capture_output=True,
                                    text=True, check=True).stdout.splitlines()[0]
    except (OSError, subprocess.CalledProcessError, IndexError):
        pass
    try:
        rev = subprocess.run(["git", "-C", str(ROOT), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, check=True).stdout.strip()
        info["commit"] = rev
    except (OSError, subprocess.CalledProcessError):
        pass
    blas = {k: os.environ[k] for k in ("OPENBLAS_NUM_THREADS", "OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")
            if k in os.environ}
    info["openblas env"] = ", ".join(f"{k}={v}" for k, v in blas.items()) or "unset"
    return info


def load(path: Path) -> Any:
    # the modules share tests/bench/timing.py (interleaved timing): importable as `timing`
    for d in (str(BENCH_DIR), str(path.parent)):
        if d not in sys.path:
            sys.path.insert(0, d)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    sys.modules[path.stem] = mod
    spec.loader.exec_module(mod)
    return mod


def check_row(row: Any) -> str:
    """'' for a well-formed row, else what is wrong with it."""
    if not isinstance(row, dict):
        return f"row is {type(row).__name__}, not dict"
    missing = [k for k in KEYS if k not in row]
    if missing:
        return f"row lacks {', '.join(missing)}"
    for k in ("ours", "baseline"):
        v = row[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            return f"{k} = {v!r} is not a finite positive number"
    return ""


def load_avg() -> list[float]:
    """os.getloadavg() (1, 5, 15 min), [] where the platform has none."""
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:
        return []


def met_of(r: dict) -> Optional[bool]:
    return r["met"] if isinstance(r.get("met"), bool) else goal_met(r["goal"], r["ours"], r["baseline"])


def _spread(r: dict) -> str:
    sp = r.get("spread")
    if not isinstance(sp, dict) or not all(isinstance(sp.get(k), (int, float)) for k in ("ours", "baseline")):
        return "—"
    return f"{100 * sp['ours']:.0f} % / {100 * sp['baseline']:.0f} %"


def table(rows: list[dict], info: dict[str, str]) -> str:
    out = ["# libmwidth benchmarks", "",
           "Every figure next to its baseline, measured side by side in the same run "
           "(`make bench`), ours and the baseline interleaved, median of the rounds; "
           "ratio = ours / baseline; spread = (p90 - p10) / median over the rounds, "
           "ours / baseline. A goal marked (absolute) is on our figure alone, not on the "
           "ratio to the baseline.", ""]
    out += [f"- **{k}**: {v}" for k, v in info.items()]
    out += ["", "| what | ours | baseline | ratio | spread | goal | met? |",
            "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        if "error" in r:
            out.append(f"| {r['what']} | ERROR: {r['error']} | | | | | NO |")
            continue
        met = met_of(r)
        mark = {True: "yes", False: "**NO**", None: "—" if not r["goal"].strip() else "?"}[met]
        what = r["what"] + (f" ({r['note']})" if r.get("note") else "")
        if r.get("failed"):
            mark = "**FAILED**"
            what = f"**FAILED: {r['failed']}** " + what
        out.append(f"| {what} | {_fmt(r['ours'])} {r['unit']} | {_fmt(r['baseline'])} {r['unit']} "
                   f"({r['baseline_name']}) | {_ratio(r['ours'] / r['baseline'])} | {_spread(r)} | "
                   f"{goal_text(r['goal'])} | {mark} |")
    return "\n".join(out) + "\n"


def as_json(rows: list[dict], info: dict[str, str], load: dict[str, list[float]]) -> str:
    """The same run for scripts: machine, load, and every row with its ratio
    and verdict (and whatever else the module gave: samples, counts)."""
    def clean(v: Any) -> Any:
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {str(k): clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        if isinstance(v, (str, int, float, bool)) or v is None:
            return v
        return str(v)
    out_rows = []
    for r in rows:
        r2 = dict(r)
        if "error" not in r:
            r2["ratio"] = r["ours"] / r["baseline"]
            r2["met"] = False if r.get("failed") else met_of(r)
        out_rows.append(clean(r2))
    return json.dumps({"machine": info, "load": load, "rows": out_rows}, indent=1) + "\n"


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=BENCH_DIR / "RESULTS.md", help="markdown file to write")
    ap.add_argument("--json", type=Path, default=None,
                    help="JSON file to write (default: results.json next to --out)")
    ap.add_argument("--only", action="append", default=[], help="run only bench_<ONLY>.py (repeatable)")
    ap.add_argument("--dir", type=Path, default=BENCH_DIR, help="where the bench_*.py modules are")
    args = ap.parse_args(argv)
    os.environ.setdefault("MW_BUILD_DIR", str(ROOT / "build"))
    os.environ.setdefault("MW_ROOT", str(ROOT))
    paths = sorted(args.dir.glob("bench_*.py"))
    if args.only:
        paths = [p for p in paths if p.stem[len("bench_"):] in args.only]
    if not paths:
        print("bench: no benchmark modules found", file=sys.stderr)
        return 1
    rows: list[dict] = []
    failed = False
    load_before = load_avg()
    for p in paths:
        print(f"bench: running {p.name} ...", file=sys.stderr, flush=True)
        try:
            got = load(p).run()
            if not isinstance(got, list) or not got:
                raise TypeError(f"run() returned {got!r}, want a non-empty list of dicts")
            for row in got:
                bad = check_row(row)
                if bad:
                    raise TypeError(bad)
            rows.extend(got)
            for row in got:
                if row.get("failed"):
                    print(f"bench: FAILED: {row['what']}: {row['failed']}", file=sys.stderr, flush=True)
                    failed = True
        except Exception as exc:  # one broken module must not hide the others
            traceback.print_exc()
            rows.append({"what": p.stem, "error": f"{type(exc).__name__}: {exc}".replace("|", "/")})
            failed = True
    loadavg = {"before": load_before, "after": load_avg()}
    info = machine()
    info["load average 1/5/15 min"] = (f"{' / '.join(map(str, loadavg['before']))} before, "
                                       f"{' / '.join(map(str, loadavg['after']))} after "
                                       f"(on {os.cpu_count()} cores)")
    text = table(rows, info)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    jpath = args.json if args.json is not None else args.out.parent / "results.json"
    jpath.parent.mkdir(parents=True, exist_ok=True)
    jpath.write_text(as_json(rows, info, loadavg))
    print(text)
    print(f"bench: {len(rows)} row(s) from {len(paths)} module(s) written to {args.out} and {jpath}",
          file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
