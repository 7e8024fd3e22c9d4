# SPDX-License-Identifier: BSD-3-Clause
"""mwidth.progress: a long command says how far it is on stderr, a short one
says nothing."""
from __future__ import annotations

import io
import re

import pytest

from mwidth.progress import Progress


def test_quiet_for_short_work_then_counts_and_time_left(monkeypatch) -> None:
    clock = [100.0]
    monkeypatch.setattr("mwidth.progress.time.monotonic", lambda: clock[0])
    out = io.StringIO()
    p = Progress(10, "things", stream=out)
    for _ in range(3):            # 3 steps within 1.5 s: below the 2 s quiet time
        clock[0] += 0.5
        p.step()
    assert out.getvalue() == ""
    clock[0] += 1.5               # step 4 at 3 s: the first line, 0.75 s per step, 6 left
    p.step()
    line = out.getvalue().strip()
    assert re.fullmatch(r"mwidth: things: 4/10 \(40 %\), 3 s, about 4 s left", line), line
    clock[0] += 1.0               # within every_s of the last line: nothing
    p.step()
    assert out.getvalue().count("\n") == 1
    clock[0] += 1.5
    p.step()
    assert "6/10 (60 %)" in out.getvalue().splitlines()[-1]
    p.done()
    assert out.getvalue().splitlines()[-1] == "mwidth: things: done in 6 s"


def test_done_is_silent_when_nothing_was_said() -> None:
    out = io.StringIO()
    p = Progress(2, "quick", stream=out)
    p.step()
    p.step()
    p.done()
    assert out.getvalue() == ""


@pytest.mark.parametrize("total", [0, -1, 2.5])
def test_total_is_checked(total) -> None:
    with pytest.raises(ValueError, match="total must be an integer >= 1"):
        Progress(total, "x")
