# SPDX-License-Identifier: BSD-3-Clause
"""Smoke tests of an installed mwidth, run from outside the checkout by
scripts/check-package.sh: the compiled library loads and answers with the
paper's closed forms (no filter, n = 0, where they are short)."""
from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version

import pytest

import mwidth

T = 1e-3        # s
DELTA = 52.5e-6  # m, the Phantom's encoder (Table IV)
C = 0.11        # N, Coulomb friction


def test_version_is_the_installed_one() -> None:
    assert mwidth.__version__ == version("mwidth")
    assert mwidth.ffi.string(mwidth.lib.mw_version()).decode() == mwidth.__version__


def test_l1_norm_of_the_double_difference() -> None:
    # D(z) = (1 - z^-1)^2 / T^2 has taps 1, -2, 1 over T^2: ||D||_1 = 4 / T^2 (eq. 34)
    assert mwidth.l1_norm(mwidth.Controller(T, mwidth.Filter.cascade(0))) == pytest.approx(4 / T**2, rel=1e-12)


def test_noise_free_mass_without_filter() -> None:
    # eq. 37: |M| <= c / ((delta / 2) ||D||_1) = c T^2 / (2 delta)
    assert mwidth.noise_free_mass(mwidth.Device(m=1.0, b=0.0, c=C, delta=DELTA),
                                  mwidth.Controller(T, mwidth.Filter.cascade(0))) == pytest.approx(C * T**2 / (2 * DELTA), rel=1e-12)


def test_passivity_without_filter() -> None:
    # eqs. 12-13: passive for -8 b T / 9 < M < b T / 2
    b = 0.13
    p = mwidth.passivity_bounds(mwidth.Device(m=1.0, b=b), mwidth.Controller(T, mwidth.Filter.cascade(0)))
    assert p.M_min == pytest.approx(-8 * b * T / 9, rel=1e-6)
    assert p.M_max == pytest.approx(b * T / 2, rel=1e-6)


def test_bad_argument_names_the_parameter() -> None:
    with pytest.raises(ValueError, match="T"):
        mwidth.l1_norm(mwidth.Controller(-1.0, mwidth.Filter.cascade(0)))


def test_optional_dependencies_not_imported() -> None:
    # matplotlib (extra "plot") and python-control (extra "control") load only
    # when used; a fresh interpreter, since this one may have loaded them
    code = ("import sys, mwidth; assert mwidth.l1_norm(T=1e-3, n=2, f0=25.0) > 0; "
            "print(sorted(m for m in ('matplotlib', 'control', 'scipy') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "[]"
