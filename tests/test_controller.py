# SPDX-License-Identifier: BSD-3-Clause
"""The Controller / Device / Environment values (issue #10): bad values are
refused naming the parameter, Filter.sos works both ways, and
the bounds of a Butterworth / Bessel loop agree with closed-loop poles
computed here from scipy's filter design, scipy's ZOH and numpy roots."""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import scipy.signal as sig

import mwidth
from mwidth import Controller, Device, Environment, Filter, device, environment, lib
from mwidth.gate import gate
from mwidth.norm import impulse_response, l1_norm, l1_norm_sum, noise_free_mass
from mwidth.sim import simulate
from mwidth.stability import closed_loop_radius, loop_response, stability_bounds

PH = device("phantom-l2")
SOFT = environment("soft")
T = 1e-3
NEW = (PH, Controller(T, Filter.cascade(2, 25.0), 1), SOFT)


def same(a, b) -> None:
    """Bit-identical results (nan equal to nan)."""
    if hasattr(a, "as_dict"):
        a, b = a.__dict__, b.__dict__
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            same(a[k], b[k])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            same(x, y)
    else:
        np.testing.assert_array_equal(a, b)


# ---- validation --------------------------------------------------------------

@pytest.mark.parametrize("kw,exc,pattern", [
    ({"T": 0.0}, ValueError, r"T must be in \[1e-06, 1\] s"),
    ({"T": "1e-3"}, TypeError, r"T must be a real number"),
    ({"delay": 17}, ValueError, r"delay must be in \[0, 16\]"),
    ({"delay": 1.5}, TypeError, r"delay must be an integer"),
    ({"filter": "butter"}, TypeError, r"filter must be an mwidth.Filter"),
    ({"filter": Filter.cascade(2, 600.0)}, ValueError, r"f0 must be in \[0.0159155, 500\) Hz"),
    ({"filter": Filter.butter(2, 500.0)}, ValueError, r"f0 must be in"),
    ({"filter": Filter.bessel(3, w0=4000.0)}, ValueError, r"w0 must be in"),
    ({"M": math.nan}, ValueError, r"M must be a finite"),
    ({"F_max": 0.0}, ValueError, r"F_max must be a finite force limit > 0 N"),
])
def test_bad_controller_values_name_the_parameter(kw: dict, exc: type, pattern: str) -> None:
    with pytest.raises(exc, match=pattern):
        Controller(**{"T": T, **kw})


def test_bad_device_and_environment_values_name_the_field() -> None:
    with pytest.raises(ValueError, match=r"m must be in"):
        Device(0.0, 0.1)
    with pytest.raises(ValueError, match=r"ke must be in \[0, "):
        Environment(ke=-1.0)
    with pytest.raises(TypeError, match="b must be a real number"):
        Device(0.1, "x")


def test_controller_pickles_and_compares_by_value() -> None:
    import pickle
    c = Controller(T, Filter.butter(2, 25.0), 1, M=0.2)
    stability_bounds(PH, c)                       # fills the C caches
    c2 = pickle.loads(pickle.dumps(c))
    assert c2 == c and hash(c2) == hash(c)
    same(stability_bounds(PH, c2, env=SOFT), stability_bounds(PH, c, env=SOFT))


def test_defaults_and_exports() -> None:
    c = Controller()
    assert (c.T, c.filter, c.delay, c.M) == (1e-3, Filter.cascade(2, 25.0), 0, 0.0)
    assert {"Controller", "Device", "Environment"} <= set(mwidth.__all__)
    assert isinstance(device("small"), Device) and isinstance(environment("rigid"), Environment)
    assert c.as_dict()["filter"] == {"kind": "cascade", "order": 2, "f0": 25.0}
    with pytest.raises(TypeError):
        Controller(1e-3, Filter.cascade(2, 25.0), 0, 1.0)       # M is keyword-only


# ---- the C structs -----------------------------------------------------------

def _resolve_ok(given, n: int, f0: float, w0: float, Tc: float) -> None:
    out, perr = mwidth.ffi.new("mw_filter *"), mwidth.ffi.new("mw_param_error *")
    assert lib.mw_filter_resolve(out, given, n, f0, w0, Tc, perr) == 0


