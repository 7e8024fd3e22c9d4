# SPDX-License-Identifier: BSD-3-Clause
"""The renderer options of the CLI (Z-Width): passivity and bounds with
--vary, noise, accuracy, limit-cycle and simulate with --renderer / --K /
--B / --Kc / --Bc, against Colgate and Schenkel's closed form, the Python API
(itself checked against an independent state matrix in test_renderer.py)
and the commands without the options."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import mwidth
from cli_inproc import run_cli
from mwidth import Controller, Filter, Renderer

CTL = ["--T", "1e-3", "--n", "2", "--f0", "25"]


def cli_json(*args: str) -> dict:
    r = run_cli(*args, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


@pytest.mark.parametrize("b,B,K", [(0.13, 0.02, 30.0), (0.5, -0.1, 200.0), (0.01, 0.0, 1.0)])
def test_passivity_vary_is_colgate_schenkel(b, B, K):
    for T in ("1e-3", "2e-4"):
        out = cli_json("passivity", "--b", str(b), "--T", T, "--n", "2", "--f0", "25", "--B", str(B), "--vary", "K")
        assert out["vary"] == "K" and out["min"] == 0.0       # a negative spring is not passive
        assert out["max"] == pytest.approx(2 * (b - abs(B)) / float(T), rel=1e-12)
        out = cli_json("passivity", "--b", str(b), "--T", T, "--n", "2", "--f0", "25", "--K", str(K), "--vary", "B")
        lim = b - K * float(T) / 2
        assert out["max"] == pytest.approx(lim, rel=1e-12) and out["min"] == pytest.approx(-lim, rel=1e-12)


def test_bounds_vary_M_without_spring_keeps_todays_keys():
    base = ["bounds", "--device", "phantom-l2", *CTL, "--delay", "1", "--env", "soft"]
    old = cli_json(*base)
    new = cli_json(*base, "--vary", "M", "--M", "0.1")
    for k in ("M_min", "M_max", "omega_star_pos", "omega_star_neg"):
        assert new[k] == old[k]
    assert (new["min"], new["max"]) == (old["M_min"], old["M_max"]) and new["vary"] == "M"


@pytest.mark.parametrize("vary", ["K", "B", "M"])
def test_bounds_direct_equals_the_api(vary):
    out = cli_json("bounds", "--device", "phantom-l2", *CTL, "--delay", "1", "--env", "medium",
                   "--K", "20", "--B", "0.05", "--M", "0.05", "--vary", vary)
    r = mwidth.stability_bounds(mwidth.device("phantom-l2"), Controller(1e-3, Filter.cascade(2, 25.0), 1,
                                renderer=Renderer.direct(20.0, 0.05, 0.05)), mwidth.environment("medium"),
                                vary=vary)
    assert (out["min"], out["max"]) == (r.min, r.max) and out["given_ok"] == r.given_ok
    assert out["renderer"] == {"kind": "direct", "K": 20.0, "B": 0.05, "M": 0.05} and out["model"] == "discrete"


@pytest.mark.parametrize("vary,name", [("M", "Mp"), ("K", "Kc"), ("B", "Bc")])
def test_bounds_indirect_names_the_proxy_parameters(vary, name):
    out = cli_json("bounds", "--device", "phantom-l2", *CTL, "--delay", "1", "--renderer", "indirect",
                   "--M", "0.2", "--Kc", "500", "--Bc", "0.5", "--vary", vary)
    r = mwidth.stability_bounds(mwidth.device("phantom-l2"), Controller(1e-3, Filter.cascade(2, 25.0), 1,
                                renderer=Renderer.indirect(0.2, 500.0, 0.5)), vary=vary)
    assert out["vary"] == name and (out["min"], out["max"]) == (r.min, r.max)
    # inside the range the closed loop is stable, past its top it is not (the API's radius)
    ctl = Controller(1e-3, Filter.cascade(2, 25.0), 1)
    p = dict(Mp=0.2, Kc=500.0, Bc=0.5)
    p[name] = out["max"] * 1.01
    assert mwidth.closed_loop_radius(mwidth.device("phantom-l2"), ctl.with_renderer(Renderer.indirect(**p))) > 1.0


def test_noise_accuracy_limit_cycle_simulate_take_the_renderer():
    d = mwidth.device("phantom-l2")
    ctl = Controller(1e-3, Filter.cascade(2, 25.0), 1)
    r = Renderer.indirect(0.2, 90.0, 0.05)
    out = cli_json("noise", "--c", str(d.c), "--delta", str(d.delta), *CTL, "--renderer", "indirect",
                   "--M", "0.2", "--Kc", "90", "--Bc", "0.05")
    n = mwidth.noise(d, Controller(1e-3, Filter.cascade(2, 25.0), 0, renderer=r))
    assert out["quantization_force"] == n.force and out["noise_free"] == n.noise_free
    out = cli_json("accuracy", "--device", "phantom-l2", *CTL, "--delay", "1", "--M", "0.2",
                   "--renderer", "indirect", "--Kc", "90", "--Bc", "0.05", "--freq", "1")
    EM = mwidth.effective_impedance(2 * math.pi * 1.0, d, ctl.with_renderer(r))["EM"]
    assert out["effective_mass"] == pytest.approx(float(EM), rel=1e-12)
    out = cli_json("limit-cycle", "--device", "phantom-l2", *CTL, "--delay", "1", "--M", "0.3", "--K", "0")
    ref = mwidth.limit_cycle(d, Controller(1e-3, Filter.cascade(2, 25.0), 1, M=0.3), model="discrete")
    assert out["frequency_hz"] == pytest.approx(ref.frequency_hz, rel=1e-9)
    out = cli_json("simulate", "--device", "phantom-l2", *CTL, "--delay", "1", "--M", "0.2", "--renderer",
                   "indirect", "--Kc", "90", "--Bc", "0.05", "--impulse", "0.01", "--duration", "2")
    sim = mwidth.simulate(d, Controller(1e-3, Filter.cascade(2, 25.0), 1, M=0.0), duration=2.0,
                          excitation=mwidth.Impulse(0.01, 2e-3, 0.01), renderer="indirect", Mp=0.2, Kc=90.0, Bc=0.05)
    assert out["x_abs_max"] == float(np.abs(sim.x).max()) and out["renderer"]["kind"] == "indirect"


@pytest.mark.parametrize("argv,option", [
    (["--renderer", "indirect", "--M", "0", "--Kc", "10"], "--M"),
    (["--renderer", "indirect", "--M", "-1", "--Kc", "10"], "--M"),
    (["--renderer", "indirect", "--M", "0.1", "--Kc", "0"], "--Kc"),
    (["--renderer", "indirect", "--M", "0.1", "--Kc", "-5"], "--Kc"),
    (["--renderer", "indirect", "--M", "0.1", "--Kc", "nan"], "--Kc"),
    (["--renderer", "indirect", "--M", "0.1"], "--Kc"),
    (["--renderer", "indirect", "--M", "0.1", "--Kc", "10", "--Bc", "-1"], "--Bc"),
    (["--K", "inf"], "--K"),
    (["--B", "nan"], "--B"),
    (["--Kc", "10"], "--Kc"),
    (["--renderer", "indirect", "--M", "0.1", "--Kc", "10", "--K", "3"], "--K"),
    (["--vary", "Q"], "--vary"),
])
def test_bad_renderer_values_exit_2_naming_the_option(argv, option):
    r = run_cli("bounds", "--device", "phantom-l2", *CTL, *argv)
    assert r.returncode == 2
    assert option in r.stderr and "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_continuous_model_is_refused_with_a_renderer():
    r = run_cli("bounds", "--device", "phantom-l2", *CTL, "--model", "continuous", "--K", "10")
    assert r.returncode == 2 and "--model" in r.stderr
