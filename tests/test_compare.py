# SPDX-License-Identifier: BSD-3-Clause
"""mwidth compare: its numbers are the underlying analyses', the coupling rule
gives the stiffest passive coupling (checked against an independent
evaluation of eq. 11 on renderer.h's C(z)), the simulated confirmation
agrees with the linear verdict on stable and unstable cases, and the CLI's
contract (bad values exit 2 naming the option; the indirect renderer is not
applicable to an added mass <= 0)."""
from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

import mwidth
from cli_inproc import run_cli
from mwidth import Renderer
from mwidth.compare import (BC_FRACTIONS, FREQS_HZ, IMPULSE, DURATION, compare, coupling_rule,
                            default_controller, passive_kc_limit)
from mwidth.experiments import classify

PHANTOM = mwidth.device("phantom-l2")
ENVS = [(n, mwidth.environment(n)) for n in mwidth.environment_names()]
CTL = default_controller()


@pytest.fixture(scope="module")
def phantom_03():
    return compare(PHANTOM, ENVS, 0.3, CTL)


def test_default_controller_is_the_daemons() -> None:
    assert (CTL.T, CTL.filter.order, CTL.filter.f0, CTL.delay) == (1e-3, 2, 30.0, 1)


@pytest.mark.parametrize("kind", ["direct", "indirect"])
def test_numbers_are_the_apis(phantom_03, kind: str) -> None:
    s = phantom_03[kind]
    M = 0.3
    r = Renderer.direct(M=M) if kind == "direct" else Renderer.indirect(M, s["coupling"]["Kc"], s["coupling"]["Bc"])
    rg = [mwidth.stability_bounds(PHANTOM, CTL.with_renderer(r), e, vary="M") for _, e in ENVS]
    st = s["stable_range"]
    assert st["min"] == max(x.min for x in rg) and st["max"] == min(x.max for x in rg)
    assert [p["stable"] for p in st["per_env"]] == [x.given_ok for x in rg]
    mu = phantom_03["margin"]
    assert st["allowed_min"] == pytest.approx(st["min"] + mu * abs(st["min"]), rel=1e-15)
    if math.isfinite(st["max"]):
        assert st["allowed_max"] == pytest.approx(st["max"] * (1 - mu), rel=1e-15)
    assert st["inside"] == (all(x.given_ok for x in rg) and st["allowed_min"] <= M <= st["allowed_max"])
    assert s["noise"] == mwidth.noise(PHANTOM, CTL.with_renderer(r)).as_dict() | (
        {"noise_free_limit": s["noise"]["noise_free_limit"]} if kind == "direct" else {})
    eff = mwidth.effective_impedance(2 * np.pi * np.array(FREQS_HZ), PHANTOM, CTL.with_renderer(r))
    em, ed = eff["EM"], eff["ED"]
    assert [a["effective_mass"] for a in s["accuracy"]["at"]] == list(em)
    assert [a["effective_damping"] for a in s["accuracy"]["at"]] == list(ed)
    assert s["accuracy"]["ideal_mass"] == PHANTOM.m + M


def test_direct_noise_is_eq37(phantom_03) -> None:
    """||C||_1 of the direct renderer is |M| ||D H^n||_1 (the closed form of norm.h)."""
    no = phantom_03["direct"]["noise"]
    l1 = 0.3 * mwidth.l1_norm(CTL)
    assert no["l1"] == pytest.approx(l1, rel=1e-9)
    assert no["margin"] == pytest.approx(PHANTOM.c - 0.5 * PHANTOM.delta * l1, rel=1e-9)
    assert no["noise_free_limit"] == pytest.approx(2 * PHANTOM.c / (PHANTOM.delta * l1 / 0.3), rel=1e-9)
    assert no["noise_free"] == (0.3 <= no["noise_free_limit"])


