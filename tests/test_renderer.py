# SPDX-License-Identifier: BSD-3-Clause
"""Z-Width (renderer.h): springs, dampers, masses and the virtual coupling to
a proxy, against computations that share no code with the library: a
closed-loop state matrix assembled here sample by sample from the
renderer's own equations (scipy's ZOH plant, the filter's sections from
scipy), Colgate and Schenkel's closed form, and direct impulse-response sums."""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal as ss

import mwidth
from mwidth import Filter
from mwidth._ffi import ffi, lib

RNG = np.random.default_rng(11)
VARY = {"M": 0, "K": 1, "B": 2}


def c_loop(T, delay, filt=None, n=2, f0=25.0):
    lp = ffi.new("mw_loop *")
    lp.T = T
    lp.delay = delay
    if filt is None:
        lp.n, lp.w0 = n, 2 * math.pi * f0
    else:
        lp.filter = filt._c(T)[0]
    return lp


def renderer(kind="direct", **p):
    r = ffi.new("mw_renderer *")
    lib.mw_renderer_default(r)
    r.kind = lib.MW_RENDERER_INDIRECT if kind == "indirect" else lib.MW_RENDERER_DIRECT
    for k, v in p.items():
        setattr(r, k, v)
    return r


def dev_env(d, e):
    return (ffi.new("mw_device *", [d.m, d.b, d.c, d.delta]), ffi.new("mw_env *", [e.me, e.be, e.ke]))


def c_bounds(dev, env, lp, r, vary, method=0):
    out = ffi.new("mw_range *")
    err = ffi.new("mw_param_error *")
    assert lib.mw_renderer_bounds(dev, env, lp, r, VARY[vary], method, out, err) == 0, ffi.string(err.field)
    return out


def c_passivity(b, lp, r, vary):
    out = ffi.new("mw_range *")
    err = ffi.new("mw_param_error *")
    assert lib.mw_renderer_passivity(b, lp, r, VARY[vary], out, err) == 0, ffi.string(err.field)
    return out


# ---- an independent closed loop, sample by sample -------------------------

class Loop:
    """The sampled-data loop as a linear map of its whole state, written from
    renderer.h's equations: plant (x, v) by scipy's ZOH, x_q = x (no
    quantization), the renderer's memory, and the delay line of forces."""

    def __init__(self, d, e, T, delay, kind, p, sos=None):
        Mt, Bt, K = d.m + e.me, d.b + e.be, e.ke
        A = np.array([[0.0, 1.0], [-K / Mt, -Bt / Mt]])
        Bm = np.array([[0.0], [1.0 / Mt]])
        self.Ad, self.Bd, *_ = ss.cont2discrete((A, Bm, np.eye(2), np.zeros((2, 1))), T, method="zoh")
        self.T, self.k, self.kind, self.p, self.sos = T, delay, kind, p, sos
        # state: x, v | x[k-1] | direct: x[k-2], the sections' z; indirect: x_p, v_p | F[k-1..k-d]
        self.nr = 1 + 2 * len(sos) if kind == "direct" else 2
        self.n = 3 + self.nr + delay

    def step(self, s):
        T, p = self.T, self.p
        x, v, x1 = s[0], s[1], s[2]
        mem = list(s[3:3 + self.nr])
        Fq = list(s[3 + self.nr:])
        if self.kind == "direct":
            x2, z = mem[0], mem[1:]
            u = (x - 2 * x1 + x2) / T**2
            new_z = []
            for i, row in enumerate(self.sos):       # direct form II transposed, as sosfilt
                b0, b1, b2, _, a1, a2 = row
                y = b0 * u + z[2 * i]
                new_z += [b1 * u - a1 * y + z[2 * i + 1], b2 * u - a2 * y]
                u = y
            F = p["K"] * x + p["B"] * (x - x1) / T + p["M"] * u
            new_mem = [x1] + new_z
        else:
            xp, vp = mem
            Fc = p["Kc"] * (x - xp) + p["Bc"] * ((x - x1) / T - vp)
            vp = vp + T * Fc / p["Mp"]
            xp = xp + T * vp
            F = Fc
            new_mem = [xp, vp]
        seq = [F] + Fq                                # F[k], F[k-1], ...
        applied = -seq[self.k]                        # k samples of delay, then ZOH
        xv = self.Ad @ np.array([x, v]) + self.Bd[:, 0] * applied
        return np.r_[xv, x, new_mem, seq[:self.k]]

    def matrix(self):
        return np.column_stack([self.step(e) for e in np.eye(self.n)])

    def radius(self, free):
        """spectral radius without the `free` eigenvalues at exactly 1 (the
        free translation of renderer.h)"""
        lam = np.linalg.eigvals(self.matrix())
        if free:
            idx = np.argsort(np.abs(lam - 1.0))[:free]
            assert np.all(np.abs(lam[idx] - 1.0) < 1e-9), lam[idx]
            lam = np.delete(lam, idx)
        return np.max(np.abs(lam))


