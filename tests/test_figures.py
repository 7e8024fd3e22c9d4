"""The paper's figures regenerate as PNGs, and their data are the library's numbers."""
from __future__ import annotations

import numpy as np
import pytest

from mwidth import figures
from mwidth.figures import fig02, fig06, fig08

OURS = ["2", "3-4", "5", "6", "7", "8", "9c", "12", "13"]


def test_all_figures_listed() -> None:
    assert set(OURS) | {"11"} <= set(figures.available())


@pytest.mark.parametrize("fig", OURS)
def test_render_png(tmp_path, fig: str) -> None:
    p = tmp_path / f"fig{fig}.png"
    figures.render(fig, str(p))
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10000


def test_fig2_n0_is_eq12_13() -> None:
    _, cur = fig02.data(f0=[10.0])
    lo, hi = cur[0]
    assert hi[0] == pytest.approx(1e-3 / 2, rel=1e-9) and lo[0] == pytest.approx(-8e-3 / 9, rel=1e-9)


def test_fig6_stated_ratios() -> None:
    _, cur = fig06.data(f0=[25.0], rates=(1000.0,))
    assert cur[(2, 1000.0)][0] == pytest.approx(25.0, rel=0.05)
    assert cur[(3, 1000.0)][0] == pytest.approx(8.0, rel=0.05)


def test_fig8_low_zeta_dips_below_20_percent() -> None:
    wn, cur, un = fig08.data(wn=np.array([60.0, 100.0]), zetas=(0.05, 1.0))
    assert np.all(cur[0.05] < 0.2) and np.all(cur[1.0] > 1.0) and un > 1.0
