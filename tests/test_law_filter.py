# SPDX-License-Identifier: BSD-3-Clause
"""The force law with any low-pass (law.h, filter.h): F = M H(z) D(z) x_q for
Butterworth, Bessel and user sections. The reference is scipy's own design
(scipy.signal.butter / bessel(..., output='sos'), never the library's) run by
scipy.signal.sosfilt on the double back difference of eq. (2) written out
here, primed as the law primes (history = the first sample)."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.signal as ss

import mwidth
from mwidth import Filter, ForceLaw
from mwidth._ffi import ffi, lib
from mwidth.errors import new_param_error

T = 1e-3
M = 0.7
FLUSH = 1e-30                      # MW_LAW_FLUSH_ACC [m/s^2], law.h


def record(n: int, seed: int, delta: float = 1e-6) -> np.ndarray:
    """A random smooth-ish motion on a delta encoder [m] (floor quantizer)."""
    rng = np.random.default_rng(seed)
    v = np.cumsum(rng.normal(0.0, 2e-2, n)) * T          # random-walk velocity [m/s] -> position
    x = np.cumsum(v) + 1e-3 * np.sin(2 * np.pi * 3.0 * T * np.arange(n)) + 0.05
    return np.floor(x / delta) * delta


def d2(x: np.ndarray) -> np.ndarray:
    """Eq. (2), (x[k] - 2 x[k-1] + x[k-2]) / T^2, history primed at x[0]."""
    xp = np.concatenate([[x[0], x[0]], x])
    return ((xp[2:] - xp[1:-1]) - (xp[1:-1] - xp[:-2])) * (1.0 / (T * T))


def scipy_sos(kind: str, order: int, f0: float) -> np.ndarray:
    if kind == "butter":
        return ss.butter(order, f0, fs=1.0 / T, output="sos")
    return ss.bessel(order, f0, norm="phase", fs=1.0 / T, output="sos")


def close(F: np.ndarray, ref: np.ndarray, rel: float = 1e-12) -> bool:
    return bool(np.max(np.abs(F - ref)) <= rel * np.max(np.abs(ref)))


@pytest.mark.parametrize("kind", ["butter", "bessel"])
@pytest.mark.parametrize("order", range(1, 9))
@pytest.mark.parametrize("f0", [25.0, 140.0])
def test_law_is_M_sosfilt_of_D(kind: str, order: int, f0: float) -> None:
    x = record(3000, seed=order + int(f0))
    ref = M * ss.sosfilt(scipy_sos(kind, order, f0), d2(x))
    filt = Filter.butter(order, f0) if kind == "butter" else Filter.bessel(order, f0)
    law = ForceLaw(M=M, T=T, F_max=1e12, filter=filt)
    F = law.run(x)
    assert close(F, ref)
    assert not law.saturated and law.saturations == 0
    # the step loop is the batch, bit for bit
    law2 = ForceLaw(M=M, T=T, F_max=1e12, filter=filt)
    assert np.array_equal(np.array([law2.step(v) for v in x]), F)


def test_user_sections() -> None:
    # odd-order Chebyshev I and elliptic low-passes: unit DC gain, not of the
    # library's families (zeros off z = -1, rippled pass band)
    for sos in (ss.cheby1(5, 1.0, 40.0, fs=1.0 / T, output="sos"),
                ss.ellip(3, 0.5, 40.0, 60.0, fs=1.0 / T, output="sos")):
        x = record(2000, seed=7)
        ref = M * ss.sosfilt(sos, d2(x))
        law = ForceLaw(M=M, T=T, F_max=1e12, filter=Filter.sos(sos))
        assert close(law.run(x), ref)


def test_saturation_and_fault_with_sections() -> None:
    filt = Filter.butter(4, 30.0)
    x = record(2000, seed=3)
    x[1000:] += 2e-3                                        # a jump: large accelerations
    ref = M * ss.sosfilt(scipy_sos("butter", 4, 30.0), d2(x))
    F_max = 0.2 * np.max(np.abs(ref))
    law = ForceLaw(M=M, T=T, F_max=F_max, filter=filt)
    F = law.run(x)
    over = np.abs(ref) > F_max * (1 + 1e-9)
    under = np.abs(ref) < F_max * (1 - 1e-9)
    assert over.sum() > 5
    # saturation clips the output only, the filter runs on
    assert np.all(np.abs(F) <= F_max)
    assert np.array_equal(F[over], np.sign(ref[over]) * F_max)
    assert close(F[under], ref[under])
    assert law.saturations >= over.sum() and law.saturations <= over.sum() + (~over & ~under).sum()
    # a non-finite sample: 0 N latched until reset, then 0 N at rest
    assert law.step(float("nan")) == 0.0 and law.faulted
    assert law.step(x[-1]) == 0.0 and law.faulted
    law.reset(0.123)
    assert not law.faulted
    assert all(law.step(0.123) == 0.0 for _ in range(50))


@pytest.mark.parametrize("filt", [Filter.cascade(3, 20.0), Filter.butter(7, 90.0), Filter.bessel(8, 10.0),
                                  Filter.sos(ss.cheby1(5, 1.0, 40.0, fs=1.0 / T, output="sos"))],
                         ids=["cascade", "butter7", "bessel8", "cheby5"])
@pytest.mark.parametrize("Mv", [0.7, -3.0])
def test_reset_gives_zero_at_rest(filt: Filter, Mv: float) -> None:
    law = ForceLaw(M=Mv, T=T, F_max=50.0, filter=filt)
    law.run(record(500, seed=1))                            # a moving state first
    for x0 in (0.0, -0.3, 1.7e-3):
        law.reset(x0)
        assert np.all(law.run(np.full(200, x0)) == 0.0)
    # and unprimed: the first sample primes there
    law2 = ForceLaw(M=Mv, T=T, F_max=50.0, filter=filt)
    assert np.all(law2.run(np.full(100, 0.42)) == 0.0)


def _mixed_sos() -> np.ndarray:
    """Real poles of opposite signs (0.999, -0.5) with the gain 1e-6 in the
    first row, a slow biquad of DC gain 1e6 after it."""
    a = [1.0, -0.499, -0.4995]
    row0 = [1e-6 * (1 + a[1] + a[2]), 0.0, 0.0, *a]
    row1 = ss.butter(2, 0.5, fs=1.0 / T, output="sos")[0] * [1e6, 1e6, 1e6, 1, 1, 1]
    return np.array([row0, row1])


@pytest.mark.parametrize("kind,order,f0", [("butter", 8, 0.2), ("bessel", 8, 0.5), ("butter", 2, 25.0),
                                           ("sos", 0, 0.5)])
def test_rest_flush_drops_at_most_M_eps(kind: str, order: int, f0: float) -> None:
    """At a low cut-off the design puts its gain (w0 T)^8 into the first row,
    whose state the later rows amplify by ~1e25 (law.h): the flush must still
    drop no more than |M| * 1e-30 N, and at rest the state must end exactly 0
    with no subnormal force on the way. Reference: sosfilt on the filter's
    own rows (the law's arithmetic, law.h), without any flush."""
    filt = {"butter": lambda: Filter.butter(order, f0), "bessel": lambda: Filter.bessel(order, f0),
            "sos": lambda: Filter.sos(_mixed_sos())}[kind]()
    x = np.concatenate([record(400, seed=11), np.zeros(400_000 if f0 < 1 else 20_000)])
    x[400:] = x[399]                                        # then at rest
    ref = M * ss.sosfilt(filt.sos_coefficients(T), d2(x))
    law = ForceLaw(M=M, T=T, F_max=1e12, filter=filt)
    F = law.run(x)
    flushed = np.flatnonzero(F != ref)
    assert flushed.size > 0 and np.all(F[flushed[0]:] == 0.0)   # bit-identical until the flush
    assert np.max(np.abs(F - ref)) <= abs(M) * FLUSH
    # the state is exactly 0 now: a new motion from rest is the filter from a zero state
    x2 = x[-1] + record(300, seed=12) - 0.05
    D = d2(np.concatenate([x, x2]))[x.size:]
    assert np.array_equal(law.run(x2), M * ss.sosfilt(filt.sos_coefficients(T), D))
    assert np.all(np.abs(F[F != 0.0]) >= np.finfo(float).tiny)  # no subnormal force
    assert flushed[0] < x.size - 1000                          # flushed well before the end


def _cfg(filt: Filter | None = None):
    cfg = ffi.new("mw_law_config *")
    lib.mw_law_config_default(cfg)
    cfg.M, cfg.T, cfg.F_max = M, T, 10.0
    if filt is not None:
        cfg.filter = filt._c(T)[0]
        cfg.n, cfg.f0, cfg.w0 = 0, 0.0, 0.0
    return cfg


def _refused(cfg) -> str:
    perr = new_param_error()
    law = ffi.new("mw_law *")
    assert lib.mw_law_config_check(cfg, perr) == lib.MW_EINVAL
    field = ffi.string(perr.field).decode()
    perr2 = new_param_error()
    assert lib.mw_law_init(law, cfg, perr2) == lib.MW_EINVAL
    assert ffi.string(perr2.field).decode() == field
    return field


def test_bad_filters_refused_naming_the_field() -> None:
    assert lib.mw_law_config_check(_cfg(Filter.butter(4, 30.0)), ffi.NULL) == lib.MW_OK
    # an unstable row: a pole pair at |p| = 1.01
    cfg = _cfg(Filter.butter(4, 30.0))
    cfg.filter.sos[1][4], cfg.filter.sos[1][5] = -1.9, 1.01 ** 2
    assert _refused(cfg) == "sos[1]"
    # DC gain 0: a zero at z = 1
    cfg = _cfg(Filter.butter(2, 30.0))
    cfg.filter.sos[0][0], cfg.filter.sos[0][1], cfg.filter.sos[0][2] = 1.0, -2.0, 1.0
    assert _refused(cfg) == "sos[0]"
    # DC gain 2
    cfg = _cfg(Filter.bessel(3, 30.0))
    for j in range(3):
        cfg.filter.sos[0][j] *= 2.0
    assert _refused(cfg) == "sos"
    # the filter's T is not the law's
    cfg = _cfg(Filter.butter(2, 30.0))
    cfg.T = 2e-3
    assert _refused(cfg) == "filter.T"
    # n, f0 or w0 besides a filter
    for name, v in (("n", 2), ("f0", 25.0), ("w0", 100.0)):
        cfg = _cfg(Filter.butter(2, 30.0))
        setattr(cfg, name, v)
        assert _refused(cfg) == name
    # a cascade whose pole is not exp(-w0 T)
    cfg = _cfg(Filter.cascade(2, 30.0))
    cfg.filter.a = cfg.filter.a * (1 + 1e-12)
    assert _refused(cfg) == "a"
    # more rows than the kind has
    cfg = _cfg(Filter.butter(2, 30.0))
    cfg.filter.n_sections = 9
    assert _refused(cfg) == "n_sections"
    # T = 0 means "no filter": then the whole filter must be zero
    cfg = _cfg(Filter.butter(2, 30.0))
    cfg.filter.T, cfg.n, cfg.f0 = 0.0, 2, 25.0
    assert _refused(cfg) == "filter.T"
    # the default configuration is the paper's cascade, filter all zero
    d = ffi.new("mw_law_config *")
    lib.mw_law_config_default(d)
    assert d.n == 2 and d.f0 == 25.0 and d.filter.T == 0.0 and d.filter.order == 0


def test_python_forcelaw_filter_argument() -> None:
    with pytest.raises(ValueError, match="n, f0 must not be given with filter"):
        ForceLaw(M=1.0, n=2, f0=25.0, filter=Filter.butter(2, 25.0))
    with pytest.raises(ValueError, match="w0"):
        ForceLaw(M=1.0, w0=100.0, filter=Filter.butter(2, 25.0))
    with pytest.raises(TypeError, match="filter"):
        ForceLaw(M=1.0, filter=[1, 0, 0, 1, 0, 0])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="f0"):                 # cut-off above Nyquist at this T
        ForceLaw(M=1.0, T=1e-2, filter=Filter.butter(2, 60.0))
    # the cascade through filter= is the law of n, f0, bit for bit
    x = record(1500, seed=5)
    a = ForceLaw(M=M, n=3, f0=20.0, T=T, F_max=1e9).run(x)
    b = ForceLaw(M=M, T=T, F_max=1e9, filter=Filter.cascade(3, 20.0)).run(x)
    assert np.array_equal(a, b)
    assert isinstance(mwidth.ForceLaw(M=0.1, filter=Filter.bessel(2, 30.0)).filter, Filter)