def passivity_rhs(device, Mp: float, Kc: float, Bc: float, T: float, k: int, th: np.ndarray) -> np.ndarray:
    """Eq. 11's right side (T/2)/(1 - cos th) Re{(1 - e^{-j th}) C e^{-j k th}} with
    renderer.h's C(z) of the indirect renderer, written out here independently."""
    z = np.exp(1j * th)
    C = Mp * (z - 1) ** 2 * (Kc * T * z + Bc * (z - 1)) / (T * z * (Mp * (z - 1) ** 2 + Bc * T * (z - 1) + Kc * T * T * z))
    return (T / 2) / (1 - np.cos(th)) * np.real((1 - np.exp(-1j * th)) * C * np.exp(-1j * k * th))


TH = np.concatenate([np.geomspace(1e-5, 0.01, 400), np.linspace(0.01, np.pi, 20000)])


@pytest.mark.slow
@pytest.mark.parametrize("name,Mp", [("phantom-l2", 0.05), ("phantom-l2", 1.0), ("small", 0.02), ("large", 2.0)])
def test_coupling_rule_is_the_stiffest_passive(name: str, Mp: float) -> None:
    d = mwidth.device(name)
    c = coupling_rule(d, CTL, Mp)
    assert c.Kc_source == c.Bc_source == "rule" and c.passive
    assert c.Kc == pytest.approx(0.9 * c.Kc_pass, rel=1e-15)
    assert any(c.Bc == pytest.approx(f * d.b, rel=1e-12) for f in BC_FRACTIONS)
    # passive by the engine, and by an independent evaluation of eq. 11
    assert mwidth.passivity_bounds(d, CTL.with_renderer(Renderer.indirect(Mp, c.Kc, c.Bc)), vary="Kc").given_ok
    assert passivity_rhs(d, Mp, c.Kc, c.Bc, CTL.T, CTL.delay, TH).max() < d.b
    # the limit is the edge: just above it eq. 11 fails (engine: to its bisection's 1e-9, here at 1 %)
    above = CTL.with_renderer(Renderer.indirect(Mp, c.Kc_pass * (1 + 1e-9), c.Bc))
    below = CTL.with_renderer(Renderer.indirect(Mp, c.Kc_pass * (1 - 1e-9), c.Bc))
    assert not mwidth.passivity_bounds(d, above, vary="Kc").given_ok
    assert mwidth.passivity_bounds(d, below, vary="Kc").given_ok
    assert passivity_rhs(d, Mp, c.Kc_pass * 1.01, c.Bc, CTL.T, CTL.delay, TH).max() > d.b
    assert passivity_rhs(d, Mp, c.Kc_pass * 0.99, c.Bc, CTL.T, CTL.delay, TH).max() < d.b
    # the stiffest over Bc to the rule's resolution: a grid five times finer gains < 2 %
    fine = max(passive_kc_limit(d, CTL, Mp, f * d.b) for f in np.arange(0.01, 0.995, 0.01))
    assert c.Kc_pass >= fine / 1.02
    assert all(passive_kc_limit(d, CTL, Mp, f * d.b) <= c.Kc_pass for f in BC_FRACTIONS)


def test_coupling_overrides() -> None:
    c = coupling_rule(PHANTOM, CTL, 0.1, Bc=0.02)
    assert c.Bc == 0.02 and c.Bc_source == "given" and c.Kc == pytest.approx(0.9 * passive_kc_limit(PHANTOM, CTL, 0.1, 0.02))
    c = coupling_rule(PHANTOM, CTL, 0.1, Kc=500.0)
    assert c.Kc == 500.0 and c.Kc_source == "given" and c.Bc_source == "rule" and not c.passive
    r = compare(PHANTOM, ENVS, 0.1, CTL, Kc=500.0, Bc=0.01, simulate_runs=False)
    assert r["indirect"]["renderer"] == {"kind": "indirect", "Mp": 0.1, "Kc": 500.0, "Bc": 0.01}


def _sim_class(r: Renderer, env):
    kw = {} if r.kind == "direct" else {"renderer": "indirect", "Mp": r.Mp, "Kc": r.Kc, "Bc": r.Bc}
    res = mwidth.simulate(PHANTOM, replace(CTL, M=r.M if r.kind == "direct" else 0.0), env,
                          excitation=IMPULSE, duration=DURATION, quantize=True, **kw)
    return classify(res, impulse_end=IMPULSE.t_start + IMPULSE.width, quantum=PHANTOM.delta).cls, res


