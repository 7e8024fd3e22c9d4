# SPDX-License-Identifier: BSD-3-Clause
"""The Python face of Z-Width: the renderer belongs to the controller
(Controller(..., renderer=Renderer...)) and each analysis answers for it;
the same numbers as the C calls (tests/test_renderer.py checks those against
an independent state matrix), the mass renderer's answers bit for bit those
of the C functions of eq. 4, Colgate and Schenkel's closed form, the
deprecated renderer_* names, and bad values named."""
from __future__ import annotations

import itertools
import math
import warnings

import numpy as np
import pytest
import scipy.signal as ss

import mwidth
from mwidth import Controller, Filter, Renderer
from mwidth._ffi import ffi, lib


def test_spring_damper_passivity_closed_form():
    d = mwidth.device("phantom-l2")
    for T in (1e-3, 2e-4):
        c = Controller(T=T, filter=Filter.cascade(2, 25.0), delay=0)
        r = mwidth.passivity_bounds(d, c.with_renderer(Renderer.direct(B=0.02)), vary="K")
        assert r.vary == "K" and r.max == pytest.approx(2 * (d.b - 0.02) / T, rel=1e-12)
        assert r.as_dict()["min"] == 0.0 and r.omega_min == 0.0     # K >= 0: the pole at DC
        r = mwidth.passivity_bounds(d, c.with_renderer(Renderer.direct(K=100.0)), vary="B")
        assert r.max == pytest.approx(d.b - 100.0 * T / 2, rel=1e-12)


def test_mass_renderer_is_stability_bounds():
    d, e = mwidth.device("phantom-l2"), mwidth.environment("medium")
    c = Controller(T=1e-3, filter=Filter.butter(2, 25.0), delay=1)
    a = mwidth.stability_bounds(d, c.with_renderer(Renderer.direct(M=0.1)), e, vary="M")
    b = mwidth.stability_bounds(d, c, env=e)
    assert (a.min, a.max) == (b.M_min, b.M_max) and a.given_ok
    # vary= alone asks the range of the mass renderer of mass controller.M
    v = mwidth.stability_bounds(d, Controller(1e-3, Filter.butter(2, 25.0), 1, M=0.1), e, vary="M")
    assert (v.min, v.max, v.given_ok) == (a.min, a.max, a.given_ok)


def test_indirect_names_and_values():
    d = mwidth.device("phantom-l2")
    c = Controller(T=1e-3, delay=1)
    r = Renderer.indirect(Mp=0.2, Kc=500.0, Bc=0.5)
    out = mwidth.stability_bounds(d, c.with_renderer(r))        # a renderer: its Range, vary M by default
    assert out.vary == "Mp" and out.min < 0.2 < out.max and out.given_ok
    assert mwidth.stability_bounds(d, c.with_renderer(r), vary="Kc").vary == "Kc"
    # inside the range the radius is below 1, past its top it is above
    assert mwidth.closed_loop_radius(d, c.with_renderer(r)) < 1.0
    past = Renderer.indirect(Mp=out.max * 1.01, Kc=500.0, Bc=0.5)
    assert mwidth.closed_loop_radius(d, c.with_renderer(past)) > 1.0
    n = mwidth.noise(d, c.with_renderer(r))
    assert n.force == pytest.approx(0.5 * d.delta * (n.l1 + n.tail)) and n.noise_free == (n.force <= d.c)


def test_effective_mass_of_a_pure_mass_renderer_is_effective_impedance():
    d = mwidth.device("phantom-l2")
    c = Controller(T=1e-3, filter=Filter.bessel(2, 30.0), delay=1, renderer=Renderer.direct(M=0.2))
    w = np.geomspace(1.0, 1000.0, 40)
    eff = mwidth.effective_impedance(w, d, c)
    Z = mwidth.closed_loop_impedance(w, d, c)
    np.testing.assert_allclose(eff["EM"], Z.imag / w)
    assert eff["EM"][0] == pytest.approx(d.m + 0.2, rel=1e-3)        # low frequency: m + M


