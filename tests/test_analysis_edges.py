# SPDX-License-Identifier: BSD-3-Clause
"""Edges of the analysis that the other tests did not hold: the certified
tail of the l1 norm where its bound is tight, and the size of the rounding
it does not bound (norm.h), the worst-case damping of a
robust design, the indirect law's rest flush with a moving proxy, and the
continuous bounds' confirmation of their lower end. Each test derives its
numbers independently (closed forms, an exact dyadic recurrence, the
closed-loop poles)."""
from __future__ import annotations

import dataclasses
import decimal
import math

import numpy as np
import pytest
import scipy.signal as ss

import mwidth
from mwidth import Controller, Environment, Filter
from mwidth._ffi import ffi, lib
from mwidth.law import ForceLaw


# ---- the certified tail of the l1 norm (norm.c) --------------------------

@pytest.mark.parametrize("T,f0", [(1e-3, 5.0), (1e-3, 30.0), (1e-4, 2.0)])
@pytest.mark.parametrize("rel_tol", [1e-3, 1e-6])
def test_certified_tail_is_exact_for_a_first_order_filter(T, f0, rel_tol):
    """After the input D(z) ends, a first-order section's output is one
    geometric series of one sign: the rest is |y_K|/(1 - a) exactly, and the
    certified bound S/(1 - q) ||s|| equals it (S = (1 - a^P)/(1 - a), q = a^P).
    So [l1, l1 + tail] must hold the closed-form norm (mw_norm_l1) and reach it
    to the bound's inflation; a tail constant too small (S/(1 + q)) misses it."""
    filt = Filter.cascade(1, f0)
    l1, tail, terms = ffi.new("double *"), ffi.new("double *"), ffi.new("size_t *")
    assert lib.mw_filter_norm_l1_sum(filt._c(T), rel_tol, l1, tail, terms, ffi.NULL) == 0
    exact = mwidth.l1_norm(Controller(T, filt))               # closed form (norm.h)
    rest = exact - l1[0]
    assert rest > 1e3 * np.finfo(float).eps * exact             # truncated, well above rounding
    assert l1[0] <= exact <= l1[0] + tail[0]
    # tight: the bound is the rest, plus the rounding allowance (norm.h) far below it
    assert rest <= tail[0] <= rest + 1e-10 * exact


def _shortfall(kind, order, w0T, quiet, small=1e-20):
    """(norm in 34 digits - (l1 + tail)) / norm for the filter at T = 1 ms."""
    T = 1e-3
    filt = getattr(Filter, kind)(order, w0T / (2 * math.pi * T))
    l1, tail = ffi.new("double *"), ffi.new("double *")
    assert lib.mw_filter_norm_l1(filt._c(T), 1e-12, l1, tail, ffi.NULL) == 0
    ref = _l1_decimal(filt.sos_coefficients(T), T, quiet, small)
    return float((ref - decimal.Decimal(l1[0]) - decimal.Decimal(tail[0])) / ref), float(tail[0]) / l1[0]


@pytest.mark.parametrize("kind", ["butter", "bessel"])
@pytest.mark.parametrize("order", [5, 6])
@pytest.mark.parametrize("w0T", [2e-3, 3e-3, 5e-3])
def test_upper_end_is_short_by_rounding_only_as_documented(kind, order, w0T):
    """norm.h: the upper end l1 + tail certifies the truncation only; the
    double-precision rounding of the recurrence may leave it below the norm
    summed in 34 digits by up to 6e-11 relative for Butterworth and Bessel of
    orders 5-6 at w0 T = 2e-3 to 5e-3 (Bessel 6 at 2e-3: 5.8e-11; Butterworth
    6 at 5e-3: 3.6e-12); the test holds that below 1e-10.
    The reference stops once its terms are below 1e-15 of the sum, a lower
    end of the norm good to ~1e-13: the claim is checked, not the sign."""
    short, tail_rel = _shortfall(kind, order, w0T, quiet=20, small=1e-15)
    assert short < 1e-10
    assert tail_rel <= 1e-12                       # the truncation stops at rel_tol


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["butter", "bessel"])
@pytest.mark.parametrize("order", [5, 6])
@pytest.mark.parametrize("w0T", [2e-3, 5e-3])
def test_upper_end_shortfall_against_the_whole_sum(kind, order, w0T):
    """The same against the whole sum (terms down to 1e-20 of it)."""
    short, _ = _shortfall(kind, order, w0T, quiet=2000)
    assert short < 1e-10


