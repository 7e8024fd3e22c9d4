# SPDX-License-Identifier: BSD-3-Clause
"""`mwidth figure filters`: its data against computations that share no code
with the library (scipy's designs, numpy roots of the closed loop, a long
direct sum, eq. 40 written out), and the qualitative statements the README
makes from them (Sec. VIII's claims across families), so that they stay true."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
import scipy.signal as ss

import mwidth
from cli_inproc import run_cli
from mwidth.figures import figfilters
from test_filter_analysis import T, boundary, closed_loop, l1_direct

PH = mwidth.device("phantom-l2")


@pytest.fixture(scope="module")
def fig() -> dict:
    return figfilters.data()


def arr(v) -> np.ndarray:
    return np.array([np.nan if x is None else x for x in v], dtype=float)


def sections(kind: str, order: int, f0: float) -> np.ndarray:
    if kind == "butter":
        return ss.butter(order, f0, fs=1.0 / T, output="sos")
    return ss.bessel(order, f0, norm="phase", fs=1.0 / T, output="sos")


def test_setting(fig) -> None:
    assert fig["T"] == T and fig["delay"] == 1 and fig["device"] == "phantom-l2"
    assert fig["environments"] == ["none", "soft", "medium", "rigid"]
    assert fig["masses"] == {"M=+0.1kg": 0.1, "M=-0.3m": -0.3 * PH.m}
    f0 = np.array(fig["f0"])
    assert f0[0] == 5.0 and f0[-1] == 200.0 and np.all(np.diff(f0) > 0) and {10.0, 25.0, 50.0} <= set(f0)


@pytest.mark.parametrize("kind,order,f0", [("butter", 2, 25.0), ("bessel", 4, 10.0), ("butter", 3, 100.0)])
def test_noise_free_mass_is_eq37_of_a_direct_sum(fig, kind, order, f0) -> None:
    i = fig["f0"].index(f0)
    got = fig["families"][kind][str(order)]["noise_free"][i]
    assert got == pytest.approx(2 * PH.c / (PH.delta * l1_direct(sections(kind, order, f0))), rel=1e-9)


# (numpy's roots of the closed-loop polynomial lose digits when the filter's
# poles cluster near z = 1: at butter 4, 10 Hz the reference itself is only
# good to ~2e-7, so the points here are ones where it is good to 1e-8)
@pytest.mark.parametrize("kind,order,f0", [("bessel", 3, 25.0), ("butter", 4, 50.0), ("butter", 1, 10.0)])
def test_stable_range_is_the_intersection_of_the_pole_boundaries(fig, kind, order, f0) -> None:
    i = fig["f0"].index(f0)
    row = fig["families"][kind][str(order)]
    lo, hi = -math.inf, math.inf
    for en in fig["environments"]:
        e = mwidth.environment(en)
        num, den = closed_loop(PH.m, PH.b, e.me, e.be, e.ke, sections(kind, order, f0), 1)
        lo, hi = max(lo, boundary(num, den, -1.0)), min(hi, boundary(num, den, 1.0))
    assert row["stable_min"][i] == pytest.approx(lo, rel=1e-7)
    assert row["stable_max"][i] == pytest.approx(hi, rel=1e-7)


def mass_error(kind: str, order: int, f0: float, M: float, f: np.ndarray) -> np.ndarray:
    """|EM/(m + M) - 1| of eq. (40), continuous model, device alone, one sample
    of delay: the analog prototype at the pre-warped cut-off, the Tustin
    double derivative, the hold and the delay as e^{-s 1.5 T}."""
    s = 2j * math.pi * np.asarray(f, dtype=float)
    wp = 2.0 / T * math.tan(math.pi * f0 * T)
    b, a = ss.butter(order, wp, analog=True) if kind == "butter" else ss.bessel(order, wp, norm="phase", analog=True)
    C = 4 * s**2 / (s * T + 2) ** 2 * np.polyval(b, s) / np.polyval(a, s) * np.exp(-1.5 * s * T)
    Z = PH.m * s + PH.b + M * C / s
    return np.abs(Z.imag / s.imag / (PH.m + M) - 1.0)


@pytest.mark.parametrize("kind,order,f0,label", [("butter", 2, 25.0, "M=+0.1kg"), ("bessel", 3, 50.0, "M=-0.3m"),
                                                 ("butter", 4, 10.0, "M=-0.3m")])
def test_accurate_band_is_the_first_10_percent_crossing(fig, kind, order, f0, label) -> None:
    i = fig["f0"].index(f0)
    band = fig["families"][kind][str(order)]["band"][label][i]
    M = fig["masses"][label]
    below = np.geomspace(0.1, band, 20000)
    assert np.all(mass_error(kind, order, f0, M, below) <= 0.1 + 1e-9)
    assert mass_error(kind, order, f0, M, np.array([band * (1 + 1e-6)]))[0] > 0.1


def test_band_is_null_where_the_mass_is_not_stable(fig) -> None:
    for kind, rows in fig["families"].items():
        for row in rows.values():
            for label, M in fig["masses"].items():
                stable = (arr(row["uncoupled_min"]) < M) & (M < arr(row["uncoupled_max"]))
                assert np.array_equal(np.isnan(arr(row["band"][label])), ~stable), (kind, label)


# ---- the README's reading of the data (Sec. VIII across families) -----------

def test_lower_cutoff_more_noise_free_mass_less_band(fig) -> None:
    # claim 1 holds in every family and order on the whole grid
    for rows in fig["families"].values():
        for row in rows.values():
            assert np.all(np.diff(arr(row["noise_free"])) < 0)
            for label in fig["masses"]:
                b = arr(row["band"][label])
                ok = ~np.isnan(b)
                assert np.all(np.diff(b[ok]) > 0)


def test_higher_order_less_band_more_noise_free_mass_except_butterworth_near_nyquist(fig) -> None:
    f0 = np.array(fig["f0"])
    for kind, rows in fig["families"].items():
        nf = np.array([arr(rows[str(n)]["noise_free"]) for n in (1, 2, 3, 4)])
        up = np.diff(nf, axis=0) > 0
        if kind == "butter":
            # order 4 rings more than order 3 at high cut-offs: its l1 norm is larger there
            assert up[:2].all() and not up[2].all()
            assert f0[~up[2]].min() > 100.0 and up[2][f0 <= 100.0].all()
        else:
            assert up.all(), kind
        for label in fig["masses"]:
            b = np.array([arr(rows[str(n)]["band"][label]) for n in (1, 2, 3, 4)])
            d = np.diff(b, axis=0)
            assert np.all((d < 0) | np.isnan(d)), (kind, label)
    # first order: the bilinear designs (identical for butter and bessel) put a
    # zero at z = -1 that the cascade lacks, and so more noise-free mass
    b1, c1 = arr(fig["families"]["butter"]["1"]["noise_free"]), arr(fig["families"]["cascade"]["1"]["noise_free"])
    assert np.array_equal(b1, arr(fig["families"]["bessel"]["1"]["noise_free"])) and np.all(b1 > c1)


def test_cli_writes_the_png_and_the_json(tmp_path) -> None:
    png = tmp_path / "f.png"
    r = run_cli("figure", "filters", "--out", str(png), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["path"] == str(png) and out["data"] == str(tmp_path / "f.json")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    d = json.loads((tmp_path / "f.json").read_text())
    assert set(d["families"]) == {"cascade", "butter", "bessel"} and set(d["families"]["bessel"]) == {"1", "2", "3", "4"}


def band_f0(fig: dict, kind: str, order: int, band: float, label: str = "M=+0.1kg") -> float:
    """The cut-off [Hz] whose accurate band is ``band`` [Hz] (log interpolation)."""
    f0 = np.array(fig["f0"])
    b = arr(fig["families"][kind][str(order)]["band"][label])
    ok = ~np.isnan(b)
    return float(np.exp(np.interp(math.log(band), np.log(b[ok]), np.log(f0[ok]))))


def test_at_equal_band_order_3_beats_order_4(fig) -> None:
    # the README: at a 5 Hz band, n = 3 is best in every family and n = 4 worse;
    # the noise-free mass there recomputed at that cut-off (not interpolated)
    for kind in fig["families"]:
        nf = {}
        for n in (1, 2, 3, 4):
            f = band_f0(fig, kind, n, 5.0)
            nf[n] = mwidth.noise_free_mass(PH, mwidth.Controller(T, getattr(mwidth.Filter, kind)(n, f), 1))
        assert max(nf, key=nf.get) == 3 and nf[4] < nf[3], (kind, nf)
    # for a 10 Hz band Butterworth n = 2 beats n = 3 and 4
    nf = {n: mwidth.noise_free_mass(PH, mwidth.Controller(T, mwidth.Filter.butter(n, band_f0(fig, "butter", n, 10.0)), 1))
          for n in (2, 3, 4)}
    assert nf[2] > nf[3] > nf[4]


def test_negative_mass_relies_little_on_the_filter(fig) -> None:
    f0 = np.array(fig["f0"])
    lo = [arr(r["stable_min"])[f0 >= 20.0] / PH.m for rows in fig["families"].values() for r in rows.values()]
    assert -0.45 < min(x.min() for x in lo) and max(x.max() for x in lo) < -0.13
    # while the positive side varies: Butterworth n = 4 falls below m
    assert arr(fig["families"]["butter"]["4"]["stable_max"]).min() < 0.5 * PH.m
