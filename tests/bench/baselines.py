# SPDX-License-Identifier: BSD-3-Clause
"""baselines.py: the baselines the benchmarks time ours against, written
plainly and independently of the library, in one place:

- control_pair: python-control's path to one stability boundary pair (c2d of
  G(s), times D(z) H(z)^n z^-k, minreal, stability_margins of L and -L);
- closed_loop_radius / check_bound: a direct numpy pole-radius check of a
  bound (the characteristic polynomial of eq. 22 built here from G(s) by ZOH,
  eqs. 2-3), the oracle against which python-control is judged;
- numpy_simulate / float_simulate: the hybrid closed loop (plant of eqs. 1 and
  8 with Karnopp friction, floor quantizer, force law of eq. 4, ZOH,
  F_act = -F) with numpy/scipy per sample, and with plain Python floats."""
from __future__ import annotations

import cmath
import math

import numpy as np


# ---------------------------------------------------------------- stability
def control_pair(m, b, me, be, ke, T, n, w0, delay) -> tuple[float, float]:
    """(M_min, M_max) [kg] the python-control way: smallest gain margin of L
    and of -L, L = M G_zoh(z) D(z) H(z)^n z^-delay."""
    import control as ct
    Gz = ct.c2d(ct.tf([1.0], [m + me, b + be, ke]), T, "zoh")
    z = ct.tf([1.0, 0.0], [1.0], T)
    a = math.exp(-w0 * T)
    L = Gz * (z - 1) ** 2 / (T * z) ** 2 * ((1 - a) * z / (z - a)) ** n
    for _ in range(delay):
        L = L / z
    L = ct.minreal(L, verbose=False)
    gp = min(ct.stability_margins(L, returnall=True)[0])
    gn = min(ct.stability_margins(-L, returnall=True)[0])
    return -gn, gp


def loop_polys(m, b, me, be, ke, T, n, w0, delay) -> tuple[np.ndarray, np.ndarray]:
    """Lbar = L/M = N(z)/D(z), descending powers of z: G(s) = 1/(mt s^2 + bt s
    + ke) by ZOH (scipy.signal.cont2discrete), D(z) = (z-1)^2/(T z)^2,
    H(z) = (1-a) z/(z-a), a = exp(-w0 T), times z^-delay."""
    from scipy.signal import cont2discrete
    num, den, _ = cont2discrete(([1.0], [m + me, b + be, ke]), T, method="zoh")
    num = np.trim_zeros(np.atleast_1d(np.squeeze(num)), "f")
    a = math.exp(-w0 * T)
    diff = [1.0, -2.0, 1.0]
    if ke == 0.0:
        # free body: G has its pole at s = 0 -> z = 1, which one factor (z - 1)
        # of D(z) cancels exactly; divide both by it (no pole stays on |z| = 1)
        den, rem = np.polydiv(den, [1.0, -1.0])
        assert abs(rem).max() < 1e-9, rem
        diff = [1.0, -1.0]
    N = np.polymul(num, np.polymul(diff, np.poly(np.zeros(n)) * (1 - a) ** n))
    D = np.polymul(np.polymul(den, [T * T, 0.0, 0.0]), np.poly(np.full(n, a)))
    D = np.polymul(D, np.poly(np.zeros(delay)))
    return N, D


def closed_loop_radius(M: float, N: np.ndarray, D: np.ndarray) -> float:
    """Largest |z| of the closed-loop poles, roots of D + M N (1 + M Lbar = 0)."""
    P = np.polyadd(D, M * N)
    return float(np.max(np.abs(np.roots(P))))


def check_bound(M: float, N: np.ndarray, D: np.ndarray, rel: float = 1e-3, grid: int = 400) -> bool:
    """M is the edge of the stable interval around M = 0: stable at every
    point of a grid from 0 to (1 - rel) M (grid linear points and as many
    geometric ones from 1e-6 M), unstable at (1 + rel) M; an infinite bound:
    stable on the grid up to +-1e6 kg."""
    top = math.copysign(1e6, M) if math.isinf(M) else M * (1 - rel)
    pts = np.concatenate([np.linspace(0.0, top, grid + 1)[1:], top * np.geomspace(1e-6, 1.0, grid)])
    if any(closed_loop_radius(float(p), N, D) >= 1.0 for p in pts):
        return False
    return math.isinf(M) or closed_loop_radius(M * (1 + rel), N, D) > 1.0


# ---------------------------------------------------------------- simulation
def _excitation(exc, t: float) -> float:
    """Chirp force [N] at t (0 after its duration)."""
    if t >= exc.duration:
        return 0.0
    return exc.amplitude * math.sin(2 * math.pi * t * (exc.f_start + 0.5 * (exc.f_end - exc.f_start) * t / exc.duration))