def state_radius(d, e, T, delay, kind, p, sos, free):
    return Loop(d, e, T, delay, kind, p, sos).radius(free)


def free_modes(d, e, kind, p):
    """eigenvalues at exactly 1 (renderer.h): none with ke > 0; otherwise the
    device position (and its velocity, with b + be = 0) unless the renderer
    holds it -- the direct K holds position, B velocity; the indirect
    renderer never holds the pair's common translation."""
    if e.ke > 0:
        return 0
    undamped = d.b + e.be == 0
    if kind == "direct":
        if p["K"] != 0:
            return 0
        return 2 if undamped and p["B"] == 0 else 1
    return 2 if undamped else 1


DIRECT_CASES = [  # device, env, T, delay, filter, K, B, M, vary
    ("phantom-l2", "none", 1e-3, 1, ("butter", 2, 25.0), 0.0, 0.0, 0.1, "K"),
    ("phantom-l2", "soft", 1e-3, 0, ("cascade", 2, 30.0), 50.0, 0.0, 0.0, "B"),
    ("medium", "medium", 5e-4, 2, ("bessel", 3, 40.0), 20.0, 0.05, 0.2, "M"),
    ("small", "rigid", 1e-3, 1, ("cascade", 1, 20.0), 10.0, 0.02, -0.01, "K"),
    ("large", "none", 1e-3, 0, ("butter", 4, 60.0), 0.0, 0.5, 0.3, "B"),
]


@pytest.mark.parametrize("dname,ename,T,delay,fspec,K,B,M,vary", DIRECT_CASES)
def test_direct_bounds_against_the_state_matrix(dname, ename, T, delay, fspec, K, B, M, vary):
    d, e = mwidth.device(dname), mwidth.environment(ename)
    kind, order, f0 = fspec
    filt = getattr(Filter, kind)(order, f0)
    sos = filt.sos_coefficients(T)
    p = dict(K=K, B=B, M=M)
    dev, env = dev_env(d, e)
    lp = c_loop(T, delay, filt)
    for method in (0, 1, 2):
        out = c_bounds(dev, env, lp, renderer(**p), vary, method)
        assert out.min < out.max
        if vary == "B" and e.ke == 0:
            # the real root at z = 1 leaves when the total damping b + be + B
            # changes sign: a closed form (the state matrix's eigenvalues are
            # a near-Jordan pair there, good to 1e-8 only)
            assert out.min == pytest.approx(-(d.b + e.be), rel=1e-12)
            out.min = -math.inf
        check_ends(out, p, vary, lambda q: state_radius(d, e, T, delay, "direct", q, sos,
                                                         free_modes(d, e, "direct", q)))


def check_ends(out, p, key, radius, rel=1e-7):
    """just inside each finite end the state matrix is stable, just outside it
    is not (an end at exactly 0 is checked from the inside only: there the
    free translation sits at z = 1)"""
    for end, outward in ((out.min, -1.0), (out.max, 1.0)):
        if not math.isfinite(end):
            continue
        other = out.max if outward < 0 else out.min
        h = rel * abs(end) if end != 0.0 else 1e-4 * (abs(other) if math.isfinite(other) else 1.0)
        q = dict(p)
        q[key] = end - outward * h
        assert radius(q) < 1.0, ("inside", key, end)
        if end != 0.0:
            q[key] = end + outward * h
            assert radius(q) > 1.0, ("outside", key, end)