@pytest.mark.parametrize("Ts", [1e-6, 1e-3, 1.0])
def test_every_design_passes_the_cores_validation(Ts: float) -> None:
    """mw_filter_validate (the core's check, no redesign) must accept every
    filter mw_filter_init builds, at the extreme cut-offs the law allows
    (w0 T = 1e-4 and just below pi), or the law would refuse a valid filter;
    and the full mw_filter_check agrees."""
    perr = new_param_error()
    kinds = ((lib.MW_FILTER_CASCADE, range(0, 9)), (lib.MW_FILTER_BUTTER, range(1, 9)),
             (lib.MW_FILTER_BESSEL, range(1, 9)))
    for kind, orders in kinds:
        for order in orders:
            for wT in (1e-4, 3e-3, 0.9, 3.1):
                f = ffi.new("mw_filter *")
                assert lib.mw_filter_init(f, kind, order, 0.0, wT / Ts, Ts, perr) == lib.MW_OK
                assert lib.mw_filter_validate(f, perr) == lib.MW_OK, (kind, order, wT, ffi.string(perr.field))
                assert lib.mw_filter_check(f, ffi.NULL) == lib.MW_OK
    # user sections as scipy gives them (odd orders: a pole and a zero at the origin)
    for sos in (ss.cheby1(5, 1.0, 40.0, fs=1e3, output="sos"), ss.butter(7, 3.0, fs=1e3, output="sos")):
        f = Filter.sos(sos)._c(1e-3)
        assert lib.mw_filter_validate(f, ffi.NULL) == lib.MW_OK


