# SPDX-License-Identifier: BSD-3-Clause
"""Virtual experiments against the analysis: the simulated stability boundary
(M-sweep, sweep.h) versus an independent pole computation written here in
numpy and versus mw_stability_bounds; BIBO with quantization; the eq. (37)
noise-free region; limit cycles versus the describing function (eq. 26-28)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.signal import cont2discrete

from mwidth import Controller, Device, Filter
from mwidth import noise_free_mass
from mwidth.experiments import classify, m_sweep
from mwidth.limitcycle import limit_cycle
from mwidth.sim import Impulse, simulate
from mwidth.stability import loop_response, stability_bounds
from values import options, sim_keywords, values

T = 1e-3
DEVICES = {"phantom": (0.094, 0.13), "medium": (0.2, 0.15), "small": (0.05, 0.05)}
ENVS = {"none": (0.0, 0.0, 0.0), "soft": (0.1, 1.0, 10.0), "rigid": (0.05, 1.0, 1000.0)}


def char_poly(M: float, *, m, b, me, be, ke, n, f0, delay=0) -> np.ndarray:
    """1 + G(z) D(z) H(z)^n z^-k M = 0 (eq. 22) as a polynomial in z: G(z) the
    ZOH equivalent of 1/((m+me)s^2 + (b+be)s + ke) (scipy), D = (z-1)^2/(T z)^2,
    H = (1-a) z/(z-a); the (z-1) common to G's pole and D's zero cancelled (ke = 0)."""
    num, den, _ = cont2discrete(([1.0], [m + me, b + be, ke]), T, method="zoh")
    num = np.trim_zeros(np.atleast_1d(np.squeeze(num)), "f")
    den = np.atleast_1d(np.squeeze(den))
    a = math.exp(-2 * math.pi * f0 * T)
    zm1_2 = np.polymul([1.0, -1.0], [1.0, -1.0])
    lhs = np.polymul(np.polymul(den, [T**2, 0.0, 0.0]), np.poly([a] * n) if n else [1.0])
    lhs = np.polymul(lhs, np.r_[1.0, np.zeros(delay)])
    rhs = M * (1 - a) ** n * np.polymul(np.polymul(num, zm1_2), np.r_[1.0, np.zeros(n)])
    p = np.polyadd(lhs, rhs)
    if ke == 0.0:
        p, r = np.polydiv(p, [1.0, -1.0])
        assert np.abs(r).max() < 1e-9 * np.abs(p).max()
    return p


def numpy_bound(sign: int, **kw) -> float:
    """The M of that sign where the largest closed-loop pole radius reaches 1."""
    rad = lambda M: np.abs(np.roots(char_poly(M, **kw))).max() - 1.0
    assert rad(0.0) < 0
    lo, hi = 0.0, sign * 1e-3
    while rad(hi) < 0:
        lo, hi = hi, hi * 1.5
        assert abs(hi) < 1e4
    return brentq(rad, lo, hi, xtol=1e-12, rtol=1e-12)


CASES = [(d, e, n, 0) for d in DEVICES for e in ENVS for n in (2, 3, 4)] + \
        [("phantom", "soft", 3, 1), ("phantom", "rigid", 2, 2), ("medium", "none", 4, 3)]


@pytest.mark.parametrize("dev,env,n,delay", CASES)
def test_simulated_boundary_matches_analysis(dev: str, env: str, n: int, delay: int) -> None:
    m, b = DEVICES[dev]
    me, be, ke = ENVS[env]
    kw = dict(m=m, b=b, me=me, be=be, ke=ke, n=n, f0=30.0, delay=delay)
    bounds = stability_bounds(*values(kw, T=T), **options(kw))
    for sign, lib_bound in ((+1, bounds.M_max), (-1, bounds.M_min)):
        Mstar = numpy_bound(sign, **kw)
        assert lib_bound == pytest.approx(Mstar, rel=1e-6)        # analysis vs numpy poles
        step = abs(Mstar) / 37.3                                     # ~2.7 % steps, off the grid
        s = m_sweep(M_step=sign * step, M_limit=2 * abs(Mstar), quantize=False, duration=3.0,
                    **sim_keywords(kw, c=0.0, F_max=1e3))
        assert s.M_unstable is not None
        # the first unstable step lies within one step above the bound, the one before below it
        assert abs(s.last_stable) < abs(Mstar) <= abs(s.M_unstable) < abs(Mstar) + step
        assert all(r.cls != "unstable" for r in s.responses[:-1])


def linear_loop(meas_err: np.ndarray, Fe: np.ndarray, *, m, b, me, be, ke, M, n, f0) -> np.ndarray:
    """x at sample times of the linear loop whose law reads x + meas_err (numpy, eqs. 2-4, 9)."""
    mt, bt = m + me, b + be
    from scipy.linalg import expm
    E = expm(np.block([[np.array([[0, 1], [-ke / mt, -bt / mt]]), np.array([[0], [1 / mt]])],
                       [np.zeros((1, 3))]]) * T)
    Ad, Bd = E[:2, :2], E[:2, 2]
    a = math.exp(-2 * math.pi * f0 * T)
    z = np.zeros(2)
    y = np.zeros(n)
    h1 = h2 = None
    xs = np.empty(Fe.size)
    for k in range(Fe.size):
        xs[k] = z[0]
        q = z[0] + meas_err[k]
        if h1 is None:
            h1 = h2 = q
        u = (q - 2 * h1 + h2) / T**2
        h2, h1 = h1, q
        for i in range(n):
            y[i] = a * y[i] + (1 - a) * u
            u = y[i]
        z = Ad @ z + Bd * (Fe[k] - M * u)
    return xs


def test_bibo_with_quantization_exact_superposition() -> None:
    # c = 0: the quantized loop is the linear loop driven by the error e = x_q - x in
    # (-delta, 0], so |x - x_lin| <= delta * ||h_e||_1 (Sec. V, BIBO), h_e the response to e
    kw = dict(m=0.094, b=0.13, me=0.2, be=5.0, ke=500.0, n=3, f0=30.0)
    delta = 52.5e-6
    M = 0.8 * stability_bounds(*values(kw, T=T), **options(kw)).M_max
    N = 3000
    r = simulate(*values({"T": 1e-3, "n": 2, **kw}, c=0.0, M=M, F_max=1e3),
                 **options(kw),
                 excitation=Impulse(0.02, 2e-3, 0.01), samples=N)
    assert r.diverged_at is None
    Fe = r.F_e
    x_lin = linear_loop(np.zeros(N), Fe, M=M, **kw)
    e = r.xq - r.x
    assert e[0] == 0.0 and e.max() <= 0 and e.min() > -delta
    np.testing.assert_allclose(r.x - x_lin, linear_loop(e, np.zeros(N), M=M, **kw) - 0.0,
                               rtol=0, atol=1e-9 * np.abs(r.x).max())
    # x_q(0) = x(0) = 0 primes the law at 0, so e -> x is time-invariant with response h
    imp = np.zeros(20001)
    imp[1] = 1.0
    h = linear_loop(imp, np.zeros(imp.size), M=M, **kw)[1:]
    assert np.abs(h[-100:]).max() < 1e-9 * np.abs(h).max()          # h has decayed: ||h||_1 converged
    bound = delta * np.abs(h).sum()
    dev = np.abs(r.x - x_lin).max()
    assert 0.0 < dev <= bound


def test_bibo_with_friction_and_quantization_stays_bounded() -> None:
    for M_frac, side in ((0.8, "M_max"), (0.8, "M_min")):
        kw = dict(m=0.094, b=0.13, me=0.2, be=5.0, ke=500.0, n=3, f0=30.0)
        M = M_frac * getattr(stability_bounds(*values(kw, T=T), **options(kw)), side)
        r = simulate(*values({"T": 1e-3, "n": 2, **kw}, c=0.11, M=M),
                     **options(kw),
                     excitation=Impulse(0.02, 2e-3, 0.01), duration=4.0)
        assert r.diverged_at is None
        assert classify(r, impulse_end=0.012).cls != "unstable"
        assert np.abs(r.x[-1000:]).max() < 0.02 / 500.0 * 5 + 0.11 / 500.0 + 10 * 52.5e-6


@pytest.mark.parametrize("f0,c", [(15.0, 0.11), (30.0, 0.11), (30.0, 0.0), (50.0, 0.0)])
def test_sweep_n1_quantized_matches_the_bound(f0: float, c: float) -> None:
    """n = 1 with the encoder: one count is a force step of M (1-a) delta / T^2 (5.4 N at
    M = 0.6 kg, 30 Hz), so the actuator force never decays although the loop is stable.
    The position-envelope criterion (sweep.h) puts the first unstable step within one
    step of the linear bound (numpy poles here); F_max = 1 kN keeps the law's saturation
    rule, which stays in force, from firing on those steps."""
    m, b, delta = 0.094, 0.13, 52.5e-6
    kw = dict(m=m, b=b, me=0.0, be=0.0, ke=0.0, n=1, f0=f0)
    Mstar = numpy_bound(+1, **kw)
    assert stability_bounds(*values(kw, T=T), **options(kw)).M_max == pytest.approx(Mstar, rel=1e-6)
    a = math.exp(-2 * math.pi * f0 * T)
    assert 0.6 * (1 - a) * delta / T**2 == pytest.approx(5.4 if f0 == 30.0 else 0.6 * (1 - a) * 52.5, rel=0.01)
    step = Mstar / 37.3
    s = m_sweep(M_step=step, M_limit=2 * Mstar, duration=3.0, **sim_keywords(kw, c=c, delta=delta, F_max=1e3))
    assert s.M_unstable is not None
    assert abs(s.M_unstable - Mstar) < step
    assert all(r.cls != "unstable" for r in s.responses[:-1])
    if c == 0.0:
        # without friction the body drifts across counts after the impulse: the former
        # force criterion (ptp F_a, last window > first) fired inside the range (measured
        # at 0.65-0.8 M_max), the position envelope stays below 2 counts there
        fa_rule = [(M, r) for M, r in zip(s.M, s.responses) if r.ptp_last > r.ptp_first]
        assert fa_rule and fa_rule[0][0] < 0.85 * Mstar
        assert fa_rule[0][1].env_last < 2 * delta


@pytest.mark.parametrize("n,f0", [(1, 15.0), (2, 15.0), (2, 30.0), (3, 30.0)])
def test_no_sustained_oscillation_inside_eq37_region(n: int, f0: float) -> None:
    m, b, c, delta = 0.094, 0.13, 0.11, 52.5e-6
    Mq = noise_free_mass(Device(m=1.0, b=0.0, c=c, delta=delta), Controller(T, Filter.cascade(n, f0)))
    bnd = stability_bounds(Device(m=m, b=b), Controller(T, Filter.cascade(n, f0)))
    for M in (0.9 * Mq, max(-0.9 * Mq, 0.5 * bnd.M_min)):
        r = simulate(Device(m=m, b=b, c=c, delta=delta), Controller(1e-3, Filter.cascade(n, f0), M=M),
                     excitation=Impulse(0.02, 2e-3, 0.01), duration=3.0)
        resp = classify(r, impulse_end=0.012)
        assert resp.cls == "quiet", (M, resp)
        assert resp.reversals == 0 and r.stuck[-100:].all()


def discrete_lbar(w, *, m, b, me, be, ke, n, f0):
    """Lbar(e^{jwT}) = G(z) D(z) H(z)^n (eq. 22 without M), numpy."""
    num, den, _ = cont2discrete(([1.0], [m + me, b + be, ke]), T, method="zoh")
    z = np.exp(1j * w * T)
    a = math.exp(-2 * math.pi * f0 * T)
    G = np.polyval(np.squeeze(num), z) / np.polyval(den, z)
    return G * (z - 1) ** 2 / (T * z) ** 2 * ((1 - a) * z / (z - a)) ** n


def df_prediction(M, lbar, w_hi):
    """Describing function, eqs. (26)-(28): the phase crossover w_LC of Lbar and the
    amplitude A (quantization intervals) with M |Lbar| N(A) = 1 on the stable branch
    A < 1, where N(A) = 2/(pi A)."""
    ws = np.linspace(1.0, w_hi, 20000)
    L = lbar(ws)
    i = np.where((np.sign(L.imag[1:]) != np.sign(L.imag[:-1])) & (L.real[1:] < 0))[0][0]
    wc = brentq(lambda w: lbar(w).imag, ws[i], ws[i + 1])
    return wc / (2 * math.pi), 2 * M * abs(lbar(wc)) / math.pi


@pytest.mark.parametrize("n,f0", [(3, 15.0), (4, 20.0), (4, 30.0)])
def test_limit_cycle_matches_describing_function(n: int, f0: float) -> None:
    # c = 0, medium environment: quantization alone sustains the oscillation (Sec. V-A)
    kw = dict(m=0.094, b=0.13, me=0.2, be=5.0, ke=500.0, n=n, f0=f0)
    delta = 52.5e-6
    ld = lambda w: discrete_lbar(w, **kw)
    lc = lambda w: loop_response(w, *values(kw, T=T), **options(kw), model="continuous")
    np.testing.assert_allclose(loop_response(np.array([50.0, 200.0]), *values(kw, T=T),
                                             **options(kw)),
                               ld(np.array([50.0, 200.0])), rtol=1e-7)
    M_max = stability_bounds(*values(kw, T=T), **options(kw)).M_max
    for frac in (0.5, 0.7):
        M = frac * M_max
        # the library's prediction on the sampled loop (quantizer before the law) and on
        # the paper's continuous model, eq. (23)
        lc_d = limit_cycle(*values(kw, M=M, delta=delta, T=T),
                           **options(kw), model="discrete")
        lc_c = limit_cycle(*values(kw, M=M, delta=delta, T=T),
                           **options(kw), model="continuous")
        assert lc_d.limit_cycle
        f_d, A_d = lc_d.frequency_hz, lc_d.A
        # the continuous model's own stable range is narrower (its M_max is below 0.7 of the
        # discrete one at n = 3, 15 Hz): past it the library reports no cycle, and the
        # harmonic balance is taken here on Lbar(jw) of eq. (23) at its phase crossover
        Mc = stability_bounds(*values(kw, T=T), **options(kw), model="continuous").M_max
        assert lc_c.limit_cycle == (M < Mc)
        f_c, A_c = df_prediction(M, lc, 0.999 * math.pi / T)
        if lc_c.limit_cycle:
            assert lc_c.frequency_hz == pytest.approx(f_c, rel=1e-6) and lc_c.A == pytest.approx(A_c, rel=1e-6)
        # the same harmonic balance written here in numpy on Lbar(e^{jwT})
        f_np, A_np = df_prediction(M, ld, 0.999 * math.pi / T)
        assert f_d == pytest.approx(f_np, rel=1e-6) and A_d == pytest.approx(A_np, rel=1e-6)
        r = simulate(*values({"T": 1e-3, "n": 2, **kw}, c=0.0, M=M),
                     **options(kw),
                     excitation=Impulse(0.02, 2e-3, 0.01), duration=4.0)
        resp = classify(r, impulse_end=0.012, quantum=delta)
        assert resp.cls == "limit_cycle"
        x = r.x[-2048:] - r.x[-2048:].mean()
        spec = np.abs(np.fft.rfft(x * np.hanning(x.size)))
        f_sim = np.fft.rfftfreq(x.size, T)[1 + np.argmax(spec[1:])]
        A_sim = np.ptp(x) / 2 / delta
        # measured: the DF on the discrete loop gets the frequency within 5 % (one FFT bin
        # is 0.49 Hz) and the amplitude within 10 %; the continuous model of eq. (23)
        # predicts a frequency 10-25 % too low and an amplitude 25-45 % too high
        assert f_sim == pytest.approx(f_d, rel=0.05)
        assert A_sim == pytest.approx(A_d, rel=0.10)
        assert lc_d.amplitude_m == pytest.approx(A_d * delta, rel=1e-15)
        assert 0.75 * f_sim < f_c < 0.92 * f_sim
        assert 1.2 * A_sim < A_c < 1.5 * A_sim
        assert A_sim < 1.0                                 # the stable small-amplitude branch


def test_large_limit_cycle_branch_appears_where_n_exceeds_one() -> None:
    """n = 1, f0 = 30 Hz, c = 0 (crossover at 264 Hz, ~4 samples a period): N(A) peaks
    at 1.12 on A > 1, so past M = M_max / 1.12 eq. 27 gains stable large-amplitude
    solutions. Measured on the hybrid model: the oscillation about the local mean is
    below 2 counts at 0.8 M_max (at 220 Hz, 17 % below the crossover) and 2.5-4.5 counts
    at 0.95 M_max, at the crossover frequency within 3 %; the describing function's amplitude (1.5 counts) is 2-3x
    low here, the quantizer seeing four samples a period."""
    m, b, delta = 0.094, 0.13, 52.5e-6
    kw = dict(m=m, b=b, n=1, f0=30.0)
    Mmax = stability_bounds(*values(kw, T=T), **options(kw)).M_max
    amp = {}
    for frac in (0.8, 0.95):
        xs = limit_cycle(*values(kw, M=frac * Mmax, delta=delta, T=T),
                         **options(kw), model="discrete").intersections
        assert len(xs) == (1 if frac < 1 / 1.1206 else 3)
        r = simulate(*values({"T": 1e-3, "n": 2, **kw}, c=0.0, delta=delta, M=frac * Mmax, F_max=1e3),
                     **options(kw),
                     excitation=Impulse(0.02, 2e-3, 0.01), duration=4.0)
        x = r.x[-2048:]
        xm = x[31:-31] - np.convolve(x, np.ones(63) / 63, "valid")      # about the local mean
        spec = np.abs(np.fft.rfft(xm * np.hanning(xm.size)))
        f_sim = np.fft.rfftfreq(xm.size, T)[1 + np.argmax(spec[1:])]
        amp[frac] = np.ptp(xm) / 2 / delta
        if frac > 0.9:
            assert f_sim == pytest.approx(xs[0].frequency_hz, rel=0.03)
    assert amp[0.8] < 2.0 < 2.5 < amp[0.95] < 4.5


def test_cli_limit_cycle_discrete_model() -> None:
    from cli_inproc import run_cli
    kw = dict(m=0.094, b=0.13, me=0.2, be=5.0, ke=500.0, n=4, f0=20.0)
    M = 0.5 * stability_bounds(*values(kw, T=T), **options(kw)).M_max
    r = run_cli("limit-cycle", "--m", "0.094", "--b", "0.13", "--me", "0.2", "--be", "5", "--ke", "500",
                "--n", "4", "--f0", "20", "--T", "1e-3", "--M", repr(M), "--delta", "52.5e-6",
                "--model", "discrete", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    f_np, A_np = df_prediction(M, lambda w: discrete_lbar(w, **kw), 0.999 * math.pi / T)
    assert out["model"] == "discrete" and out["limit_cycle"] is True
    assert out["frequency_hz"] == pytest.approx(f_np, rel=1e-6)
    assert out["amplitude_m"] == pytest.approx(A_np * 52.5e-6, rel=1e-6)


def test_cli_sweep_matches_the_analysis() -> None:
    import subprocess
    import sys
    kw = dict(m=0.094, b=0.13, n=4, f0=30.0)
    Mstar = numpy_bound(+1, me=0.0, be=0.0, ke=0.0, **kw)
    step = Mstar / 41.7
    r = subprocess.run([sys.executable, "-m", "mwidth", "sweep", "--device", "phantom-l2", "--c", "0",
                        "--n", "4", "--f0", "30", "--no-quantize", "--F-max", "1000", "--step", str(step),
                        "--limit", "1", "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["M_last_stable"] < Mstar <= out["M_unstable"] < Mstar + step
    assert [s["class"] for s in out["steps"]][-1] == "unstable"
