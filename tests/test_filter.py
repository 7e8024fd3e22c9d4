# SPDX-License-Identifier: BSD-3-Clause
"""mw_filter / mwidth.Filter: the low-pass as one value.

References are independent of lib/model/filter.c: scipy's designs (butter, bessel,
sos2tf, sosfilt, sosfreqz, freqz), a recurrence of eq. (3) written out here,
the force law of eq. (4) with D(z) applied here, numpy's roots, and the
defining properties of the families (Butterworth |H| = 1/sqrt 2 at the
pre-warped cut-off, phase-normalised Bessel phase -N pi/4 there).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal as ss

import mwidth
from mwidth import Filter

ORDERS = range(1, 9)
# (f0 as a fraction of the sample rate, T): from the cut-off floor w0 T = 1e-4
# to just below Nyquist, at several sample periods
CASES = [(1.0001e-4 / (2 * math.pi), 1e-3), (1e-3, 1e-3), (0.025, 1e-3), (0.1, 2.5e-4),
         (0.25, 1e-4), (0.3, 1e-6), (0.45, 1.0), (0.499, 1e-3)]


def scipy_sos(kind: str, N: int, f0: float, T: float, output: str = "sos"):
    if kind == "butter":
        return ss.butter(N, f0, fs=1 / T, output=output)
    return ss.bessel(N, f0, norm="phase", fs=1 / T, output=output)


def row_error(ours: np.ndarray, ref: np.ndarray) -> float:
    """max deviation per row: numerator relative to the row's largest b,
    denominator absolute (a0 = 1 sets its scale)."""
    sb = np.max(np.abs(ref[:, :3]), axis=1, keepdims=True)
    return float(max(np.max(np.abs(ours[:, :3] - ref[:, :3]) / sb), np.max(np.abs(ours[:, 3:] - ref[:, 3:]))))


@pytest.mark.parametrize("kind", ["butter", "bessel"])
def test_sections_and_tf_match_scipy(kind: str) -> None:
    worst_sos = worst_tf = 0.0
    for N in ORDERS:
        for frac, T in CASES:
            f0 = frac / T
            filt = getattr(Filter, kind)(N, f0)
            ours, ref = filt.sos_coefficients(T), scipy_sos(kind, N, f0, T)
            assert ours.shape == ref.shape, (N, frac)
            worst_sos = max(worst_sos, row_error(ours, ref))
            num, den = filt.polynomials(T)
            b, a = scipy_sos(kind, N, f0, T, output="ba")
            assert len(num) == len(den) == N + 1
            worst_tf = max(worst_tf, np.max(np.abs(num - b)) / np.max(np.abs(b)),
                           np.max(np.abs(den - a)) / np.max(np.abs(a)))
    assert worst_sos <= 1e-12
    assert worst_tf <= 1e-12


@pytest.mark.parametrize("kind", ["butter", "bessel", "cascade"])
def test_polynomials_match_sos2tf(kind: str) -> None:
    for N in ORDERS:
        for frac, T in CASES[1:]:
            filt = getattr(Filter, kind)(N, frac / T)
            num, den = filt.polynomials(T)
            b, a = ss.sos2tf(filt.sos_coefficients(T))
            pad = len(b) - len(num)      # sos2tf keeps the padded rows' trailing zeros
            assert pad >= 0 and np.all(b[len(num):] == 0) and np.all(a[len(den):] == 0)
            assert np.max(np.abs(num - b[:len(num)])) <= 1e-12 * np.max(np.abs(b))
            assert np.max(np.abs(den - a[:len(den)])) <= 1e-12 * np.max(np.abs(a))


@pytest.mark.parametrize("kind", ["butter", "bessel", "cascade"])
def test_step_matches_sosfilt(kind: str) -> None:
    rng = np.random.default_rng(10)
    u = rng.standard_normal(4000)
    worst = 0.0
    for N in ORDERS:
        for frac, T in [(0.01, 1e-3), (0.025, 1e-3), (0.2, 1e-4), (0.45, 1e-3)]:
            filt = getattr(Filter, kind)(N, frac / T)
            y = filt.filter(u, T)
            ref = ss.sosfilt(filt.sos_coefficients(T), u)
            worst = max(worst, float(np.max(np.abs(y - ref)) / np.max(np.abs(ref))))
    assert worst <= 1e-12
    if kind != "cascade":
        # the same direct form II transposed, the same order of operations
        filt = getattr(Filter, kind)(4, 25.0)
        assert np.array_equal(filt.filter(u, 1e-3), ss.sosfilt(filt.sos_coefficients(1e-3), u))


def test_cascade_is_the_recurrence_of_eq3_bit_for_bit() -> None:
    rng = np.random.default_rng(3)
    u = rng.standard_normal(500)
    T, f0 = 1e-3, 25.0
    w0T = 2 * math.pi * f0 * T
    a, b = math.exp(-w0T), -math.expm1(-w0T)   # lowpass.h: b = 1 - a, without cancellation
    for n in range(0, 9):
        y = [0.0] * n
        want = np.empty_like(u)
        for k, v in enumerate(u):
            x = float(v)
            for i in range(n):
                x = a * y[i] + b * x
                y[i] = x
            want[k] = x
        got = Filter.cascade(n, f0).filter(u, T)
        assert np.array_equal(got, want), n
        # with 1 - a rounded the way a hand copy would write it, it differs in the last bits only
        if n:
            assert abs((1 - a) - b) <= 1e-15


def test_cascade_is_the_force_law_bit_for_bit() -> None:
    """ForceLaw with M = 1 and F_max out of reach gives H^n D x; D applied here
    as the law does ((x - x1) - (x1 - x2)) / T^2, history primed at x[0]."""
    rng = np.random.default_rng(4)
    delta, T = 52.5e-6, 1e-3
    x = delta * np.floor(np.cumsum(rng.standard_normal(3000)) * 3e-4 / delta)
    inv_T2 = 1.0 / (T * T)
    acc = np.empty_like(x)
    x1 = x2 = float(x[0])
    for k, v in enumerate(x):
        acc[k] = ((v - x1) - (x1 - x2)) * inv_T2
        x2, x1 = x1, float(v)
    for n in range(0, 9):
        for f0 in (2.0, 25.0, 400.0):
            law = mwidth.ForceLaw(M=1.0, n=n, f0=f0, T=T, F_max=1e300).run(x)
            assert np.array_equal(law, Filter.cascade(n, f0).filter(acc, T)), (n, f0)


@pytest.mark.parametrize("kind", ["butter", "bessel", "cascade"])
def test_freqresp_matches_sosfreqz_and_freqz(kind: str) -> None:
    for N in ORDERS:
        for frac, T in CASES[1:]:
            filt = getattr(Filter, kind)(N, frac / T)
            w = np.linspace(0.0, math.pi / T, 257)
            H = filt.freqresp(w, T)
            _, ref = ss.sosfreqz(filt.sos_coefficients(T), worN=w * T)
            # f0 >= 0.25/T: near Nyquist each row is a ratio of two small numbers
            # (zeros at z = -1, poles close to it): both evaluations lose digits there
            assert np.max(np.abs(H - ref)) <= (1e-12 if frac <= 0.1 else 1e-9)
            if kind != "cascade" and 0.025 <= frac <= 0.1 and N <= 4:
                # the expanded polynomials lose digits with the order and at low
                # w0 T (2.5e-10 at order 8, f0 = 0.025/T): a second, looser reference
                _, ref2 = ss.freqz(*scipy_sos(kind, N, frac / T, T, output="ba"), worN=w * T)
                assert np.max(np.abs(H - ref2)) <= 1e-10
            # unit DC gain, to the rounding of 1 + a1 + a2 = O((w0 T)^2) per row
            w0T = 2 * math.pi * frac
            assert abs(H[0] - 1.0) <= 1e-13 + 2e-16 * N / w0T**2


def bessel_prototype(N: int) -> np.ndarray:
    """Roots of the reverse Bessel polynomial sum_k (2N-k)!/(2^(N-k) k! (N-k)!) s^k,
    scaled to unit product (phase normalisation), by numpy."""
    c = [math.factorial(2 * N - k) / (2 ** (N - k) * math.factorial(k) * math.factorial(N - k))
         for k in range(N + 1)]
    return np.roots(c[::-1]) * c[0] ** (-1.0 / N)


def test_family_properties_at_the_cutoff() -> None:
    """Butterworth: |H| = 1/sqrt 2 at f0 (pre-warped). Bessel: the bilinear
    transform pre-warped at f0 maps the analog prototype's response at 1 rad/s
    onto f0, so the phase there is the prototype's -sum arg(j - p) (roots by
    numpy). Cascade: eq. 3 by hand."""
    for N in ORDERS:
        p = bessel_prototype(N)
        want_phase = -float(np.sum(np.angle(1j - p)))
        want_mag = float(np.prod(np.abs(p)) / np.prod(np.abs(1j - p)))
        for f0, T in [(25.0, 1e-3), (300.0, 1e-3), (1.0, 1e-2)]:
            w = np.array([2 * math.pi * f0])
            Hb = Filter.butter(N, f0).freqresp(w, T)[0]
            assert abs(abs(Hb) - 1 / math.sqrt(2)) <= 1e-12
            Hs = Filter.bessel(N, f0).freqresp(w, T)[0]
            ph = np.unwrap(np.angle(Filter.bessel(N, f0).freqresp(np.linspace(0, w[0], 400), T)))[-1]
            assert abs(ph - want_phase) <= 1e-11, (N, f0)
            assert abs(abs(Hs) - want_mag) <= 1e-12, (N, f0)
            a = math.exp(-2 * math.pi * f0 * T)
            z = np.exp(1j * w[0] * T)
            assert abs(Filter.cascade(N, f0).freqresp(w, T)[0] - ((1 - a) * z / (z - a)) ** N) <= 1e-12


@pytest.mark.parametrize("kind", ["butter", "bessel", "cascade"])
def test_impulse_and_pole_radius(kind: str) -> None:
    for N in (1, 2, 5, 8):
        T, f0 = 1e-3, 40.0
        filt = getattr(Filter, kind)(N, f0)
        h = filt.impulse(300, T)
        e = np.zeros(300)
        e[0] = 1.0
        ref = ss.sosfilt(filt.sos_coefficients(T), e)
        assert np.max(np.abs(h - ref)) <= 1e-12 * np.max(np.abs(ref))
        if kind == "cascade":     # an n-fold pole: np.roots would scatter it by eps^(1/n)
            assert filt.pole_radius(T) == math.exp(-2 * math.pi * f0 * T)
        else:
            rows = ss.butter(N, f0, fs=1 / T, output="sos") if kind == "butter" else \
                ss.bessel(N, f0, norm="phase", fs=1 / T, output="sos")
            want = max(np.max(np.abs(np.roots(r[3:]))) for r in rows)
            assert abs(filt.pole_radius(T) - want) <= 1e-14
        assert filt.pole_radius(T) < 1.0


def test_tf_is_a_python_control_transfer_function() -> None:
    control = pytest.importorskip("control")
    T = 1e-3
    G = Filter.butter(3, 50.0).tf(T)
    assert isinstance(G, control.TransferFunction) and G.dt == T
    b, a = ss.butter(3, 50.0, fs=1 / T)
    z = np.exp(1j * 2 * math.pi * 80.0 * T)
    assert abs(G(z) - np.polyval(b, z) / np.polyval(a, z)) <= 1e-12
    assert abs(complex(G(1.0)) - 1.0) <= 1e-12


def test_sos_round_trip_of_scipy_designs() -> None:
    """scipy's own sections are accepted, at the cut-off floor too (where the
    rounding of a1, a2 moves the DC gain by ~1e-8: the widened tolerance)."""
    for N in ORDERS:
        for frac, T in CASES:
            for kind in ("butter", "bessel"):
                ref = scipy_sos(kind, N, frac / T, T)
                filt = Filter.sos(ref)
                assert filt.order == N
                assert np.array_equal(filt.sos_coefficients(T), ref / ref[:, 3:4])
    # a0 != 1 is normalised
    ref = ss.butter(2, 25.0, fs=1000.0, output="sos")
    assert np.allclose(Filter.sos(3.0 * ref).sos_coefficients(1e-3), ref, rtol=1e-15, atol=0)


def message(exc: pytest.ExceptionInfo) -> str:
    return str(exc.value)


def test_bad_filters_are_refused_naming_the_field() -> None:
    T = 1e-3
    with pytest.raises(ValueError) as e:
        Filter.butter(0, 25.0)
    assert "order must be in [1, 8]" in message(e)
    with pytest.raises(ValueError) as e:
        Filter.bessel(9, 25.0)
    assert "order must be in [1, 8], got 9" in message(e)
    with pytest.raises(ValueError) as e:
        Filter.cascade(9, 25.0)
    assert "n (the number of sections) must be in [0, 8]" in message(e)
    Filter.cascade(0, 25.0).sos_coefficients(T)      # n = 0 is the law's "no filter"
    for kind in ("cascade", "butter", "bessel"):
        with pytest.raises(ValueError) as e:
            getattr(Filter, kind)(2, 500.0).sos_coefficients(T)   # at Nyquist
        assert "f0 must be in" in message(e) and "500" in message(e)
        with pytest.raises(ValueError) as e:
            getattr(Filter, kind)(2, w0=math.pi / T).impulse(4, T)
        assert "w0 must be in" in message(e)
    good = ss.butter(4, 25.0, fs=1 / T, output="sos")
    unstable = good.copy()
    unstable[1, 3:] = [1.0, -1.0, 1.2]            # complex pair, |p| = sqrt(1.2) > 1, in row 1
    with pytest.raises(ValueError) as e:
        Filter.sos(unstable)
    assert "sos[1]" in message(e) and "unstable" in message(e)
    dc0 = good.copy()
    dc0[0, :3] = [1.0, -2.0, 1.0]                 # zeros at z = 1
    with pytest.raises(ValueError) as e:
        Filter.sos(dc0)
    assert "sos[0]" in message(e) and "DC gain 0" in message(e)
    with pytest.raises(ValueError) as e:
        Filter.sos(np.vstack([np.hstack([2.0 * good[0, :3], good[0, 3:]]), good[1:]]))   # DC gain 2
    assert "sos: DC gain must be 1 within 1e-9" in message(e)
    with pytest.raises(ValueError) as e:
        Filter.sos(np.vstack([good, good, good]))   # 6 rows
    assert "n_sections in [1, 4]" in message(e)
    nan = good.copy()
    nan[1, 1] = float("nan")
    with pytest.raises(ValueError) as e:
        Filter.sos(nan)
    assert "sos[1]" in message(e) and "finite" in message(e)
    with pytest.raises(ValueError):
        Filter("lowpass", 2, f0=25.0)
    with pytest.raises(TypeError):
        Filter.butter(2.5, 25.0)  # type: ignore[arg-type]


def test_as_dict_names_the_filter() -> None:
    assert Filter.butter(2, 25.0).as_dict() == {"kind": "butter", "order": 2, "f0": 25.0}
    assert Filter.cascade(3, w0=100.0).as_dict() == {"kind": "cascade", "order": 3, "w0": 100.0}
