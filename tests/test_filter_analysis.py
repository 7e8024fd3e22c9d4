# SPDX-License-Identifier: BSD-3-Clause
"""Every analysis with a filter that is not the paper's cascade (Butterworth,
Bessel, user sections), against computations that share no code with the
library: scipy's filter design, scipy's ZOH discretisation, numpy roots of
the closed-loop polynomial, direct sums and dense frequency grids.

The C structs are filled directly (mw_loop.filter), so this checks the
library's analyses, not a Python wrapper."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.signal as ss

import mwidth
from mwidth import Filter
from mwidth._ffi import ffi, lib

T = 1e-3
RNG = np.random.default_rng(20261215)


def design(kind: str, order: int, f0: float) -> tuple[np.ndarray, Filter]:
    """scipy's sections and the library's filter of the same design."""
    if kind == "butter":
        sos = ss.butter(order, f0, fs=1.0 / T, output="sos")
        return sos, Filter.butter(order, f0)
    if kind == "bessel":
        sos = ss.bessel(order, f0, norm="phase", fs=1.0 / T, output="sos")
        return sos, Filter.bessel(order, f0)
    # user sections: a Chebyshev type I (0.5 dB ripple, peaking), normalised to unit DC gain
    sos = ss.cheby1(order, 0.5, f0, fs=1.0 / T, output="sos")
    z, p, k = ss.sos2zpk(sos)
    dc = np.real(k * np.prod(1 - z) / np.prod(1 - p))
    sos[0, :3] /= dc
    return sos, Filter.sos(sos)


def c_loop(filt: Filter, delay: int):
    lp = ffi.new("mw_loop *")
    lp.T = T
    lp.delay = delay
    lp.filter = filt._c(T)[0]
    return lp


def c_dev_env(m: float, b: float, me: float, be: float, ke: float, c: float = 0.0, delta: float = 1.0):
    return ffi.new("mw_device *", [m, b, c, delta]), ffi.new("mw_env *", [me, be, ke])


def bounds(dev, env, lp, model: int = 0, method: str = "auto"):
    out = ffi.new("mw_bounds *")
    err = ffi.new("mw_param_error *")
    fn = {"auto": lib.mw_stability_bounds, "poles": lib.mw_stability_bounds_poles,
          "crossings": lib.mw_stability_bounds_crossings}[method]
    rc = fn(dev, env, lp, model, out, err)
    assert rc == 0, ffi.string(err.field)
    return out.M_min, out.M_max


# ---- an independent closed loop -------------------------------------------

def closed_loop(m, b, me, be, ke, sos, delay):
    """num, den (descending powers of z) of Lbar = G D H z^-k, G by scipy's ZOH,
    H from the sections, with the plant's poles at z = 1 cancelled against D."""
    Mt, Bt, K = m + me, b + be, ke
    gn, gd, _ = ss.cont2discrete(([1.0], [Mt, Bt, K]), T, method="zoh")
    gn = np.trim_zeros(np.ravel(gn), "f")
    gd = np.ravel(gd)
    dn = np.array([1.0, -2.0, 1.0]) / T**2                  # (z - 1)^2 / T^2 over z^2
    dd = np.array([1.0, 0.0, 0.0])
    # cancel z = 1 between the plant's denominator and D's numerator, exactly
    for _ in range(2 if K == 0 and Bt == 0 else (1 if K == 0 else 0)):
        gd, r = np.polydiv(gd, [1.0, -1.0])
        assert abs(r[-1]) < 1e-9
        dn, r = np.polydiv(dn, [1.0, -1.0])
    hn, hd = np.array([1.0]), np.array([1.0])
    for row in sos:
        hn = np.polymul(hn, row[:3])
        hd = np.polymul(hd, row[3:])
    num = np.polymul(np.polymul(gn, dn), hn)
    den = np.polymul(np.polymul(np.polymul(gd, dd), hd), np.r_[1.0, np.zeros(delay)])
    return num, den


def radius(num, den, M):
    n = np.zeros(len(den))
    n[len(den) - len(num):] = num
    return np.max(np.abs(np.roots(den + M * n)))


