"""Benchmark: the hybrid closed-loop simulation (simulate.h) with friction and
quantization at T = 1 ms, against real time and against a straightforward
numpy/scipy implementation of the same simulation (below), same process."""
from __future__ import annotations

import math
import time

import numpy as np
from scipy.linalg import expm
from scipy.optimize import brentq

from mwidth.sim import Chirp, simulate

P = dict(m=0.094, b=0.13, c=0.11, delta=52.5e-6, me=0.2, be=5.0, ke=500.0,
         M=0.05, n=2, f0=30.0, T=1e-3, F_max=10.0)
EXC = Chirp(0.1, 5.0, 20.0, 1.0)


def numpy_simulate(duration: float, *, m, b, c, delta, me, be, ke, M, n, f0, T, F_max):
    """The same hybrid model written plainly: plant flows by scipy.linalg.expm of
    the augmented matrix, Karnopp stick-slip with the velocity zero located by
    brentq, floor quantizer, force law of eqs. (2)-(4), ZOH, F_act = -F."""
    mt, bt = m + me, b + be
    A = np.array([[0.0, 1.0], [-ke / mt, -bt / mt]])

    def flow(z, u, t):
        E = expm(np.block([[A, np.array([[0.0], [1.0 / mt]])], [np.zeros((1, 3))]]) * t)
        return E[:2, :2] @ z + E[:2, 2] * u

    Ed = expm(np.block([[A, np.array([[0.0], [1.0 / mt]])], [np.zeros((1, 3))]]) * T)
    Ad, Bd = Ed[:2, :2], Ed[:2, 2]
    a = math.exp(-2 * math.pi * f0 * T)
    N = int(round(duration / T))
    z = np.zeros(2)
    y = np.zeros(n)
    h1 = h2 = None
    xs = np.empty(N)
    for k in range(N):
        t = k * T
        F_e = EXC.amplitude * math.sin(2 * math.pi * t * (EXC.f_start + 0.5 * (EXC.f_end - EXC.f_start) * t / EXC.duration)) \
            if t < EXC.duration else 0.0
        xq = delta * math.floor(z[0] / delta)
        if h1 is None:
            h1 = h2 = xq
        u = (xq - 2 * h1 + h2) / T**2
        h2, h1 = h1, xq
        for i in range(n):
            y[i] = a * y[i] + (1 - a) * u
            u = y[i]
        Fa = -min(max(M * u, -F_max), F_max)
        F = Fa + F_e
        xs[k] = z[0]
        rem = T
        while rem > 0:
            if z[1] == 0.0:
                Fn = F - ke * z[0]
                if abs(Fn) <= c:
                    break
                s = math.copysign(1.0, Fn)
            else:
                s = math.copysign(1.0, z[1])
            z1 = Ad @ z + Bd * (F - s * c) if rem == T else flow(z, F - s * c, rem)
            if z1[1] * s > 0 or z[1] == 0.0:
                z = z1
                break
            tz = brentq(lambda tt: flow(z, F - s * c, tt)[1], 0.0, rem, xtol=1e-15)
            z = flow(z, F - s * c, tz)
            z[1] = 0.0
            rem -= tz
    return xs


def run() -> list[dict]:
    dur_c, dur_np = 20.0, 2.0                            # both inside the chirp: moving, reversing
    simulate(**P, excitation=EXC, duration=1.0)          # warm-up
    t0 = time.perf_counter()
    r = simulate(**P, excitation=EXC, duration=dur_c, x_max=10.0)
    t_c = (time.perf_counter() - t0) / dur_c              # wall seconds per simulated second
    assert r.diverged_at is None
    t0 = time.perf_counter()
    xs = numpy_simulate(dur_np, **P)
    t_np = (time.perf_counter() - t0) / dur_np
    # the two implementations agree on the trajectory they share
    assert np.abs(xs - r.x[: xs.size]).max() < 1e-6
    return [
        {"what": "hybrid closed loop, friction + encoder, T = 1 ms: simulated s per wall s",
         "ours": 1.0 / t_c, "baseline": 1.0, "baseline_name": "real time",
         "unit": "x real time", "goal": ">= 2000x baseline"},
        {"what": "hybrid closed loop, friction + encoder, T = 1 ms: wall ms per simulated s",
         "ours": 1e3 * t_c, "baseline": 1e3 * t_np, "baseline_name": "numpy/scipy loop (same model)",
         "unit": "ms", "goal": "<= 0.01x baseline"},
    ]


if __name__ == "__main__":
    for row in run():
        print(row)
