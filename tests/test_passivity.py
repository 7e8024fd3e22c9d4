# SPDX-License-Identifier: BSD-3-Clause
"""Passivity (Sec. III, eqs. 11-13, Appendix B): the sign convention of eq. 11,
the closed forms of eqs. 12-13 and the worst-case frequencies, by formula."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cli_inproc import run_cli
from mwidth import Controller, Device, Filter
from mwidth.passivity import passivity_bounds, passivity_rhs


def cs_rhs(Q, th, T, sign=-1):
    """Colgate & Schenkel's right side (sign = -1) or the paper's printed one (+1),
    evaluated directly from a control law Q(z)."""
    z = np.exp(1j * th)
    return T / 2 / (1 - np.cos(th)) * np.real((1 - np.exp(sign * 1j * th)) * Q(z))


def test_spring_and_delay_reproduce_colgate_schenkel() -> None:
    # the e^{-jwT} form: spring K -> b > KT/2; K z^-1 -> b > 3KT/2
    th = np.linspace(1e-3, np.pi, 2001)
    T, K = 1e-3, 100.0
    assert cs_rhs(lambda z: K + 0 * z, th, T).max() == pytest.approx(K * T / 2, rel=1e-6)
    assert cs_rhs(lambda z: K / z, th, T).max() == pytest.approx(1.5 * K * T, rel=1e-5)
    # the printed e^{+jwT} form would make a delayed spring *more* passive: b > -KT/2
    assert cs_rhs(lambda z: K / z, th, T, sign=+1).max() == pytest.approx(-K * T / 2, rel=1e-6)


def test_eq46_and_rhs_n0() -> None:
    T = 1e-3
    w = np.linspace(1.0, np.pi / T, 500)
    s2 = np.sin(w * T / 2) ** 2
    # eq. 46: (M/T) s^2 (8 s^2 - 6), M = 1 kg
    assert passivity_rhs(w, Controller(T, Filter.cascade(0))) == pytest.approx(s2 * (8 * s2 - 6) / T, rel=1e-9, abs=1e-9)
    # and the same from the control law Q = D directly
    D = lambda z: (z - 1) ** 2 / (T * z) ** 2
    assert passivity_rhs(w, Controller(T, Filter.cascade(0))) == pytest.approx(cs_rhs(D, w * T, T), rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("b,T", [(0.13, 1e-3), (1.0, 5e-4), (0.05, 2e-3)])
def test_eq12_13_closed_forms(b: float, T: float) -> None:
    r = passivity_bounds(Device(m=1.0, b=b), Controller(T, Filter.cascade(0)))
    assert r.M_max == pytest.approx(b * T / 2, rel=1e-9)          # eq. 12
    assert r.M_min == pytest.approx(-8 * b * T / 9, rel=1e-9)     # eq. 13
    assert r.m_width == pytest.approx(b * T * (0.5 + 8 / 9), rel=1e-9)
    # Appendix B: worst case at w = pi/T (M > 0) and at s^2 = 3/8 (M < 0),
    # i.e. w T = 2 asin(sqrt(3/8)) = 1.3181, not the printed 4/3
    assert r.omega_pos * T == pytest.approx(np.pi, rel=1e-9)
    assert r.omega_neg * T == pytest.approx(2 * math.asin(math.sqrt(3 / 8)), rel=1e-6)
    assert abs(r.omega_neg * T - 4 / 3) > 0.01


def test_filter_expands_positive_range_not_negative() -> None:
    """Fig. 2: low-pass filtering widens the positive passive range much more
    than the negative one for n >= 2 (b = 1 N*s/m, T = 1 ms, f0 = 25 Hz: we
    compute 81 g / -12.7 g for n = 2 and 111 g / -16.8 g for n = 3, against
    0.5 g / -0.89 g unfiltered); for n = 1 both sides grow alike (6.4 / -6.8 g)."""
    r0 = passivity_bounds(Device(m=1.0, b=1.0), Controller(1e-3, Filter.cascade(0)))
    for n in (1, 2, 3):
        r = passivity_bounds(Device(m=1.0, b=1.0), Controller(1e-3, Filter.cascade(n, 25.0)))
        assert r.M_max > 10 * r0.M_max
        if n >= 2:
            assert r.M_max > 5 * abs(r.M_min)
        # brute-force check of the bound on a dense grid of eq. 11
        w = np.linspace(1e-2, np.pi / 1e-3, 200001)
        R = passivity_rhs(w, Controller(1e-3, Filter.cascade(n, 25.0)))
        assert 1.0 / R.max() == pytest.approx(r.M_max, rel=1e-6)
        assert -1.0 / (-R).max() == pytest.approx(r.M_min, rel=1e-6)


def test_cli_passivity_contract() -> None:
    r = run_cli("passivity", "--b", "0.13", "--T", "1e-3", "--n", "0", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == {"schema", "M_min", "M_max", "m_width"}
    assert out["M_max"] == pytest.approx(0.13e-3 / 2, rel=1e-9)
    assert out["m_width"] == pytest.approx(out["M_max"] - out["M_min"], rel=1e-12)
    r = run_cli("passivity", "--b", "-1", "--T", "1e-3", "--n", "2", "--f0", "25", "--json")
    assert r.returncode == 2 and "--b must be in [0, 100000] N*s/m" in r.stderr     # the device's range
