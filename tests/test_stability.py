# SPDX-License-Identifier: BSD-3-Clause
"""Stability boundary (eqs. 14-22): both ways agree, python-control agrees,
the z = 1 cancellation matters, and the paper's stated numbers (Table III,
Sec. IV-A, Figs. 5-8) as we compute them."""
from __future__ import annotations

import itertools
import json
import math
import re

import numpy as np
import pytest

import mwidth
from cli_inproc import run_cli
from mwidth.stability import closed_loop_radius, loop_response, natural_frequency, plant_zoh, stability_bounds
from values import options, values

DEVICES = ["small", "medium", "large"]
ENVS = ["none", "soft", "medium", "rigid"]


def kw(dev: str, env: str, **extra) -> dict:
    d, e = mwidth.device(dev), mwidth.environment(env)
    return dict(m=d.m, b=d.b, me=e.me, be=e.be, ke=e.ke, **extra)


@pytest.mark.parametrize("dev,env", list(itertools.product(DEVICES, ENVS)))
def test_two_ways_agree_discrete(dev: str, env: str) -> None:
    # way a (pole radius bisection) vs way b (phase crossovers), 1e-6 relative
    for n, k in itertools.product((0, 1, 2, 3), (0, 2)):
        p = dict(T=1e-3, n=n, delay=k, **({"f0": 25.0} if n else {}), **kw(dev, env))
        a = stability_bounds(*values(p), **options(p), method="poles")
        b = stability_bounds(*values(p), **options(p), method="crossings")
        assert a.M_max == pytest.approx(b.M_max, rel=1e-6), (n, k)
        assert a.M_min == pytest.approx(b.M_min, rel=1e-6), (n, k)
        assert a.omega_star_pos == pytest.approx(b.omega_star_pos, rel=1e-4, abs=1e-6)
        assert a.M_min < 0 < a.M_max


@pytest.mark.parametrize("dev,env", [("small", "none"), ("medium", "medium"), ("large", "rigid")])
def test_two_ways_agree_continuous(dev: str, env: str) -> None:
    # way a here has the delay as a [12/12] Pade approximant: agreement 1e-6
    for n, k in itertools.product((1, 3), (0, 1)):
        p = dict(T=1e-3, n=n, delay=k, w0=180.0, model="continuous", **kw(dev, env))
        a = stability_bounds(*values(p), **options(p), method="poles")
        b = stability_bounds(*values(p), **options(p), method="crossings")
        assert a.M_max == pytest.approx(b.M_max, rel=1e-6)
        assert a.M_min == pytest.approx(b.M_min, rel=1e-6)


def _ct_loop(m, b, me, be, ke, T, n, w0, k):
    import control as ct
    Gz = ct.c2d(ct.tf([1.0], [m + me, b + be, ke]), T, "zoh")
    z = ct.tf([1.0, 0.0], [1.0], T)
    a = math.exp(-w0 * T)
    L = Gz * (z - 1) ** 2 / (T * z) ** 2 * ((1 - a) * z / (z - a)) ** n
    for _ in range(k):
        L = L / z
    return ct.minreal(L, verbose=False)


@pytest.mark.parametrize("dev,env,n,k", [("medium", "none", 2, 0), ("small", "soft", 1, 1),
                                         ("large", "medium", 3, 0), ("medium", "rigid", 2, 2)])
def test_against_python_control(dev: str, env: str, n: int, k: int) -> None:
    ct = pytest.importorskip("control")
    p = kw(dev, env)
    w0 = 2 * math.pi * 25
    L = _ct_loop(**p, T=1e-3, n=n, w0=w0, k=k)
    r = stability_bounds(*values(p, T=1e-3, n=n, w0=w0, delay=k),
                         **options(p))
    # the smallest gain margin of L (M = 1 kg) over all its phase crossovers is
    # M_max, of -L is |M_min| (python-control's default pick is not always the
    # smallest one, hence returnall)
    assert min(ct.stability_margins(L, returnall=True)[0]) == pytest.approx(r.M_max, rel=1e-6)
    assert min(ct.stability_margins(-L, returnall=True)[0]) == pytest.approx(-r.M_min, rel=1e-6)
    # closed-loop poles of feedback(M L, 1) against our pole radius
    for M in (0.5 * r.M_min, 0.7 * r.M_max, 1.2 * r.M_max):
        assert max(abs(ct.feedback(M * L, 1).poles())) == pytest.approx(
            closed_loop_radius(*values(p, T=1e-3, n=n, w0=w0, delay=k, M=M)), rel=1e-9)
    # and our Lbar is python-control's frequency response
    w = np.array([3.0, 40.0, 700.0])
    assert loop_response(w, *values(p, T=1e-3, n=n, w0=w0, delay=k),
                         **options(p)) == pytest.approx(
        L(np.exp(1j * w * 1e-3)), rel=1e-7)


