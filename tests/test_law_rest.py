# SPDX-License-Identifier: BSD-3-Clause
"""The force law at rest (law.h: state below MW_LAW_FLUSH_ACC = 1e-30 m/s^2 is
flushed to exact 0) and the linear plant at rest (plant.h: 1e-30 m, m/s).

The reference is an independent plain-Python-float recurrence of eqs. (2)-(4)
(IEEE double arithmetic without flushing, exactly the operations the header
describes): while moving, the library must give the very same forces bit for
bit; at rest, the reference sinks into subnormals and the library must not."""
from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import mwidth
from mwidth import ForceLaw
from mwidth.sim import Impulse, simulate
from values import options, values

TINY = sys.float_info.min          # smallest normal double, 2.2e-308
FLUSH = 1e-30                      # MW_LAW_FLUSH_ACC [m/s^2], law.h


def reference(x: list[float], *, M: float, n: int, f0: float, T: float, F_max: float) -> list[float]:
    """Eq. (4) in plain floats: primed at x[0], state 0, no flush."""
    w0 = 2.0 * math.pi * f0
    a, b, k = math.exp(-w0 * T), -math.expm1(-w0 * T), 1.0 / (T * T)
    x1 = x2 = x[0]
    y = [0.0] * n
    out = []
    for xi in x:
        u = ((xi - x1) - (x1 - x2)) * k
        x2, x1 = x1, xi
        for i in range(n):
            u = a * y[i] + b * u
            y[i] = u
        f = M * u
        out.append(F_max if f > F_max else (-F_max if f < -F_max else f))
    return out


def moving_input(rng: np.random.Generator, N: int, delta: float, w0T: float) -> np.ndarray:
    """Random count walk: steps of -3..3 counts (never 0), held for up to 40
    samples and at most 20/(w0 T) (the state decays by at most e^-20 between
    counts: far too little to fall below 1e-30)."""
    counts = np.empty(N)
    c, i = 0.0, 0
    hmax = max(1, min(40, int(20.0 / w0T)))
    while i < N:
        hold = int(rng.integers(1, hmax + 1))
        counts[i:i + hold] = c
        c += float(rng.choice([-3, -2, -1, 1, 2, 3]))
        i += hold
    return delta * counts


@pytest.mark.parametrize("seed", range(6))
def test_moving_forces_bit_identical_to_plain_recurrence(seed: int) -> None:
    rng = np.random.default_rng(100 + seed)
    for _ in range(5):
        T = float(10 ** rng.uniform(-4, -2))
        kw = dict(M=float(rng.uniform(-2, 2)), n=int(rng.integers(0, 5)),
                  f0=float(rng.uniform(5, min(100.0, 0.45 / T))), T=T, F_max=float(rng.uniform(0.5, 50)))
        delta = float(10 ** rng.uniform(-7, -4))
        x = moving_input(rng, 3000, delta, 2 * math.pi * kw["f0"] * kw["T"])
        want = np.array(reference(list(x), **kw))
        law = ForceLaw(**kw)
        got_run = law.run(x)
        law2 = ForceLaw(**kw)
        got_step = np.array([law2.step(v) for v in x])
        assert np.array_equal(got_run.view(np.uint64), want.view(np.uint64)), kw
        assert np.array_equal(got_step.view(np.uint64), want.view(np.uint64)), kw


