# SPDX-License-Identifier: BSD-3-Clause
"""The force law F = M H^n D x_q (eq. 4) through the Python harness: blocks
against their analytic forms, safety behaviour, and bit-identity with C step."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy.special import comb

import mwidth
from mwidth import ForceLaw, MwValueError


def analytic_g(T: float, w0: float, n: int, length: int) -> np.ndarray:
    """g[k] = (h[k] - 2h[k-1] + h[k-2])/T^2, h[k] = (1-a)^n C(k+n-1, n-1) a^k."""
    a = math.exp(-w0 * T)
    k = np.arange(length)
    h = np.where(k == 0, 1.0, 0.0) if n == 0 else (1 - a) ** n * comb(k + n - 1, n - 1) * a ** k
    hp = np.concatenate([[0.0, 0.0], h])
    return (hp[2:] - 2 * hp[1:-1] + hp[:-2]) / T**2


@pytest.mark.parametrize("n", range(0, 5))
@pytest.mark.parametrize("f0", [5.0, 30.0, 120.0])
def test_impulse_response_matches_analytic(n: int, f0: float) -> None:
    T, M = 1e-3, -0.3
    law = ForceLaw(M=M, n=n, f0=f0, T=T, F_max=1e300)
    law.reset(0.0)
    x = np.zeros(200)
    x[0] = 1e-6
    want = M * 1e-6 * analytic_g(T, 2 * math.pi * f0, n, 200)
    assert_allclose(law.run(x), want, rtol=1e-9, atol=1e-12 * abs(want).max())
    assert_allclose(mwidth.impulse_response(mwidth.Controller(T, mwidth.Filter.cascade(n, f0)), 200) * M * 1e-6, want, rtol=1e-9,
                    atol=1e-12 * abs(want).max())


def test_unit_dc_gain_and_parabola() -> None:
    # x = t^2/2 -> D gives 1 m/s^2 after two samples; H^n has unit DC gain,
    # so F -> M * 1 m/s^2 once the filters settle.
    T, M = 2.0**-10, 0.7
    t = np.arange(6000) * T
    for n in range(0, 6):
        law = ForceLaw(M=M, n=n, w0=200.0, T=T, F_max=1e9)
        law.reset(0.0)
        F = law.run(0.5 * t**2)
        if n == 0:
            assert np.all(F[2:] == M)          # exact on a binary grid
        assert_allclose(F[-1], M, rtol=1e-12)


def test_reset_gives_zero_force_at_rest_and_kick_without() -> None:
    T, x0, M, f0, n = 1e-3, 0.0513, 0.4, 25.0, 2
    a = math.exp(-2 * math.pi * f0 * T)
    law = ForceLaw(M=M, n=n, f0=f0, T=T, F_max=1e9)
    assert np.all(law.run(np.full(300, x0)) == 0.0)       # unprimed: primes itself
    law.reset(x0)
    assert np.all(law.run(np.full(300, x0)) == 0.0)
    law.reset(0.0)                                         # history at 0, robot at x0
    assert law.step(x0) == pytest.approx(M * (1 - a) ** n * x0 / T**2, rel=1e-12)


def test_nan_latches_fault_until_reset() -> None:
    law = ForceLaw(M=0.1, n=3, f0=20.0)
    law.reset(0.0)
    x = np.linspace(0, 1e-3, 50)
    x[20] = np.nan
    F = law.run(x)
    assert law.faulted and np.all(F[20:] == 0.0) and np.any(F[:20] != 0.0)
    assert law.step(0.0) == 0.0
    law.reset(0.0)
    assert not law.faulted and law.step(0.0) == 0.0


def test_saturation_clips_and_counts() -> None:
    law = ForceLaw(M=1.0, n=0, f0=10.0, T=1e-3, F_max=2.0)
    law.reset(0.0)
    F = law.run(np.array([1e-3, 1e-3, 1e-3, 1e-3 + 1e-7]))
    # accelerations 1000, -1000, 0, 0.1 m/s^2 -> +2, -2 (clipped), 0, 0.1 N
    assert_allclose(F, [2.0, -2.0, 0.0, 0.1], rtol=1e-9)
    assert law.saturations == 2 and not law.saturated


def test_run_bit_identical_to_step() -> None:
    rng = np.random.default_rng(1)
    x = mwidth.quantize(np.cumsum(rng.normal(0, 2e-4, 20000)), 52.5e-6)
    a = ForceLaw(M=-0.05, n=4, f0=17.0, F_max=0.05)
    b = ForceLaw(M=-0.05, n=4, f0=17.0, F_max=0.05)
    Fa = a.run(x)
    Fb = np.array([b.step(v) for v in x])
    assert_array_equal(Fa.view(np.uint64), Fb.view(np.uint64))
    assert a.saturations == b.saturations > 0


def test_quantize_floor() -> None:
    x = np.array([-1.5e-6, -1e-6, -0.2e-6, 0.0, 0.9e-6, 2.5e-6])
    assert_allclose(mwidth.quantize(x, 1e-6), [-2e-6, -1e-6, -1e-6, 0.0, 0.0, 2e-6], atol=1e-20)
    with pytest.raises(ValueError, match="delta"):
        mwidth.quantize(x, 0.0)
    with pytest.raises(ValueError, match=r"x\[1\]"):
        mwidth.quantize([0.0, np.inf], 1e-6)


@pytest.mark.parametrize("kw,field,pattern", [
    ({"M": math.nan}, "M", r"M must be in \[-1000, 1000\] kg, got nan"),
    ({"M": 2e3}, "M", r"M must be in \[-1000, 1000\] kg"),
    ({"T": 0.0}, "T", r"T must be in \[1e-06, 1\] s"),
    ({"T": -1e-3}, "T", r"T must be"),
    ({"n": 9}, "n", r"n must be in \[0, 8\]"),
    ({"n": -1}, "n", r"n must be in \[0, 8\]"),
    ({"f0": 0.0}, "f0", r"f0 must be in \[0.0159155, 500\) Hz"),
    ({"f0": 700.0}, "f0", r"f0 must be in \[0.0159155, 500\) Hz, got 700"),
    ({"f0": None, "w0": 3200.0}, "w0", r"w0 must be in \[0.1, 3141.59\) rad/s"),
    ({"F_max": 0.0}, "F_max", r"F_max must be in \(0, inf\) N"),
    ({"F_max": math.inf}, "F_max", r"F_max must be"),
])
def test_invalid_parameters_raise_value_error(kw: dict, field: str, pattern: str) -> None:
    args = {"M": 0.1, "n": 2, "f0": 25.0, "T": 1e-3, "F_max": 10.0}
    args.update(kw)
    with pytest.raises(ValueError, match=pattern) as e:
        ForceLaw(**args)
    assert isinstance(e.value, MwValueError) and e.value.name == "MW_EINVAL"


def test_type_errors_and_cutoff_ambiguity() -> None:
    with pytest.raises(TypeError, match="n must be an integer"):
        ForceLaw(M=0.1, n=2.5, f0=10.0)
    with pytest.raises(TypeError, match="M must be a real number"):
        ForceLaw(M="heavy", n=2, f0=10.0)
    with pytest.raises(ValueError, match="exactly one of f0"):
        ForceLaw(M=0.1, n=2, f0=10.0, w0=60.0)
    with pytest.raises(ValueError, match="exactly one of f0"):
        ForceLaw(M=0.1, n=2)
    law = ForceLaw(M=0.1, n=2, f0=10.0)
    with pytest.raises(ValueError, match="M must be"):
        law.set_M(math.inf)


def test_error_table_walk() -> None:
    lib, ffi = mwidth.lib, mwidth.ffi
    msgs = {ffi.string(lib.mw_strerror(-c)).decode() for c in range(lib.MW_ERROR_COUNT)}
    assert len(msgs) == lib.MW_ERROR_COUNT and "unknown error" not in msgs
    assert ffi.string(lib.mw_strerror(-lib.MW_ERROR_COUNT)).decode() == "unknown error"