def numpy_simulate(duration: float, exc, *, m, b, c, delta, me, be, ke, M, n, f0, T, F_max):
    """The same hybrid model written plainly: plant flows by scipy.linalg.expm of
    the augmented matrix, Karnopp stick-slip with the velocity zero located by
    brentq, floor quantizer, force law of eqs. (2)-(4), ZOH, F_act = -F."""
    from scipy.linalg import expm
    from scipy.optimize import brentq
    mt, bt = m + me, b + be
    A = np.array([[0.0, 1.0], [-ke / mt, -bt / mt]])
    Aug = np.block([[A, np.array([[0.0], [1.0 / mt]])], [np.zeros((1, 3))]])

    def flow(z, u, t):
        E = expm(Aug * t)
        return E[:2, :2] @ z + E[:2, 2] * u

    Ed = expm(Aug * T)
    Ad, Bd = Ed[:2, :2], Ed[:2, 2]
    a = math.exp(-2 * math.pi * f0 * T)
    N = int(round(duration / T))
    z = np.zeros(2)
    y = np.zeros(n)
    h1 = h2 = None
    xs = np.empty(N)
    for k in range(N):
        F_e = _excitation(exc, k * T)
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


def float_simulate(duration: float, exc, *, m, b, c, delta, me, be, ke, M, n, f0, T, F_max):
    """numpy_simulate in plain Python floats: the flow of the 2x2 system in
    closed form from its eigenvalues (cmath; distinct roots, ke > 0), the
    velocity zero by bisection-secant (scipy brentq on a float function)."""
    from scipy.optimize import brentq
    mt, bt = m + me, b + be
    if ke <= 0.0:
        raise ValueError("float_simulate needs ke > 0 (distinct eigenvalues)")
    disc = cmath.sqrt(bt * bt - 4.0 * mt * ke)
    l1, l2 = (-bt + disc) / (2 * mt), (-bt - disc) / (2 * mt)
    A10, A11 = -ke / mt, -bt / mt

    def expm2(t):
        """exp(A t) = (e1 (A - l2 I) - e2 (A - l1 I)) / (l1 - l2), real part."""
        e1, e2, d = cmath.exp(l1 * t), cmath.exp(l2 * t), l1 - l2
        p00 = ((e1 * (0 - l2) - e2 * (0 - l1)) / d).real
        p01 = ((e1 - e2) / d).real
        p10 = ((e1 - e2) * A10 / d).real
        p11 = ((e1 * (A11 - l2) - e2 * (A11 - l1)) / d).real
        return p00, p01, p10, p11

    def flow(x, v, u, t):
        """x, v after t with constant force u: deviation from x_eq = u/ke decays."""
        p00, p01, p10, p11 = expm2(t)
        xe = u / ke
        return xe + p00 * (x - xe) + p01 * v, p10 * (x - xe) + p11 * v

    PT = expm2(T)                                  # the full sample, computed once

    def flow_T(x, v, u):
        xe = u / ke
        return xe + PT[0] * (x - xe) + PT[1] * v, PT[2] * (x - xe) + PT[3] * v

    a = math.exp(-2 * math.pi * f0 * T)
    N = int(round(duration / T))
    x = v = 0.0
    y = [0.0] * n
    h1 = h2 = None
    xs = [0.0] * N
    for k in range(N):
        F_e = _excitation(exc, k * T)
        xq = delta * math.floor(x / delta)
        if h1 is None:
            h1 = h2 = xq
        u = (xq - 2 * h1 + h2) / T**2
        h2, h1 = h1, xq
        for i in range(n):
            y[i] = a * y[i] + (1 - a) * u
            u = y[i]
        Fa = -min(max(M * u, -F_max), F_max)
        F = Fa + F_e
        xs[k] = x
        rem = T
        while rem > 0:
            if v == 0.0:
                Fn = F - ke * x
                if abs(Fn) <= c:
                    break
                s = math.copysign(1.0, Fn)
            else:
                s = math.copysign(1.0, v)
            uu = F - s * c
            x1, v1 = flow_T(x, v, uu) if rem == T else flow(x, v, uu, rem)
            if v1 * s > 0 or v == 0.0:
                x, v = x1, v1
                break
            x0_, v0_ = x, v
            tz = brentq(lambda tt: flow(x0_, v0_, uu, tt)[1], 0.0, rem, xtol=1e-15)
            x, _ = flow(x0_, v0_, uu, tz)
            v = 0.0
            rem -= tz
    return xs
