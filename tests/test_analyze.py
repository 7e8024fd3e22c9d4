# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth analyze``: the design report's numbers are the library's, and it
writes the design-region PNG."""
from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

import mwidth
from mwidth.gate import DEFAULTS
from cli_inproc import run_cli
from mwidth.commands.analyze import accurate


def test_analyze_report_and_png(tmp_path) -> None:
    png = tmp_path / "design.png"
    r = run_cli("analyze", "--json", "--png", str(png))
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    d = mwidth.device("phantom-l2")
    # passive range at the controller's own delay: n = 2, f0 = the daemon's default (30 Hz),
    # one sample of delay, b = 0.13; eq. 12 bounds it from below for +M
    pas = mwidth.passivity_bounds(mwidth.Device(1.0, d.b), mwidth.Controller(
        1e-3, mwidth.Filter.cascade(2, DEFAULTS["f0"]), DEFAULTS["delay"]))
    assert DEFAULTS["delay"] == 1
    assert out["passivity"]["M_max"] == pytest.approx(pas.M_max, rel=1e-12)
    assert out["passivity"]["M_min"] == pytest.approx(pas.M_min, rel=1e-12)
    assert out["passivity"]["M_max"] > d.b * 1e-3 / 2
    rigid = mwidth.environment("rigid")
    ref = mwidth.stability_bounds(mwidth.Device(m=d.m, b=d.b),
                                  mwidth.Controller(1e-3, mwidth.Filter.cascade(2, DEFAULTS["f0"]), DEFAULTS["delay"]),
                                  env=mwidth.Environment(me=rigid.me, be=rigid.be, ke=rigid.ke))
    stab = {r["environment"]: r for r in out["stability"]}
    assert stab["rigid"]["M_min"] == pytest.approx(ref.M_min, rel=1e-12)
    assert (stab["rigid"]["me"], stab["rigid"]["ke"]) == (rigid.me, rigid.ke)
    assert [r["environment"] for r in out["stability"]] == ["none", "soft", "medium", "rigid"]
    lo = max(v["M_min"] for v in out["stability"])
    assert out["stable_all_environments"]["M_min"] == lo
    assert out["stable_and_noise_free"]["M_max"] == pytest.approx(
        min(out["noise_free_M_max"], out["stable_all_environments"]["M_max"]))
    acc = [r for r in out["accuracy"] if r["M"] == 4 * d.m and r["frequency_hz"] == 1.0]
    assert len(acc) == 1 and acc[0]["effective_mass"] == pytest.approx(5 * d.m, rel=0.02)  # Fig. 12: ~5m
    assert [r["M"] for r in out["limit_cycle"]] == [4 * d.m, -0.5 * d.m]
    # the noise-free table: one object per (n, f0), eq. 37 at each
    assert len(out["noise_free_table"]) == 16
    for r in out["noise_free_table"]:
        assert r["M_max"] == pytest.approx(mwidth.noise_free_mass(mwidth.Device(m=1.0, b=0.0, c=d.c, delta=d.delta),
                                                                  mwidth.Controller(1e-3, mwidth.Filter.cascade(r["n"], r["f0"]))),
                                           rel=1e-12)
    assert out["design_png"] == str(png) and png.read_bytes()[:4] == b"\x89PNG"


def test_accuracy_mask() -> None:
    d = mwidth.device("phantom-l2")
    M = np.array([-0.5 * d.m, 0.5 * d.m, 20 * d.m])
    ok = accurate(M, f=1.0, tol=0.1, m=d.m, b=d.b, T=1e-3, n=2, f0=25.0, delay=0)
    # at 1 Hz, 25 Hz cut-off: +-0.5 m render within 10 %, 20 m does not (EM falls off)
    Z = mwidth.closed_loop_impedance(2 * np.pi, mwidth.Device(m=d.m, b=d.b),
                                     mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 25.0), M=20 * d.m))
    assert list(ok[:2]) == [True, True]
    assert ok[2] == (abs(Z.imag / (2 * np.pi) / (21 * d.m) - 1) <= 0.1)


def test_design_region_boundary_curves() -> None:
    from mwidth.commands.analyze import design_region, region_bands
    d = mwidth.device("phantom-l2")
    f0 = np.array([4.0, 25.0, 90.0])
    reg = design_region(d, T=1e-3, n=2, delay=0, f_acc=5.0, tol=0.1, f0_grid=f0)
    for i, f in enumerate(f0):
        # stable edges: the pole method (way a) over every preset environment, a second method
        env = [mwidth.environment(e) for e in mwidth.environment_names()]
        pb = [mwidth.stability_bounds(mwidth.Device(m=d.m, b=d.b),
                                      mwidth.Controller(1e-3, mwidth.Filter.cascade(2, f)),
                                      env=mwidth.Environment(me=e.me, be=e.be, ke=e.ke), method="poles") for e in env]
        assert reg["stable_hi"][i] == pytest.approx(min(b.M_max for b in pb), rel=1e-6)
        assert reg["stable_lo"][i] == pytest.approx(max(b.M_min for b in pb), rel=1e-6)
        # accuracy edges: eq. 40 evaluated here on either side of each edge, 1e-4 m apart
        w = 2 * np.pi * 5.0
        for edge, out in ((reg["acc_hi"][i], +1), (reg["acc_lo"][i], -1)):
            if edge in (reg["M_hi"], reg["M_lo"]):
                continue
            for M, want in ((edge - out * 1e-4 * d.m, True), (edge + out * 1e-4 * d.m, False)):
                Z = complex(mwidth.closed_loop_impedance(w, mwidth.Device(m=d.m, b=d.b),
                                                         mwidth.Controller(1e-3, mwidth.Filter.cascade(2, f), M=M)))
                ok = (d.m + M) > 0 and abs(Z.imag / w / (d.m + M) - 1) <= 0.1 and Z.real >= 0
                assert ok == want, (f, edge, M)
        # the dense-grid mask changes exactly once on each side of M = 0, at the edges
        Ms = np.linspace(reg["M_lo"], reg["M_hi"], 4001)
        mask = accurate(Ms, f=5.0, tol=0.1, m=d.m, b=d.b, T=1e-3, n=2, f0=f, delay=0)
        assert np.count_nonzero(np.diff(mask.astype(int))) <= 2
        inside = Ms[mask]
        h = Ms[1] - Ms[0]
        assert inside.min() - h <= reg["acc_lo"][i] <= inside.min() + 1e-12
        assert inside.max() - 1e-12 <= reg["acc_hi"][i] <= inside.max() + h
    nq = [mwidth.noise_free_mass(mwidth.Device(m=1.0, b=0.0, c=d.c, delta=d.delta),
                                 mwidth.Controller(1e-3, mwidth.Filter.cascade(2, f))) for f in f0]
    np.testing.assert_allclose(reg["noise_free"], nq, rtol=1e-12)
    bands = region_bands(reg)
    lo, hi = bands["accurate"]
    # the nested bands: accurate inside noise-free inside stable, 25 Hz band as eq. 37/40 say
    assert np.all(bands["noise_free"][0] >= bands["stable"][0]) and np.all(lo >= bands["noise_free"][0])
    assert hi[1] == pytest.approx(min(nq[1], reg["acc_hi"][1], reg["stable_hi"][1]))


def test_custom_device_is_named_custom() -> None:
    r = run_cli("analyze", "--m", "0.5", "--b", "2", "--c", "0.3", "--delta", "1e-5", "--json")
    assert r.returncode == 0, r.stderr
    dev = json.loads(r.stdout)["device"]
    assert (dev["name"], dev["preset"]) == ("custom", None)
    assert (dev["m"], dev["b"], dev["c"], dev["delta"]) == (0.5, 2.0, 0.3, 1e-5)
    r = run_cli("analyze", "--m", "0.5", "--b", "2", "--c", "0.3", "--delta", "1e-5", "--no-png")
    assert r.stdout.startswith("Device custom:")
    # a preset with one parameter replaced is custom too, and says where it came from
    r = run_cli("analyze", "--device", "small", "--c", "0.05", "--json")
    dev = json.loads(r.stdout)["device"]
    assert (dev["name"], dev["preset"], dev["c"], dev["m"]) == ("custom", "small", 0.05, 0.05)


def test_missing_device_parameters_are_named_not_filled_in() -> None:
    r = run_cli("analyze", "--m", "0.5", "--b", "2", "--json")
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.startswith("mwidth analyze: --c, --delta are required") and len(r.stderr.splitlines()) == 1


def test_env_preset_and_custom() -> None:
    r = run_cli("analyze", "--env", "soft", "--env", "0.2:5:500", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    d = mwidth.device("phantom-l2")
    assert [s["environment"] for s in out["stability"]] == ["soft", "custom 0.2:5:500"]
    # ME:BE:KE 0.2:5:500 is Table III's medium environment: the same bounds by poles
    ref = mwidth.stability_bounds(mwidth.Device(m=d.m, b=d.b),
                                  mwidth.Controller(1e-3, mwidth.Filter.cascade(2, DEFAULTS["f0"]), DEFAULTS["delay"]),
                                  env=mwidth.Environment(me=0.2, be=5.0, ke=500.0), method="poles")
    assert out["stability"][1]["M_max"] == pytest.approx(ref.M_max, rel=1e-6)
    soft = mwidth.stability_bounds(mwidth.Device(m=d.m, b=d.b),
                                   mwidth.Controller(1e-3, mwidth.Filter.cascade(2, DEFAULTS["f0"]), DEFAULTS["delay"]),
                                   env=mwidth.Environment(me=0.1, be=1.0, ke=10.0), method="poles")
    assert out["stable_all_environments"]["M_max"] == pytest.approx(min(ref.M_max, soft.M_max), rel=1e-6)
    for bad in ("hard", "1:2", "1:-2:3", "a:b:c"):
        r = run_cli("analyze", "--env", bad, "--json")
        assert r.returncode == 2 and r.stderr.startswith("mwidth analyze: --env") and len(r.stderr.splitlines()) == 1


def test_text_writes_mass_ratios_as_times_m() -> None:
    r = run_cli("analyze", "--no-png")
    out = r.stdout
    d = mwidth.device("phantom-l2")
    Mq = mwidth.noise_free_mass(mwidth.Device(m=1.0, b=0.0, c=d.c, delta=d.delta),
                                mwidth.Controller(1e-3, mwidth.Filter.cascade(2, DEFAULTS["f0"])))
    assert f"({Mq / d.m:.2f} × m)" in out
    # every ratio to the device mass is "<number> × m"; no bare "<number> m" ratio is left
    assert out.count(" × m ..") == 4 and not re.search(r"\d m( \.\.|\))", out)


def _negative_zeros(v, path="") -> list:
    if isinstance(v, dict):
        return [p for k, x in v.items() for p in _negative_zeros(x, f"{path}.{k}")]
    if isinstance(v, list):
        return [p for i, x in enumerate(v) for p in _negative_zeros(x, f"{path}[{i}]")]
    return [path] if isinstance(v, float) and v == 0.0 and math.copysign(1.0, v) < 0 else []


def test_no_negative_zero_in_json() -> None:
    # b = 0: the library's passive range is (-0.0, 0.0) (eq. 11 with no damping)
    assert math.copysign(1.0, mwidth.passivity_bounds(mwidth.Device(m=1.0, b=0.0),
                                                      mwidth.Controller(1e-3, mwidth.Filter.cascade(1, 20.0))).M_min) < 0
    r = run_cli("passivity", "--b", "0", "--T", "1e-3", "--n", "1", "--f0", "20", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["M_min"] == 0.0 and "-0.0" not in r.stdout
    for args in (["analyze", "--m", "0.1", "--b", "0", "--c", "0", "--delta", "1e-5", "--n", "1", "--json"],
                 ["accuracy", "--m", "0.1", "--b", "0", "--T", "1e-3", "--n", "0", "--M", "-0.0", "--freq", "1",
                  "--json"]):
        r = run_cli(*args)
        assert r.returncode == 0, r.stderr
        assert _negative_zeros(json.loads(r.stdout)) == []
