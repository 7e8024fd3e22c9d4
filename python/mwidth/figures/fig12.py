# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 12: Bode and effective impedances of Z(jw) (eq. 40) for positive
virtual mass M = 4m, Phantom Premium 1.5, f0 = 25 Hz, 1 kHz, n = 1, 2, 3."""
from __future__ import annotations

from ._impedance import data as _data, render as _render

FIGURE = 12
TITLE = "Closed-loop impedance, M = 4m (Fig. 12)"


def data(f=None):
    return _data(4.0, f)


def render(path: str) -> None:
    _render(path, 4.0, "Positive virtual mass M = 4 × m: Z(jw) and effective impedances (continuous model)")
