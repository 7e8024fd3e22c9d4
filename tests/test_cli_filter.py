# SPDX-License-Identifier: BSD-3-Clause
"""`--filter butter|bessel|sos:FILE` on the command line: each command's JSON
numbers against a computation in this file that shares no code with the
library: scipy's filter design (butter, bessel: the sections the CLI's
filter should be), scipy's ZOH plant, numpy roots of the closed loop
(tests/test_filter_analysis.py's reference helpers), a long direct sum of
sosfilt for the l1 norm, a dense frequency grid for passivity, eq. (40)
written out for accuracy, and scipy.signal.dlsim of the linear closed loop
for simulate. The Phantom (phantom-l2, Table IV) at T = 1 ms, as the issue's
"done when" asks."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.signal as ss

import mwidth
from cli_inproc import run_cli
from test_filter_analysis import T, boundary, closed_loop, l1_direct

PH = mwidth.device("phantom-l2")
FAMILIES = [("butter", 2, 25.0), ("bessel", 2, 25.0), ("butter", 4, 40.0), ("bessel", 3, 15.0)]
IDS = [f"{k}{n}-{f:g}Hz" for k, n, f in FAMILIES]


def sections(kind: str, order: int, f0: float) -> np.ndarray:
    if kind == "butter":
        return ss.butter(order, f0, fs=1.0 / T, output="sos")
    return ss.bessel(order, f0, norm="phase", fs=1.0 / T, output="sos")


def cli_json(*argv: str) -> dict:
    r = run_cli(*argv, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def loop_args(kind: str, order: int, f0: float) -> list[str]:
    return ["--T", str(T), "--n", str(order), "--f0", str(f0), "--filter", kind]


@pytest.mark.parametrize("kind,order,f0", FAMILIES, ids=IDS)
@pytest.mark.parametrize("env,delay", [("none", 0), ("soft", 1), ("rigid", 1)])
def test_bounds_are_the_closed_loop_poles(kind, order, f0, env, delay):
    d = cli_json("bounds", "--device", "phantom-l2", "--env", env, "--delay", str(delay),
                 *loop_args(kind, order, f0))
    assert d["filter"] == {"kind": kind, "order": order, "f0": f0}
    e = mwidth.environment(env)
    num, den = closed_loop(PH.m, PH.b, e.me, e.be, e.ke, sections(kind, order, f0), delay)
    for key, sign in (("M_min", -1.0), ("M_max", 1.0)):
        ref = boundary(num, den, sign)
        got = d[key]
        if math.isinf(ref):
            assert got is None
        else:
            assert got == pytest.approx(ref, rel=1e-7), (key, got, ref)


def test_issue_done_when_bounds_command():
    # the exact command of the issue
    d = cli_json("bounds", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25",
                 "--filter", "butter")
    num, den = closed_loop(PH.m, PH.b, 0.0, 0.0, 0.0, sections("butter", 2, 25.0), 0)
    assert d["M_max"] == pytest.approx(boundary(num, den, 1.0), rel=1e-7)
    assert d["M_min"] == pytest.approx(boundary(num, den, -1.0), rel=1e-7)


@pytest.mark.parametrize("kind,order,f0", FAMILIES, ids=IDS)
def test_noise_is_eq37_of_a_long_direct_sum(kind, order, f0):
    d = cli_json("noise", "--c", str(PH.c), "--delta", str(PH.delta), *loop_args(kind, order, f0))
    l1 = l1_direct(sections(kind, order, f0))
    assert d["l1_norm"] == pytest.approx(l1, rel=1e-9)
    assert d["M_max"] == pytest.approx(2 * PH.c / (PH.delta * l1), rel=1e-9)
    assert d["filter"]["kind"] == kind


def passive_range(sos: np.ndarray, b: float, delay: int = 0) -> tuple[float, float]:
    """Eq. (11) on a dense grid: passive iff b > M R(theta) for all theta,
    R = T/(2(1 - cos theta)) Re{(1 - e^{-j theta}) C(e^{j theta})}, C = D H z^-k (M = 1 kg)."""
    th = np.linspace(1e-6, math.pi, 400001)
    z = np.exp(1j * th)
    _, H = ss.sosfreqz(sos, worN=th)
    C = (1 - 1 / z) ** 2 / T**2 * H * z ** (-delay)
    R = T / (2 * (1 - np.cos(th))) * np.real((1 - 1 / z) * C)
    hi = b / R.max() if R.max() > 0 else math.inf
    lo = -b / (-R).max() if (-R).max() > 0 else -math.inf
    return lo, hi


@pytest.mark.parametrize("kind,order,f0", FAMILIES, ids=IDS)
def test_passivity_against_a_dense_grid(kind, order, f0):
    d = cli_json("passivity", "--b", str(PH.b), *loop_args(kind, order, f0))
    lo, hi = passive_range(sections(kind, order, f0), PH.b)
    assert d["M_max"] == pytest.approx(hi, rel=1e-5)
    assert d["M_min"] == pytest.approx(lo, rel=1e-5)
    assert d["m_width"] == pytest.approx(hi - lo, rel=1e-5)


@pytest.mark.parametrize("kind,order,f0", FAMILIES, ids=IDS)
@pytest.mark.parametrize("M,freq,delay", [(0.1, 5.0, 1), (-0.03, 30.0, 0)])
def test_accuracy_is_eq40_written_out(kind, order, f0, M, freq, delay):
    e = mwidth.environment("soft")
    sos = sections(kind, order, f0)
    w = 2 * math.pi * freq
    s = 1j * w
    base = (PH.m + e.me) * s + (PH.b + e.be) + e.ke / s
    # discrete model: the sampled law D H z^-k behind a zero-order hold
    th = w * T
    z = np.exp(1j * th)
    _, H = ss.sosfreqz(sos, worN=[th])
    ctrl = (1 - 1 / z) ** 2 / T**2 * H[0] * z**-delay * (1 - 1 / z) / (1j * th)
    Z_disc = base + M * ctrl / s
    # continuous model (eq. 40): the analog prototype the bilinear design maps,
    # the Tustin double derivative and the half-sample hold as a delay
    wp = 2.0 / T * math.tan(math.pi * f0 * T)
    ba = ss.butter(order, wp, analog=True) if kind == "butter" else ss.bessel(order, wp, norm="phase", analog=True)
    Ha = np.polyval(ba[0], s) / np.polyval(ba[1], s)
    D = 4 * s**2 / (s * T + 2) ** 2
    Z_cont = base + M * D * Ha * np.exp(-s * (delay + 0.5) * T) / s
    for model, Z in (("discrete", Z_disc), ("continuous", Z_cont)):
        d = cli_json("accuracy", "--device", "phantom-l2", "--env", "soft", "--delay", str(delay),
                     "--M", str(M), "--freq", str(freq), "--model", model, *loop_args(kind, order, f0))
        assert d["effective_mass"] == pytest.approx(Z.imag / w, rel=1e-9), model
        assert d["effective_damping"] == pytest.approx(Z.real, rel=1e-9, abs=1e-12), model


@pytest.mark.parametrize("kind,order,f0", FAMILIES, ids=IDS)
def test_limit_cycle_sits_on_the_phase_crossover(kind, order, f0):
    # eq. (27) on the sampled loop: N(A) = 2/(pi A) on A < 1 and M N(A) = M_i,
    # M_i = -1/Lbar(w) the independent boundary gain where Lbar is real
    sos = sections(kind, order, f0)
    num, den = closed_loop(PH.m, PH.b, 0.0, 0.0, 0.0, sos, 1)
    M_max = boundary(num, den, 1.0)
    M = 0.9 * M_max
    d = cli_json("limit-cycle", "--device", "phantom-l2", "--delay", "1", "--M", repr(M),
                 "--model", "discrete", *loop_args(kind, order, f0))
    assert d["limit_cycle"] is True
    zz = np.exp(2j * math.pi * d["frequency_hz"] * T)
    L = np.polyval(num, zz) / np.polyval(den, zz)
    assert abs(L.imag) < 1e-7 * abs(L.real) and -1.0 / L.real == pytest.approx(M_max, rel=1e-7)
    # the predicted cycle is one of the listed intersections (others lie on
    # other phase crossovers, with their own M_i)
    first = next(x for x in d["intersections"] if x["frequency_hz"] == d["frequency_hz"] and x["stable"])
    assert first["M_i"] == pytest.approx(M_max, rel=1e-7)
    assert first["A"] == pytest.approx(2 * M / (math.pi * M_max), rel=1e-7)
    assert d["amplitude_m"] == pytest.approx(first["A"] * PH.delta, rel=1e-9)


@pytest.mark.parametrize("kind,order,f0", FAMILIES, ids=IDS)
@pytest.mark.parametrize("delay", [0, 1])
def test_simulate_is_dlsim_of_the_linear_loop(tmp_path, kind, order, f0, delay):
    """No friction, no quantizer (--c 0 --no-quantize), no force limit: the
    sampled hybrid model is the linear loop x/F_e = G / (1 + M G D H z^-k)."""
    csv = tmp_path / "run.csv"
    M = 0.05
    d = cli_json("simulate", "--device", "phantom-l2", "--c", "0", "--env", "soft", "--delay", str(delay),
                 "--M", str(M), "--F-max", "1e9", "--no-quantize", "--impulse", "0.01", "--width", "0.02",
                 "--duration", "0.6", "--csv", str(csv), *loop_args(kind, order, f0))
    assert d["diverged_at"] is None and d["filter"]["kind"] == kind
    cols = np.loadtxt(csv, delimiter=",", skiprows=1)
    x, Fe = cols[:, 1], cols[:, 5]
    e = mwidth.environment("soft")
    num, den = closed_loop(PH.m, PH.b, e.me, e.be, e.ke, sections(kind, order, f0), delay)
    gn, gd, _ = ss.cont2discrete(([1.0], [PH.m + e.me, PH.b + e.be, e.ke]), T, method="zoh")
    gn = np.trim_zeros(np.ravel(gn), "f")
    rest = np.polydiv(den, np.ravel(gd))[0]        # ke > 0: no pole at z = 1 was cancelled
    _, y = ss.dlsim((np.polymul(gn, rest), np.polyadd(den, M * num), T), Fe)
    y = y.ravel()
    assert np.abs(y).max() > 1e-4
    assert np.max(np.abs(x - y)) <= 1e-7 * np.abs(y).max()
    assert d["x_abs_max"] == pytest.approx(np.abs(y).max(), rel=1e-7)
    assert d["x_final"] == pytest.approx(y[-1], rel=1e-6, abs=1e-9 * np.abs(y).max())


@pytest.mark.parametrize("kind", ["butter", "bessel"])
def test_sweep_finds_the_pole_boundary_within_one_step(kind):
    # the linear hybrid model (no friction, no quantizer): the first M whose
    # impulse response grows is the first step past the closed-loop boundary
    step = 0.02
    d = cli_json("sweep", "--device", "phantom-l2", "--c", "0", "--no-quantize", "--step", str(step),
                 "--limit", "1.5", "--duration", "3", *loop_args(kind, 2, 25.0))
    num, den = closed_loop(PH.m, PH.b, 0.0, 0.0, 0.0, sections(kind, 2, 25.0), 0)
    ref = boundary(num, den, 1.0)
    assert d["filter"]["kind"] == kind
    assert d["M_last_stable"] < ref < d["M_unstable"] <= ref + step * (1 + 1e-9)


@pytest.mark.parametrize("kind", ["butter", "bessel"])
def test_compare_direct_side_is_the_pole_boundary(kind):
    d = cli_json("compare", "--device", "phantom-l2", "--added-mass", "0.05", "--no-simulate",
                 *loop_args(kind, 2, 25.0))
    assert d["controller"]["filter"] == {"kind": kind, "order": 2, "f0": 25.0}
    sos = sections(kind, 2, 25.0)
    for row in d["direct"]["stable_range"]["per_env"]:
        e = mwidth.environment(row["env"])
        num, den = closed_loop(PH.m, PH.b, e.me, e.be, e.ke, sos, 1)       # compare's delay: 1
        assert row["max"] == pytest.approx(boundary(num, den, 1.0), rel=1e-7), row
        assert row["min"] == pytest.approx(boundary(num, den, -1.0), rel=1e-7), row
    assert d["direct"]["noise"]["noise_free_limit"] == pytest.approx(2 * PH.c / (PH.delta * l1_direct(sos)), rel=1e-9)


# ---- sos:FILE ----------------------------------------------------------------

def test_sos_file_forms_agree_with_the_family(tmp_path):
    # butter order 4 as text (whitespace, commas, comments), .npy and .json: the
    # same loop as --filter butter, and the JSON carries the sections
    sos = sections("butter", 4, 25.0)
    txt = tmp_path / "b.sos"
    txt.write_text("# scipy.signal.butter(4, 25, fs=1000, output='sos')\n\n"
                   + "\n".join(", ".join(repr(float(v)) for v in r[:3]) + "  " + " ".join(repr(float(v)) for v in r[3:])
                               + "  # section" for r in sos) + "\n")
    npy, js = tmp_path / "b.npy", tmp_path / "b.json"
    np.save(npy, sos)
    js.write_text(json.dumps(sos.tolist()))
    ref = cli_json("bounds", "--device", "phantom-l2", *loop_args("butter", 4, 25.0))
    for path in (txt, npy, js):
        d = cli_json("bounds", "--device", "phantom-l2", "--T", "1e-3", "--filter", f"sos:{path}")
        assert d["filter"]["kind"] == "sos" and d["filter"]["order"] == 4
        np.testing.assert_allclose(d["filter"]["sections"], sos / sos[:, 3:4], rtol=0, atol=0)
        assert d["M_max"] == pytest.approx(ref["M_max"], rel=1e-9)
        assert d["M_min"] == pytest.approx(ref["M_min"], rel=1e-9)


def test_default_is_the_cascade_and_unnamed():
    # without --filter the JSON is that of earlier releases (no "filter" key);
    # --filter cascade gives the same numbers and names the filter
    plain = cli_json("bounds", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25")
    named = cli_json("bounds", "--device", "phantom-l2", *loop_args("cascade", 2, 25.0))
    assert "filter" not in plain
    assert named.pop("filter") == {"kind": "cascade", "order": 2, "f0": 25.0}
    assert named == plain


def test_analyze_names_the_filter_and_runs_the_gate_on_it():
    d = cli_json("analyze", "--no-png", "--filter", "butter", "--n", "2", "--f0", "25", "--delay", "1")
    assert d["controller"]["filter"] == {"kind": "butter", "order": 2, "f0": 25.0}
    rows = {r["environment"]: r for r in d["stability"]}
    for en, r in rows.items():
        e = mwidth.environment(en)
        num, den = closed_loop(PH.m, PH.b, e.me, e.be, e.ke, sections("butter", 2, 25.0), 1)
        assert r["M_max"] == pytest.approx(boundary(num, den, 1.0), rel=1e-7), en
    # the gate's stable range is the intersection over the environments
    assert d["preflight"]["M_stable"][1] == pytest.approx(min(r["M_max"] for r in rows.values()), rel=1e-9)
    assert d["noise_free_M_max"] == pytest.approx(2 * PH.c / (PH.delta * l1_direct(sections("butter", 2, 25.0))),
                                                  rel=1e-9)
