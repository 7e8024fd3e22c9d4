# SPDX-License-Identifier: BSD-3-Clause
"""Describing function and limit cycles (Sec. V-A, eqs. 26-28) and the accuracy
of the rendered impedance (Sec. VI, eq. 40, Figs. 12-13)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

import mwidth
from cli_inproc import run_cli
from mwidth.accuracy import closed_loop_impedance, effective_impedance
from mwidth.limitcycle import describing_function, limit_cycle
from mwidth.stability import stability_bounds
from values import options, values

PH = mwidth.device("phantom-l2")
LOOP = dict(T=1e-3, n=2, f0=25.0)


def df_numeric(A: float) -> float:
    """First-harmonic gain of q(x) = floor(x) + 1/2 for x = A sin(phi), by quadrature."""
    phi = (np.arange(200000) + 0.5) * (2 * np.pi / 200000)
    y = np.floor(A * np.sin(phi)) + 0.5
    return float(np.sum(y * np.sin(phi)) * (2 * np.pi / 200000) / (np.pi * A))


@pytest.mark.parametrize("A", [0.3, 0.9, 1.5, 2.7, 6.2])
def test_describing_function_eq26(A: float) -> None:
    assert describing_function(A) == pytest.approx(df_numeric(A), rel=1e-4)


def test_describing_function_limits() -> None:
    assert describing_function(0.5) == pytest.approx(4 / np.pi, rel=1e-15)    # relay of +-1/2
    assert describing_function(1e4) == pytest.approx(1.0, rel=1e-3)            # N -> 1
    with pytest.raises(ValueError, match="A must be in"):
        describing_function(0.0)


@pytest.mark.parametrize("M", [0.2, -0.05])
def test_limit_cycle_harmonic_balance(M: float) -> None:
    """The predicted (w, A) satisfies eq. 27, Lbar(jw) M N(A) = -1, with Lbar of
    eq. 23 evaluated here term by term."""
    delta = PH.delta
    r = limit_cycle(*values(LOOP, M=M, delta=delta, m=PH.m, b=PH.b),
                    **options(LOOP))
    assert r.limit_cycle and r.A < 1
    w, T, w0 = 2 * np.pi * r.frequency_hz, 1e-3, 2 * np.pi * 25
    s = 1j * w
    Lbar = 4 * s ** 2 / (s * T + 2) ** 2 / (PH.m * s ** 2 + PH.b * s) * (w0 / (s + w0)) ** 2 * np.exp(-s * T / 2)
    N = 2 / (np.pi * r.A)
    assert Lbar * M * N == pytest.approx(-1.0, abs=1e-9)
    assert r.amplitude_m == pytest.approx(r.A * delta, rel=1e-15)
    # the frequency is the one that limits stability on M's side
    b = stability_bounds(*values(LOOP, m=PH.m, b=PH.b), **options(LOOP),
                         model="continuous")
    assert r.frequency_hz * 2 * np.pi == pytest.approx(b.omega_star_pos if M > 0 else b.omega_star_neg, rel=1e-12)


def test_no_limit_cycle_outside_stable_range() -> None:
    b = stability_bounds(*values(LOOP, m=PH.m, b=PH.b), **options(LOOP),
                         model="continuous")
    r = limit_cycle(*values(LOOP, M=1.1 * b.M_max, delta=PH.delta, m=PH.m, b=PH.b),
                    **options(LOOP))
    assert not r.limit_cycle and not r.loop_stable
    assert not limit_cycle(*values(LOOP, M=0.0, delta=PH.delta, m=PH.m, b=PH.b),
                           **options(LOOP)).limit_cycle


def test_cli_limit_cycle_contract() -> None:
    r = run_cli("limit-cycle", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25",
                "--M", "0.2", "--delta", "52.5e-6", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert {"limit_cycle", "frequency_hz", "amplitude_m"} <= set(out) and out["model"] == "continuous"
    assert out["limit_cycle"] is True and out["amplitude_m"] < 52.5e-6
    r = run_cli("limit-cycle", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25",
                "--M", "50", "--delta", "52.5e-6", "--json")
    out = json.loads(r.stdout)
    assert out["limit_cycle"] is False and out["frequency_hz"] is None and out["amplitude_m"] is None
    r = run_cli("limit-cycle", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25",
                "--M", "0.2", "--delta", "0", "--json")
    assert r.returncode == 2 and "delta must be in [1e-12, 1] m" in r.stderr


def eq40(w, M, m, b, T, n, w0, k=0):
    """Eq. 40 as printed: (1 + G D H^n M e^{-s(T/2 + kT)}) / (s G), G = 1/(m s^2 + b s)."""
    s = 1j * np.asarray(w)
    G = 1 / (m * s ** 2 + b * s)
    D = 4 * s ** 2 / (s * T + 2) ** 2
    H = w0 / (s + w0)
    return (1 + G * D * H ** n * M * np.exp(-s * (T / 2 + k * T))) / (s * G)


def test_impedance_eq40() -> None:
    w = np.array([0.5, 6.0, 60.0, 600.0])
    for M, n, k in ((4 * PH.m, 1, 0), (-0.5 * PH.m, 3, 2)):
        Z = closed_loop_impedance(w, mwidth.Device(m=PH.m, b=PH.b),
                                  mwidth.Controller(1e-3, mwidth.Filter.cascade(n, 25.0), k, M=M))
        assert Z == pytest.approx(eq40(w, M, PH.m, PH.b, 1e-3, n, 2 * np.pi * 25, k), rel=1e-12)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_fig12_positive_mass(n: int) -> None:
    """M = 4m: close to ideal (EM = 5m, ED = b) at low frequency; at high
    frequency less mass than ideal and more damping."""
    M = 4 * PH.m
    e = effective_impedance(np.array([2 * np.pi * 0.1, 2 * np.pi * 20]),
                            *values({**LOOP, "n": n}, M=M, m=PH.m, b=PH.b),
                            **options(LOOP))
    assert e["EM"][0] / PH.m == pytest.approx(5.0, rel=0.01)
    assert e["ED"][0] == pytest.approx(PH.b, rel=0.05)
    assert e["EM"][1] < 0.8 * 5 * PH.m and e["ED"][1] > 2 * PH.b


@pytest.mark.parametrize("n", [1, 2, 3])
def test_fig13_negative_mass(n: int) -> None:
    """M = -0.5m: EM = 0.5m, ED = b at low frequency; above a few Hz more mass
    than ideal and negative effective damping (energy generating, EJF > 0)."""
    M = -0.5 * PH.m
    f = np.array([0.1, 10.0])
    e = effective_impedance(2 * np.pi * f, *values({**LOOP, "n": n}, M=M, m=PH.m, b=PH.b),
                            **options(LOOP))
    assert e["EM"][0] / PH.m == pytest.approx(0.5, rel=0.01)
    assert e["ED"][0] == pytest.approx(PH.b, rel=0.05)
    assert e["EM"][1] > 0.5 * PH.m and e["ED"][1] < 0 and e["EJF"][1] > 0
    # the phase of Z exceeds 90 degrees exactly where ED < 0
    Z = closed_loop_impedance(2 * np.pi * f, *values({**LOOP, "n": n}, M=M, m=PH.m, b=PH.b),
                              **options(LOOP))
    assert np.angle(Z[1], deg=True) > 90


def test_low_frequency_damping_is_the_loop_time_lag() -> None:
    """At low w, ED - b = M w^2 tau with tau the loop's total time lag:
    continuous T (Tustin D) + n/w0 (H(s)) + T/2 (ZOH); discrete T (D(z)) +
    n a T/(1 - a) (group delay of H(z) at DC) + T/2 (ZOH). The two models
    differ by n T/2 here: H(s) of eq. 6 is not the exact equivalent of eq. 3."""
    T, w0, n, M = 1e-3, 2 * np.pi * 25, 2, 0.3
    a = math.exp(-w0 * T)
    w = np.array([2 * np.pi * 0.05])
    kw = dict(M=M, m=PH.m, b=PH.b, **LOOP)
    for model, tau in (("continuous", T + n / w0 + T / 2), ("discrete", T + n * a * T / (1 - a) + T / 2)):
        Z = closed_loop_impedance(w, *values(kw), **options(kw), model=model)
        assert Z.real[0] - PH.b == pytest.approx(M * w[0] ** 2 * tau, rel=1e-3)
        assert Z.imag[0] / w[0] == pytest.approx(PH.m + M, rel=1e-3)


def test_cli_accuracy_contract() -> None:
    r = run_cli("accuracy", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25",
                "--M", "-0.047", "--freq", "20", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert {"effective_mass", "effective_damping"} <= set(out)
    Z = eq40(2 * np.pi * 20, -0.047, PH.m, PH.b, 1e-3, 2, 2 * np.pi * 25)
    assert out["effective_mass"] == pytest.approx(Z.imag / (2 * np.pi * 20), rel=1e-12)
    assert out["effective_damping"] == pytest.approx(Z.real, rel=1e-12)
    r = run_cli("accuracy", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25",
                "--M", "0.1", "--freq", "-3", "--json")
    assert r.returncode == 2 and "--freq must be in (0, 1e+06] Hz" in r.stderr


def n_numpy(A: np.ndarray) -> np.ndarray:
    """Eq. (26) written here, vectorised: N(A) = 2/(pi A) + 4/(pi A^2) sum sqrt(A^2 - l^2)."""
    A = np.asarray(A, dtype=float)
    l = np.arange(1, int(A.max()) + 1)[None, :]
    terms = np.sqrt(np.clip(A[:, None] ** 2 - l ** 2, 0.0, None))
    return 2 / (np.pi * A) + 4 / (np.pi * A ** 2) * terms.sum(axis=1)


def test_every_limit_cycle_intersection() -> None:
    """n = 1, f0 = 30 Hz, M = 0.95 M_max on the sampled loop: N(A) rises above 1
    after A = 1 (to 1.12), so eq. 27 has three solutions at the crossover limiting
    stability: A < 1 (stable), on the rise of N (unstable), on its fall (stable)."""
    from mwidth.limitcycle import limit_cycles
    loop = dict(m=PH.m, b=PH.b, T=1e-3, n=1, f0=30.0)
    Mmax = stability_bounds(*values(loop), **options(loop)).M_max
    M = 0.95 * Mmax
    lc = limit_cycle(*values(loop, M=M, delta=PH.delta),
                     **options(loop), model="discrete")
    xs = lc.intersections
    assert [x.stable for x in xs] == [True, False, True]
    # the count: sign changes of N(A) - M_i/M on a dense grid of the formula written here
    A = np.linspace(1e-3, 20.0, 400001)
    g = n_numpy(A) - Mmax / M
    assert np.count_nonzero(np.diff(np.sign(g))) == len(xs)
    for x in xs:
        assert x.M_i == pytest.approx(Mmax, rel=1e-12)
        assert df_numeric(x.A) == pytest.approx(Mmax / M, rel=1e-4)        # N(A) = M_i / M
        assert x.amplitude_m == pytest.approx(x.A * PH.delta, rel=1e-15)
        # harmonic balance on Lbar(e^{jwT}) written here: ZOH of 1/(m s^2 + b s) with the
        # z = 1 pole cancelled against D = (z - 1)^2 / (T z)^2, H = (1 - a) z / (z - a)
        T, a = 1e-3, math.exp(-2 * math.pi * 30.0 * 1e-3)
        al = PH.b / PH.m
        p = math.exp(-al * T)
        n1, n0 = (al * T - 1 + p) / (PH.m * al ** 2), (1 - p - al * T * p) / (PH.m * al ** 2)
        z = np.exp(1j * 2 * np.pi * x.frequency_hz * T)
        Lbar = (n1 * z + n0) / (z - p) * (z - 1) / (T * z) ** 2 * (1 - a) * z / (z - a)
        assert Lbar * M * df_numeric(x.A) == pytest.approx(-1.0, abs=2e-4)
        # Loeb, checked on the closed-loop poles at the describing gain M N(A +- 0.01)
        up = mwidth.closed_loop_radius(*values(loop, M=M * float(describing_function(x.A + 0.01))), **options(loop))
        dn = mwidth.closed_loop_radius(*values(loop, M=M * float(describing_function(x.A - 0.01))), **options(loop))
        assert x.stable == (up < 1.0 < dn) and x.stable != (dn < 1.0 < up)
    # the CLI's stable cycle is the first (A < 1) one
    assert (lc.A, lc.frequency_hz) == pytest.approx((xs[0].A, xs[0].frequency_hz), rel=1e-12)
    assert lc.A == pytest.approx(2 * 0.95 / np.pi, rel=1e-12)
    # far inside the range only the A < 1 cycle: N(A) <= 1.12 on A >= 1
    assert len(limit_cycles(*values(loop, M=0.5 * Mmax, delta=PH.delta),
                            **options(loop), model="discrete")) == 1
    with pytest.raises(ValueError, match="A_max must be in"):
        limit_cycles(*values(loop, M=M, delta=PH.delta),
                     **options(loop), A_max=500.0)


@pytest.mark.parametrize("side", ["M_max", "M_min"])
def test_loeb_on_the_continuous_model(side: str) -> None:
    """Eq. 23 (Sec. V-A's model), M = 0.95 of either bound: at the crossover limiting
    stability the three solutions (A < 1, the rise and the fall of N) and their Loeb
    verdicts, checked on the Pade pole method: the largest Re s at the describing
    gain M N(A +- 0.01) is < 0 after an amplitude increase iff the cycle is stable."""
    from mwidth.limitcycle import limit_cycles
    b = stability_bounds(*values(LOOP, m=PH.m, b=PH.b), **options(LOOP),
                         model="continuous")
    Mb = getattr(b, side)
    M = 0.95 * Mb
    xs = [x for x in limit_cycles(*values(LOOP, M=M, delta=PH.delta, m=PH.m, b=PH.b),
                                  **options(LOOP),
                                  model="continuous")
          if x.M_i == pytest.approx(Mb, rel=1e-12)]
    assert [x.stable for x in xs] == [True, False, True]
    w_star = b.omega_star_pos if side == "M_max" else b.omega_star_neg
    for x in xs:
        assert 2 * np.pi * x.frequency_hz == pytest.approx(w_star, rel=1e-12)
        assert df_numeric(x.A) == pytest.approx(1 / 0.95, rel=1e-4)
        up = mwidth.closed_loop_radius(*values(LOOP, M=M * float(describing_function(x.A + 0.01)), m=PH.m,
                                              b=PH.b), **options(LOOP), model="continuous")
        dn = mwidth.closed_loop_radius(*values(LOOP, M=M * float(describing_function(x.A - 0.01)), m=PH.m,
                                              b=PH.b), **options(LOOP), model="continuous")
        assert x.stable == (up < 0.0 < dn) and x.stable != (dn < 0.0 < up)


def test_cli_limit_cycle_lists_intersections() -> None:
    r = run_cli("limit-cycle", "--device", "phantom-l2", "--T", "1e-3", "--n", "1", "--f0", "30",
                "--M", "1.04", "--delta", "52.5e-6", "--model", "discrete", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["limit_cycle"] is True and out["amplitude_m"] < 52.5e-6     # the contract: A < 1
    xs = out["intersections"]
    assert [x["stable"] for x in xs] == [True, False, True]
    assert out["amplitude_m"] == pytest.approx(xs[0]["amplitude_m"], rel=1e-12)
    assert xs[2]["amplitude_m"] > 52.5e-6