def test_loop_and_law_structs() -> None:
    c = Controller(T, Filter.cascade(2, 25.0), 3)
    loop = c.to_c()
    assert (loop.T, loop.n, loop.w0, loop.delay) == (T, 2, 2 * math.pi * 25.0, 3)
    assert bytes(mwidth.ffi.buffer(mwidth.ffi.addressof(loop.filter))) == bytes(mwidth.ffi.sizeof("mw_filter"))
    b = Controller(T, Filter.butter(4, 40.0), 3)
    loop = b.to_c()
    assert (loop.n, loop.w0, loop.filter.kind, loop.filter.order, loop.filter.T) == (0, 0.0, lib.MW_FILTER_BUTTER, 4, T)
    _resolve_ok(mwidth.ffi.addressof(loop.filter), loop.n, 0.0, loop.w0, loop.T)
    law = mwidth.ffi.new("mw_law_config *")
    b.fill_law(law)
    assert (law.n, law.f0, law.w0, law.T, law.F_max) == (0, 0.0, 0.0, T, 10.0)
    _resolve_ok(mwidth.ffi.addressof(law.filter), law.n, law.f0, law.w0, law.T)
    np.testing.assert_allclose(np.array([list(r) for r in law.filter.sos][:2]),
                               sig.butter(4, 40.0, fs=1 / T, output="sos"), rtol=0, atol=1e-12)
    c.fill_law(law)           # back to the cascade: the filter field is cleared
    assert law.filter.T == 0.0 and (law.n, law.f0) == (2, 25.0)


def test_force_law_of_a_controller_is_the_keyword_law() -> None:
    x = np.cumsum(np.random.default_rng(3).standard_normal(300)) * 1e-4
    c = Controller(T, Filter.cascade(3, 40.0), M=0.3, F_max=1e300)
    a = c.force_law()
    b = mwidth.ForceLaw(M=0.3, n=3, f0=40.0, T=T, F_max=1e300)
    np.testing.assert_array_equal(a.run(x), b.run(x))
    assert (a.n, a.w0, a.M) == (3, 2 * math.pi * 40.0, 0.3)


def _check_law_against_sosfilt(filt: Filter, sos: np.ndarray) -> None:
    """M = 1, F_max out of reach: F = H D x, D as the law does it (history primed at x[0])."""
    x = np.cumsum(np.random.default_rng(5).standard_normal(2000)) * 1e-4
    acc = np.diff(np.concatenate(([x[0], x[0]], x)), 2) / T ** 2
    F = Controller(T, filt, M=1.0, F_max=1e300).force_law().run(x)
    y = sig.sosfilt(sos, acc)
    np.testing.assert_allclose(F, y, rtol=1e-12, atol=1e-12 * np.max(np.abs(y)))


def test_law_check_on_the_cascade() -> None:
    a = math.exp(-2 * math.pi * 25.0 * T)
    _check_law_against_sosfilt(Filter.cascade(2, 25.0), np.array([[1 - a, 0, 0, 1, -a, 0]] * 2))


@pytest.mark.parametrize("filt,ref", [
    (Filter.butter(2, 25.0), lambda: sig.butter(2, 25.0, fs=1 / T, output="sos")),
    (Filter.bessel(3, 60.0), lambda: sig.bessel(3, 60.0, norm="phase", fs=1 / T, output="sos")),
])
def test_force_law_of_other_filters_is_sosfilt(filt: Filter, ref) -> None:
    _check_law_against_sosfilt(filt, ref())


# ---- Filter.sos both ways, Filter.tf ---------------------------------------

