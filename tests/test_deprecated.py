# SPDX-License-Identifier: BSD-3-Clause
"""The deprecated keyword forms of earlier releases (m=, b=, me=, be=, ke=,
T=, n=, f0=, w0=, delay=, M=, F_max=; the old positional forms of l1_norm,
l1_norm_sum, impulse_response, noise_free_mass and closed_loop_radius; the
keyword grids of n, f0 and w0 in stability_bounds): every one still works,
gives the numbers of the value form (Device, Controller, Environment) bit for
bit, and warns with a DeprecationWarning naming the keywords. The only file
that calls them: the suite runs with mwidth's DeprecationWarning as an error
(tests/conftest.py), so each call here is inside pytest.warns."""
from __future__ import annotations

import re
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import mwidth
from mwidth import Controller, Device, Filter, device, environment, ffi
from mwidth.accuracy import closed_loop_impedance, effective_impedance
from mwidth.gate import gate
from mwidth.limitcycle import limit_cycles
from mwidth.norm import impulse_response, l1_norm, l1_norm_sum, noise_free_mass
from mwidth.passivity import passivity_bounds, passivity_rhs
from mwidth.sensitivity import elasticity, table_i, table_ii
from mwidth.sim import Impulse, sim_config, simulate
from mwidth.stability import (closed_loop_radius, loop_polynomials, loop_response, loop_tf, natural_frequency,
                              plant_zoh, stability_bounds)
from test_controller import same

PH = device("phantom-l2")
SOFT = environment("soft")
T = 1e-3
OLD = dict(m=PH.m, b=PH.b, me=SOFT.me, be=SOFT.be, ke=SOFT.ke, T=T, n=2, f0=25.0, delay=1)
NEW = (PH, Controller(T, Filter.cascade(2, 25.0), 1), SOFT)


def old(fn, *args, **kw):
    """fn in its deprecated keyword form, which must warn."""
    with pytest.warns(DeprecationWarning, match=fn.__name__):
        return fn(*args, **kw)