def _zoh_plant(d, e, T):
    """G(z) = X/F of (m + me) s^2 + (b + be) s + ke under a zero-order hold, by scipy."""
    num, den, _ = ss.cont2discrete(([1.0], [d.m + e.me, d.b + e.be, e.ke]), T, method="zoh")
    return np.ravel(num), np.ravel(den)


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_loop_response_of_a_renderer_is_C_times_the_zoh_plant(delay):
    # a pure spring C = K: L = K G(z) z^-delay with G by scipy's ZOH
    d, e, T, K = mwidth.device("phantom-l2"), mwidth.environment("soft"), 1e-3, 40.0
    c = Controller(T, Filter.cascade(2, 25.0), delay, renderer=Renderer.direct(K=K))
    w = np.geomspace(0.5, math.pi / T, 25)
    z = np.exp(1j * w * T)
    num, den = _zoh_plant(d, e, T)
    L = K * np.polyval(num, z) / np.polyval(den, z) * z ** -delay
    np.testing.assert_allclose(mwidth.loop_response(w, d, c, e), L, rtol=1e-9, atol=1e-12 * np.abs(L).max())


def test_loop_response_of_a_renderer_is_affine_in_M():
    # L(K, B, M) - L(K, B, 0) = M Lbar, Lbar the mass renderer's loop (eq. 24), to rounding
    d, e, T = mwidth.device("small"), mwidth.environment("medium"), 5e-4
    base = Controller(T, Filter.butter(3, 40.0), 1)
    w = np.geomspace(1.0, 0.99 * math.pi / T, 30)
    M = 0.07
    a = mwidth.loop_response(w, d, base.with_renderer(Renderer.direct(K=300.0, B=0.4, M=M)), e)
    b = mwidth.loop_response(w, d, base.with_renderer(Renderer.direct(K=300.0, B=0.4)), e)
    np.testing.assert_allclose(a - b, M * mwidth.loop_response(w, d, base, e), rtol=1e-8, atol=1e-12)


def test_limit_cycle_of_a_renderer_is_one_result_type():
    d, e = mwidth.device("phantom-l2"), mwidth.environment("soft")
    c = Controller(1e-3, Filter.cascade(2, 25.0), 1, renderer=Renderer.direct(K=100.0, B=0.05, M=0.02))
    lc = mwidth.limit_cycle(d, c, e)
    assert isinstance(lc, mwidth.LimitCycle) and lc.model == "discrete" and lc.intersections == ()
    out = ffi.new("mw_limit_cycle *")
    dev = ffi.new("mw_device *", [d.m, d.b, d.c, d.delta])
    env = ffi.new("mw_env *", [e.me, e.be, e.ke])
    lp = ffi.new("mw_loop *", {"T": 1e-3, "n": 2, "w0": 2 * math.pi * 25.0, "delay": 1})
    r = ffi.new("mw_renderer *")
    lib.mw_renderer_default(r)
    r.K, r.B, r.M = 100.0, 0.05, 0.02
    assert lib.mw_renderer_limit_cycle(dev, env, lp, r, d.delta, out, ffi.NULL) == 0
    assert (lc.limit_cycle, lc.frequency_hz, lc.amplitude_m, lc.A) == (
        bool(out.exists), out.frequency_hz, out.amplitude_m, out.A)


# ---- the mass renderer, bit for bit --------------------------------------

def _c_loop(T, delay, filt):
    lp = ffi.new("mw_loop *")
    lp.T, lp.delay = T, delay
    if filt.kind == "cascade":
        lp.n, lp.w0 = filt.order, 2 * math.pi * filt.f0
    else:
        lp.filter = filt._c(T)[0]
    return lp