INDIRECT_CASES = [  # device, env, T, delay, Mp, Kc, Bc, vary
    ("phantom-l2", "none", 1e-3, 1, 0.2, 500.0, 0.5, "M"),
    ("phantom-l2", "soft", 1e-3, 0, 0.1, 800.0, 0.2, "K"),
    ("medium", "rigid", 1e-3, 0, 0.5, 2000.0, 1.0, "B"),
    ("phantom-l2", "medium", 1e-3, 1, 0.05, 400.0, 0.3, "B"),
    ("small", "medium", 5e-4, 2, 0.05, 300.0, 0.05, "M"),
]


@pytest.mark.parametrize("dname,ename,T,delay,Mp,Kc,Bc,vary", INDIRECT_CASES)
def test_indirect_bounds_against_the_state_matrix(dname, ename, T, delay, Mp, Kc, Bc, vary):
    d, e = mwidth.device(dname), mwidth.environment(ename)
    p = dict(Mp=Mp, Kc=Kc, Bc=Bc)
    key = {"M": "Mp", "K": "Kc", "B": "Bc"}[vary]
    dev, env = dev_env(d, e)
    lp = c_loop(T, delay)
    free = free_modes(d, e, "indirect", p)
    assert state_radius(d, e, T, delay, "indirect", p, None, free) < 1.0
    for method in (0, 1, 2):
        out = c_bounds(dev, env, lp, renderer("indirect", **p), vary, method)
        assert out.given_ok == 1
        assert out.min < p[key] < out.max
        check_ends(out, p, key, lambda q: state_radius(d, e, T, delay, "indirect", q, None, free))


def test_indirect_radius_equals_the_state_matrix():
    for _ in range(10):
        d, e = mwidth.device(RNG.choice(["phantom-l2", "small", "medium"])), mwidth.environment(
            RNG.choice(["none", "soft", "rigid"]))
        p = dict(Mp=float(RNG.uniform(0.02, 0.5)), Kc=float(RNG.uniform(50, 1500)), Bc=float(RNG.uniform(0, 1)))
        k = int(RNG.integers(0, 3))
        dev, env = dev_env(d, e)
        rad = ffi.new("double *")
        assert lib.mw_renderer_radius(dev, env, c_loop(1e-3, k), renderer("indirect", **p), rad, ffi.NULL) == 0
        ref = state_radius(d, e, 1e-3, k, "indirect", p, None, free_modes(d, e, "indirect", p))
        assert rad[0] == pytest.approx(ref, rel=1e-9, abs=1e-12)


def test_uncoupled_spring_bound_tends_to_2_b_plus_B_over_T():
    # a virtual wall on a free device, no delay, no filter term: K_max -> 2 (b + B)/T
    d = mwidth.device("phantom-l2")
    dev, env = dev_env(d, mwidth.environment("none"))
    B = 0.05
    errs = []
    for T in (1e-3, 1e-4, 1e-5):
        out = c_bounds(dev, env, c_loop(T, 0), renderer(B=B), "K")
        errs.append(abs(out.max * T / (2 * (d.b + B)) - 1.0))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-2


# ---- passivity -------------------------------------------------------------

def test_spring_damper_passivity_is_colgate_schenkel():
    for _ in range(20):
        T = float(10 ** RNG.uniform(-4, -2))
        b = float(RNG.uniform(0.01, 1.0))
        B = float(RNG.uniform(-0.9, 0.9) * b)
        K = float(RNG.uniform(0, 1) * 2 * (b - abs(B)) / T)
        lp = c_loop(T, 0)
        out = c_passivity(b, lp, renderer(B=B), "K")
        assert out.max == pytest.approx(2 * (b - abs(B)) / T, rel=1e-12)
        assert out.min == 0.0 and out.omega_min == 0.0     # K >= 0: the pole at DC
        out = c_passivity(b, lp, renderer(K=K), "B")
        assert out.max == pytest.approx(b - K * T / 2, rel=1e-12)
        assert out.min == pytest.approx(-(b - K * T / 2), rel=1e-12)