def boundary(num, den, sign):
    """the first |M| of that sign where the closed loop reaches |z| = 1, by
    a geometric scan and bisection on numpy's root radius"""
    lo, hi = 0.0, 1e-4
    while radius(num, den, sign * hi) < 1.0:
        lo, hi = hi, hi * 1.5
        if hi > 1e5:
            return sign * math.inf
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if radius(num, den, sign * mid) < 1.0:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-13 * hi:
            break
    return sign * 0.5 * (lo + hi)


CASES = [  # kind, order, f0, delay, device, environment
    ("butter", 2, 25.0, 1, "phantom-l2", "none"),
    ("butter", 1, 40.0, 0, "medium", "soft"),
    ("butter", 4, 25.0, 2, "small", "rigid"),
    ("bessel", 2, 25.0, 1, "phantom-l2", "medium"),
    ("bessel", 3, 60.0, 0, "large", "soft"),
    ("bessel", 5, 25.0, 1, "medium", "none"),
    ("sos", 2, 25.0, 1, "phantom-l2", "soft"),
    ("sos", 3, 30.0, 0, "small", "medium"),
]


@pytest.mark.parametrize("kind,order,f0,delay,dname,ename", CASES)
def test_bounds_against_independent_poles(kind, order, f0, delay, dname, ename):
    sos, filt = design(kind, order, f0)
    d, e = mwidth.device(dname), mwidth.environment(ename)
    dev, env = c_dev_env(d.m, d.b, e.me, e.be, e.ke)
    lp = c_loop(filt, delay)
    num, den = closed_loop(d.m, d.b, e.me, e.be, e.ke, sos, delay)
    ref = (boundary(num, den, -1.0), boundary(num, den, 1.0))
    for method in ("crossings", "poles"):
        got = bounds(dev, env, lp, 0, method)
        for g, r in zip(got, ref):
            if math.isinf(r):
                assert math.isinf(g) and (g > 0) == (r > 0)
            else:
                assert g == pytest.approx(r, rel=1e-7), (method, got, ref)


def test_cascade_as_a_filter_value_is_bit_identical():
    # the cascade given as mw_loop.filter is the same loop as n / w0
    d, e = mwidth.device("phantom-l2"), mwidth.environment("soft")
    dev, env = c_dev_env(d.m, d.b, e.me, e.be, e.ke)
    for n, f0, k in itertools.product((0, 1, 2, 5), (10.0, 30.0), (0, 1, 3)):
        old = ffi.new("mw_loop *", [T, n, 2 * math.pi * f0, k])
        new = c_loop(Filter.cascade(n, f0), k)
        for model in (0, 1):
            assert bounds(dev, env, old, model) == bounds(dev, env, new, model)


@pytest.mark.parametrize("kind", ["butter", "bessel", "sos"])
def test_continuous_model_is_the_analog_prototype(kind):
    """The continuous model's H(s) is the rows at v = sT/2: for butter that is
    the analog Butterworth at the pre-warped cut-off, so its bounds equal a
    loop built from scipy's analog design with that cut-off (Pade-free check:
    the crossing of Im L(jw) = 0 on a dense grid)."""
    sos, filt = design(kind, 2, 25.0)
    d = mwidth.device("phantom-l2")
    dev, env = c_dev_env(d.m, d.b, 0.0, 0.0, 0.0)
    lp = c_loop(filt, 1)
    w = np.linspace(1.0, 0.99 * math.pi / T, 20000)
    re, im = ffi.new("double[]", len(w)), ffi.new("double[]", len(w))
    err = ffi.new("mw_param_error *")
    assert lib.mw_loop_response(dev, env, lp, 1, ffi.from_buffer("double[]", w), re, im, len(w), err) == 0
    got = np.frombuffer(ffi.buffer(re), float) + 1j * np.frombuffer(ffi.buffer(im), float)
    s = 1j * w
    if kind == "sos":
        # the same rows mapped back by s = (2/T)(z - 1)/(z + 1)
        z = (1 + s * T / 2) / (1 - s * T / 2)
        H = np.prod([np.polyval(r[:3][::-1], 1 / z) / np.polyval(r[3:][::-1], 1 / z) for r in sos], axis=0)
    else:
        wp = 2.0 / T * math.tan(math.pi * 25.0 * T)          # pre-warped cut-off [rad/s]
        if kind == "butter":
            b, a = ss.butter(2, wp, analog=True)
        else:
            b, a = ss.bessel(2, wp, norm="phase", analog=True)
        H = np.polyval(b, s) / np.polyval(a, s)
    D = 4 * s**2 / (s * T + 2) ** 2
    G = 1.0 / (d.m * s**2 + d.b * s)
    ref = G * D * H * np.exp(-s * 1.5 * T)
    np.testing.assert_allclose(got, ref, rtol=1e-9)


