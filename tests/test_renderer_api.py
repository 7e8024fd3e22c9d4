# SPDX-License-Identifier: BSD-3-Clause
"""The Python face of Z-Width (mwidth.Renderer and the renderer_* analyses):
the same numbers as the C calls (tests/test_renderer.py checks those against
an independent state matrix), Colgate and Schenkel's closed form, and bad
values named."""
from __future__ import annotations

import math

import numpy as np
import pytest

import mwidth
from mwidth import Controller, Filter, Renderer


def test_spring_damper_passivity_closed_form():
    d = mwidth.device("phantom-l2")
    for T in (1e-3, 2e-4):
        c = Controller(T=T, filter=Filter.cascade(2, 25.0), delay=0)
        r = mwidth.renderer_passivity(d, c, Renderer.direct(B=0.02), vary="K")
        assert r.vary == "K" and r.max == pytest.approx(2 * (d.b - 0.02) / T, rel=1e-12)
        assert r.as_dict()["min"] == 0.0 and r.omega_min == 0.0     # K >= 0: the pole at DC
        r = mwidth.renderer_passivity(d, c, Renderer.direct(K=100.0), vary="B")
        assert r.max == pytest.approx(d.b - 100.0 * T / 2, rel=1e-12)


def test_mass_renderer_is_stability_bounds():
    d, e = mwidth.device("phantom-l2"), mwidth.environment("medium")
    c = Controller(T=1e-3, filter=Filter.butter(2, 25.0), delay=1)
    a = mwidth.renderer_bounds(d, c, Renderer.direct(M=0.1), "M", env=e)
    b = mwidth.stability_bounds(d, c, env=e)
    assert (a.min, a.max) == (b.M_min, b.M_max) and a.given_ok


def test_indirect_names_and_values():
    d = mwidth.device("phantom-l2")
    c = Controller(T=1e-3, delay=1)
    r = Renderer.indirect(Mp=0.2, Kc=500.0, Bc=0.5)
    out = mwidth.renderer_bounds(d, c, r, "M")
    assert out.vary == "Mp" and out.min < 0.2 < out.max and out.given_ok
    assert mwidth.renderer_bounds(d, c, r, "Kc").vary == "Kc"
    # inside the range the radius is below 1, past its top it is above
    assert mwidth.renderer_radius(d, c, r) < 1.0
    assert mwidth.renderer_radius(d, c, Renderer.indirect(Mp=out.max * 1.01, Kc=500.0, Bc=0.5)) > 1.0
    n = mwidth.renderer_noise(d, c, r)
    assert n.force == pytest.approx(0.5 * d.delta * (n.l1 + n.tail)) and n.noise_free == (n.force <= d.c)


def test_effective_mass_of_a_pure_mass_renderer_is_effective_impedance():
    d = mwidth.device("phantom-l2")
    c = Controller(T=1e-3, filter=Filter.bessel(2, 30.0), delay=1)
    w = np.geomspace(1.0, 1000.0, 40)
    EM, ED = mwidth.effective_mass_damping(d, c, Renderer.direct(M=0.2), w)
    Z = mwidth.renderer_impedance(d, c, Renderer.direct(M=0.2), w)
    np.testing.assert_allclose(EM, Z.imag / w)
    assert EM[0] == pytest.approx(d.m + 0.2, rel=1e-3)        # low frequency: m + M


@pytest.mark.parametrize("kw,name", [(dict(Mp=0.0, Kc=1.0), "Mp"), (dict(Mp=1.0, Kc=-1.0), "Kc"),
                                     (dict(Mp=1.0, Kc=1.0, Bc=-0.1), "Bc"), (dict(Mp=math.nan, Kc=1.0), "Mp")])
def test_bad_indirect_values_name_the_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        Renderer.indirect(**kw)


def test_bad_vary_and_kind():
    with pytest.raises(ValueError, match="vary"):
        mwidth.renderer_bounds(mwidth.device("small"), Controller(), Renderer(), vary="X")
    with pytest.raises(ValueError, match="kind"):
        Renderer("spring")
    with pytest.raises(TypeError, match="renderer"):
        mwidth.renderer_bounds(mwidth.device("small"), Controller(), "direct")