def _k_max_brute(b, B, T, delay):
    """The passive K limit by brute force over c = cos(wT) of R(th) in
    renderer.h: K T sin(th/2 + k th)/(2 sin(th/2)) - B cos((1 + k) th) < b;
    delay 0: K T/2 + |B| (Colgate and Schenkel); delay 1:
    K T (1 + 2c)/2 + B (1 - 2c^2)."""
    if delay == 0:
        return 2 * (b - abs(B)) / T
    c = np.linspace(-1.0, 1.0, 400001)
    lo, hi = 0.0, 4 * b / T
    for _ in range(200):
        K = 0.5 * (lo + hi)
        lo, hi = (K, hi) if np.max(K * T * (1 + 2 * c) / 2 + B * (1 - 2 * c * c)) <= b else (lo, K)
    return lo


@pytest.mark.parametrize("delay", [0, 1])
@pytest.mark.parametrize("B", [-0.05, 0.0, 0.02, 0.06])
def test_spring_passivity_starts_at_zero_and_ends_at_the_closed_form(delay, B):
    # the case: b = 0.1, T = 1 ms, B = 0.02 reported -inf < K < 160 N/m
    T, b = 1e-3, 0.1
    out = c_passivity(b, c_loop(T, delay), renderer(B=B), "K")
    assert out.min == 0.0 and out.omega_min == 0.0
    assert out.max == pytest.approx(_k_max_brute(b, B, T, delay), rel=1e-6)


@pytest.mark.parametrize("vary", ["B", "M"])
@pytest.mark.parametrize("delay", [0, 1])
def test_a_negative_spring_is_never_passive(vary, delay):
    # F/V = K T/(1 - z^-1): a pole at z = 1 with residue K < 0, whatever b, B and M are
    out = c_passivity(10.0, c_loop(1e-3, delay), renderer(K=-5.0, B=0.01, M=0.001), vary)
    assert not out.given_ok and math.isnan(out.min) and math.isnan(out.max)
    # K = 0 is the edge, and passive
    out = c_passivity(10.0, c_loop(1e-3, delay), renderer(K=0.0, B=0.01, M=0.001), vary)
    assert out.given_ok and out.min <= 0.01 <= out.max if vary == "B" else out.given_ok


def test_negative_mass_with_a_spring_is_the_springless_range_shifted():
    # M and B enter through (1 - z^-1): no pole at DC, so a spring K > 0 only
    # moves the M range (eq. 11 is affine in M and K); a negative M stays passive
    # where b covers it
    T, b, K = 1e-3, 0.1, 20.0
    lp = c_loop(T, 0, n=0)
    out = c_passivity(b, lp, renderer(K=K, M=-1e-5), "M")
    assert out.given_ok and out.min < -1e-5 < 0.0 < out.max
    # n = 0, delay 0: R_M = (T/2) Re{(1 - e^{-j th})^3}/(T^2 (1 - cos th)) =
    # -(2/T) 2 sin(th/2) sin(3 th/2), whose largest value for M < 0 is at
    # max sin(x) sin(3x) = 9/16; the spring takes K T/2 of b:
    # M_min = -(b - K T/2) (8/9) T
    assert out.min == pytest.approx(-(b - K * T / 2) * 8 * T / 9, rel=1e-9)


def _proxy_roots(Mp, Kc, Bc, T):
    return np.roots([Mp, Kc * T * T + Bc * T - 2 * Mp, Mp - Bc * T])


@pytest.mark.parametrize("Mp,Kc,Bc", [(0.01, 1e5, 1.0), (0.01, 1e3, 50.0), (0.01, 1e6, 0.05)])
def test_indirect_with_an_unstable_proxy_is_never_passive(Mp, Kc, Bc):
    # these were reported passive (Kc up to inf): the frequency test of eq. 11
    # reads C on the unit circle, which says nothing of a C with a pole outside
    T = 1e-3
    assert np.max(np.abs(_proxy_roots(Mp, Kc, Bc, T))) > 1.0
    for vary in ("K", "B", "M"):
        out = c_passivity(0.1, c_loop(T, 0), renderer("indirect", Mp=Mp, Kc=Kc, Bc=Bc), vary)
        assert not out.given_ok and math.isnan(out.max)


