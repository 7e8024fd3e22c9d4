# SPDX-License-Identifier: BSD-3-Clause
"""Progress of a long command on stderr (stdout stays the answer).

``Progress(total, what)`` counts steps; nothing is printed for work that ends
within ``quiet_s`` (2 s), then one line at most every ``every_s`` seconds:
``mwidth: <what>: 5/48 (10 %), 12 s, about 1 min 40 s left``. Commands that
run a known number of steps (``figure direct-vs-indirect``: one comparison
per device and added mass) report through it."""
from __future__ import annotations

import sys
import time
from typing import Optional, TextIO


def _dur(s: float) -> str:
    s = max(0.0, s)
    return f"{s:.0f} s" if s < 60 else f"{int(s // 60)} min {int(s % 60)} s"


class Progress:
    """Counts ``total`` steps of ``what``; ``step()`` after each. A step
    count and the time left (from the mean step so far) go to ``stream``
    (stderr) once the work has taken more than ``quiet_s`` seconds, then
    every ``every_s`` seconds, and a last line at ``done()``."""

    def __init__(self, total: int, what: str, *, stream: Optional[TextIO] = None,
                 quiet_s: float = 2.0, every_s: float = 2.0) -> None:
        if int(total) != total or total < 1:
            raise ValueError(f"total must be an integer >= 1 (steps), got {total}")
        self.total, self.what = int(total), what
        self.stream = stream if stream is not None else sys.stderr
        self.quiet_s, self.every_s = quiet_s, every_s
        self.n = 0
        self.t0 = time.monotonic()
        self.last: Optional[float] = None     # when a line was last printed

    def step(self, k: int = 1) -> None:
        self.n += k
        now = time.monotonic()
        el = now - self.t0
        if el < self.quiet_s or (self.last is not None and now - self.last < self.every_s):
            return
        self.last = now
        left = el / self.n * (self.total - self.n) if self.n else 0.0
        print(f"mwidth: {self.what}: {self.n}/{self.total} ({100 * self.n // self.total} %), {_dur(el)}, "
              f"about {_dur(left)} left", file=self.stream, flush=True)

    def done(self) -> None:
        if self.last is not None:        # said something before: say that it ended
            print(f"mwidth: {self.what}: done in {_dur(time.monotonic() - self.t0)}", file=self.stream,
                  flush=True)
