# SPDX-License-Identifier: BSD-3-Clause
"""The paper's figures regenerate as PNGs, and their data are the library's numbers."""
from __future__ import annotations

import numpy as np
import pytest

from mwidth import figures
from mwidth.figures import fig02, fig06, fig08

OURS = ["2", "3-4", "5", "6", "7", "8", "9c", "12", "13", "filters"]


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


@pytest.fixture
def drawn(monkeypatch):
    """The matplotlib Figure each render() saves, kept for inspection."""
    from matplotlib.figure import Figure
    figs = []
    real = Figure.savefig

    def keep(self, *a, **kw):
        figs.append(self)
        return real(self, *a, **kw)
    monkeypatch.setattr(Figure, "savefig", keep)
    return figs


def test_fig3_4_phase_ticks_at_multiples_of_90(tmp_path, drawn) -> None:
    figures.render("3-4", str(tmp_path / "f.png"))
    phase_axes = [a for a in drawn[0].axes if "phase" in a.get_ylabel()]
    assert len(phase_axes) == 2
    for a in phase_axes:
        ticks = [t for t in a.get_yticks() if a.get_ylim()[0] <= t <= a.get_ylim()[1]]
        assert len(ticks) >= 4 and all(t % 90 == 0 for t in ticks)


def test_fig6_legend_names_the_sample_rate(tmp_path, drawn) -> None:
    figures.render("6", str(tmp_path / "f.png"))
    for a in drawn[0].axes:
        leg = a.get_legend()
        assert leg.get_title().get_text() == "sample rate"
        assert [t.get_text() for t in leg.get_texts()] == ["500 Hz", "1000 Hz", "2000 Hz", "4000 Hz"]


def test_fig13_legends_are_legible(tmp_path, drawn) -> None:
    figures.render("13", str(tmp_path / "f.png"))
    sizes = [t.get_fontsize() for a in drawn[0].axes for t in a.get_legend().get_texts()]
    assert len(sizes) > 10 and min(sizes) >= 8


def test_design_png_labels_the_f0_line(tmp_path, drawn) -> None:
    from cli_inproc import run_cli
    r = run_cli("analyze", "--f0", "30", "--png", str(tmp_path / "d.png"))
    assert r.returncode == 0, r.stderr
    ax = drawn[0].axes[0]
    assert "f0 = 30 Hz (this report)" in [t.get_text() for t in ax.texts]
    assert "Phantom Premium 1.5 (ℓ2 fit)" in ax.get_title() and "l2" not in ax.get_title()