@pytest.mark.parametrize("M,stable", [(0.3, True), (1.45, False)])
def test_direct_simulation_agrees_with_the_linear_verdict(M: float, stable: bool) -> None:
    none = [ENVS[0]]
    M_max = mwidth.stability_bounds(PHANTOM, CTL.with_renderer(Renderer.direct(M=0.0)), vary="M").max
    assert (M < M_max) == stable          # 1.45 kg is twice the uncoupled M_max
    s = compare(PHANTOM, none, M, CTL)["direct"]["simulation"][0]
    assert s["linear_stable"] == stable and s["stable"] == stable and s["agrees"]
    cls, res = _sim_class(Renderer.direct(M=M), none[0][1])
    assert s["class"] == cls and s["F_peak"] == np.abs(res.F_a).max()
    assert (cls == "unstable") == (not stable)


def test_indirect_simulation_agrees_with_the_linear_verdict() -> None:
    none = [ENVS[0]]
    s = compare(PHANTOM, none, 0.3, CTL)["indirect"]
    assert s["simulation"][0]["linear_stable"] and s["simulation"][0]["stable"]
    # a proxy too light for its coupling: semi-implicit Euler of Mp on Kc diverges (Kc T^2/Mp = 10 > 4)
    bad = compare(PHANTOM, none, 0.01, CTL, Kc=1e5, Bc=0.0)["indirect"]
    assert not bad["coupling"]["passive"] and not bad["stable_range"]["per_env"][0]["stable"]
    assert mwidth.closed_loop_radius(PHANTOM, CTL.with_renderer(Renderer.indirect(0.01, 1e5, 0.0))) > 1.0
    sim = bad["simulation"][0]
    assert not sim["linear_stable"] and not sim["stable"] and sim["agrees"]


