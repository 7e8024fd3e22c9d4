# SPDX-License-Identifier: BSD-3-Clause
"""The README's statements about the paper's Table II, Fig. 3, Fig. 17 and the
describing function, each measured here (README "Where we differ")."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import mwidth
from mwidth.experiments import classify
from mwidth.limitcycle import limit_cycle
from mwidth.sensitivity import elasticity, table_ii
from mwidth.sim import Impulse, simulate
from mwidth.stability import stability_bounds
from values import options, values

MED = mwidth.device("medium")
ENVS = ("soft", "medium", "rigid")


def fig3_loop(env: str, n: int, model: str) -> dict:
    e = mwidth.environment(env)
    return dict(m=MED.m, b=MED.b, me=e.me, be=e.be, ke=e.ke, T=1e-3, n=n, w0=180.0, model=model)


# ---------------------------------------------------------------- Table II, w0
# d ln M_max / d ln w0 per order, in every Table III environment (README, Table II)
W0_ELASTICITY = {  # n: (discrete lo, hi), (continuous lo, hi)
    1: ((-0.92, -0.90), (-0.86, -0.84)),
    2: ((-1.04, -0.99), (-0.89, -0.84)),
    3: ((-0.10, 0.01), (-0.40, -0.27)),
    4: ((0.054, 0.30), (-0.20, 0.10)),
}


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_table_ii_w0_on_plus_m_per_order(n: int) -> None:
    for model, (lo, hi) in zip(("discrete", "continuous"), W0_ELASTICITY[n]):
        es = [elasticity("w0", *values(fig3_loop(env, n, model)), **options(fig3_loop(env, n, model)))[0] for env in ENVS]
        assert lo <= min(es) and max(es) <= hi, (model, es)
        signs = [table_ii(*values({"delay": 0, **fig3_loop(env, n, model)}),
                          **options(fig3_loop(env, n, model)))["w0"][0] for env in ENVS]
        if n <= 2:
            assert signs == [-1, -1, -1]               # w0 weakens the +M margin
        if n == 4 and model == "discrete":
            assert signs == [1, 1, 1]                  # ... and strengthens it at n = 4
    # at n >= 3 the effect is about a tenth of n = 1 or less (the paper: "does not significantly affect")
    e1 = abs(elasticity("w0", *values(fig3_loop("medium", 1, "discrete")),
                        **options(fig3_loop("medium", 1, "discrete")))[0])
    if n >= 3:
        assert abs(elasticity("w0", *values(fig3_loop("medium", n, "discrete")),
                              **options(fig3_loop("medium", n, "discrete")))[0]) < 0.12 * e1


def test_table_ii_without_environment_spring() -> None:
    kw = dict(m=MED.m, b=MED.b, me=0.0, be=0.0, ke=0.0, T=1e-3, n=2, w0=180.0, model="discrete")
    t = table_ii(*values({"delay": 0, **kw}), **options(kw))                                  # no ZeroDivisionError
    assert set(t) == {"w0"} and t["w0"][0] == -1
    with pytest.raises(ValueError, match="ke must be > 0"):
        elasticity("wn", *values(kw), **options(kw))
    with pytest.raises(ValueError, match="ke must be > 0"):
        elasticity("zeta", *values(kw), **options(kw))


# ---------------------------------------------------------------- Fig. 3
def lbar_continuous(w: np.ndarray, *, m, b, me, be, ke, T, n, w0) -> np.ndarray:
    """Lbar = L/M of eq. 15 in numpy: P/(m+me) D(s) H(s)^n e^{-s T/2}."""
    mt = m + me
    wn, zeta = math.sqrt(ke / mt), (b + be) / (2 * math.sqrt(ke * mt))
    s = 1j * w
    P = 1 / (wn ** 2 + 2 * zeta * wn * s + s ** 2)
    Ds = 4 * s ** 2 / (s * T + 2) ** 2
    return P / mt * Ds * (w0 / (s + w0)) ** n * np.exp(-s * T / 2)


def gain_margins(**kw) -> tuple[float, float]:
    """(M_max, -M_min) [kg]: 1/|Lbar| at the phase crossovers, smallest each sign."""
    f = lambda w: lbar_continuous(np.asarray(w), **kw)
    ws = np.geomspace(0.1, 2e5, 400000)
    L = f(ws)
    idx = np.flatnonzero(np.sign(L.imag[1:]) != np.sign(L.imag[:-1]))
    pos, neg = [], []
    for i in idx:
        wc = brentq(lambda w: f(w).imag, ws[i], ws[i + 1], xtol=1e-12)
        Lc = f(wc)
        (pos if Lc.real < 0 else neg).append(1 / abs(Lc))
    return min(pos), min(neg)


def test_fig3_case_in_both_normalisations() -> None:
    """Sec. IV-A reads M/(m + me) ~ 10 (+M) and ~ 0.56 (-M) for Fig. 3 at n = 3
    (continuous model). Measured: n = 3 gives 9.78 m = 4.89 (m + me) and
    0.947 m = 0.474 (m + me): in the paper's M/(m + me) it matches neither;
    n = 2 gives 8.93 and 0.541 (m + me), matching both."""
    m, mt = MED.m, MED.m + mwidth.environment("medium").me
    got = {}
    for n in (2, 3):
        kw = fig3_loop("medium", n, "continuous")
        r = stability_bounds(*values(kw), **options(kw))
        kw.pop("model")
        hi, lo = gain_margins(**kw)                    # independent: numpy eq. 15
        assert r.M_max == pytest.approx(hi, rel=1e-6) and -r.M_min == pytest.approx(lo, rel=1e-6)
        got[n] = (hi, lo)
    assert got[3][0] / m == pytest.approx(9.78, abs=0.005) and got[3][0] / mt == pytest.approx(4.89, abs=0.005)
    assert got[3][1] / m == pytest.approx(0.947, abs=0.0005) and got[3][1] / mt == pytest.approx(0.474, abs=0.0005)
    assert got[2][0] / mt == pytest.approx(8.93, abs=0.005) and got[2][1] / mt == pytest.approx(0.541, abs=0.0005)
    # n = 3 in M/(m + me) is off the paper's 10 / 0.56 by more than 15 %; n = 2 within 11 % and 4 %
    assert abs(got[3][0] / mt / 10 - 1) > 0.5 and abs(got[3][1] / mt / 0.56 - 1) > 0.15
    assert abs(got[2][0] / mt / 10 - 1) < 0.11 and abs(got[2][1] / mt / 0.56 - 1) < 0.04


# ---------------------------------------------------------------- Fig. 17
PH = mwidth.device("phantom-l2")
KICK = Impulse(0.02, 2e-3, 0.01)          # Fig. 17's impulse: 0.02 N s over 2 ms at t = 10 ms


def _run(M: float, c: float, duration: float):
    r = simulate(mwidth.Device(m=PH.m, b=PH.b, c=c, delta=PH.delta),
                 mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), M=M), excitation=KICK,
                 duration=duration)
    return r, classify(r, impulse_end=KICK.t_start + KICK.width, quantum=PH.delta)


def test_fig17_less_friction_gives_no_sustained_cycle_at_140_g() -> None:
    """README: at 140 g (n = 2, f0 = 30 Hz, the impulse above) no friction
    level sustains a cycle. The sweep's 4 s window sees count reversals at
    c = 0.11/55 N, but the force is exactly 0 from 4.1 s on; at 0.11/367 N
    (0.3 mN) from 7.4 s, and with no friction at all from 18.2 s."""
    ends = {}
    for k, end in ((55.0, 4.12), (367.0, 7.42), (math.inf, 18.19)):
        c = PH.c / k
        _, short = _run(0.14, c, 4.0)
        r, long_ = _run(0.14, c, 20.0)
        assert long_.cls == "quiet"
        last = float(r.t[np.flatnonzero(r.F_a)[-1]])    # the force is exactly 0 after this
        assert last == pytest.approx(end, abs=0.01)
        ends[k] = last
        if k == 55.0:
            assert short.cls == "limit_cycle" and short.reversals > 20   # what a 4 s window reports
    assert ends[55.0] < ends[367.0] < ends[math.inf]
    # no friction level in between sustains one either (20 s runs, c from 0.11 N down to 0.11/1e4 N)
    for c in PH.c / np.geomspace(1.0, 1e4, 13):
        assert _run(0.14, float(c), 20.0)[1].cls == "quiet"


def test_fig17_frictionless_oscillation_needs_more_mass_and_dies_out() -> None:
    """With c = 0 an oscillation outlasting 20 s starts at 0.17 kg (not at
    0.14-0.16 kg); none outlasts 60 s up to 0.3 kg."""
    at20 = {round(M, 2): _run(M, 0.0, 20.0)[1].cls for M in np.arange(0.14, 0.205, 0.01)}
    assert [at20[M] for M in (0.14, 0.15, 0.16)] == ["quiet"] * 3
    assert at20[0.17] == "limit_cycle"
    for M in np.arange(0.14, 0.305, 0.02):
        assert _run(float(M), 0.0, 60.0)[1].cls == "quiet"


# ---------------------------------------------------------------- describing function
LC_CASES = 120
LC_SEED = 8


def _sim_cycle(r, delta: float, T: float) -> tuple[float, float]:
    """(frequency [Hz], amplitude [quantization intervals]) of the cycle in the
    last 2.048 s: x minus its centred 101-sample moving mean (removes the slow
    drift of a soft environment), FFT peak above 5 Hz, half the peak-to-peak."""
    xx = r.x[-2048 - 100:]
    x = xx[50:-50] - np.convolve(xx, np.ones(101) / 101, mode="valid")
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    fr = np.fft.rfftfreq(x.size, T)
    k = fr >= 5.0
    return float(fr[k][np.argmax(spec[k])]), float(np.ptp(x) / 2 / delta)


def _q(v: np.ndarray) -> tuple[float, float, float]:
    a = np.abs(v)
    return float(np.median(a)), float(np.quantile(a, 0.9)), float(a.max())


@pytest.mark.slow
def test_describing_function_errors_on_a_random_set() -> None:
    """README, limit cycles: the discrete describing function against the
    hybrid simulation (c = 0: quantization alone) on a seeded random set:
    devices small/medium/large/Phantom, environments soft/medium/rigid,
    n = 2-4, f0 = 10-40 Hz, M = 0.3-0.9 of the discrete M_max, T = 1 ms, the
    Fig. 17 impulse, 12 s runs; every case is a cycle in both. Relative
    errors |prediction/simulation - 1|: frequency median 2 %, p90 13 %, max
    7x (a soft-environment case: irregular chatter over a slow drift);
    amplitude median 11 %, p90 49 %, max 74 %, under-predicted in 74 % of the
    cases; both within 5 % and 10 % in only 43 %. The continuous model of
    eq. (23), where it predicts a cycle at all (51 of 120): frequency median
    13 % (p90 25 %), amplitude median 41 % (p90 69 %)."""
    T, delta = 1e-3, 52.5e-6
    rng = np.random.default_rng(LC_SEED)
    devs = ("small", "medium", "large", "phantom-l2")
    fe, ae, fc, ac, lo_sign = [], [], [], [], []
    for _ in range(LC_CASES):
        d = mwidth.device(devs[int(rng.integers(len(devs)))])
        e = mwidth.environment(ENVS[int(rng.integers(len(ENVS)))])
        n, f0, frac = int(rng.integers(2, 5)), float(rng.uniform(10, 40)), float(rng.uniform(0.3, 0.9))
        kw = dict(m=d.m, b=d.b, me=e.me, be=e.be, ke=e.ke, n=n, f0=f0)
        M = frac * stability_bounds(*values(kw, T=T), **options(kw)).M_max
        lc = limit_cycle(*values(kw, M=M, delta=delta, T=T),
                         **options(kw), model="discrete")
        r = simulate(*values({"T": 1e-3, "n": 2, **kw}, c=0.0, M=M, F_max=1e3),
                     **options(kw), excitation=KICK,
                     duration=12.0)
        assert lc.limit_cycle and classify(r, impulse_end=0.012, quantum=delta).cls == "limit_cycle"
        f_sim, A_sim = _sim_cycle(r, delta, T)
        fe.append(lc.frequency_hz / f_sim - 1)
        ae.append(lc.A / A_sim - 1)
        cc = limit_cycle(*values(kw, M=M, delta=delta, T=T),
                         **options(kw), model="continuous")
        if cc.limit_cycle:
            fc.append(cc.frequency_hz / f_sim - 1)
            ac.append(cc.A / A_sim - 1)
    fe_, ae_ = np.array(fe), np.array(ae)
    f_med, f_p90, f_max = _q(fe_)
    a_med, a_p90, a_max = _q(ae_)
    assert 0.015 < f_med < 0.025 and 0.11 < f_p90 < 0.15 and 6.0 < f_max < 8.0
    assert 0.095 < a_med < 0.12 and 0.45 < a_p90 < 0.53 and 0.70 < a_max < 0.78
    assert 0.70 < np.mean(ae_ < 0) < 0.78
    # within the "5 % and 10 %" of the fixed test cases: fewer than half of the set
    assert 0.40 < np.mean((np.abs(fe_) <= 0.05) & (np.abs(ae_) <= 0.10)) < 0.47
    assert len(fc) == 51
    cf, ca = _q(np.array(fc)), _q(np.array(ac))
    assert 0.12 < cf[0] < 0.15 and 0.23 < cf[1] < 0.28
    assert 0.38 < ca[0] < 0.44 and 0.65 < ca[1] < 0.73