def test_zoh_plant_against_scipy() -> None:
    from scipy.signal import cont2discrete
    num, den, _ = cont2discrete(([1.0], [0.25, 6.0, 1000.0]), 1e-3, method="zoh")
    n_ours, d_ours = plant_zoh(mwidth.Device(m=0.2, b=1.0), mwidth.Controller(1e-3, mwidth.Filter.cascade(0)),
                               env=mwidth.Environment(me=0.05, be=5.0, ke=1000.0))
    assert d_ours == pytest.approx(den, rel=1e-12)
    assert n_ours == pytest.approx(np.ravel(num)[1:], rel=1e-9)


def test_cancellation_at_z1_matters() -> None:
    """ke = 0: the naive product G(z) D(z) keeps the plant pole at z = 1 as a
    closed-loop pole for every M (numerator and denominator share (z - 1)), so a
    pole-radius test on it calls every M unstable; the cancelled loop is stable."""
    m, b, T = 0.2, 0.15, 1e-3
    gnum, gden = plant_zoh(mwidth.Device(m=m, b=b), mwidth.Controller(T, mwidth.Filter.cascade(0)))
    assert np.max(np.abs(np.roots(gden) - 1.0)) < 1e-12 or np.min(np.abs(np.roots(gden) - 1.0)) < 1e-12
    num = np.polymul(gnum, [1.0, -2.0, 1.0]) / T ** 2          # G D, n = 0, no cancellation
    den = np.polymul(gden, [1.0, 0.0, 0.0])
    r = stability_bounds(mwidth.Device(m=m, b=b), mwidth.Controller(T, mwidth.Filter.cascade(0)))
    M = 0.5 * r.M_max
    naive = np.max(np.abs(np.roots(np.polyadd(den, M * num))))
    assert naive >= 1.0 - 1e-7                                  # z = 1 survives
    assert closed_loop_radius(mwidth.Device(m=m, b=b), mwidth.Controller(T, mwidth.Filter.cascade(0), M=M)) < 1.0 - 1e-4
    # and, for n = 0, no damping: Lbar = (z + 1)/(2 m z^2) exactly -> (-m, 2m)
    r0 = stability_bounds(mwidth.Device(m=0.3, b=0.0), mwidth.Controller(T, mwidth.Filter.cascade(0)))
    assert (r0.M_min, r0.M_max) == pytest.approx((-0.3, 0.6), rel=1e-12)


def test_table_iii_natural_frequency_and_damping() -> None:
    table = {("small", "soft"): (8.2, 0.43), ("small", "medium"): (44.7, 0.23), ("small", "rigid"): (100.0, 0.05),
             ("medium", "soft"): (5.8, 0.33), ("medium", "medium"): (35.4, 0.18), ("medium", "rigid"): (63.2, 0.04),
             ("large", "soft"): (4.1, 0.41), ("large", "medium"): (26.7, 0.16), ("large", "rigid"): (42.6, 0.04)}
    for (dn, en), (wn, zeta) in table.items():
        d, e = mwidth.device(dn), mwidth.environment(en)
        w, z = natural_frequency(mwidth.Device(m=d.m, b=d.b), mwidth.Environment(me=e.me, be=e.be, ke=e.ke))
        assert w == pytest.approx(wn, abs=0.051) and z == pytest.approx(zeta, abs=0.0051)


@pytest.mark.parametrize("n,ratio", [(2, 25.0), (3, 8.0)])
def test_fig6_positive_mass_ratio(n: int, ratio: float) -> None:
    # Fig. 6 / Sec. IV-B3: M/m ~ 25 (n = 2), ~ 8 (n = 3), 1 kHz, f0 = 25 Hz, no delay
    for dev in DEVICES:
        d = mwidth.device(dev)
        r = stability_bounds(mwidth.Device(m=d.m, b=d.b),
                             mwidth.Controller(1e-3, mwidth.Filter.cascade(n, 25.0)))
        assert r.M_max / d.m == pytest.approx(ratio, rel=0.05)