def test_validation_is_weaker_than_the_design_check_only_by_design_identity() -> None:
    """A Butterworth whose rows are scaled against each other (row 0 x 2, row 1
    / 2: still a stable unit-gain low-pass) is no longer its own design:
    mw_filter_check refuses it, the core's mw_filter_validate runs it (law.h),
    and the law renders exactly those rows."""
    filt = Filter.butter(4, 30.0)
    cfg = _cfg(filt)
    for j in range(3):
        cfg.filter.sos[0][j] *= 2.0
        cfg.filter.sos[1][j] *= 0.5
    assert lib.mw_filter_check(ffi.addressof(cfg.filter), ffi.NULL) == lib.MW_EINVAL
    assert lib.mw_filter_validate(ffi.addressof(cfg.filter), ffi.NULL) == lib.MW_OK
    cfg.F_max = 1e12
    law = ffi.new("mw_law *")
    assert lib.mw_law_init(law, cfg, ffi.NULL) == lib.MW_OK
    x = record(1000, seed=9)
    F = np.empty_like(x)
    lib.mw_law_run(law, ffi.from_buffer("double[]", x), ffi.from_buffer("double[]", F), x.size)
    rows = np.array([[cfg.filter.sos[i][j] for j in range(6)] for i in range(2)])
    assert np.array_equal(F, M * ss.sosfilt(rows, d2(x)))