def test_filter_sos_is_constructor_and_method() -> None:
    ref = sig.butter(3, 30.0, fs=1 / T, output="sos")
    f = Filter.sos(ref)
    assert isinstance(f, Filter) and f.kind == "sos" and f.order == 3
    bw = Filter.butter(3, 30.0)
    np.testing.assert_allclose(bw.sos(T), ref, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(bw.sos(T), bw.sos_coefficients(T))
    np.testing.assert_allclose(f.sos(T), ref, rtol=0, atol=1e-15)
    u = np.zeros(200)
    u[0] = 1.0
    np.testing.assert_allclose(sig.sosfilt(bw.sos(T), u), bw.impulse(200, T), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("filt,ref", [
    (Filter.butter(2, 25.0), lambda: sig.butter(2, 25.0, fs=1 / T, output="sos")),
    (Filter.bessel(4, 40.0), lambda: sig.bessel(4, 40.0, norm="phase", fs=1 / T, output="sos")),
])
def test_filter_tf_is_python_control_and_matches_scipy(filt: Filter, ref) -> None:
    import control
    H = filt.tf(T)
    assert isinstance(H, control.TransferFunction) and H.dt == T
    w = np.array([1.0, 60.0, 157.0, 900.0, 3000.0])
    _, h = sig.sosfreqz(ref(), worN=w * T)          # rad/sample
    np.testing.assert_allclose(H(np.exp(1j * w * T)), h, rtol=1e-10)


# ---- bounds of other filters against closed-loop poles ---------------------

def _loop_poly(dev: Device, env: Environment, sos: np.ndarray, Ts: float, delay: int):
    """Lbar(z) = G(z) D(z) H(z) z^-k = Num/Den (descending in z): G the ZOH of
    1/(Mt s^2 + Bt s + K) (scipy), D = (z - 1)^2/(T^2 z^2), H from the sections;
    the z = 1 poles of G cancelled against D's zeros."""
    Mt, Bt, K = dev.m + env.me, dev.b + env.be, env.ke
    gn, gd, _ = sig.cont2discrete(([1.0], [Mt, Bt, K]), Ts, method="zoh")
    gn = np.trim_zeros(np.atleast_1d(np.squeeze(gn)), "f")
    hb, ha = sig.sos2tf(sos)
    num = np.polymul(np.polymul(gn, [1.0, -2.0, 1.0]), hb)
    den = np.polymul(np.polymul(gd, [Ts ** 2, 0.0, 0.0]), np.polymul(ha, [1.0] + [0.0] * delay))
    for _ in range(2 - (2 if K > 0 else (1 if Bt > 0 else 0))):
        num, rn = np.polydiv(num, [1.0, -1.0])
        den, rd = np.polydiv(den, [1.0, -1.0])
    return num, den


def _radius(num: np.ndarray, den: np.ndarray, M: float) -> float:
    p = np.polyadd(den, M * num)
    return float(np.max(np.abs(np.roots(p))))


FILTERS = [
    (Filter.butter(2, 25.0), lambda: sig.butter(2, 25.0, fs=1 / T, output="sos")),
    (Filter.bessel(2, 25.0), lambda: sig.bessel(2, 25.0, norm="phase", fs=1 / T, output="sos")),
    (Filter.butter(3, 60.0), lambda: sig.butter(3, 60.0, fs=1 / T, output="sos")),
]


def _check_bounds_against_poles(filt: Filter, sos: np.ndarray, env: str, delay: int) -> None:
    e = environment(env)
    r = stability_bounds(PH, Controller(T, filt, delay), env=e)
    num, den = _loop_poly(PH, e, sos, T, delay)
    for M in (r.M_max, r.M_min):
        assert math.isfinite(M)
        # the bound is where the closed loop turns unstable: stable just inside, unstable past it
        assert _radius(num, den, M * (1 - 1e-7)) < 1.0 < _radius(num, den, M * (1 + 1e-7)), (M, env)
        # and the range in between is stable all the way (no earlier crossing)
        for t in np.linspace(0.0, 1.0, 41)[1:-1]:
            assert _radius(num, den, t * M) < 1.0, (t, M)


@pytest.mark.parametrize("env", ["soft", "rigid", "none"])
@pytest.mark.parametrize("delay", [0, 1])
def test_pole_check_on_the_cascade(env: str, delay: int) -> None:
    """The pole computation below, on the paper's cascade (its first-order rows
    written out here), agrees with the library: the check itself is sound."""
    a = math.exp(-2 * math.pi * 25.0 * T)
    _check_bounds_against_poles(Filter.cascade(2, 25.0), np.array([[1 - a, 0, 0, 1, -a, 0]] * 2), env, delay)


@pytest.mark.parametrize("filt,ref", FILTERS)
@pytest.mark.parametrize("env", ["soft", "rigid"])
@pytest.mark.parametrize("delay", [0, 1])
def test_bounds_of_other_filters_against_poles(filt: Filter, ref, env: str, delay: int) -> None:
    _check_bounds_against_poles(filt, ref(), env, delay)


def _check_response_and_radius(filt: Filter, sos: np.ndarray, env: str, delay: int) -> None:
    e = environment(env)
    c = Controller(T, filt, delay)
    num, den = _loop_poly(PH, e, sos, T, delay)
    w = np.array([3.0, 40.0, 400.0, 2500.0])
    z = np.exp(1j * w * T)
    # the expanded polynomials lose digits near z = 1 (low w): 1e-7, as for the bounds
    np.testing.assert_allclose(loop_response(w, PH, c, env=e), np.polyval(num, z) / np.polyval(den, z),
                               rtol=1e-7)
    for M in (0.05, -0.03):
        assert closed_loop_radius(PH, replace(c, M=M), env=e) == pytest.approx(_radius(num, den, M), rel=1e-7)


@pytest.mark.parametrize("env", ["soft", "none"])
def test_response_check_on_the_cascade(env: str) -> None:
    a = math.exp(-2 * math.pi * 25.0 * T)
    _check_response_and_radius(Filter.cascade(2, 25.0), np.array([[1 - a, 0, 0, 1, -a, 0]] * 2), env, 1)


@pytest.mark.parametrize("filt,ref", FILTERS)
@pytest.mark.parametrize("env", ["soft", "none"])
def test_response_and_radius_of_other_filters(filt: Filter, ref, env: str) -> None:
    _check_response_and_radius(filt, ref(), env, 1)


@pytest.mark.parametrize("filt,ref", FILTERS)
def test_norm_and_eq37_of_other_filters_against_a_long_sum(filt: Filter, ref) -> None:
    """||D H||_1 against the direct sum of |D applied to sosfilt's impulse
    response| over 2e5 samples (the rest decays below 1e-30 of it)."""
    c = Controller(T, filt)
    u = np.zeros(200_000)
    u[0] = 1.0
    g = np.diff(np.concatenate(([0.0, 0.0], sig.sosfilt(ref(), u))), 2) / T ** 2
    direct = math.fsum(np.abs(g))
    assert l1_norm(c) == pytest.approx(direct, rel=1e-9)
    s, tail, _ = l1_norm_sum(c, rel_tol=1e-12)
    assert s <= direct * (1 + 1e-12) and direct <= (s + tail) * (1 + 1e-12)
    np.testing.assert_allclose(impulse_response(c, 500), g[:500], rtol=1e-10, atol=1e-10 * np.max(np.abs(g)))
    assert noise_free_mass(PH, c) == pytest.approx(2 * PH.c / (PH.delta * direct), rel=1e-9)


def test_grid_of_a_designed_filter_equals_single_calls() -> None:
    m = np.array([0.05, 0.094, 0.3])
    ke = np.array([[0.0], [10.0], [1000.0]])
    for filt in (Filter.butter(2, 25.0), Filter.bessel(3, w0=300.0), Filter.sos(sig.butter(2, 25.0, fs=1 / T, output="sos"))):
        c = Controller(T, filt, 1)
        g = stability_bounds(Device(m, PH.b), c, env=Environment(0.1, 1.0, ke))
        assert g.M_max.shape == (3, 3)
        for i, j in np.ndindex(3, 3):
            s = stability_bounds(Device(float(m[j]), PH.b), c, env=Environment(0.1, 1.0, float(ke[i, 0])))
            assert (s.M_min, s.M_max) == (g.M_min[i, j], g.M_max[i, j]), (filt.kind, i, j)


def test_daemon_config_filter_is_the_controller(tmp_path) -> None:
    from mwidth.gate import read_daemon_config
    rows = sig.butter(4, 25.0, fs=1 / T, output="sos")
    (tmp_path / "b.ini").write_text("[law]\nfilter = butter\nn = 4\nf0 = 25\n")
    (tmp_path / "s.ini").write_text("[law]\nfilter = sos\nsos = " + ", ".join(repr(float(v)) for v in rows.ravel()) + "\n")
    (tmp_path / "c.ini").write_text("[law]\nn = 3\nf0 = 20\n")
    b, s, c = (read_daemon_config(tmp_path / f"{k}.ini") for k in "bsc")
    assert b.controller.filter == Filter.butter(4, 25.0) and c.filter is None
    assert c.controller == Controller(T, Filter.cascade(3, 20.0), c.delay)
    envs = [environment(e) for e in b.env_names]
    gb, gs = gate(PH, envs, b.controller, margin=0.1), gate(PH, envs, s.controller, margin=0.1)
    assert gs.M_max == pytest.approx(gb.M_max, rel=1e-9) and gs.M_min == pytest.approx(gb.M_min, rel=1e-9)
    for text, pattern in (("filter = cheby\n", r"law.filter must be one of"),
                          ("filter = butter\nsos = 1 2 1 1 0 0\n", r"law.sos is given, but law.filter = butter"),
                          ("filter = sos\nsos = 1 2 1\n", r"law.sos = sos: must give the sections"),
                          ("filter = sos\nsos = 1 0 0 1 -1.5 0\n", r"law.sos = sos: .*sos\[0\]"),
                          ("filter = butter\nn = 9\n", r"law.filter = butter: .*order must be in \[1, 8\]")):
        (tmp_path / "x.ini").write_text("[law]\n" + text)
        with pytest.raises(ValueError, match=pattern):
            read_daemon_config(tmp_path / "x.ini")


def _check_simulate_against_dlsim(filt: Filter, sos: np.ndarray, delay: int) -> None:
    """The linear hybrid model (no friction, no quantizer) sampled is exact:
    x/F_ext = G / (1 + M G D H z^-k), G the ZOH plant; dlsim of that closed
    loop, its polynomials built here from scipy, gives x at the samples."""
    d, e, M = Device(PH.m, PH.b, c=0.0, delta=PH.delta), SOFT, 0.05
    u = np.zeros(600)
    u[10:40] = 0.1
    r = simulate(d, Controller(T, filt, delay, M=M, F_max=1e9), env=e, samples=u.size, excitation=u,
                 quantize=False)
    num, den = _loop_poly(d, e, sos, T, delay)
    gn, gd, _ = sig.cont2discrete(([1.0], [d.m + e.me, d.b + e.be, e.ke]), T, method="zoh")
    gn = np.trim_zeros(np.atleast_1d(np.squeeze(gn)), "f")
    # G / (1 + M Num/Den) with Den = gd * rest (ke > 0: no cancellation was made)
    rest = np.polydiv(den, gd)[0]
    _, y = sig.dlsim((np.polymul(gn, rest), np.polyadd(den, M * num), T), u)
    y = y.ravel()
    assert r.diverged_at is None
    assert np.max(np.abs(r.x - y)) <= 1e-7 * np.max(np.abs(y))


@pytest.mark.parametrize("delay", [0, 1])
def test_simulate_check_on_the_cascade(delay: int) -> None:
    a = math.exp(-2 * math.pi * 25.0 * T)
    _check_simulate_against_dlsim(Filter.cascade(2, 25.0), np.array([[1 - a, 0, 0, 1, -a, 0]] * 2), delay)


@pytest.mark.parametrize("filt,ref", FILTERS)
def test_simulate_of_other_filters_against_dlsim(filt: Filter, ref) -> None:
    _check_simulate_against_dlsim(filt, ref(), 1)


def test_array_of_controllers_equals_single_calls() -> None:
    ctls = [Controller(T, Filter.cascade(2, f), 1) for f in (10.0, 40.0)] + \
           [Controller(2e-3, Filter.butter(3, 30.0)), Controller(T, Filter.bessel(2, w0=200.0), 2)]
    envs = Environment(0.1, 1.0, np.array([[0.0], [1000.0]]))
    for cs in (ctls, ctls[:2] + [Controller(T, Filter.sos(sig.butter(2, 25.0, fs=1 / T, output="sos")))]):
        g = stability_bounds(PH, cs, env=envs)
        assert g.M_max.shape == (2, len(cs))
        for i, j in np.ndindex(g.M_max.shape):
            s = stability_bounds(PH, cs[j], env=Environment(0.1, 1.0, float(envs.ke[i, 0])))
            assert (s.M_min, s.M_max) == (g.M_min[i, j], g.M_max[i, j]), (i, j)
    with pytest.raises(TypeError, match="array of Controllers"):
        stability_bounds(PH, [ctls[0], "x"])