def test_fig7_delay_shrinks_positive_range() -> None:
    d = mwidth.device("medium")
    for n in (2, 3):
        M = [stability_bounds(mwidth.Device(m=d.m, b=d.b),
                              mwidth.Controller(1e-3, mwidth.Filter.cascade(n, 25.0), k)).M_max for k in range(4)]
        assert all(x > y for x, y in zip(M, M[1:]))
        assert M[1] < 0.8 * M[0]


def test_fig8_negative_mass_statements() -> None:
    d = mwidth.device("medium")
    # complete compensation of the uncoupled robot is stable (M_min < -m)
    assert stability_bounds(mwidth.Device(m=d.m, b=d.b),
                            mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 25.0))).M_min < -d.m
    # rigid, low damping: unstable between 10 and 20 % compensation of m + me
    e = mwidth.environment("rigid")
    r = stability_bounds(mwidth.Device(m=d.m, b=d.b), mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 25.0)),
                         env=mwidth.Environment(me=e.me, be=e.be, ke=e.ke))
    assert 0.10 < -r.M_min / (d.m + e.me) < 0.20
    # soft, high damping: stable to about 90 %
    e = mwidth.environment("soft")
    r = stability_bounds(mwidth.Device(m=d.m, b=d.b), mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 25.0)),
                         env=mwidth.Environment(me=e.me, be=e.be, ke=e.ke))
    assert 0.85 < -r.M_min / (d.m + e.me) < 1.0


def test_sec_iv_a_fig3_gain_margins() -> None:
    """Fig. 3's case (medium device, medium environment, w0 = 180 rad/s, 1 kHz,
    n = 3, |M/m| = 1): the paper reads GM ~ 10 for +M and ~ 0.56 for -M off its
    Bode plot. The continuous model gives 9.8 for +M (agrees) but 0.95 for -M:
    |Lbar| at the -M crossover (42.7 rad/s, just above w_n = 35.4 rad/s) is
    m / 0.947, which a hand evaluation of eq. 15 confirms (|P D| = 2.31/(m+me),
    |H|^3 = 0.921, M/(m+me) = 0.5)."""
    p = kw("medium", "medium", T=1e-3, n=3, w0=180.0, model="continuous")
    r = stability_bounds(*values(p), **options(p))
    m = 0.2
    assert r.M_max / m == pytest.approx(9.78, abs=0.05)
    assert -r.M_min / m == pytest.approx(0.947, abs=0.005)
    # hand evaluation of |L(j w)| at the crossover, eq. 15 term by term
    w, T, wn, zeta = r.omega_star_neg, 1e-3, math.sqrt(500 / 0.4), 5.15 / (2 * math.sqrt(500 * 0.4))
    P = 1 / complex(wn ** 2 - w ** 2, 2 * zeta * wn * w)
    Ds = 4 * (1j * w) ** 2 / (1j * w * T + 2) ** 2
    H3 = (180 / (1j * w + 180)) ** 3
    L = m / 0.4 * P * Ds * H3 * np.exp(-1j * w * T / 2)
    assert abs(L.imag) < 1e-6 * abs(L) and 1 / L.real == pytest.approx(-r.M_min / m, rel=1e-9)


def test_table_i_trends() -> None:
    """Table I (signs by finite differences of the bounds, discrete model):
    damping widens both sides, stiffness and T and delay narrow them."""
    base = dict(m=0.2, b=0.15, me=0.2, be=5.0, ke=500.0, T=1e-3, n=2, f0=25.0, delay=0)
    def rng(**ch):
        r = stability_bounds(*values({**base, **ch}), **options({**base, **ch}))
        return r.M_max, -r.M_min
    p0, n0 = rng()
    pb, nb = rng(be=6.0)
    assert pb > p0 and nb > n0
    pk, nk = rng(ke=600.0)
    assert nk < n0
    pT, nT = rng(T=1.2e-3)
    assert pT < p0
    pd, nd = rng(delay=1)
    assert pd < p0 and nd < n0