@pytest.mark.parametrize("M", ["-0.05", "0"])
def test_indirect_not_applicable_to_mass_compensation(M: str) -> None:
    r = run_cli("compare", "--device", "phantom-l2", "--added-mass", M, "--no-simulate", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["indirect"]["applicable"] is False and "mass compensation" in out["indirect"]["reason"]
    assert out["direct"]["applicable"] is True and out["direct"]["renderer"]["M"] == float(M)
    t = run_cli("compare", "--device", "phantom-l2", "--added-mass", M, "--no-simulate")
    assert "indirect: not applicable" in t.stdout


def test_json_contract() -> None:
    r = run_cli("compare", "--device", "phantom-l2", "--env", "none,rigid", "--added-mass", "0.1", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["schema"] == "mwidth/1" and out["envs"] == ["none", "rigid"] and out["model"] == "discrete"
    for kind in ("direct", "indirect"):
        s = out[kind]
        assert set(s) >= {"applicable", "renderer", "stable_range", "noise", "accuracy", "simulation"}
        assert [a["freq_hz"] for a in s["accuracy"]["at"]] == [1.0, 3.0, 10.0, 30.0]
        assert [x["env"] for x in s["simulation"]] == ["none", "rigid"]
    assert out["indirect"]["stable_range"]["vary"] == "Mp" and out["indirect"]["stable_range"]["max"] is None
    assert out["indirect"]["coupling"]["Kc_source"] == "rule"


@pytest.mark.parametrize("args,option", [
    (["--added-mass", "nan"], "--added-mass"),
    (["--added-mass", "2000"], "--added-mass"),
    (["--added-mass", "0.1", "--Kc", "0"], "--Kc"),
    (["--added-mass", "0.1", "--Kc", "-5"], "--Kc"),
    (["--added-mass", "0.1", "--Bc", "-1e-3"], "--Bc"),
    (["--added-mass", "0.1", "--Bc", "inf"], "--Bc"),
    (["--added-mass", "0.1", "--margin", "1"], "--margin"),
    (["--added-mass", "0.1", "--env", "none,bogus"], "--env"),
    (["--added-mass", "0.1", "--f0", "600"], "--f0"),
    ([], "--added-mass"),
])
def test_bad_values_exit_2_naming_the_option(args: list, option: str) -> None:
    r = run_cli("compare", "--device", "phantom-l2", *args)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and r.stdout == "" and len(lines) == 1, r.stderr
    assert lines[0].startswith("mwidth compare: ") and option in lines[0]


# ---- the README's "Direct or indirect?" claims, measured ----------------------

# the Phantom in the fast suite; the three Table III presets (the same
# claims, ~3 s each) in the slow one
@pytest.mark.parametrize("name", ["phantom-l2"] + [pytest.param(n, marks=pytest.mark.slow)
                                                   for n in ("small", "medium", "large")])
def test_readme_direct_or_indirect(name: str) -> None:
    d = mwidth.device(name)
    r = {k: compare(d, ENVS, k * d.m, CTL, simulate_runs=False) for k in (0.5, 1.0, 3.0, 10.0)}
    for k, x in r.items():
        # the passive coupling is stable in every environment at every positive added mass
        assert x["indirect"]["stable_range"]["inside"] and x["indirect"]["coupling"]["passive"]
        # the direct renderer to 3 m, not at 10 m (its M_max is 7.7 m uncoupled)
        assert x["direct"]["stable_range"]["inside"] == (k < 10)
        # direct: E_M within 10 % of m + M at 3 Hz; indirect: not from 3 m on
        assert abs(x["direct"]["accuracy"]["at"][1]["mass_error"]) <= 0.1
        if k >= 3:
            assert abs(x["indirect"]["accuracy"]["at"][1]["mass_error"]) > 0.1
            # the coupling's quantization force is the smaller one for heavy proxies
            assert x["indirect"]["noise"]["quantization_force"] < x["direct"]["noise"]["quantization_force"]
    assert r[0.5]["indirect"]["noise"]["quantization_force"] > r[0.5]["direct"]["noise"]["quantization_force"]


@pytest.mark.slow
def test_readme_phantom_noise_and_accuracy_limits() -> None:
    one = [ENVS[0]]
    at = lambda k: compare(PHANTOM, one, k * PHANTOM.m, CTL, simulate_runs=False)  # noqa: E731
    lo, hi = at(0.34), at(0.36)             # the coupling's noise-free limit: 0.35 m (direct: 0.65 m)
    assert lo["indirect"]["noise"]["noise_free"] and not hi["indirect"]["noise"]["noise_free"]
    assert lo["direct"]["noise"]["noise_free_limit"] == pytest.approx(0.0610, abs=5e-5)
    a, b = at(0.55), at(0.6)                # the coupling within 10 % at 3 Hz to 0.55 m
    assert abs(a["indirect"]["accuracy"]["at"][1]["mass_error"]) <= 0.1 < abs(b["indirect"]["accuracy"]["at"][1]["mass_error"])
    a, b = at(0.4), at(0.45)                # direct within 10 % at 10 Hz to 0.4 m
    assert abs(a["direct"]["accuracy"]["at"][2]["mass_error"]) <= 0.1 < abs(b["direct"]["accuracy"]["at"][2]["mass_error"])


def test_readme_simulation_beyond_the_linear_analysis() -> None:
    """Large device (c = 0) at M = 5 kg in the medium environment: linearly stable
    (M_max = 5.48 kg there), but the quantization force ((delta/2)||C||_1 = 9.0 N)
    saturates the 10 N actuator and the detector calls it unstable; with 1000 N it
    is a sustained limit cycle."""
    d, med = mwidth.device("large"), [ENVS[2]]
    r = compare(d, med, 5.0, CTL)["direct"]
    assert r["stable_range"]["per_env"][0]["stable"] and r["stable_range"]["max"] == pytest.approx(5.48, abs=0.01)
    assert r["noise"]["quantization_force"] == pytest.approx(9.01, abs=0.01)
    s = r["simulation"][0]
    assert not s["stable"] and not s["agrees"] and s["class"] == "unstable" and s["saturated_samples"] > 0
    s = compare(d, med, 5.0, CTL, F_max=1000.0)["direct"]["simulation"][0]
    assert s["stable"] and s["class"] == "limit_cycle" and s["saturated_samples"] == 0


def test_readme_daemon_envelope_on_a_passive_coupling() -> None:
    """Small device (c = 0), 0.5 kg proxy, no environment: passive and linearly
    stable; the device-proxy mode (sqrt(Kc/Mp)/2 pi = 1.35 Hz) rings on, by
    more than 5 mm, but the renderer generates no energy and nothing grows:
    the daemon's detector lets it run."""
    d = mwidth.device("small")
    r = compare(d, [ENVS[0]], 0.5, CTL)["indirect"]
    assert r["coupling"]["passive"] and r["coupling_resonance_hz"] == pytest.approx(1.35, abs=0.01)
    s = r["simulation"][0]
    assert s["linear_stable"] and s["stable"] and s["class"] == "limit_cycle" and s["daemon_stop"] is None


TABLE = [("phantom-l2", (-0.5, 0.5, 1, 3, 10)), ("small", (0.5, 3, 10)), ("medium", (0.5, 3, 10)),
         ("large", (0.5, 3, 10))]


@pytest.mark.slow
def test_readme_table_simulation_agrees_but_once() -> None:
    disagree = []
    for name, ks in TABLE:
        d = mwidth.device(name)
        for k in ks:
            r = compare(d, ENVS, k * d.m, CTL)
            for kind in ("direct", "indirect"):
                if r[kind]["applicable"]:
                    disagree += [(name, k, kind, s["env"]) for s in r[kind]["simulation"] if not s["agrees"]]
            if r["indirect"]["applicable"]:     # the rule's Bc is 0.4 b, its Kc near 0.9 * 0.8 b/T
                c = r["indirect"]["coupling"]
                assert c["Bc"] == pytest.approx(0.4 * d.b, rel=1e-12)
                assert c["Kc_passive_limit"] == pytest.approx(0.8 * d.b / CTL.T, rel=0.01)
    assert disagree == [("large", 10, "direct", "medium")]


def test_readme_phantom_coupling_numbers() -> None:
    r = compare(PHANTOM, ENVS, PHANTOM.m, CTL, simulate_runs=False)["indirect"]
    c = r["coupling"]
    assert c["Kc_passive_limit"] == pytest.approx(103.8, abs=0.05) and c["Kc"] == pytest.approx(93.5, abs=0.05)
    assert r["coupling_resonance_hz"] == pytest.approx(5.0, abs=0.05)
    assert r["stable_range"]["min"] == pytest.approx(c["Kc"] * CTL.T ** 2 / 2, rel=0.1)
    r3 = compare(PHANTOM, ENVS, 3 * PHANTOM.m, CTL, simulate_runs=False)["indirect"]
    assert r3["coupling_resonance_hz"] == pytest.approx(2.9, abs=0.05)
    assert r3["accuracy"]["at"][1]["effective_mass"] == pytest.approx(-3.8, abs=0.05)
    one = [ENVS[0]]
    a, b = (compare(PHANTOM, one, k * PHANTOM.m, CTL, simulate_runs=False)["indirect"] for k in (0.1, 0.15))
    assert abs(a["accuracy"]["at"][2]["mass_error"]) <= 0.1 < abs(b["accuracy"]["at"][2]["mass_error"])


def test_readme_compensation_on_the_phantom() -> None:
    r = compare(PHANTOM, ENVS, -0.5 * PHANTOM.m, CTL)
    st = r["direct"]["stable_range"]
    assert [p["stable"] for p in st["per_env"]] == [True, True, True, False]
    assert [s["stable"] for s in r["direct"]["simulation"]] == [True, True, True, False]
    assert st["min"] == pytest.approx(-0.019, abs=5e-4) and st["per_env"][0]["min"] == pytest.approx(-0.095, abs=5e-4)
