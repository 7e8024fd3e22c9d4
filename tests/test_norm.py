# SPDX-License-Identifier: BSD-3-Clause
"""||D H^n||_1 closed form vs summed impulse response, and eq. (37)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal

import mwidth
from values import options, values

F0S = [1.0, 2.0, 5.0, 12.5, 25.0, 60.0, 110.0, 200.0]


def ctl(T: float, n: int, f0: float | None = None, w0: float | None = None) -> mwidth.Controller:
    """The controller of H(z)^n at T [s], cut-off f0 [Hz] or w0 [rad/s]."""
    return mwidth.Controller(T, mwidth.Filter.cascade(n, f0, w0=w0))


def enc(c: float, delta: float) -> mwidth.Device:
    """A device of Coulomb friction c [N] and encoder resolution delta [m]
    (its m and b do not enter eq. 37)."""
    return mwidth.Device(m=1.0, b=0.0, c=c, delta=delta)


@pytest.mark.parametrize("T", [1e-4, 5e-4, 1e-3, 2e-3])
@pytest.mark.parametrize("n", range(0, 5))
def test_closed_form_matches_sum(T: float, n: int) -> None:
    for f0 in F0S:
        if f0 >= 0.5 / T:
            continue
        closed = mwidth.l1_norm(ctl(T, n, f0))
        s, tail, terms = mwidth.l1_norm_sum(ctl(T, n, f0), rel_tol=1e-13)
        assert tail <= 1e-13 * s
        assert s <= closed * (1 + 1e-9) and closed <= (s + tail) * (1 + 1e-9)
        assert closed == pytest.approx(s, rel=1e-9)


def test_closed_form_against_scipy_impulse_response() -> None:
    # an independent third computation: scipy.signal.lfilter of the transfer
    # function (1 - z^-1)^2 (1-a)^n / (T^2 (1 - a z^-1)^n)
    T, f0 = 1e-3, 30.0
    a = math.exp(-2 * math.pi * f0 * T)
    for n in range(0, 5):
        b = np.polymul([1, -2, 1], [(1 - a) ** n]) / T**2
        den = np.poly([a] * n) if n else np.array([1.0])
        imp = np.zeros(20000)
        imp[0] = 1
        g = signal.lfilter(b, den, imp)
        assert mwidth.l1_norm(ctl(T, n, f0)) == pytest.approx(np.abs(g).sum(), rel=1e-9)


def test_small_orders_explicit() -> None:
    T, w0 = 1e-3, 150.0
    a = math.exp(-w0 * T)
    assert mwidth.l1_norm(ctl(T, 0)) == pytest.approx(4 / T**2, rel=1e-15)
    assert mwidth.l1_norm(ctl(T, 1, w0=w0)) == pytest.approx(2 * (1 - a) * (2 - a) / T**2, rel=1e-13)


def test_noise_free_mass_formula_and_fig11_trends() -> None:
    c, d, T = 0.11, 52.5e-6, 1e-3
    # eq. 37: |M| <= 2c / (delta ||D H^n||_1)
    l1 = mwidth.l1_norm(ctl(T, 2, 30.0))
    assert mwidth.noise_free_mass(enc(c, d), ctl(T, 2, 30.0)) == pytest.approx(2 * c / (d * l1), rel=1e-15)
    # Fig. 11 / Sec. V: more friction, finer encoder, more filtering -> larger noise-free range
    nf = mwidth.noise_free_mass(enc(c, d), ctl(T, 2, 30.0))
    assert mwidth.noise_free_mass(enc(2 * c, d), ctl(T, 2, 30.0)) == pytest.approx(2 * nf)
    assert mwidth.noise_free_mass(enc(c, d / 4), ctl(T, 2, 30.0)) == pytest.approx(4 * nf)
    f0 = np.linspace(1, 100, 60)
    prev = None
    for n in (1, 2, 3):
        M = np.array([mwidth.noise_free_mass(enc(c, d), ctl(T, n, f)) for f in f0])
        assert np.all(np.diff(M) < 0)          # lower cut-off: larger bound
        if prev is not None:
            assert np.all(M > prev)            # higher order: larger bound
        prev = M
    # without filtering the bound is c/(2 delta) * T^2 ... = 2c T^2/(4 delta)
    assert mwidth.noise_free_mass(enc(c, d), ctl(T, 0)) == pytest.approx(c * T**2 / (2 * d), rel=1e-14)


def test_sec_vii_noise_experiment_is_bracketed() -> None:
    # Fig. 17(b)/(c): Phantom, n = 2, f0 = 30 Hz: no limit cycle at M = 50 g,
    # limit cycles at M = 150 g. Eq. 37 is sufficient, so its bound must not
    # exceed the experimental onset (150 g); we compute 61 g.
    ph = mwidth.device("phantom-l2")
    M = mwidth.noise_free_mass(enc(ph.c, ph.delta),
                               mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0)))
    assert 0.05 < M < 0.15
    assert M == pytest.approx(0.0610, abs=5e-4)


@pytest.mark.parametrize("kw,pattern", [
    ({"c": -0.1}, r"c must be in \[0, 10000\] N"),
    ({"delta": 0.0}, r"delta must be in \[1e-12, 1\] m"),
    ({"T": 0.0}, r"T must be"),
    ({"n": 9}, r"n .*must be in \[0, 8\]"),
    ({"f0": 600.0}, r"f0 must be in \[0.0159155, 500\) Hz"),
])
def test_noise_free_mass_rejects(kw: dict, pattern: str) -> None:
    args = {"c": 0.1, "delta": 1e-5, "T": 1e-3, "f0": 20.0, "n": 2}
    args.update(kw)
    with pytest.raises(ValueError, match=pattern):
        mwidth.noise_free_mass(*values({"n": 2, "m": 1.0, "b": 0.0, **args})[:2],
                               **options(args))


def test_sum_reports_non_convergence() -> None:
    with pytest.raises(mwidth.MwError, match="did not converge"):
        mwidth.l1_norm_sum(mwidth.Controller(1e-4, mwidth.Filter.cascade(3, 1.0)), max_terms=100)


def test_cutoff_floor_and_extreme_inputs() -> None:
    T = 1e-3
    # w0 T >= 1e-4: below, a section is hardly a filter and the impulse response
    # of D H^n would last ~n/(w0 T) samples; such a cut-off is refused at once
    with pytest.raises(ValueError, match=r"w0 must be in \[0.1, 3141.59\) rad/s, got 9.99"):
        mwidth.l1_norm(ctl(T, 8, w0=1e-39))
    with pytest.raises(ValueError, match=r"w0 must be in \[0.1,"):
        mwidth.ForceLaw(M=0.1, n=2, w0=1e-3, T=T)
    # at the floor itself both forms still agree, to the eps/(w0 T)^2 = 1e-8
    # that any second difference of so slow a response keeps (norm.h)
    for n in (2, 8):
        closed = mwidth.l1_norm(ctl(T, n, w0=1e-4 / T))
        s, tail, terms = mwidth.l1_norm_sum(ctl(T, n, w0=1e-4 / T),
                                            rel_tol=1e-12)
        assert terms > 1e5 and closed == pytest.approx(s, rel=2e-8)
    # the largest friction over the finest encoder stays a finite number
    M = mwidth.noise_free_mass(enc(1e4, 1e-12), ctl(T, 8, w0=1e-4 / T))
    assert np.isfinite(M) and M == pytest.approx(2e4 / (1e-12 * mwidth.l1_norm(ctl(T, 8, w0=1e-4 / T))))
    # counts that fit int32 but whose position overflows a double
    with pytest.raises(ValueError, match=r"x\[0\]"):
        mwidth.quantize([-1.7976931348623157e308], 8.7e304)
