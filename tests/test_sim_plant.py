# SPDX-License-Identifier: BSD-3-Clause
"""The per-sample plant (plant.h) against independent solutions: scipy's
matrix exponential for the linear part, closed forms for Coulomb friction."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.linalg import expm

from mwidth.sim import Plant


def test_linear_part_matches_scipy_expm() -> None:
    # (m+me) x'' + (b+be) x' + ke x = F, ZOH: z[k+1] = Ad z[k] + Bd F[k] (Ad, Bd by expm)
    m, b, me, be, ke, T = 0.094, 0.13, 0.05, 1.0, 1000.0, 1e-3
    mt, bt = m + me, b + be
    A = np.array([[0.0, 1.0], [-ke / mt, -bt / mt]])
    Bc = np.array([[0.0], [1.0 / mt]])
    aug = expm(np.block([[A, Bc], [np.zeros((1, 3))]]) * T)
    Ad, Bd = aug[:2, :2], aug[:2, 2]
    rng = np.random.default_rng(1)
    F = rng.normal(0.0, 1.0, 400)
    p = Plant(m=m, b=b, c=0.0, me=me, be=be, ke=ke, T=T)
    p.reset(1e-3, -0.02)
    z = np.array([1e-3, -0.02])
    xs, vs = [], []
    for f in F:
        p.advance(0.0, f)
        z = Ad @ z + Bd * f
        xs.append((p.x, z[0]))
        vs.append((p.v, z[1]))
    xs, vs = np.array(xs), np.array(vs)
    assert_allclose(xs[:, 0], xs[:, 1], rtol=0, atol=1e-12 * np.abs(xs[:, 1]).max())
    assert_allclose(vs[:, 0], vs[:, 1], rtol=0, atol=1e-12 * np.abs(vs[:, 1]).max())


def test_friction_closed_forms() -> None:
    m, c, T = 0.094, 0.11, 1e-3
    p = Plant(m=m, b=0.0, c=c, T=T, x_max=10.0)
    for _ in range(300):                   # |F| < c: a free mass never moves
        p.advance(0.05, -0.1)
    assert p.x == 0.0 and p.v == 0.0 and p.stuck
    p.reset()
    for _ in range(300):                   # F > c: x = (F - c) t^2 / (2m)
        p.advance(0.3, 0.0)
    assert_allclose(p.x, (0.3 - c) * 0.3**2 / (2 * m), rtol=1e-12)
    v0 = 0.0377                            # coasting: stops at x* = m v0^2/(2c)
    p.reset(0.0, v0)
    n = math.ceil(m * v0 / c / T)
    for _ in range(n):
        p.advance(0.0)
    assert p.stuck and p.v == 0.0
    assert_allclose(p.x, m * v0**2 / (2 * c), rtol=1e-12)


def test_bad_parameters_name_the_field() -> None:
    for kw, field in [({"m": 0.0}, "m"), ({"b": -1.0}, "b"), ({"c": -0.1}, "c"),
                      ({"delta": 0.0}, "delta"), ({"ke": -1.0}, "ke"), ({"T": 2.0}, "T"),
                      ({"F_act_max": 0.0}, "F_act_max"), ({"me": math.nan}, "me")]:
        args = {"m": 0.1, "b": 0.1} | kw
        with pytest.raises(ValueError, match=field):
            Plant(**args)
    p = Plant(m=0.1, b=0.1)
    with pytest.raises(ValueError, match="finite"):
        p.advance(math.inf)
    with pytest.raises(TypeError, match="m must be a real number"):
        Plant(m="heavy", b=0.1)