def _l1_decimal(sos, T, quiet_for, small):
    """sum |g[k]| of g = D H on an impulse, H the sections as given (the
    doubles taken exactly), in 34 significant digits (decimal), until the
    terms are below ``small`` of the sum for ``quiet_for`` samples."""
    ctx = decimal.Context(prec=34)
    D = decimal.Decimal
    secs = [[D(float(c)) for c in row] for row in sos]
    state = [[D(0), D(0)] for _ in secs]
    total, quiet, k = D(0), 0, 0
    T2 = ctx.multiply(D(T), D(T))
    lim = D(small)
    one = (D(1), D(-2), D(1))
    with decimal.localcontext(ctx):
        while quiet < quiet_for:
            u = one[k] if k < 3 else D(0)
            for (b0, b1, b2, a0, a1, a2), s in zip(secs, state):     # direct form II transposed
                y = (b0 * u + s[0]) / a0
                s[0] = b1 * u - a1 * y + s[1]
                s[1] = b2 * u - a2 * y
                u = y
            g = abs(u) / T2
            total += g
            quiet = quiet + 1 if g < lim * total else 0
            k += 1
    return total


# ---- the robust design's worst damping (design.py) ----------------------

def test_robust_passivity_limit_is_at_the_worst_damping():
    """With uncertainty u the passive |M| limit below passive_below is
    b (1 - u) / max(-R(w)) (eq. 11 is linear in b): R here from H by scipy's
    sosfreqz, independent of passivity.c. Taken at the nominal b it would be
    1/(1 - u) = 1.25 times too large."""
    dev = mwidth.device("phantom-l2")
    u, below, M, T, delay = 0.2, 10.0, -0.02, 1e-3, 1
    d = mwidth.design(dev, [mwidth.environment("soft")], M, uncertainty=u, passive_below=below,
                      families=("cascade",), orders=(2,), points=8, samples=0, T=T, delay=delay)
    cands = [c for c in d.candidates if math.isfinite(c.passive_M)]
    assert cands
    w = 2 * np.pi * np.geomspace(1e-3, below, 20000)
    th = w * T
    for c in cands[:4]:
        _, H = ss.sosfreqz(c.filter.sos_coefficients(T), worN=th)
        zi = np.exp(-1j * th)
        C = H * (1 - zi) ** 2 / T**2                 # M = 1 kg: C = H D
        R = T / (2 * (1 - np.cos(th))) * np.real((1 - zi) * C * zi**delay)
        assert c.passive_M == pytest.approx(dev.b * (1 - u) / np.max(-R), rel=1e-3)


# ---- the indirect law's rest (law.c) --------------------------------------

def test_indirect_rest_flush_leaves_a_moving_proxy_alone():
    """A dyadic case that the recurrence computes exactly: after x_q = a, a + e
    the coupling force is 2^-121 N (tiny, so the law checks the proxy's rest),
    the proxy sits 2^-141 m from x_q but moves at 4e-25 m/s (> 1e-30 m/s): it is
    not at rest, and the next forces are the plain recurrence's, -Bc v_p."""
    T, Mp, Kc, Bc = 2.0**-10, 1.0, 2.0**18, 2.0**8
    law = ForceLaw(M=0.0, n=0, f0=100.0, T=T, F_max=1e3, renderer="indirect", Mp=Mp, Kc=Kc, Bc=Bc)
    law.reset(0.0)
    a, e = 2.0**-90, 2.0**-140
    xs = [a, a + e, a + e, a + e, a + e]
    xp = vp = x1 = 0.0
    ref = []
    for x in xs:                                         # the recurrence of law.h, no flush
        F = Kc * (x - xp) + Bc * ((x - x1) / T - vp)
        vp += T * F / Mp
        xp += T * vp
        x1 = x
        ref.append(F)
    assert ref[1] == 2.0**-121 and 0 < abs(ref[1]) < 1e-30     # the flag is set
    assert abs(xs[1] - (2.0**-90 + 2.0**-141)) < 1e-30          # the proxy on x_q ...
    assert ref[2] == -(2.0**-73)                                 # ... but moving: -Bc v_p
    assert [law.step(x) for x in xs] == ref


# ---- the continuous bounds' confirmation (stability.c) ------------------

def test_continuous_lower_bound_is_confirmed_by_the_poles():
    """A case (found by a random search) where the phase crossings of the
    continuous model give M_min = -99.6 kg, but the loop is unstable below
    -1.094 kg: the default method must confirm M_min on the poles (the largest
    real part changes sign there) and fall back to them, not trust M_max's
    confirmation alone."""
    d = mwidth.Device(0.020920167531421105, 0.0)
    e = Environment(0.0063752492370774076, 0.00202207416360148, 459858.3252536298)
    c = Controller(0.004598957969321501, Filter.butter(2, 12.123092366742434), 5)
    cross = mwidth.stability_bounds(d, c, e, model="continuous", method="crossings")
    b = mwidth.stability_bounds(d, c, e, model="continuous")

    def re_max(M):
        return mwidth.closed_loop_radius(d, dataclasses.replace(c, M=M), e, model="continuous")

    assert re_max(0.999 * cross.M_max) < 0 < re_max(1.001 * cross.M_max)    # M_max: right
    assert re_max(0.5 * cross.M_min) > 0                                      # M_min: a crossing missed
    assert re_max(0.99 * b.M_min) < 0 < re_max(1.01 * b.M_min)
    assert b.M_min == pytest.approx(-1.0942529839519461, rel=1e-6)
    assert b.M_max == pytest.approx(cross.M_max, rel=1e-12)
