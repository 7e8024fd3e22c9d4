# SPDX-License-Identifier: BSD-3-Clause
"""The closed-loop hybrid simulation (simulate.h) against an independent
discrete closed-loop state-space built here with scipy.linalg.expm, and its
friction, saturation, delay and divergence behaviour."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.linalg import expm

from mwidth import Controller, Device, Environment, Filter
from mwidth.sim import Chirp, Impulse, simulate
from values import options, values


def closed_loop_ss(*, m, b, me, be, ke, M, n, w0, T, delay):
    """Discrete closed loop of Fig. 1(d) without quantization: state
    [x, v, x[k-1], x[k-2], y_1..y_n, F[k-1]..F[k-delay]] sampled at t_k; input F_ext[k].
    Plant by the ZOH exponential (eq. 9), law from eqs. (2)-(4), F_act = -F[k-delay]."""
    mt, bt = m + me, b + be
    Ac = np.array([[0.0, 1.0], [-ke / mt, -bt / mt]])
    Bc = np.array([[0.0], [1.0 / mt]])
    E = expm(np.block([[Ac, Bc], [np.zeros((1, 3))]]) * T)
    Ad, Bd = E[:2, :2], E[:2, 2]
    a = math.exp(-w0 * T)
    N = 4 + n + delay
    # law output at sample k as a row vector acting on the state at t_k:
    # acc = (x - 2 x1 + x2)/T^2; y_i' = a y_i + (1-a) y_{i-1}' (y_0' = acc); F = M y_n'
    rows = []
    prev = np.zeros(N)
    prev[0], prev[2], prev[3] = 1 / T**2, -2 / T**2, 1 / T**2
    for i in range(n):
        r = (1 - a) * prev
        r[4 + i] += a
        rows.append(r)
        prev = r
    F_row = M * prev
    A = np.zeros((N, N))
    B = np.zeros(N)
    Fa_row = -F_row if delay == 0 else np.eye(N)[4 + n + delay - 1] * -1.0
    A[:2, :] = np.outer(Bd, Fa_row)
    A[:2, :2] += Ad
    B[:2] = Bd
    A[2, 0] = 1.0            # x[k-1] <- x[k]
    A[3, 2] = 1.0            # x[k-2] <- x[k-1]
    for i in range(n):
        A[4 + i] = rows[i]
    if delay > 0:
        A[4 + n] = F_row     # F[k-1] <- F[k]
        for j in range(1, delay):
            A[4 + n + j, 4 + n + j - 1] = 1.0
    return A, B, F_row, Fa_row


@pytest.mark.parametrize("n,delay,env", [(0, 0, (0, 0, 0)), (1, 0, (0.05, 1.0, 1000.0)),
                                         (2, 2, (0.1, 1.0, 10.0)), (3, 1, (0.2, 5.0, 500.0)),
                                         (4, 0, (0.0, 0.0, 0.0))])
@pytest.mark.parametrize("M", [0.05, -0.04])
def test_linear_closed_loop_is_exact(n: int, delay: int, env, M: float) -> None:
    m, b, T, f0 = 0.094, 0.13, 1e-3, 30.0
    me, be, ke = env
    rng = np.random.default_rng(7)
    Fe = rng.normal(0.0, 0.5, 600)
    x0, v0 = 2e-3, -0.05
    r = simulate(Device(m=m, b=b, c=0.0), Controller(T, Filter.cascade(n, f0), delay, M=M, F_max=1e6),
                 env=Environment(me=me, be=be, ke=ke), quantize=False, x0=x0, v0=v0, excitation=Fe,
                 samples=Fe.size)
    assert r.diverged_at is None
    A, B, F_row, Fa_row = closed_loop_ss(m=m, b=b, me=me, be=be, ke=ke, M=M, n=n,
                                         w0=2 * math.pi * f0, T=T, delay=delay)
    z = np.zeros(A.shape[0])
    z[:4] = [x0, v0, x0, x0]          # law primed at x_q(0): zero force at rest
    xs, vs, fa = [], [], []
    for k in range(Fe.size):
        xs.append(z[0]); vs.append(z[1]); fa.append(Fa_row @ z if delay else -F_row @ z)
        z = A @ z + B * Fe[k]
    xs, vs, fa = map(np.array, (xs, vs, fa))
    assert np.abs(xs).max() > 1e-3
    assert_allclose(r.x, xs, rtol=0, atol=1e-9 * np.abs(xs).max())
    assert_allclose(r.v, vs, rtol=0, atol=1e-9 * np.abs(vs).max())
    assert_allclose(r.F_a, fa, rtol=0, atol=1e-9 * np.abs(fa).max())
    assert_allclose(r.xq, r.x, rtol=0, atol=0)      # quantize=False: the law reads x
    assert_allclose(r.F_e, Fe, rtol=0, atol=0)


def test_impulse_area_and_quantized_reading() -> None:
    # a free mass with no law: the pulse [10.5 ms, 13 ms) is held as its exact average
    # over each sample, h/2 in sample 10 and h in 11, 12 (h = area/width): momentum =
    # area, and afterwards x = area/m (t - t_c), t_c the centroid of the held force
    m, T, area, width = 0.2, 1e-3, 0.01, 2.5e-3
    r = simulate(Device(m=m, b=0.0), Controller(T, Filter.cascade(2, 25.0), M=0.0),
                 excitation=Impulse(area, width, 0.0105), samples=100)
    h = area / width
    want = np.zeros(100)
    want[10], want[11], want[12] = h / 2, h, h
    assert_allclose(r.F_e, want, rtol=1e-12, atol=0)
    assert_allclose(r.v[-1], area / m, rtol=1e-12)
    t_c = (0.5 * 0.0105 + 0.0115 + 0.0125) / 2.5
    assert_allclose(r.x[-1], area / m * (r.t[-1] - t_c), rtol=1e-10)
    delta = 52.5e-6
    assert_allclose(r.xq, delta * np.floor(r.x / delta), rtol=0, atol=0)
    assert np.all(r.F_a == 0.0)


def test_chirp_samples_and_saturation_flag() -> None:
    T = 1e-3
    r = simulate(Device(m=0.094, b=0.13), Controller(T, Filter.cascade(2, 25.0), M=0.0), x_max=100.0,
                 excitation=Chirp(0.1, 5.0, 0.5, 0.7, 0.1), samples=800)
    t = np.arange(800) * T
    tau = t - 0.1
    want = np.where((tau >= 0) & (tau < 0.5), 0.7 * np.sin(2 * np.pi * tau * (0.1 + 0.5 * 4.9 * tau / 0.5)), 0.0)
    assert_allclose(r.F_e, want, rtol=0, atol=1e-12)
    # a large virtual mass on a strong pulse saturates the law at F_max
    r = simulate(Device(m=0.094, b=0.13), Controller(T, Filter.cascade(2, 25.0), M=0.5, F_max=1.0),
                 excitation=Impulse(0.05, 2e-3), samples=200)
    assert r.saturated.any() and np.abs(r.F_a).max() == 1.0


def test_friction_stops_the_closed_loop_quiet() -> None:
    # Phantom-l2 with M inside the eq. (37) noise-free region: after the pulse the body
    # sticks, the encoder stops and the force decays to zero
    r = simulate(Device(m=0.094, b=0.13, c=0.11), Controller(1e-3, Filter.cascade(2, 30.0), M=0.01),
                 excitation=Impulse(0.02, 2e-3), duration=3.0)
    assert r.stuck[-500:].all()
    assert np.ptp(r.xq[-500:]) == 0.0
    assert np.abs(r.F_a[-1]) < 1e-12


def test_divergence_stops_cleanly() -> None:
    # far beyond the stability bound: the run stops at the sample whose state broke
    # |x| <= x_max and returns everything before it
    r = simulate(Device(m=0.094, b=0.13, c=0.0), Controller(1e-3, Filter.cascade(2, 30.0), M=-0.2, F_max=1e6),
                 x_max=0.05, excitation=Impulse(0.01, 1e-3), duration=5.0)
    assert r.diverged_at is not None and r.diverged_at == r.x.size < 5000
    assert np.isfinite(r.x).all() and np.abs(r.x).max() <= 0.05


def test_bad_input() -> None:
    base = dict(m=0.1, b=0.1, M=0.1, n=2, f0=20.0, samples=10)
    with pytest.raises(ValueError, match="width"):
        simulate(*values({"T": 1e-3, "n": 2, **base}), **options(base),
                 excitation=Impulse(0.01, 5e-4))
    with pytest.raises(ValueError, match="f_end"):
        simulate(*values({"T": 1e-3, "n": 2, **base}), **options(base),
                 excitation=Chirp(0.1, 600.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="delay"):
        simulate(*values({"T": 1e-3, "n": 2, **base}, delay=65),
                 **options(base))
    with pytest.raises(ValueError, match="samples"):
        simulate(*values({"T": 1e-3, "n": 2, **base}), **options(base),
                 excitation=np.array([0.0, np.nan]))
    with pytest.raises(ValueError, match="m must be"):
        simulate(*values({"T": 1e-3, "n": 2, **base | {"m": -1.0}}),
                 **options(base | {"m": -1.0}))
    with pytest.raises(ValueError, match="f0"):
        simulate(*values({"T": 1e-3, "n": 2, **base | {"f0": 700.0}}),
                 **options(base | {"f0": 700.0}))


def test_cli_simulate_json_and_errors(tmp_path) -> None:
    import json
    import subprocess
    import sys
    run = lambda *a: subprocess.run([sys.executable, "-m", "mwidth", "simulate", *a],
                                    capture_output=True, text=True)
    # a free device (no law) pushed by a 0.01 N*s impulse over 2 ms: v = area/m once moving;
    # friction c = 0.11 N then stops it after m v / c = area / c seconds
    r = run("--m", "0.1", "--b", "0", "--c", "0.11", "--delta", "52.5e-6", "--M", "0", "--impulse", "0.01",
            "--width", "0.002",
            "--duration", "0.5", "--csv", str(tmp_path / "s.csv"), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["samples"] == 500 and out["diverged_at"] is None and out["F_a_abs_max"] == 0.0
    # impulse 5 N for 2 ms against 0.11 N: momentum (5 - 0.11) * 0.002, then decel 1.1 m/s^2
    v1 = (5 - 0.11) * 0.002 / 0.1
    x_stop = 0.5 * (5 - 0.11) / 0.1 * 0.002**2 + v1**2 / (2 * 1.1)
    assert out["x_final"] == pytest.approx(x_stop, rel=1e-9)
    data = np.loadtxt(tmp_path / "s.csv", delimiter=",", skiprows=1)
    assert data.shape == (500, 7)
    r = run("--m", "0.1", "--b", "0", "--c", "0", "--delta", "52.5e-6", "--M", "-0.2", "--F-max", "1000",
            "--impulse", "0.01",
            "--duration", "5", "--json")
    assert r.returncode == 1 and json.loads(r.stdout)["diverged_at"] > 0
    for args, msg in [(["--impulse", "0.01", "--width", "1e-4", "--M", "0"], "width must be in [0.001"),
                      (["--impulse", "0.01"], "--M KG is required"),
                      (["--M", "0", "--m", "-1", "--b", "0"], "m must be in [0.0001, 10000] kg")]:
        r = run(*args, "--json")
        assert r.returncode == 2 and msg in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