# ---- the l1 norm and eq. 37 -----------------------------------------------

def l1_direct(sos, n=200000):
    x = np.zeros(n)
    x[0] = 1.0
    g = ss.sosfilt(sos, np.convolve(x, [1.0, -2.0, 1.0])[:n]) / T**2
    return np.sum(np.abs(g))


@pytest.mark.parametrize("kind,order,f0", [("butter", 2, 25.0), ("butter", 8, 100.0), ("bessel", 4, 25.0),
                                           ("bessel", 1, 5.0), ("sos", 2, 30.0), ("sos", 5, 50.0)])
def test_l1_against_long_direct_sum(kind, order, f0):
    sos, filt = design(kind, order, f0)
    c = filt._c(T)
    l1, tail = ffi.new("double *"), ffi.new("double *")
    err = ffi.new("mw_param_error *")
    assert lib.mw_filter_norm_l1(c, 1e-12, l1, tail, err) == 0
    ref = l1_direct(sos)
    assert l1[0] == pytest.approx(ref, rel=1e-9)
    assert 0.0 <= tail[0] <= 1e-12 * l1[0]
    assert l1[0] <= ref * (1 + 1e-12) <= (l1[0] + tail[0]) * (1 + 1e-11)


def test_l1_tail_is_certified_not_guessed():
    # stop early (rel_tol 1e-3): the true norm lies in [l1, l1 + tail], and the
    # bound does not make the sum run long: at most 3x the samples after which
    # the true rest is below rel_tol (the bound's constant S/(1-q) costs only
    # log(S/(1-q)) / log(1/radius) samples)
    sos, filt = design("bessel", 6, 20.0)
    c = filt._c(T)
    l1, tail = ffi.new("double *"), ffi.new("double *")
    terms = ffi.new("size_t *")
    assert lib.mw_filter_norm_l1_sum(c, 1e-3, l1, tail, terms, ffi.NULL) == 0
    ref = l1_direct(sos)
    rest = ref - l1[0]
    assert 0.0 <= rest <= tail[0]
    assert tail[0] <= 1e-3 * l1[0]
    x = np.zeros(100000)
    x[0] = 1.0
    g = np.abs(ss.sosfilt(sos, np.convolve(x, [1.0, -2.0, 1.0])[:len(x)]) / T**2)
    rests = g.sum() - np.cumsum(g)
    needed = int(np.argmax(rests <= 1e-3 * g.sum())) + 1
    assert needed <= terms[0] <= 3 * needed, (needed, terms[0])


@pytest.mark.parametrize("n,f0", [(1, 25.0), (2, 25.0), (4, 80.0), (8, 10.0)])
def test_summed_form_matches_the_cascade_closed_form(n, f0):
    c = Filter.cascade(n, f0)._c(T)
    l1, tail, closed = ffi.new("double *"), ffi.new("double *"), ffi.new("double *")
    assert lib.mw_filter_norm_l1_sum(c, 1e-13, l1, tail, ffi.NULL, ffi.NULL) == 0
    assert lib.mw_norm_l1(T, 2 * math.pi * f0, n, closed, ffi.NULL) == 0
    assert l1[0] == pytest.approx(closed[0], rel=1e-11)


