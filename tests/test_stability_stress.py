# SPDX-License-Identifier: BSD-3-Clause
"""The discrete stability boundary (eq. 21/22) at fast sampling, where the
poles that matter sit next to z = 1: a stress set of 200 random cases with
T 1e-4..3e-4 s, n 3..4, delay 0..2 and every preset environment, against a
60-digit oracle (tests/stability_oracle.py: the closed-loop pole radius from
mpmath, bisected; cached in tests/data/stability_stress_oracle.json because
it takes minutes, and recomputed live here on a subset), and the 2000-case
random set of the benchmarks (T 1e-4..1e-2, n 0..4)."""
from __future__ import annotations

import json
import math
import os

import mpmath as mp
import numpy as np
import pytest

from mwidth import stability_bounds
from stability_oracle import DATA, Loop, random_cases, stress_cases
from values import options, values

METHODS = ("default", "crossings", "poles")


@pytest.fixture(scope="module")
def oracle() -> list[dict]:
    with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), DATA)) as f:
        rows = json.load(f)["rows"]
    assert [r["case"] for r in rows] == stress_cases()       # the file is of this set
    assert len(rows) >= 200
    return rows


def _rel(a: float, b: float) -> float:
    if math.isinf(a) or math.isinf(b):
        return 0.0 if a == b else math.inf
    return abs(a / b - 1.0)


def test_stress_set_within_1e8_of_the_oracle(oracle: list[dict]) -> None:
    worst = (0.0, None)
    for row in oracle:
        c = row["case"]
        for method in METHODS:
            r = stability_bounds(*values(c), **options(c), method=method)
            for key in ("M_min", "M_max"):
                e = _rel(getattr(r, key), float(mp.mpf(row[key])))
                if e > worst[0]:
                    worst = (e, (method, key, c))
    assert worst[0] < 1e-8, worst


@pytest.mark.slow
def test_oracle_live_on_a_subset(oracle: list[dict]) -> None:
    """The cache is the oracle: on every 25th case, the 60-digit radius is < 1
    at half of each bound and brackets 1 within 1e-9 of the library's bound."""
    for row in oracle[::25]:
        c = row["case"]
        L = Loop(**c)
        r = stability_bounds(*values(c), **options(c))
        for M in (r.M_min, r.M_max):
            assert L.radius(0.5 * M) < 1
            assert L.radius(M * (1 - 1e-9)) < 1 < L.radius(M * (1 + 1e-9)), (c, M)
            assert abs(M / float(mp.mpf(row["M_max" if M > 0 else "M_min"])) - 1) < 1e-9


@pytest.mark.parametrize("cases", ["stress", pytest.param("random2000", marks=pytest.mark.slow)])
def test_never_nothing_stable_and_the_ways_agree(cases: str) -> None:
    """Every case has b > 0, so the open loop is stable and M = 0 is inside the
    range: never (0, 0). The crossings, the poles and the default agree to 1e-8."""
    cs = stress_cases() if cases == "stress" else random_cases(2000, 2000)
    worst = 0.0
    for c in cs:
        d, x, p = (stability_bounds(*values(c), **options(c), method=m) for m in METHODS)
        assert d.M_min < 0.0 < d.M_max, c
        for key in ("M_min", "M_max"):
            e = max(_rel(getattr(d, key), getattr(p, key)), _rel(getattr(x, key), getattr(p, key)))
            assert e < 1e-8, (key, c, d, x, p)
            worst = max(worst, e)
    assert worst < 1e-8


@pytest.mark.slow
def test_the_array_call_gives_the_single_calls() -> None:
    cs = random_cases(2000, 2000)
    arr = {k: np.array([c[k] for c in cs]) for k in cs[0]}
    g = stability_bounds(*values(arr), **options(arr))
    one = [stability_bounds(*values(c), **options(c)) for c in cs]
    assert np.array_equal(g.M_min, [r.M_min for r in one])
    assert np.array_equal(g.M_max, [r.M_max for r in one])
    assert np.array_equal(g.omega_star_pos, [r.omega_star_pos for r in one], equal_nan=True)