def _c_complex(fn, *a, w):
    w = np.ascontiguousarray(w, dtype=float)
    re, im = np.empty_like(w), np.empty_like(w)
    assert fn(*a, ffi.from_buffer("double[]", w), ffi.from_buffer("double[]", re, require_writable=True),
              ffi.from_buffer("double[]", im, require_writable=True), len(w), ffi.NULL) == 0
    return re + 1j * im


MASS_CASES = list(itertools.product(("phantom-l2", "small", "large"),
                                    (("cascade", 2, 25.0), ("cascade", 3, 40.0), ("butter", 2, 30.0)),
                                    (0, 1), (0.05, -0.01)))


@pytest.mark.parametrize("dname,fspec,delay,M", MASS_CASES)
def test_mass_renderer_answers_are_the_c_functions_bit_for_bit(dname, fspec, delay, M):
    """36 cases: each analysis of the mass renderer (no renderer=, or
    renderer=None) gives exactly (==) the floats of the C function of eq. 4
    on a loop built here by hand."""
    d = mwidth.device(dname)
    e = mwidth.environment(("none", "soft", "rigid")[MASS_CASES.index((dname, fspec, delay, M)) % 3])
    kind, n, f0 = fspec
    filt = getattr(Filter, kind)(n, f0)
    T = 1e-3
    ctl = Controller(T, filt, delay, M=M)
    assert ctl == Controller(T, filt, delay, M=M, renderer=None)
    lp = _c_loop(T, delay, filt)
    dev = ffi.new("mw_device *", [d.m, d.b, d.c, d.delta])
    env = ffi.new("mw_env *", [e.me, e.be, e.ke])

    b = mwidth.stability_bounds(d, ctl, e)
    out = ffi.new("mw_bounds *")
    assert lib.mw_stability_bounds(dev, env, lp, 0, out, ffi.NULL) == 0
    assert (b.M_min, b.M_max, b.omega_star_neg, b.omega_star_pos) == (
        out.M_min, out.M_max, out.omega_star_neg, out.omega_star_pos)

    p = mwidth.passivity_bounds(d, ctl)
    po = ffi.new("mw_passivity *")
    assert lib.mw_passivity_bounds(d.b, lp, po, ffi.NULL) == 0
    assert (p.M_min, p.M_max, p.m_width) == (po.M_min, po.M_max, po.m_width)

    q = ffi.new("double *")
    if kind == "cascade":
        assert lib.mw_noise_free_mass(d.c, d.delta, T, 2 * math.pi * f0, n, q, ffi.NULL) == 0
    else:
        assert lib.mw_noise_free_mass_filter(d.c, d.delta, filt._c(T), q, ffi.NULL) == 0
    assert mwidth.noise_free_mass(d, ctl) == q[0]

    rad = ffi.new("double *")
    assert lib.mw_closed_loop_radius(dev, env, lp, 0, M, rad, ffi.NULL) == 0
    assert mwidth.closed_loop_radius(d, ctl, e) == rad[0]

    w = np.array([1.0, 30.0, 400.0, 3000.0])
    assert np.array_equal(mwidth.loop_response(w, d, ctl, e), _c_complex(lib.mw_loop_response, dev, env, lp, 0, w=w))
    Z = _c_complex(lib.mw_closed_loop_impedance, dev, env, lp, 1, M, w=w)      # continuous: the default
    assert np.array_equal(mwidth.closed_loop_impedance(w, d, ctl, e), Z)
    assert np.array_equal(mwidth.effective_impedance(w, d, ctl, e)["EM"], Z.imag / w)

    lc = mwidth.limit_cycle(d, ctl, e)
    lo = ffi.new("mw_limit_cycle *")
    assert lib.mw_limit_cycle_predict(dev, env, lp, 1, M, d.delta, lo, ffi.NULL) == 0
    assert (lc.limit_cycle, lc.frequency_hz, lc.amplitude_m, lc.A) == (
        bool(lo.exists), lo.frequency_hz, lo.amplitude_m, lo.A) or (
        not lc.limit_cycle and not lo.exists and math.isnan(lc.A) and math.isnan(lo.A))