def test_noise_free_mass_uses_the_upper_end_of_the_norm():
    d = mwidth.device("phantom-l2")
    for kind, order in (("butter", 2), ("bessel", 3)):
        sos, filt = design(kind, order, 25.0)
        out = ffi.new("double *")
        assert lib.mw_noise_free_mass_filter(d.c, d.delta, filt._c(T), out, ffi.NULL) == 0
        assert out[0] == pytest.approx(2 * d.c / (d.delta * l1_direct(sos)), rel=1e-9)
    # cascade: the old function, to the bit
    out, old = ffi.new("double *"), ffi.new("double *")
    assert lib.mw_noise_free_mass_filter(d.c, d.delta, Filter.cascade(2, 30.0)._c(T), out, ffi.NULL) == 0
    assert lib.mw_noise_free_mass(d.c, d.delta, T, 2 * math.pi * 30.0, 2, old, ffi.NULL) == 0
    assert out[0] == old[0]


# ---- passivity, eq. 11 ----------------------------------------------------

@pytest.mark.parametrize("kind,order,delay", [("butter", 2, 0), ("butter", 3, 1), ("bessel", 2, 1), ("sos", 2, 0)])
def test_passivity_against_a_dense_grid(kind, order, delay):
    sos, filt = design(kind, order, 25.0)
    lp = c_loop(filt, delay)
    out = ffi.new("mw_passivity *")
    b = 0.01
    assert lib.mw_passivity_bounds(b, lp, out, ffi.NULL) == 0
    th = np.linspace(1e-6, math.pi, 400001)
    z = np.exp(1j * th)
    _, H = ss.sosfreqz(sos, worN=th)
    C = (1 - 1 / z) ** 2 / T**2 * H * z ** (-delay)             # M = 1 kg
    R = T / (2 * (1 - np.cos(th))) * np.real((1 - 1 / z) * C)
    ref_max = b / R.max() if R.max() > 0 else math.inf
    ref_min = -b / (-R).max() if (-R).max() > 0 else -math.inf
    assert out.M_max == pytest.approx(ref_max, rel=1e-5)
    assert out.M_min == pytest.approx(ref_min, rel=1e-5)


# ---- accuracy, eq. 40 -----------------------------------------------------

@pytest.mark.parametrize("kind", ["butter", "bessel", "sos"])
def test_closed_loop_impedance_against_the_formula(kind):
    sos, filt = design(kind, 3, 25.0)
    d, e = mwidth.device("phantom-l2"), mwidth.environment("soft")
    dev, env = c_dev_env(d.m, d.b, e.me, e.be, e.ke)
    lp = c_loop(filt, 1)
    w = np.geomspace(1.0, 0.9 * math.pi / T, 300)
    re, im = ffi.new("double[]", len(w)), ffi.new("double[]", len(w))
    M = 0.05
    assert lib.mw_closed_loop_impedance(dev, env, lp, 0, M, ffi.from_buffer("double[]", w), re, im,
                                        len(w), ffi.NULL) == 0
    got = np.frombuffer(ffi.buffer(re), float) + 1j * np.frombuffer(ffi.buffer(im), float)
    s, th = 1j * w, w * T
    z = np.exp(1j * th)
    _, H = ss.sosfreqz(sos, worN=th)
    ctrl = (1 - 1 / z) ** 2 / T**2 * H * z**-1 * (1 - 1 / z) / (1j * th)   # D H z^-k ZOH
    ref = (d.m + e.me) * s + (d.b + e.be) + e.ke / s + M * ctrl / s
    np.testing.assert_allclose(got, ref, rtol=1e-10)


# ---- describing-function limit cycles -------------------------------------

def test_limit_cycle_frequency_is_the_phase_crossover_of_the_filtered_loop():
    sos, filt = design("butter", 2, 25.0)
    d = mwidth.device("phantom-l2")
    dev, env = c_dev_env(d.m, d.b, 0.0, 0.0, 0.0)
    lp = c_loop(filt, 1)
    num, den = closed_loop(d.m, d.b, 0.0, 0.0, 0.0, sos, 1)
    M_max = boundary(num, den, 1.0)
    out = ffi.new("mw_limit_cycle *")
    M = 0.9 * M_max
    assert lib.mw_limit_cycle_predict(dev, env, lp, 0, M, d.delta, out, ffi.NULL) == 0
    assert out.exists == 1 and out.loop_stable == 1
    # N(A) = M_i / M with the independent boundary gain, and Lbar real at omega
    assert out.A == pytest.approx(2 * M / (math.pi * M_max), rel=1e-7)
    zz = np.exp(1j * out.omega * T)
    L = np.polyval(num, zz) / np.polyval(den, zz)
    assert abs(L.imag) < 1e-7 * abs(L.real)
    assert -1.0 / L.real == pytest.approx(M_max, rel=1e-7)


