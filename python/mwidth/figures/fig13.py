# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 13: Bode and effective impedances of Z(jw) (eq. 40) for negative
virtual mass M = -0.5m, Phantom Premium 1.5, f0 = 25 Hz, 1 kHz, n = 1, 2, 3;
effective damping below zero marks the non-passive (energy generating) band."""
from __future__ import annotations

from ._impedance import data as _data, render as _render

FIGURE = 13
TITLE = "Closed-loop impedance, M = -0.5m (Fig. 13)"


def data(f=None):
    return _data(-0.5, f)


def render(path: str) -> None:
    _render(path, -0.5, "Negative virtual mass M = -0.5 × m: Z(jw) and effective impedances (continuous model)")
