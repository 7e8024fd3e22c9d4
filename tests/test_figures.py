# SPDX-License-Identifier: BSD-3-Clause
"""The paper's figures regenerate as PNGs, and their data are the library's numbers."""
from __future__ import annotations

import numpy as np
import pytest

import mwidth

from mwidth import figures
from mwidth.figures import fig02, fig06, fig08, fig_direct_vs_indirect, fig_zwidth

OURS = ["2", "3-4", "5", "6", "7", "8", "9c", "12", "13", "zwidth", "direct-vs-indirect", "filters"]
# direct-vs-indirect computes 4 devices x 12 masses x compare (~40 s CPU): its
# data are checked by test_direct_vs_indirect_data_is_compares, its drawing on
# one device and two masses by test_direct_vs_indirect_renders_small
SLOW_PNG = {"filters"}      # over 5 s


def test_all_figures_listed() -> None:
    assert set(OURS) | {"11"} <= set(figures.available())


@pytest.mark.parametrize("fig", [pytest.param(f, marks=pytest.mark.slow) if f in SLOW_PNG else f
                                 for f in OURS if f != "direct-vs-indirect"])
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


def _cs_or_delay1(b: float, B: float, T: float, delay: int) -> float:
    """The passive K limit written out once more by brute force over cos(wT) = c:
    max_c K T (1 + 2c)/2 + B (1 - 2c^2) = b (delay 1), K T/2 + |B| = b (delay 0)."""
    if delay == 0:
        return 2 * (b - abs(B)) / T
    c = np.linspace(-1.0, 1.0, 200001)
    lo, hi = 0.0, 4 * b / T
    for _ in range(200):
        K = 0.5 * (lo + hi)
        lo, hi = (K, hi) if np.max(K * T * (1 + 2 * c) / 2 + B * (1 - 2 * c * c)) <= b else (lo, K)
    return lo


@pytest.mark.parametrize("delay", [0, 1])
def test_zwidth_passive_boundary_is_the_closed_form(delay: int) -> None:
    z = fig_zwidth.data(n_stable=4, delay=delay)
    closed = np.array([fig_zwidth.passive_k_max_closed(z["b"], B, z["T"], delay) for B in z["B_pass"]])
    assert np.allclose(z["K_pass"], closed, rtol=1e-9, atol=0.0)
    if delay == 0:      # Colgate and Schenkel: b = K T/2 + |B|
        assert np.allclose(z["K_pass"], 2 * (z["b"] - np.abs(z["B_pass"])) / z["T"], rtol=1e-9)
    for B in (-0.1, 0.0, 0.02, 0.05, 0.1):     # the closed form against a brute-force sweep of c
        assert fig_zwidth.passive_k_max_closed(z["b"], B, z["T"], delay) == pytest.approx(
            _cs_or_delay1(z["b"], B, z["T"], delay), rel=1e-6)


def test_zwidth_stable_boundary_is_on_the_pole_radius() -> None:
    z = fig_zwidth.data(B=np.array([0.0]), n_stable=12)
    d, ctl = z["device"], z["controller"]
    assert z["B_range"][0] == pytest.approx(-d.b, rel=1e-9)
    for B, K in zip(z["B_stable"], z["K_stable"]):
        assert K > 0 and mwidth.stability_bounds(d, ctl.with_renderer(mwidth.Renderer.direct(B=B)),
                                                 vary="K").max == K
        assert mwidth.closed_loop_radius(d, ctl.with_renderer(mwidth.Renderer.direct(K=K * (1 - 1e-6), B=B))) < 1.0
        assert mwidth.closed_loop_radius(d, ctl.with_renderer(mwidth.Renderer.direct(K=K * (1 + 1e-6), B=B))) > 1.0
    # passive inside stable: every passive wall is a stable one
    Bp, Kp = z["B_pass"], z["K_pass"]
    for B, K in zip(Bp, Kp):
        if B > z["B_range"][0]:
            assert mwidth.closed_loop_radius(d, ctl.with_renderer(mwidth.Renderer.direct(K=0.999 * K, B=B))) < 1.0


@pytest.fixture(scope="module")
def dvi_small() -> dict:
    return fig_direct_vs_indirect.data(devices=("medium", "small"), ratios=np.array([0.5, 20.0]))


@pytest.mark.xdist_group("dvi")       # one worker computes dvi_small for both
def test_direct_vs_indirect_renders_small(tmp_path, dvi_small) -> None:
    p = tmp_path / "dvi.png"
    fig_direct_vs_indirect.render(str(p), dvi_small)
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 10000


@pytest.mark.xdist_group("dvi")
def test_direct_vs_indirect_data_is_compares(dvi_small) -> None:
    from mwidth.compare import compare, default_controller
    z = dvi_small["medium"]
    d = mwidth.device("medium")
    envs = [(n, mwidth.environment(n)) for n in mwidth.environment_names()]
    for i, M in enumerate(z["M"]):
        r = compare(d, envs, float(M), default_controller(), simulate_runs=False)
        assert z["direct"]["use"][i] == M / r["direct"]["stable_range"]["max"]
        assert z["indirect"]["use"][i] == r["indirect"]["stable_range"]["min"] / M
        assert z["direct"]["noise_force"][i] == r["direct"]["noise"]["quantization_force"]
        assert z["indirect"]["E10"][i] == r["indirect"]["accuracy"]["at"][2]["effective_mass"] / (d.m + M)
    # 20 m is past the direct renderer's stable range (M_max = 7.7 m uncoupled), never the passive coupling's
    assert list(z["direct"]["use"] < 1) == [True, False] and np.all(z["indirect"]["use"] < 1)
