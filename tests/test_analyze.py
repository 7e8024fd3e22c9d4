"""``mwidth analyze``: the design report's numbers are the library's, and it
writes the design-region PNG."""
from __future__ import annotations

import json

import numpy as np
import pytest

import mwidth
from cli_inproc import run_cli
from mwidth.commands.analyze import accurate


def test_analyze_report_and_png(tmp_path) -> None:
    png = tmp_path / "design.png"
    r = run_cli("analyze", "--json", "--png", str(png))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    d = mwidth.device("phantom-l2")
    # passive range: n = 2, f0 = 25 Hz, b = 0.13; eq. 12 bounds it from below for +M
    assert out["passivity"]["M_max"] == pytest.approx(
        mwidth.passivity_bounds(b=d.b, T=1e-3, n=2, f0=25.0).M_max, rel=1e-12)
    assert out["passivity"]["M_max"] > d.b * 1e-3 / 2
    rigid = mwidth.environment("rigid")
    ref = mwidth.stability_bounds(m=d.m, b=d.b, me=rigid.me, be=rigid.be, ke=rigid.ke, T=1e-3, n=2, f0=25.0)
    assert out["stability"]["rigid"]["M_min"] == pytest.approx(ref.M_min, rel=1e-12)
    assert set(out["stability"]) == {"none", "soft", "medium", "rigid"}
    lo = max(v["M_min"] for v in out["stability"].values())
    assert out["stable_all_environments"]["M_min"] == lo
    assert out["stable_and_noise_free"]["M_max"] == pytest.approx(
        min(out["noise_free_M_max"], out["stable_all_environments"]["M_max"]))
    acc = out["accuracy"][f"{4 * d.m:g}"]["1"]
    assert acc["effective_mass"] == pytest.approx(5 * d.m, rel=0.02)      # Fig. 12: ~5m at low f
    assert out["design_png"] == str(png) and png.read_bytes()[:4] == b"\x89PNG"


def test_accuracy_mask() -> None:
    d = mwidth.device("phantom-l2")
    M = np.array([-0.5 * d.m, 0.5 * d.m, 20 * d.m])
    ok = accurate(M, f=1.0, tol=0.1, m=d.m, b=d.b, T=1e-3, n=2, f0=25.0, delay=0)
    # at 1 Hz, 25 Hz cut-off: +-0.5 m render within 10 %, 20 m does not (EM falls off)
    Z = mwidth.closed_loop_impedance(2 * np.pi, M=20 * d.m, m=d.m, b=d.b, T=1e-3, n=2, f0=25.0)
    assert list(ok[:2]) == [True, True]
    assert ok[2] == (abs(Z.imag / (2 * np.pi) / (21 * d.m) - 1) <= 0.1)