# ---- bad values -----------------------------------------------------------

@pytest.mark.parametrize("kw,name", [(dict(Mp=0.0, Kc=1.0), "Mp"), (dict(Mp=1.0, Kc=-1.0), "Kc"),
                                     (dict(Mp=1.0, Kc=1.0, Bc=-0.1), "Bc"), (dict(Mp=math.nan, Kc=1.0), "Mp")])
def test_bad_indirect_values_name_the_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        Renderer.indirect(**kw)


def test_bad_vary_and_kind():
    d = mwidth.device("small")
    with pytest.raises(ValueError, match="vary"):
        mwidth.stability_bounds(d, Controller(renderer=Renderer()), vary="X")
    with pytest.raises(ValueError, match="vary must be K, B or M"):
        mwidth.passivity_bounds(d, Controller(), vary="Kc")
    with pytest.raises(ValueError, match="kind"):
        Renderer("spring")
    with pytest.raises(TypeError, match="renderer"):
        Controller(renderer="direct")


def test_renderer_and_mass_are_given_once():
    with pytest.raises(ValueError, match="M must not be given beside renderer="):
        Controller(M=0.3, renderer=Renderer.direct(M=0.2))
    with pytest.raises(ValueError, match="M must not be given beside renderer="):
        Controller(M=0.3, renderer=Renderer.indirect(0.2, 100.0))
    assert Controller(M=0.2, renderer=Renderer.direct(M=0.2)).M == 0.2
    assert Controller(renderer=Renderer.direct(K=5.0, M=0.4)).M == 0.4
    with pytest.raises(TypeError, match="renderer"):
        Controller(np.array([1e-3, 2e-3]), renderer=Renderer.direct(K=1.0))


def test_the_mass_renderers_own_questions_refuse_another_renderer():
    d = mwidth.device("small")
    c = Controller(renderer=Renderer.direct(K=10.0))
    with pytest.raises(ValueError, match="mwidth.noise"):
        mwidth.noise_free_mass(d, c)
    with pytest.raises(ValueError, match="mass renderer"):
        mwidth.limit_cycles(d, c)
    for call in (lambda: mwidth.stability_bounds(d, c, model="continuous"),
                 lambda: mwidth.closed_loop_impedance(1.0, d, c, model="continuous"),
                 lambda: mwidth.limit_cycle(d, c, model="continuous")):
        with pytest.raises(ValueError, match="model must be 'discrete'"):
            call()


def test_simulate_takes_the_controllers_renderer():
    d = mwidth.device("phantom-l2")
    base = Controller(1e-3, Filter.cascade(2, 25.0), 1, F_max=1e6)
    imp = mwidth.Impulse(0.01, 2e-3, 0.01)
    for r, kw in ((Renderer.direct(K=80.0, B=0.05, M=0.03), dict(K=80.0, B=0.05)),
                  (Renderer.indirect(0.2, 90.0, 0.05), dict(renderer="indirect", Mp=0.2, Kc=90.0, Bc=0.05))):
        a = mwidth.simulate(d, base.with_renderer(r), duration=0.3, excitation=imp, quantize=False)
        ref_ctl = base if r.kind == "indirect" else Controller(1e-3, Filter.cascade(2, 25.0), 1, M=r.M, F_max=1e6)
        b = mwidth.simulate(d, ref_ctl, duration=0.3, excitation=imp, quantize=False, **kw)
        assert np.array_equal(a.x, b.x) and np.array_equal(a.F_a, b.F_a)
    with pytest.raises(ValueError, match="give the renderer once"):
        mwidth.simulate(d, base.with_renderer(Renderer.direct(K=1.0)), duration=0.1, K=2.0)
    with pytest.raises(ValueError, match="mass renderer"):
        mwidth.gate(d, [mwidth.environment("soft")], base.with_renderer(Renderer.direct(K=1.0)), margin=0.1)