@pytest.mark.parametrize("n", [1, 2, 3, 4, 8])
def test_at_rest_state_flushes_to_exact_zero(n: int) -> None:
    M, f0, T, delta = 1000.0, 5.0, 1e-3, 52.5e-6     # |M| at its limit, slow filter
    N = 60000
    x = [0.0] + [delta] * (N - 1)                    # one count step, then at rest
    ref = np.array(reference(x, M=M, n=n, f0=f0, T=T, F_max=1e9))
    # the plain recurrence sinks into subnormals and stays there (the slow path)
    assert 0.0 < abs(ref[-1]) < TINY
    assert np.count_nonzero((ref != 0) & (np.abs(ref) < TINY)) > N // 2
    law_run = ForceLaw(M=M, n=n, f0=f0, T=T, F_max=1e9)
    law_step = ForceLaw(M=M, n=n, f0=f0, T=T, F_max=1e9)
    F_run = law_run.run(np.array(x))
    F_step = np.array([law_step.step(v) for v in x])
    assert np.array_equal(F_run.view(np.uint64), F_step.view(np.uint64))
    # never subnormal; exact 0 from the flush on, and for ever after
    assert not np.any((F_run != 0) & (np.abs(F_run) < TINY))
    first_zero = int(np.flatnonzero(F_run)[-1]) + 1     # zero from here to the end
    assert first_zero < N // 2
    # identical to the plain recurrence up to the flush, and the flush drops
    # at most n * 1e-30 m/s^2 * |M| of force (law.h)
    assert np.array_equal(F_run[:first_zero].view(np.uint64), ref[:first_zero].view(np.uint64))
    assert np.max(np.abs(F_run - ref)) <= n * FLUSH * M
    # it did flush below the threshold, not at a physically visible force
    assert np.max(np.abs(ref[first_zero:])) < n * FLUSH * M


def test_moves_again_after_the_flush() -> None:
    """A flushed law responds to the next count exactly as a fresh one at rest."""
    kw = dict(M=0.3, n=3, f0=25.0, T=1e-3, F_max=5.0)
    delta = 52.5e-6
    rest = [0.0] + [delta] * 19999
    law = ForceLaw(**kw)
    law.run(np.array(rest))
    then = np.array([delta] * 3 + [2 * delta] * 500)
    fresh = ForceLaw(**kw)
    fresh.reset(delta)
    F = law.run(then)
    assert np.array_equal(F, fresh.run(then)) and np.max(np.abs(F)) > 0.01


def _normal_or_zero(v: np.ndarray) -> bool:
    return not bool(np.any((v != 0) & (np.abs(v) < TINY)))


def test_simulator_at_rest_with_friction_commands_exact_zero() -> None:
    r = simulate(mwidth.Device(m=0.094, b=0.13, c=0.11, delta=52.5e-6),
                 mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), M=0.05, F_max=10.0),
                 env=mwidth.Environment(me=0.2, be=5.0, ke=500.0), excitation=Impulse(0.01, 1e-3),
                 duration=200.0)
    assert r.diverged_at is None
    assert _normal_or_zero(r.F_a) and np.all(r.F_a[-100000:] == 0.0)
    assert np.all(r.v[-100000:] == 0.0)           # stuck


def test_linear_simulator_at_rest_reaches_exact_zero() -> None:
    """No friction, no quantizer: the free decay from x0 reaches exact 0 in
    position, velocity and force, never passing through subnormals; until
    then it follows the exact free response of the damped oscillator."""
    m, b, me, be, ke = 0.094, 0.13, 0.2, 5.0, 500.0
    kw = dict(m=m, b=b, c=0.0, delta=52.5e-6, me=me, be=be, ke=ke, n=2, f0=30.0, T=1e-3, F_max=10.0,
              quantize=False, x0=1e-3)
    r = simulate(*values({"T": 1e-3, "n": 2, **kw}, M=0.05),
                 **options(kw), duration=200.0)
    for v in (r.x, r.v, r.F_a):
        assert _normal_or_zero(v)
    assert np.all(r.x[-50000:] == 0.0) and np.all(r.v[-50000:] == 0.0) and np.all(r.F_a[-50000:] == 0.0)
    r = simulate(*values({"T": 1e-3, "n": 2, **kw}, M=0.0), **options(kw),
                 duration=2.0)
    # closed form of the underdamped free response, where it is above 1e-12 m
    mt, bt = m + me, b + be
    s = bt / (2 * mt)
    wd = math.sqrt(ke / mt - s * s)
    t = r.t[:2000]
    xe = 1e-3 * np.exp(-s * t) * (np.cos(wd * t) + s / wd * np.sin(wd * t))
    assert np.max(np.abs(r.x[:2000] - xe)) < 1e-12
