# SPDX-License-Identifier: BSD-3-Clause
"""timing.py: the one place where benchmarks time ours against a baseline.

Every benchmark module times its candidates *interleaved*: in each round every
candidate runs once, in turn, so that load from other processes on this shared
machine falls on all of them alike; rounds are repeated (at least 5) and the
median and the spread are reported, never one lucky run.

    from timing import interleaved, row
    st = interleaved({"ours": f, "numpy": g}, reps=7, number=100)
    st["ours"].median      # seconds per call (number calls per timed sample)
    st["ours"].spread      # (p90 - p10) / median over the rounds
    r = row("what ...", st["ours"], st["numpy"], "numpy baseline", "us",
            scale=1e6, goal="<= 1x baseline")   # a scripts/bench.py row
    # r["spread"] = {"ours": .., "baseline": ..}, r["rounds"], r["samples"]:
    # scripts/bench.py prints the spread column and keeps all in results.json

`interleaved` also accepts a list of callables (then it returns a list), and
a (callable, number) pair in place of a callable, to repeat a fast candidate
more often per timed sample than a slow one (times stay per call).
`Stats` holds every round's time, so a caller can take any other quantile.
"""
from __future__ import annotations

import statistics
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence, Union

MIN_REPS = 5


@dataclass(frozen=True)
class Stats:
    """Times [s per call] of one candidate, one per round."""
    times: tuple[float, ...] = field(default_factory=tuple)

    @property
    def median(self) -> float:
        return statistics.median(self.times)

    @property
    def min(self) -> float:
        return min(self.times)

    @property
    def max(self) -> float:
        return max(self.times)

    def quantile(self, q: float) -> float:
        """q-quantile (0..1) of the rounds, linear interpolation."""
        s = sorted(self.times)
        if len(s) == 1:
            return s[0]
        pos = q * (len(s) - 1)
        lo = int(pos)
        hi = min(lo + 1, len(s) - 1)
        return s[lo] + (s[hi] - s[lo]) * (pos - lo)

    @property
    def spread(self) -> float:
        """(p90 - p10) / median: the relative width of the rounds' times."""
        return (self.quantile(0.9) - self.quantile(0.1)) / self.median

    def describe(self, scale: float = 1.0, unit: str = "") -> str:
        """'median (p10-p90, N rounds)' in the given scale and unit."""
        u = f" {unit}" if unit else ""
        return (f"median {self.median * scale:.3g}{u}, p10-p90 {self.quantile(0.1) * scale:.3g}-"
                f"{self.quantile(0.9) * scale:.3g}{u}, {len(self.times)} rounds")


Fns = Union[Mapping[str, Callable[[], Any]], Sequence[Callable[[], Any]]]


def interleaved(fns: Fns, *, reps: int = 7, number: int = 1, warmup: int = 1) -> Any:
    """Time every callable ``reps`` times, the callables taking turns within
    each round (after ``warmup`` untimed rounds); each timed sample is
    ``number`` calls, reported per call. The order within a round rotates from
    round to round, so that no candidate always runs right after another.
    Returns {name: Stats} for a mapping, [Stats] for a sequence."""
    if reps < MIN_REPS:
        raise ValueError(f"reps = {reps}: at least {MIN_REPS} rounds")
    if number < 1:
        raise ValueError(f"number = {number}: at least 1")
    names = list(fns.keys()) if isinstance(fns, Mapping) else list(range(len(fns)))
    calls = [fns[k] if isinstance(fns[k], tuple) else (fns[k], number) for k in names]
    if not calls:
        raise ValueError("no callables to time")
    if any(c[1] < 1 for c in calls):
        raise ValueError("every number must be at least 1")
    times: list[list[float]] = [[] for _ in calls]
    for r in range(warmup + reps):
        k = len(calls)
        for j in range(k):
            i = (j + r) % k
            fn, num = calls[i]
            t0 = time.perf_counter()
            for _ in range(num):
                fn()
            dt = (time.perf_counter() - t0) / num
            if r >= warmup:
                times[i].append(dt)
    stats = [Stats(tuple(t)) for t in times]
    return dict(zip(names, stats)) if isinstance(fns, Mapping) else stats


def row(what: str, ours: Stats, base: Stats, baseline_name: str, unit: str, *,
        scale: float = 1.0, goal: str = "", invert: bool = False, note: str = "") -> dict:
    """A scripts/bench.py row from two Stats: medians (times scale; or
    scale / median for a rate, invert=True), and the spread of both in the note."""
    f = (lambda s: scale / s.median) if invert else (lambda s: s.median * scale)
    g = (lambda t: scale / t) if invert else (lambda t: t * scale)
    out = {"what": what, "ours": f(ours), "baseline": f(base), "baseline_name": baseline_name,
           "unit": unit, "goal": goal, "rounds": len(ours.times),
           "spread": {"ours": ours.spread, "baseline": base.spread},
           "samples": {"ours": [g(t) for t in ours.times], "baseline": [g(t) for t in base.times]}}
    if note:
        out["note"] = note
    return out