def test_cli_bounds_contract() -> None:
    r = run_cli("bounds", "--m", "0.2", "--b", "0.15", "--T", "1e-3", "--n", "2", "--f0", "25", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == {"schema", "M_min", "M_max", "omega_star_pos", "omega_star_neg", "model"}
    assert out["model"] == "discrete"
    ref = stability_bounds(mwidth.Device(m=0.2, b=0.15),
                           mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 25.0)))
    assert out["M_max"] == pytest.approx(ref.M_max, rel=1e-15)
    r = run_cli("bounds", "--device", "medium", "--env", "rigid", "--T", "1e-3", "--n", "3", "--w0", "180",
                "--delay", "1", "--model", "continuous", "--json")
    assert json.loads(r.stdout)["model"] == "continuous"


@pytest.mark.parametrize("args,msg", [
    (["--m", "0.2", "--b", "0.15", "--T", "1e-3", "--n", "2", "--f0", "25", "--delay", "17"], "delay must be in [0, 16]"),
    (["--m", "0.2", "--b", "-1", "--T", "1e-3", "--n", "2", "--f0", "25"], "b must be in [0, 100000] N*s/m"),
    (["--m", "0.2", "--b", "0.1", "--T", "1e-3", "--n", "9", "--f0", "25"], "n must be in [0, 8]"),
    (["--m", "0.2", "--b", "0.1", "--ke", "nan", "--T", "1e-3", "--n", "2", "--f0", "25"], "ke must be in"),
])
def test_cli_bounds_bad_values(args: list, msg: str) -> None:
    r = run_cli("bounds", *args, "--json")
    assert r.returncode == 2 and r.stdout == "" and msg in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("kw,exc,msg", [
    (dict(m=-0.2), ValueError, "m must be in [0.0001, 10000] kg"),
    (dict(ke=float("inf")), ValueError, "ke must be in [0, 1e+09] N/m"),
    (dict(T=2.0), ValueError, "T must be in [1e-06, 1] s"),
    (dict(f0=600.0), ValueError, "f0 must be in [0.0159155, 500) Hz"),
    (dict(delay=-1), ValueError, "delay must be in [0, 16] samples"),
    (dict(n="2"), TypeError, "n must be an integer"),
    (dict(model="hybrid"), ValueError, "model must be one of discrete, continuous"),
])
def test_python_rejects_bad_parameters(kw: dict, exc: type, msg: str) -> None:
    p = dict(m=0.2, b=0.15, T=1e-3, n=2, f0=25.0)
    p.update(kw)
    with pytest.raises(exc, match=re.escape(msg)):
        stability_bounds(*values(p), **options(p))


@pytest.mark.parametrize("n", [2, 3])
def test_fig5_statements(n: int) -> None:
    """Fig. 5 (medium device, 1 kHz): the passive range (eq. 11) lies inside the
    stable range of every environment (passivity implies coupled stability); the
    spring-damper helps +M beyond the uncoupled range but not -M; a stiff spring
    brings the -M range down to near the passive one."""
    from mwidth.passivity import passivity_bounds
    d = mwidth.device("medium")
    for f0 in (15.0, 25.0, 60.0):
        p = passivity_bounds(mwidth.Device(m=1.0, b=d.b),
                             mwidth.Controller(1e-3, mwidth.Filter.cascade(n, f0)))
        un = stability_bounds(mwidth.Device(m=d.m, b=d.b),
                              mwidth.Controller(1e-3, mwidth.Filter.cascade(n, f0)))
        sp = stability_bounds(mwidth.Device(m=d.m, b=d.b),
                              mwidth.Controller(1e-3, mwidth.Filter.cascade(n, f0)),
                              env=mwidth.Environment(ke=1000.0))
        sd = stability_bounds(mwidth.Device(m=d.m, b=d.b),
                              mwidth.Controller(1e-3, mwidth.Filter.cascade(n, f0)),
                              env=mwidth.Environment(be=5.0, ke=1000.0))
        for r in (un, sp, sd):
            assert r.M_min < p.M_min and p.M_max < r.M_max
        assert sd.M_max >= un.M_max * (1 - 1e-9)
        assert -sd.M_min < -un.M_min
        if f0 <= 25.0:                               # the curves touch near 10-25 Hz
            assert -sp.M_min < 3 * -p.M_min


