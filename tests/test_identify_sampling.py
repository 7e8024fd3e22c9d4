# SPDX-License-Identifier: BSD-3-Clause
"""identify's force sampling (identify.h): a commanded force held over each
sample (zoh, the default) or a force sensor read at the sample instants
(instant). Each record is generated the way its sampling says, and identify
must recover m, b, c with the matching setting; the other setting is biased
(the half-sample shift), which is why the option exists."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from mwidth.identify import identify
from mwidth.sim import simulate
from values import options, values

T = 1e-3
SUB = 20                                        # fine steps per sample for the "continuous" force
TRUE = dict(m=0.094, b=0.13, c=0.11)            # phantom-l2, Table IV


def chirp(t: np.ndarray, A: float = 0.5, f1: float = 0.1, f2: float = 10.0, dur: float = 20.0) -> np.ndarray:
    return A * np.sin(2 * np.pi * t * (f1 + 0.5 * (f2 - f1) * t / dur))


def instant_record(**ch) -> tuple[np.ndarray, np.ndarray]:
    """The force is a smooth chirp f(t); the plant runs it (ZOH on T/20, i.e.
    the continuous force to 1/20 of a sample); both x and f are read at t_k."""
    tf = np.arange(int(20.0 / T) * SUB) * (T / SUB)
    r = simulate(*values({"T": 1e-3, "n": 2, **TRUE}, M=0.0, n=1, f0=10.0, T=T / SUB, F_max=100.0),
                 **options(TRUE),
                 quantize=False, excitation=chirp(tf, **ch), samples=tf.size, x_max=100.0)
    return chirp(tf[::SUB], **ch), r.x[::SUB]


def zoh_record(**ch) -> tuple[np.ndarray, np.ndarray]:
    """The force is commanded per sample and held (the simulator's F_e)."""
    t = np.arange(int(20.0 / T)) * T
    r = simulate(*values({"T": 1e-3, "n": 2, **TRUE}, M=0.0, n=1, f0=10.0, T=T, F_max=100.0),
                 **options(TRUE),
                 quantize=False, excitation=chirp(t, **ch), samples=t.size, x_max=100.0)
    return r.F_e, r.x


def errs(q) -> dict[str, float]:
    return {k: getattr(q, k) / v - 1 for k, v in TRUE.items()}


@pytest.mark.parametrize("objective", ["l2", "l1"])
def test_instant_force_recovered_with_instant_sampling(objective: str) -> None:
    f, x = instant_record()
    e = errs(identify(f, x, T=T, objective=objective, force_sampling="instant"))
    assert all(abs(v) < 0.015 for v in e.values()), e
    # the same record taken as zoh: the force is half a sample late, c high and b low
    z = errs(identify(f, x, T=T, objective=objective, force_sampling="zoh"))
    assert 0.04 < z["c"] < 0.08 and -0.07 < z["b"] < -0.03, z


def test_bias_grows_with_the_chirp_band() -> None:
    """c +1 % (0.3 N, to 5 Hz) ... +20 % (1 N, to 20 Hz) when instant data is
    fitted as zoh; with instant sampling within 1.5 %."""
    got = {}
    for A, f2 in ((0.3, 5.0), (0.5, 5.0), (1.0, 20.0)):
        f, x = instant_record(A=A, f2=f2)
        got[(A, f2)] = errs(identify(f, x, T=T, force_sampling="zoh"))["c"]
        assert abs(errs(identify(f, x, T=T, force_sampling="instant"))["c"]) < 0.015
    assert 0.005 < got[(0.3, 5.0)] < 0.015 and 0.02 < got[(0.5, 5.0)] < 0.035 and 0.17 < got[(1.0, 20.0)] < 0.23


def test_zoh_force_recovered_with_zoh_sampling() -> None:
    f, x = zoh_record()
    e = errs(identify(f, x, T=T, force_sampling="zoh"))
    assert all(abs(v) < 0.015 for v in e.values()), e
    w = errs(identify(f, x, T=T, force_sampling="instant"))
    assert w["c"] < -0.03 and w["b"] > 0.03, w         # the opposite shift


def test_invalid_force_sampling() -> None:
    with pytest.raises(ValueError, match="force_sampling must be 'zoh' or 'instant'"):
        identify(np.zeros(100), np.zeros(100), force_sampling="held")


def test_cli_force_sampling(tmp_path) -> None:
    f, x = instant_record()
    t = np.arange(f.size) * T
    path = tmp_path / "rec.csv"
    np.savetxt(path, np.column_stack([t, f, x]), delimiter=",", header="t,F_e,x", comments="")
    out = {}
    for mode in ("zoh", "instant"):
        p = subprocess.run([sys.executable, "-m", "mwidth", "identify", str(path), "--force-sampling", mode, "--json"],
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        out[mode] = json.loads(p.stdout)
    ref = identify(f, x, T=T, force_sampling="instant")
    assert out["instant"]["c"] == pytest.approx(ref.c, rel=1e-9)
    assert abs(out["instant"]["c"] / TRUE["c"] - 1) < 0.015 and out["zoh"]["c"] / TRUE["c"] - 1 > 0.04
    p = subprocess.run([sys.executable, "-m", "mwidth", "identify", str(path), "--force-sampling", "held"],
                       capture_output=True, text=True)
    assert p.returncode == 2 and "--force-sampling" in p.stderr
