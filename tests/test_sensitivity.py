# SPDX-License-Identifier: BSD-3-Clause
"""Tables I and II: signs of the gain-margin change as each parameter
increases, computed from the stability boundary by finite differences (Fig. 3
loop: medium device, w0 = 180 rad/s, T = 1 ms, continuous model as in Sec. IV-A)."""
from __future__ import annotations

import math

import pytest

import mwidth
from mwidth.sensitivity import elasticity, table_i, table_ii
from mwidth.stability import stability_bounds
from values import options, values

D = mwidth.device("medium")


def loop(env: str, n: int, model: str = "continuous") -> dict:
    e = mwidth.environment(env)
    return dict(m=D.m, b=D.b, me=e.me, be=e.be, ke=e.ke, T=1e-3, n=n, w0=180.0, model=model)


def test_elasticity_is_a_finite_difference_of_the_bound() -> None:
    kw = loop("medium", 2)
    lo = stability_bounds(*values(kw, be=5.0 * 0.95), **options(kw))
    hi = stability_bounds(*values(kw, be=5.0 * 1.05), **options(kw))
    e = elasticity("be", *values(kw), **options(kw))
    d = math.log(1.05 / 0.95)
    assert e[1] == pytest.approx(math.log(hi.M_min / lo.M_min) / d, rel=1e-12)


@pytest.mark.parametrize("env", ["soft", "medium", "rigid"])
@pytest.mark.parametrize("n", [1, 2, 3])
def test_table_i(env: str, n: int) -> None:
    t = table_i(*values({"delay": 0, **loop(env, n)}), **options(loop(env, n)))
    assert t["|M/(m+me)|"] == (-1, -1)
    assert t["be"][1] == 1 and t["be"][0] >= 0             # damping helps (+M: marginal)
    assert t["ke"][1] == -1 and t["ke"][0] <= 0            # stiffness hurts (+M: marginal)
    assert t["td"][0] == -1 and t["td"][1] <= 0            # delay hurts
    assert t["T"][0] <= 0 and t["T"][1] <= 0               # slower sampling hurts or is marginal
    assert t["low-pass filtering"][0] == 1                 # filtering helps +M
    # ...but, unlike the paper's Table I, not -M: the filter's phase lag moves the
    # -M crossover near w_n to where |Lbar| is larger (n = 1, soft: no effect)
    assert t["low-pass filtering"][1] == (0 if (env, n) == ("soft", 1) else -1)


@pytest.mark.parametrize("env", ["soft", "medium", "rigid"])
def test_table_ii(env: str) -> None:
    for n in (1, 2):
        t = table_ii(*values({"delay": 0, **loop(env, n)}), **options(loop(env, n)))
        assert t["w0"][0] == -1                          # +M, n = 1, 2: w0 lowers the margin
        assert t["zeta"] == (0, 1)                       # zeta: no effect on +M, raises -M
        if env != "soft" or n > 1:
            assert t["wn"][1] == -1                      # zeta < 0.5: w_n lowers the -M margin
        assert t["wn"][0] == 0
    # n = 3: the +M effect of w0 is much weaker than for n = 1, 2 (discrete: 0.07-0.10
    # against 0.9-1.0), though the continuous model still shows 0.27-0.40
    for model in ("discrete", "continuous"):
        e3 = abs(elasticity("w0", *values(loop(env, 3, model)), **options(loop(env, 3, model)))[0])
        e1 = abs(elasticity("w0", *values(loop(env, 1, model)), **options(loop(env, 1, model)))[0])
        assert e3 < 0.5 * e1


def test_table_ii_wn_sign_flips_with_zeta() -> None:
    def ewn(zeta: float) -> float:
        wn, Mt = 35.0, 0.4
        kw = dict(m=0.2, b=0.15, me=0.2, be=2 * zeta * wn * Mt - 0.15, ke=wn ** 2 * Mt,
                  T=1e-3, n=2, w0=180.0, model="continuous")
        return elasticity("wn", *values(kw), **options(kw))[1]
    assert ewn(0.3) < -0.05 and ewn(0.9) > 0.05