def test_crowded_crossings_are_found() -> None:
    """A lightly damped device (b = 1 mN*s/m) on a stiff coupling (me = 50 g,
    ke = 142.64 kN/m, resonance ~995 rad/s, damping ratio 4e-6) with 3 samples of
    delay: the two phase crossovers at the resonance lie 0.2 % apart (a former
    2048-point scan missed them); the crossover polynomial finds both, and
    the crossings alone agree with the pole bisection."""
    from test_sim_sweep import numpy_bound
    p = dict(m=0.094, b=1e-3, me=0.05, be=0.0, ke=1.4264e5, T=1e-3, n=2, f0=30.0, delay=3)
    cr = stability_bounds(*values(p), **options(p), method="crossings")
    po = stability_bounds(*values(p), **options(p), method="poles")
    df = stability_bounds(*values(p), **options(p))
    assert cr.M_max == pytest.approx(po.M_max, rel=1e-8)                  # the close pair
    assert cr.M_min == pytest.approx(po.M_min, rel=1e-8)
    assert df.M_max == pytest.approx(po.M_max, rel=1e-6)
    assert df.M_min == pytest.approx(po.M_min, rel=1e-6)
    # independently: the numpy pole radius of eq. 22 reaches 1 there
    np_kw = {k: v for k, v in p.items() if k != "T"}
    assert df.M_max == pytest.approx(numpy_bound(+1, **np_kw), rel=1e-6)
    assert df.M_min == pytest.approx(numpy_bound(-1, **np_kw), rel=1e-6)
    # the resonance frequency and the phase crossovers limiting both sides (pole angles)
    wr = math.sqrt(p["ke"] / (p["m"] + p["me"]))
    assert abs(po.omega_star_pos / wr - 1) < 0.01 and abs(po.omega_star_neg / wr - 1) < 0.01
    # the confirmation both sides: stable at 0.999, unstable at 1.001 of each bound
    for M in (df.M_max, df.M_min):
        assert closed_loop_radius(*values(p, M=0.999 * M)) < 1.0 < closed_loop_radius(*values(p, M=1.001 * M))


@pytest.mark.parametrize("dev,env,n,k", [("medium", "none", 2, 0), ("small", "soft", 1, 1),
                                         ("medium", "rigid", 2, 2)])
def test_loop_tf_for_python_control_users(dev: str, env: str, n: int, k: int) -> None:
    ct = pytest.importorskip("control")
    p = kw(dev, env)
    w0, T = 2 * math.pi * 25, 1e-3
    L = mwidth.loop_tf(*values(p, T=T, n=n, w0=w0, delay=k),
                       **options(p))
    assert L.dt == T
    # equals python-control's own construction c2d(G) D H^n z^-k (built above
    # independently) at every frequency, and has the z = 1 cancellation made:
    # no pole on the unit circle at z = 1
    ref = _ct_loop(**p, T=T, n=n, w0=w0, k=k)
    w = np.geomspace(0.5, 0.99 * math.pi / T, 60)
    assert np.allclose(L(np.exp(1j * w * T)), ref(np.exp(1j * w * T)), rtol=1e-8)
    assert np.all(abs(L.poles() - 1.0) > 1e-6)
    # gain margins of L and -L are the stable range
    r = stability_bounds(*values(p, T=T, n=n, w0=w0, delay=k),
                         **options(p))
    assert min(ct.stability_margins(L, returnall=True)[0]) == pytest.approx(r.M_max, rel=1e-6)
    assert min(ct.stability_margins(-L, returnall=True)[0]) == pytest.approx(-r.M_min, rel=1e-6)


