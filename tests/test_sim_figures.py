# SPDX-License-Identifier: BSD-3-Clause
"""Figs. 15-18 regenerated from simulation: every figure renders, and the
numbers behind them are asserted as measured (see the module docstrings)."""
from __future__ import annotations

import numpy as np
import pytest

from mwidth import figures
from mwidth.figures import fig15, fig16, fig17


@pytest.mark.parametrize("fig", ["15", "16", "17", "18"])
def test_renders_png(fig: str, tmp_path) -> None:
    p = tmp_path / f"fig{fig}.png"
    figures.render(fig, str(p))
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 20000


def test_fig15_positive_boundary() -> None:
    for name, (f0, th, hy, li) in fig15.data(steps=50).items():
        # linear hybrid: the first unstable step is within one step (2 %) above the analysis
        assert np.all(th <= li) and np.all(li <= th * 1.02 + 1e-12), name
        # with friction and the encoder the sweep finds a larger stable range (Coulomb
        # friction dissipates the impulse before a slow growth shows): measured up to +30 %
        assert np.all(hy >= li) and np.all(hy <= 1.35 * th), name


def test_fig16_negative_boundary() -> None:
    for b_e, (K, th, hy, li) in fig16.data(steps=50).items():
        assert np.all(th >= li) and np.all(li >= th * 1.02 - 1e-12), b_e
        # friction + encoder: more compensation is stable, measured up to 1.66x |M_min| at
        # B = 1 N*s/m, K >= 1000 N/m (friction is a large part of the dissipation there)
        assert np.all(hy <= li) and np.all(hy >= 1.75 * th), b_e
    # smaller K and larger B allow more compensation (Sec. VII-A)
    th1 = fig16.data(K=(100.0, 1000.0), B=(1.0, 5.0), steps=10)
    assert th1[5.0][1][0] < th1[1.0][1][0] and th1[1.0][1][0] < th1[1.0][1][1]


def test_fig17_noise_boundaries() -> None:
    f0, curves, resp = fig17.data(f0=(20.0, 30.0, 50.0))
    for n, (th, sim, low) in curves.items():
        # eq. (37) is sufficient: no oscillation is ever found inside it
        assert np.all(np.isnan(sim) | (sim >= th))
        assert np.all(np.isnan(low) | (low >= th * fig17.C_LOW / 0.11))
    # measured: with Table IV's c = 0.11 N no noise limit cycle appears for n = 2, 3 below
    # 1 kg (the paper's Phantom shows one at 150 g for n = 2, f0 = 30 Hz); with c/10 it does
    for n in (2, 3):
        assert np.all(np.isnan(curves[n][1]))
        assert np.all(np.isfinite(curves[n][2][1:]))      # f0 = 30, 50 Hz
    # (b), (c): with c = 0.11 N the force dies out after the impulse at 50 g and 150 g
    for M in (0.05, 0.15):
        t, F = resp[(M, 0.11)]
        assert np.abs(F[t > 1.0]).max() < 1e-6