def test_indirect_passive_coupling_ends_before_the_proxy_diverges():
    # a damped device (b = 1e4 N*s/m): eq. 11 on the unit circle no longer binds Kc
    # before the proxy's own recursion diverges, which is then the end
    T, Mp, Bc = 1e-3, 0.01, 5.0
    out = c_passivity(1e4, c_loop(T, 0), renderer("indirect", Mp=Mp, Kc=100.0, Bc=Bc), "K")
    edge = (4 * Mp - 2 * Bc * T) / T**2          # Jury: Kc T^2 + 2 Bc T < 4 Mp
    assert out.given_ok and out.max == pytest.approx(edge, rel=1e-9)
    assert np.max(np.abs(_proxy_roots(Mp, out.max * (1 - 1e-6), Bc, T))) < 1.0
    assert np.max(np.abs(_proxy_roots(Mp, out.max * (1 + 1e-6), Bc, T))) > 1.0


def test_mass_passivity_is_the_m_renderer_range():
    lp = c_loop(1e-3, 1, Filter.butter(2, 25.0))
    ref = ffi.new("mw_passivity *")
    assert lib.mw_passivity_bounds(0.1, lp, ref, ffi.NULL) == 0
    out = c_passivity(0.1, lp, renderer(), "M")
    assert out.max == pytest.approx(ref.M_max, rel=1e-9)
    assert out.min == pytest.approx(ref.M_min, rel=1e-9)


def test_indirect_passivity_against_a_dense_grid():
    T, b = 1e-3, 0.1
    p = dict(Mp=0.2, Kc=100.0, Bc=0.02)
    out = c_passivity(b, c_loop(T, 0), renderer("indirect", **p), "K")
    th = np.linspace(1e-6, math.pi, 200001)

    def worst(Kc):
        q = np.exp(-1j * th)
        d1 = 1 - q
        C = p["Mp"] * d1**2 * (Kc * T + p["Bc"] * d1) / (
            T * (p["Mp"] * d1**2 + p["Bc"] * T * (q - q**2) + Kc * T**2 * q))
        return np.max(T / (2 * (1 - np.cos(th))) * np.real(d1 * C))

    assert worst(p["Kc"]) < b
    assert worst(out.max * (1 - 1e-6)) < b < worst(out.max * (1 + 1e-4))


# ---- the l1 norm and the noise condition -----------------------------------

def test_direct_l1_against_the_impulse_response():
    T = 1e-3
    filt = Filter.bessel(3, 30.0)
    sos = filt.sos_coefficients(T)
    K, B, M = 40.0, 0.3, 0.15
    l1, tail = ffi.new("double *"), ffi.new("double *")
    assert lib.mw_renderer_norm_l1(c_loop(T, 0, filt), renderer(K=K, B=B, M=M), 1e-12, l1, tail, ffi.NULL) == 0
    x = np.zeros(100000)
    x[0] = 1.0
    c = K * x + B * np.r_[x[0], np.diff(x)] / T + M * ss.sosfilt(sos, np.convolve(x, [1, -2, 1])[:len(x)]) / T**2
    assert l1[0] == pytest.approx(np.sum(np.abs(c)), rel=1e-9)


def test_indirect_l1_against_the_impulse_response():
    T = 1e-3
    p = dict(Mp=0.2, Kc=500.0, Bc=0.5)
    l1, tail = ffi.new("double *"), ffi.new("double *")
    assert lib.mw_renderer_norm_l1(c_loop(T, 0), renderer("indirect", **p), 1e-12, l1, tail, ffi.NULL) == 0
    # the renderer's own recurrence on a unit position impulse
    n = 200000
    x = np.zeros(n)
    x[0] = 1.0
    xp = vp = x1 = 0.0
    out = np.zeros(n)
    for k in range(n):
        Fc = p["Kc"] * (x[k] - xp) + p["Bc"] * ((x[k] - x1) / T - vp)
        vp += T * Fc / p["Mp"]
        xp += T * vp
        x1 = x[k]
        out[k] = Fc
    assert abs(out[-1]) < 1e-12 * np.sum(np.abs(out))
    assert l1[0] == pytest.approx(np.sum(np.abs(out)), rel=1e-9)