def test_loop_tf_continuous_matches_eq15() -> None:
    pytest.importorskip("control")
    # eq. 15 written out: Lbar(s) = P(s)/(m+me) D(s) H(s)^n e^{-s(T/2 + kT)}
    m, b, me, be, ke, T, n, w0, k = 0.2, 0.15, 0.2, 5.0, 500.0, 1e-3, 2, 180.0, 1
    L = mwidth.loop_tf(mwidth.Device(m=m, b=b), mwidth.Controller(T, mwidth.Filter.cascade(n, w0=w0), k),
                       env=mwidth.Environment(me=me, be=be, ke=ke), model="continuous", pade=0)
    num, den, delay_s = mwidth.loop_polynomials(mwidth.Device(m=m, b=b),
                                                mwidth.Controller(T, mwidth.Filter.cascade(n, w0=w0), k),
                                                env=mwidth.Environment(me=me, be=be, ke=ke),
                                                model="continuous")
    assert delay_s == pytest.approx(T / 2 + k * T, rel=1e-15)
    s = 1j * np.geomspace(1.0, 2000.0, 40)
    eq15 = 1 / ((m + me) * s**2 + (b + be) * s + ke) * 4 * s**2 / (s * T + 2) ** 2 * (w0 / (s + w0)) ** n
    assert np.allclose(L(s), eq15, rtol=1e-10)
    full = mwidth.loop_response(s.imag, mwidth.Device(m=m, b=b),
                                mwidth.Controller(T, mwidth.Filter.cascade(n, w0=w0), k),
                                env=mwidth.Environment(me=me, be=be, ke=ke), model="continuous")
    assert np.allclose(full, eq15 * np.exp(-s * delay_s), rtol=1e-10)
    with pytest.raises(ValueError, match="pade must be in"):
        mwidth.loop_tf(mwidth.Device(m=m, b=b), mwidth.Controller(T, mwidth.Filter.cascade(n, w0=w0)),
                       model="continuous", pade=11)


def test_arrays_broadcast_like_a_ufunc() -> None:
    """Arrays of any parameters broadcast; each element is the single call's."""
    f0 = np.geomspace(2.0, 200.0, 7)
    T = np.array([1e-3, 2.5e-4])[:, None]
    n = np.array([1, 2, 3])[:, None, None]
    # the filters of the grid as an array of Controllers (values.controller)
    r = stability_bounds(*values(dict(m=0.2, b=0.15, me=0.2, be=5.0, ke=500.0, T=T, n=n, f0=f0, delay=1)))
    assert r.M_max.shape == r.M_min.shape == r.omega_star_pos.shape == (3, 2, 7)
    for i, j, k in [(0, 0, 0), (2, 1, 6), (1, 0, 3)]:
        s = stability_bounds(mwidth.Device(m=0.2, b=0.15),
                             mwidth.Controller(float(T[j, 0]), mwidth.Filter.cascade(int(n[i, 0, 0]), float(f0[k])), 1),
                             env=mwidth.Environment(me=0.2, be=5.0, ke=500.0))
        assert (r.M_min[i, j, k], r.M_max[i, j, k]) == (s.M_min, s.M_max)
    for method in ("crossings", "poles"):
        p = stability_bounds(mwidth.Device(m=[0.1, 0.3], b=0.1),
                             mwidth.Controller(1e-3, mwidth.Filter.cascade(2, w0=150.0)), method=method,
                             threads=1)
        assert p.M_max[1] == stability_bounds(mwidth.Device(m=0.3, b=0.1),
                                              mwidth.Controller(1e-3, mwidth.Filter.cascade(2, w0=150.0)),
                                              method=method).M_max
    # the continuous model too, and n = 0 needs no cut-off
    c = stability_bounds(mwidth.Device(m=np.array([0.2]), b=0.15),
                         mwidth.Controller(1e-3, mwidth.Filter.cascade(0)), model="continuous")
    assert c.M_max[0] == stability_bounds(mwidth.Device(m=0.2, b=0.15),
                                          mwidth.Controller(1e-3, mwidth.Filter.cascade(0)),
                                          model="continuous").M_max


@pytest.mark.parametrize("kw,exc,msg", [
    (dict(m=[0.1, -1.0]), ValueError, "element 1 .*m must be"),
    (dict(delay=[0, 17]), ValueError, "element 1 .*delay"),
    (dict(m=[0.1, 0.2], b=[0.1, 0.2, 0.3]), ValueError, "do not broadcast"),
    (dict(m=[0.1], threads=-1), ValueError, "threads must be in"),
])
def test_arrays_name_the_bad_parameter(kw: dict, exc: type, msg: str) -> None:
    p = dict(m=0.1, b=0.1, T=1e-3, n=2, f0=20.0)
    p.update(kw)
    with pytest.raises(exc, match=msg):
        stability_bounds(*values(p), **options(p))