# ---- refusals -------------------------------------------------------------

def test_loop_with_filter_and_n_is_refused_naming_n():
    lp = c_loop(Filter.butter(2, 25.0), 0)
    lp.n = 2
    err = ffi.new("mw_param_error *")
    assert lib.mw_loop_check(lp, err) == lib.MW_EINVAL
    assert ffi.string(err.field) == b"n"
    lp.n = 0
    lp.filter.T = 2e-3
    assert lib.mw_loop_check(lp, err) == lib.MW_EINVAL
    assert ffi.string(err.field) == b"filter.T"
    lp.filter.T = T
    lp.filter.sos[0][4] += 1e-3          # not its own design any more
    assert lib.mw_loop_check(lp, err) == lib.MW_EINVAL
    assert ffi.string(err.field) == b"sos"


def test_grid_with_filter_kinds_equals_single_calls():
    # mw_bounds_grid.kind: element i is mw_filter_init(kind[i], n[i], 0, w0[i], T[i])
    d = mwidth.device("phantom-l2")
    envs = [mwidth.environment(e) for e in ("none", "soft", "rigid")]
    rows = [(k, n, f0, e, dl) for k in (0, 1, 2) for n in (1, 2, 4) for f0 in (15.0, 40.0)
            for e in envs for dl in (0, 1)]
    N = len(rows)
    arr = lambda vals, t="double[]": ffi.new(t, list(vals))
    keep = dict(m=arr([d.m] * N), b=arr([d.b] * N), me=arr([r[3].me for r in rows]),
                be=arr([r[3].be for r in rows]), ke=arr([r[3].ke for r in rows]), T=arr([T] * N),
                w0=arr([2 * math.pi * r[2] for r in rows]), n=arr([r[1] for r in rows], "int[]"),
                delay=arr([r[4] for r in rows], "int[]"), kind=arr([r[0] for r in rows], "int[]"))
    g = ffi.new("mw_bounds_grid *")
    g.count = N
    for k, v in keep.items():
        setattr(g, k, v)
    out = ffi.new("mw_bounds[]", N)
    err = ffi.new("mw_param_error *")
    assert lib.mw_stability_bounds_grid(g, 0, 0, 0, out, ffi.NULL, ffi.NULL, err) == 0
    kinds = {0: Filter.cascade, 1: Filter.butter, 2: Filter.bessel}
    for i, (k, n, f0, e, dl) in enumerate(rows):
        dev, env = c_dev_env(d.m, d.b, e.me, e.be, e.ke)
        ref = bounds(dev, env, c_loop(kinds[k](n, f0), dl))
        assert (out[i].M_min, out[i].M_max) == ref, rows[i]
    # user sections have no grid form
    keep["kind"][0] = lib.MW_FILTER_SOS
    g.kind = keep["kind"]
    idx = ffi.new("size_t *")
    assert lib.mw_stability_bounds_grid(g, 0, 0, 0, out, idx, ffi.NULL, err) == lib.MW_EINVAL
    assert ffi.string(err.field) == b"kind" and idx[0] == 0


@pytest.mark.parametrize("kind", ["butter", "bessel", "sos"])
def test_highest_order_and_longest_delay(kind):
    # order 8 with 16 samples of delay: the largest loop polynomials (degree 28
    # in v; the crossing polynomial num(v) den(-v) of degree 56 has its own buffer)
    sos, filt = design(kind, 8 if kind != "sos" else 6, 100.0)
    d, e = mwidth.device("medium"), mwidth.environment("soft")
    dev, env = c_dev_env(d.m, d.b, e.me, e.be, e.ke)
    lp = c_loop(filt, 16)
    num, den = closed_loop(d.m, d.b, e.me, e.be, e.ke, sos, 16)
    ref = boundary(num, den, 1.0)
    for method in ("crossings", "poles", "auto"):
        assert bounds(dev, env, lp, 0, method)[1] == pytest.approx(ref, rel=1e-7), method