def test_unstable_proxy_is_refused():
    l1, tail = ffi.new("double *"), ffi.new("double *")
    err = ffi.new("mw_param_error *")
    # Kc T^2 / Mp > 4: the proxy on its spring alone diverges (semi-implicit Euler)
    r = renderer("indirect", Mp=0.001, Kc=5000.0, Bc=0.0)
    assert lib.mw_renderer_norm_l1(c_loop(1e-3, 0), r, 1e-9, l1, tail, err) == lib.MW_EINVAL
    assert ffi.string(err.field) == b"Kc"


# ---- the M renderer is today's --------------------------------------------

def test_direct_with_no_spring_or_damper_is_the_m_renderer():
    d, e = mwidth.device("phantom-l2"), mwidth.environment("soft")
    dev, env = dev_env(d, e)
    lp = c_loop(1e-3, 1)
    for method, fn in ((0, lib.mw_stability_bounds), (1, lib.mw_stability_bounds_crossings),
                       (2, lib.mw_stability_bounds_poles)):
        ref = ffi.new("mw_bounds *")
        assert fn(dev, env, lp, 0, ref, ffi.NULL) == 0
        out = c_bounds(dev, env, lp, renderer(M=0.2), "M", method)
        assert (out.min, out.max) == (ref.M_min, ref.M_max)
    w = np.geomspace(1.0, 3000.0, 50)
    re, im = ffi.new("double[]", 50), ffi.new("double[]", 50)
    r2, i2 = ffi.new("double[]", 50), ffi.new("double[]", 50)
    wb = ffi.from_buffer("double[]", w)
    assert lib.mw_closed_loop_impedance(dev, env, lp, 0, 0.2, wb, re, im, 50, ffi.NULL) == 0
    assert lib.mw_renderer_impedance(dev, env, lp, renderer(M=0.2), wb, r2, i2, 50, ffi.NULL) == 0
    np.testing.assert_allclose(np.frombuffer(ffi.buffer(r2), float), np.frombuffer(ffi.buffer(re), float),
                               rtol=1e-13)
    np.testing.assert_allclose(np.frombuffer(ffi.buffer(i2), float), np.frombuffer(ffi.buffer(im), float),
                               rtol=1e-13)
    a, b = ffi.new("mw_limit_cycle *"), ffi.new("mw_limit_cycle *")
    assert lib.mw_limit_cycle_predict(dev, env, lp, 0, 0.2, d.delta, a, ffi.NULL) == 0
    assert lib.mw_renderer_limit_cycle(dev, env, lp, renderer(M=0.2), d.delta, b, ffi.NULL) == 0
    assert b.A == pytest.approx(a.A, rel=1e-9) and b.omega == pytest.approx(a.omega, rel=1e-9)


# ---- refusals --------------------------------------------------------------

@pytest.mark.parametrize("field,value", [("Mp", 0.0), ("Mp", -1.0), ("Kc", 0.0), ("Bc", -0.1),
                                         ("Kc", math.inf), ("Mp", math.nan)])
def test_bad_indirect_values_are_refused_by_name(field, value):
    r = renderer("indirect")
    setattr(r, field, value)
    err = ffi.new("mw_param_error *")
    assert lib.mw_renderer_check(r, err) == lib.MW_EINVAL
    assert ffi.string(err.field).decode() == field


@pytest.mark.parametrize("field", ["K", "B", "M"])
def test_bad_direct_values_are_refused_by_name(field):
    r = renderer()
    setattr(r, field, math.nan)
    err = ffi.new("mw_param_error *")
    out = ffi.new("mw_range *")
    d = mwidth.device("phantom-l2")
    dev, env = dev_env(d, mwidth.environment("none"))
    assert lib.mw_renderer_bounds(dev, env, c_loop(1e-3, 0), r, 0, 0, out, err) == lib.MW_EINVAL
    assert ffi.string(err.field).decode() == field
