# SPDX-License-Identifier: BSD-3-Clause
"""Identification of m, b, c (Sec. VII-C, eqs. 41-43) on simulated records,
the C CSV reader, and `mwidth simulate --csv | mwidth identify`."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from mwidth import Controller, Device, Filter
from mwidth.identify import identify, parse_csv, sample_period
from mwidth.sim import Chirp, simulate
from values import options, values

TRUE = {"m": 0.094, "b": 0.13, "c": 0.11}      # phantom-l2, Table IV


@pytest.fixture(scope="module")
def chirp_run():
    # Sec. VII-C excitation: chirp 0.1 -> 5 Hz over 20 s, open loop (M = 0), no quantization
    return simulate(*values({"T": 1e-3, "n": 2, **TRUE}, M=0.0, n=2, f0=25.0),
                    **options(TRUE), quantize=False,
                    x_max=100.0, excitation=Chirp(0.1, 5.0, 20.0, 0.5), duration=20.0)


def rel_err(r) -> dict:
    return {k: abs(getattr(r, k) - v) / v for k, v in TRUE.items()}


@pytest.mark.parametrize("objective", ["l2", "l1"])
def test_recovers_within_2_percent_without_quantization(chirp_run, objective: str) -> None:
    for smooth in (None, 20.0):
        r = identify(chirp_run.F_e, chirp_run.x, objective=objective, f_smooth=smooth)
        assert max(rel_err(r).values()) < 0.02, (smooth, r)
    # unsmoothed central differences are exact to O((w T)^2) on the 5 Hz chirp: far inside 2 %
    r = identify(chirp_run.F_e, chirp_run.x, objective=objective, f_smooth=None)
    assert max(rel_err(r).values()) < 1e-3


def test_degrades_gracefully_with_quantization(chirp_run) -> None:
    # same pipeline (20 Hz zero-phase smoothing) on x and on delta*floor(x/delta):
    # the change due to quantization grows with delta, and stays within 2 % of the
    # truth at the Phantom's 52.5 um
    ref = identify(chirp_run.F_e, chirp_run.x, objective="l2", f_smooth=20.0)
    dev, err = [], []
    for delta in (52.5e-6, 500e-6, 5e-3):
        xq = delta * np.floor(chirp_run.x / delta)
        r = identify(chirp_run.F_e, xq, objective="l2", f_smooth=20.0)
        dev.append(max(abs(getattr(r, k) - getattr(ref, k)) / getattr(ref, k) for k in TRUE))
        err.append(max(rel_err(r).values()))
    assert err[0] < 0.02 and err[1] < 0.02
    assert dev[0] < dev[1] < dev[2]
    assert dev[0] < 1e-3             # 52.5 um changes the estimate by < 0.1 %


def test_l1_resists_outliers(chirp_run) -> None:
    # 2 % of the force samples hit by +-3 N spikes: l1 (eq. 43) stays within 2 %, l2 does not
    rng = np.random.default_rng(3)
    f = chirp_run.F_e.copy()
    idx = rng.choice(f.size, f.size // 50, replace=False)
    f[idx] += rng.choice([-3.0, 3.0], idx.size)
    r1 = identify(f, chirp_run.x, objective="l1", f_smooth=None)
    r2 = identify(f, chirp_run.x, objective="l2", f_smooth=None)
    assert max(rel_err(r1).values()) < 0.02
    assert max(rel_err(r2).values()) > 0.02


def test_csv_reader() -> None:
    text = "# a comment\r\n x , t ,F_e\r\n1.5,0.0,2\r\n\r\n2.5, 0.001 ,-3e-1\r\n"
    t, f, x = parse_csv(text)
    assert t.tolist() == [0.0, 0.001] and f.tolist() == [2.0, -0.3] and x.tolist() == [1.5, 2.5]
    t, f, x = parse_csv(b"0,1,2\n0.5,3,4")                       # no header: t, F_e, x
    assert t.tolist() == [0.0, 0.5] and f.tolist() == [1.0, 3.0] and x.tolist() == [2.0, 4.0]
    for bad, line in [("t,F_e,x\n0,1,2\n0,1\n", 3), ("t,F_e,x\n0,nan,1\n", 2),
                      ("t,q,x\n0,1,2\n", 1), ("0,1,2\nt,F_e,x\n", 2), ("0,1,abc\n", 1)]:
        with pytest.raises(ValueError, match=f"line {line}"):
            parse_csv(bad)
    assert sample_period([0.0, 0.002, 0.004]) == pytest.approx(0.002, rel=1e-12)
    with pytest.raises(ValueError):
        sample_period([0.0, 0.001, 0.003])


def test_bad_input() -> None:
    with pytest.raises(ValueError, match="objective"):
        identify([0.0] * 10, [0.0] * 10, objective="l3")
    with pytest.raises(ValueError, match="same length"):
        identify([0.0] * 10, [0.0] * 9)
    with pytest.raises(ValueError, match="x"):
        identify(np.zeros(100), np.zeros(100), v_min=0.0)     # no motion: rank-deficient
    with pytest.raises(ValueError, match="f_smooth"):
        identify(np.zeros(100), np.arange(100.0), f_smooth=900.0)


def test_cli_simulate_csv_then_identify(tmp_path) -> None:
    csv = tmp_path / "chirp.csv"
    r = subprocess.run([sys.executable, "-m", "mwidth", "simulate", "--device", "phantom-l2", "--M", "0",
                        "--chirp", "0.1", "5", "20", "0.5", "--t-start", "0", "--duration", "20", "--x-max", "100",
                        "--csv", str(csv), "--json"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["samples"] == 20000 and s["diverged_at"] is None and s["F_a_abs_max"] == 0.0
    for obj in ("l2", "l1"):
        r = subprocess.run([sys.executable, "-m", "mwidth", "identify", str(csv), "--objective", obj, "--json"],
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        out = json.loads(r.stdout)
        assert set(out) == {"schema", "m", "b", "c"}
        for k, v in TRUE.items():                 # quantized at 52.5 um, smoothed at 20 Hz
            assert out[k] == pytest.approx(v, rel=0.02)
    r = subprocess.run([sys.executable, "-m", "mwidth", "identify", str(tmp_path / "nope.csv"), "--json"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "cannot read" in r.stderr


def test_a_record_that_never_moves_is_refused() -> None:
    """A chirp below the Coulomb friction leaves the device still: no m or b is in
    the record, and least squares would answer m = b = c = 0; it is refused."""
    t = np.arange(3000) * 1e-3
    F = 0.05 * np.sin(2 * np.pi * t)          # |F| < c = 0.11 N: the Phantom does not move
    r = simulate(Device(m=0.094, b=0.13, c=0.11, delta=52.5e-6),
                 Controller(1e-3, Filter.cascade(2, 30.0), M=0.0), duration=3.0,
                 excitation=Chirp(f_start=1.0, f_end=1.0, duration=3.0, amplitude=0.05))
    assert np.ptp(r.x) == 0.0
    with pytest.raises(ValueError, match="too few moving samples"):
        identify(F, np.zeros_like(t), T=1e-3)
    with pytest.raises(ValueError, match="too few moving samples"):
        identify(r.F_e, r.x, T=1e-3)