def new(fn, *args, **kw):
    """fn in the new form, which must not warn."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return fn(*args, **kw)


# ---- the new and the deprecated forms: identical numbers (cascade) -----------

@pytest.mark.parametrize("method", ["default", "crossings", "poles"])
@pytest.mark.parametrize("model", ["discrete", "continuous"])
def test_bounds_new_equals_old(method: str, model: str) -> None:
    d, c, e = NEW
    same(new(stability_bounds, d, c, env=e, model=model, method=method),
         old(stability_bounds, **OLD, model=model, method=method))


def test_bounds_array_forms_equal_old() -> None:
    m = np.array([0.05, 0.094, 0.3])
    Ts = np.array([[5e-4], [1e-3]])
    a = new(stability_bounds, Device(m, PH.b), Controller(Ts, Filter.cascade(2, 25.0), 1), env=SOFT)
    b = old(stability_bounds, **{**OLD, "m": m, "T": Ts})
    same(a, b)
    assert a.M_max.shape == (2, 3)
    # elementwise, the scalar new form gives the same numbers
    for i, j in np.ndindex(2, 3):
        s = stability_bounds(Device(float(m[j]), PH.b), Controller(float(Ts[i, 0]), Filter.cascade(2, 25.0), 1), SOFT)
        assert s.M_max == a.M_max[i, j] and s.M_min == a.M_min[i, j]
    # a grid of orders needs the old keywords (no one Filter holds it): still works
    g = old(stability_bounds, **{**OLD, "n": np.array([1, 2, 3])})
    assert g.M_max[1] == stability_bounds(*NEW[:2], env=SOFT).M_max


def test_loop_functions_new_equal_old() -> None:
    d, c, e = NEW
    w = np.linspace(1.0, 3000.0, 7)
    same(new(loop_response, w, d, c, env=e), old(loop_response, w, **OLD))
    same(new(loop_polynomials, d, c, env=e, model="continuous"), old(loop_polynomials, **OLD, model="continuous"))
    same(new(closed_loop_radius, d, replace(c, M=1.5), env=e), old(closed_loop_radius, 1.5, **OLD))
    same(new(closed_loop_impedance, w, d, replace(c, M=0.2), env=e), old(closed_loop_impedance, w, M=0.2, **OLD))
    same(new(mwidth.limit_cycle, d, replace(c, M=-0.1), env=e),
         old(mwidth.limit_cycle, M=-0.1, delta=PH.delta, **OLD))


def test_passivity_and_norm_new_equal_old() -> None:
    d, c, _ = NEW
    loop = dict(T=T, n=2, f0=25.0, delay=1)
    same(new(passivity_bounds, d, c), old(passivity_bounds, b=PH.b, **loop))
    same(new(passivity_rhs, [10.0, 100.0], c), old(passivity_rhs, [10.0, 100.0], **loop))
    c0 = Controller(T, Filter.cascade(3, w0=200.0))
    same(new(l1_norm, c0), old(l1_norm, T, w0=200.0, n=3))
    same(new(l1_norm_sum, c0, rel_tol=1e-9), old(l1_norm_sum, T, None, 200.0, 3, rel_tol=1e-9))
    same(new(impulse_response, c0, 50), old(impulse_response, T, 50, w0=200.0, n=3))
    same(new(noise_free_mass, d, c0), old(noise_free_mass, PH.c, PH.delta, T, w0=200.0, n=3))
    # no filter: n = 0 without a cut-off, as before
    same(new(l1_norm, Controller(T, Filter.cascade(0))), old(l1_norm, T, n=0))


def test_sim_gate_sensitivity_new_equal_old() -> None:
    d, c, e = NEW
    kick = Impulse(0.02, 2e-3, 0.01)
    a = new(simulate, d, replace(c, M=0.05, F_max=5.0), env=e, duration=0.2, excitation=kick)
    b = old(simulate, m=PH.m, b=PH.b, c=PH.c, delta=PH.delta, me=SOFT.me, be=SOFT.be, ke=SOFT.ke,
            M=0.05, n=2, f0=25.0, T=T, F_max=5.0, delay=1, duration=0.2, excitation=kick)
    same({k: getattr(a, k) for k in ("t", "x", "xq", "v", "F_a", "F_e", "flags")},
         {k: getattr(b, k) for k in ("t", "x", "xq", "v", "F_a", "F_e", "flags")})
    envs = [environment(n) for n in ("soft", "rigid")]
    same(new(gate, d, envs, replace(c, M=0.1), margin=0.2),
         old(gate, d, envs, T=T, n=2, f0=25.0, delay=1, M=0.1, margin=0.2))
    cw = Controller(T, Filter.cascade(2, w0=180.0), 1)
    kw = {**OLD, "f0": None, "w0": 180.0}
    del kw["f0"]
    for p in ("b", "ke", "T", "w0", "delay", "wn"):
        same(new(elasticity, p, d, cw, env=e), old(elasticity, p, **kw))
    same(new(table_i, d, cw, env=e), old(table_i, **kw))


def test_the_other_functions_new_equal_old() -> None:
    d, c, e = NEW
    w = np.array([5.0, 50.0])
    same(new(plant_zoh, d, c, env=e), old(plant_zoh, m=PH.m, b=PH.b, me=SOFT.me, be=SOFT.be, ke=SOFT.ke, T=T))
    same(new(natural_frequency, d, e), old(natural_frequency, m=PH.m, b=PH.b, me=SOFT.me, be=SOFT.be, ke=SOFT.ke))
    same(new(effective_impedance, w, d, replace(c, M=0.1), env=e), old(effective_impedance, w, M=0.1, **OLD))
    same(new(limit_cycles, d, replace(c, M=-0.1), env=e), old(limit_cycles, M=-0.1, delta=PH.delta, **OLD))
    kw = {k: v for k, v in OLD.items() if k != "f0"}
    same(new(table_ii, d, Controller(T, Filter.cascade(2, w0=180.0), 1), env=e), old(table_ii, **kw, w0=180.0))
    pytest.importorskip("control")
    a, b = new(loop_tf, d, c, env=e), old(loop_tf, **OLD)
    same((a.num[0][0], a.den[0][0], a.dt), (b.num[0][0], b.den[0][0], b.dt))


def test_warning_names_the_given_keywords_and_points_at_the_caller() -> None:
    with pytest.warns(DeprecationWarning) as rec:
        l1_norm(T, f0=25.0)
    msg = str(rec[0].message)
    assert "T, f0" in msg and "n," not in msg and "mwidth.Controller" in msg
    assert rec[0].filename == __file__


def test_mixing_values_and_old_keywords_is_refused() -> None:
    with pytest.raises(TypeError, match="not both"):
        stability_bounds(PH, NEW[1], m=0.1)
    with pytest.raises(TypeError, match="missing keyword argument 'T'"), pytest.warns(DeprecationWarning):
        stability_bounds(m=0.1, b=0.1, n=2, f0=25.0)


def test_sim_config_new_equals_old() -> None:
    d, c, e = NEW
    kick = Impulse(0.02, 2e-3, 0.01)
    a, _keep_a = new(sim_config, d, replace(c, M=0.05), env=e, excitation=kick)
    b, _keep_b = old(sim_config, **OLD, M=0.05, c=PH.c, delta=PH.delta, excitation=kick)

    def fields(x):           # the struct's numbers, field by field (pointers left out)
        if not isinstance(x, ffi.CData):
            return x
        t = ffi.typeof(x)
        if t.kind == "struct":
            return {f: fields(getattr(x, f)) for f, _ in t.fields}
        if t.kind == "array":
            return [fields(v) for v in x]
        return None
    assert fields(a[0]) == fields(b[0])
    assert fields(a[0])["plant"]["dev"]["m"] == PH.m and fields(a[0])["law"]["M"] == 0.05


def _deprecated_functions() -> dict[str, object]:
    """Every public function of mwidth that takes the old keywords: the
    wrapper of controller.legacy_keywords."""
    import importlib
    import pkgutil
    out = {}
    for info in pkgutil.iter_modules(mwidth.__path__):
        if info.name.startswith("_") or info.name in ("figures", "commands", "cli", "__main__"):
            continue
        mod = importlib.import_module(f"mwidth.{info.name}")
        for name, fn in vars(mod).items():
            code = getattr(fn, "__code__", None)
            if code is not None and code.co_name == "wrapper" and code.co_filename.endswith("controller.py") \
                    and getattr(fn, "__module__", "") == mod.__name__:
                out[name] = fn
    return out


def test_every_deprecated_form_is_checked_here() -> None:
    """Each function with a deprecated keyword form is called in it, in this
    file, through old() (which requires the DeprecationWarning)."""
    names = set(_deprecated_functions())
    assert len(names) >= 20, names
    src = Path(__file__).read_text()
    called = set(re.findall(r"\bold\((?:mwidth\.)?(\w+)", src))
    assert names <= called, sorted(names - called)


@pytest.mark.parametrize("kw,exc,msg", [
    (dict(f0=[10.0, 600.0]), ValueError, "f0 must be in .* at index 1"),
    (dict(n=[1.5, 2]), TypeError, "n must be an integer"),
])
def test_keyword_grids_name_the_bad_parameter(kw: dict, exc: type, msg: str) -> None:
    """The keyword grid of filters (arrays of n, f0) checks each element."""
    p = dict(m=0.1, b=0.1, T=1e-3, n=2, f0=20.0)
    p.update(kw)
    with pytest.raises(exc, match=msg), pytest.warns(DeprecationWarning, match="stability_bounds"):
        stability_bounds(**p)


@pytest.mark.parametrize("kw,pattern", [
    ({"n": 9}, r"n must be in \[0, 8\]"),
    ({"f0": 600.0}, r"f0 must be in \[0.0159155, 500\) Hz"),
])
def test_old_positional_noise_free_mass_names_the_bad_parameter(kw: dict, pattern: str) -> None:
    args = {"c": 0.1, "delta": 1e-5, "T": 1e-3, "f0": 20.0, "n": 2}
    args.update(kw)
    with pytest.raises(ValueError, match=pattern), pytest.warns(DeprecationWarning, match="noise_free_mass"):
        noise_free_mass(**args)


# ---- the renderer_* names of the previous release: the same floats ----------

def test_deprecated_renderer_names_answer_the_same() -> None:
    from mwidth import Renderer
    d, e = device("phantom-l2"), environment("soft")
    base = Controller(1e-3, Filter.cascade(2, 25.0), 1)
    w = np.array([2.0, 60.0, 900.0])
    for r in (Renderer.direct(K=80.0, B=0.03, M=0.05), Renderer.direct(M=0.1), Renderer.indirect(0.2, 300.0, 0.4)):
        c = base.with_renderer(r)
        pairs = [
            (old(mwidth.renderer_bounds, d, base, r, "K", env=e), new(mwidth.stability_bounds, d, c, e, vary="K")),
            (old(mwidth.renderer_bounds, d, base, r), new(mwidth.stability_bounds, d, c)),
            (old(mwidth.renderer_passivity, d, base, r, "B"), new(mwidth.passivity_bounds, d, c, vary="B")),
            (old(mwidth.renderer_noise, d, base, r), new(mwidth.noise, d, c)),
            (old(mwidth.renderer_radius, d, base, r, e), new(mwidth.closed_loop_radius, d, c, e)),
        ]
        for a, b in pairs:
            assert repr(a) == repr(b)          # every float the same (nan too)
        Z = old(mwidth.renderer_impedance, d, base, r, w, e)
        assert np.array_equal(Z, new(closed_loop_impedance, w, d, c, e))
        EM, ED = old(mwidth.effective_mass_damping, d, base, r, w, e)
        eff = new(effective_impedance, w, d, c, e)
        assert np.array_equal(EM, eff["EM"]) and np.array_equal(ED, eff["ED"])
        lc = old(mwidth.renderer_limit_cycle, d, base, r, e)
        lc_new = new(mwidth.limit_cycle, d, c, e)
        assert (lc.exists, lc.frequency_hz, lc.amplitude_m) == (lc_new.limit_cycle, lc_new.frequency_hz,
                                                                lc_new.amplitude_m) or not (lc.exists or lc_new.limit_cycle)
        C = old(mwidth.renderer_response, base, r, w)
        assert np.array_equal(C, new(mwidth.renderer.response, base, r, w))
