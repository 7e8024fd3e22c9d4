# SPDX-License-Identifier: BSD-3-Clause
"""Closed-loop apparent mass and damping versus commanded M (Sec. VII-C,
Fig. 18): the C pipeline (simulate + identify) against an independent numpy
computation on the linear loop, and Fig. 18's trends on the full hybrid model."""
from __future__ import annotations

import math

import numpy as np
import pytest

from mwidth import Controller, Device, Filter
from mwidth.experiments import apparent_impedance
from mwidth.sim import Chirp
from test_sim_sweep import linear_loop

m, b, c, T = 0.094, 0.13, 0.11, 1e-3


def numpy_fit(M: float, f0: float) -> tuple[float, float]:
    """Linear loop (numpy) under the 0.1-5 Hz, 20 s chirp, then eq. (42) by numpy
    lstsq with central differences and the ZOH force aligned as (f[k-1]+f[k])/2."""
    N = 20000
    t = np.arange(N) * T
    Fe = 0.5 * np.sin(2 * math.pi * t * (0.1 + 0.5 * 4.9 * t / 20.0))
    x = linear_loop(np.zeros(N), Fe, m=m, b=b, me=0.0, be=0.0, ke=0.0, M=M, n=2, f0=f0)
    v = (x[2:] - x[:-2]) / (2 * T)
    a = (x[2:] - 2 * x[1:-1] + x[:-2]) / T**2
    f = 0.5 * (Fe[:-2] + Fe[1:-1])
    keep = np.abs(v) >= 0.05 * np.sqrt(np.mean((np.diff(x) / T) ** 2))
    sol = np.linalg.lstsq(np.column_stack([a, v])[keep], f[keep], rcond=None)[0]
    return float(sol[0]), float(sol[1])


@pytest.mark.parametrize("f0", [5.0, 15.0])
def test_pipeline_matches_numpy_on_the_linear_loop(f0: float) -> None:
    Ms = [-0.5 * m, m, 3 * m]
    got = apparent_impedance(Ms, device=Device(m=m, b=b, c=0.0), controller=Controller(1e-3, Filter.cascade(2, f0)),
                             quantize=False, f_smooth=None)
    for g, M in zip(got, Ms):
        mh, bh = numpy_fit(M, f0)
        assert g.m_hat == pytest.approx(mh, rel=2e-3)
        assert g.b_hat == pytest.approx(bh, rel=2e-3)


@pytest.fixture(scope="module")
def fig18():
    Ms = [-0.5 * m, -0.25 * m, 0.0, m, 3 * m, 5 * m]
    return Ms, {f0: apparent_impedance(Ms, device=Device(m=m, b=b, c=c), controller=Controller(1e-3, Filter.cascade(2, f0)))
                for f0 in (5.0, 15.0)}


def test_fig18_trends_on_the_hybrid_model(fig18) -> None:
    Ms, res = fig18
    for f0, rows in res.items():
        mh = np.array([r.m_hat for r in rows])
        bh = np.array([r.b_hat for r in rows])
        assert np.all(np.diff(mh) > 0)                    # apparent mass grows with M
        assert np.all(np.diff(bh) > 0)                    # damping: up for M > 0, down for M < 0
        assert mh[2] == pytest.approx(m, rel=0.02) and bh[2] == pytest.approx(b, rel=0.02)
        assert np.all(mh[3:] < m + np.array(Ms[3:]))      # positive M: always short of m + M
    m5, m15 = (np.array([r.m_hat for r in res[f]]) for f in (5.0, 15.0))
    b5, b15 = (np.array([r.b_hat for r in res[f]]) for f in (5.0, 15.0))
    ideal = m + np.array(Ms)
    # measured: at f0 = 5 Hz the apparent mass at M = 5m is ~0.4 of m + M, at 15 Hz ~0.87
    assert m5[-1] / ideal[-1] < 0.5 < 0.8 < m15[-1] / ideal[-1]
    assert np.all(m5[3:] < m15[3:])                       # lower f0: larger mass shortfall
    assert np.all(b5[3:] > b15[3:])                       # lower f0: more damping for M > 0
    assert b5[0] < b15[0] < b                             # and less for M < 0 (Fig. 18)
    # negative M: the mass falls below m (compensation), closer to m + M at 15 Hz
    assert m15[0] < m5[0] < m


def test_l1_and_l2_agree(fig18) -> None:
    # Sec. VII-C: "no large difference between the l1 and l2 estimates"; measured within 20 %
    Ms, res = fig18
    l1 = apparent_impedance(Ms, device=Device(m=m, b=b, c=c), controller=Controller(1e-3, Filter.cascade(2, 15.0)),
                            objective="l1")
    for a, r in zip(l1, res[15.0]):
        assert a.m_hat == pytest.approx(r.m_hat, rel=0.1)
        assert a.b_hat == pytest.approx(r.b_hat, rel=0.2)
