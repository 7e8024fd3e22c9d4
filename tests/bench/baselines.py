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


# ------------------------------------------------- many boundaries, vectorised
def _pmul(P: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Row-wise polynomial product of two stacks (descending coefficients)."""
    out = np.zeros((max(len(P), len(R)), P.shape[1] + R.shape[1] - 1))
    for i in range(P.shape[1]):
        out[:, i:i + R.shape[1]] += P[:, i:i + 1] * R
    return out


def crossing_polys(cases, f0) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The boundary problem of every (case, f0) element as one polynomial.
    Lbar = N/D (loop_polys, common z factors cancelled; N = (z-1)^k N1, the
    differentiator's zeros, k = 2, or 1 for a free body), and
    Q(z) = D(z) z^d N(1/z) - N(z) z^d D(1/z), d = deg D, whose roots on the
    unit circle are the z = e^{j theta} where Lbar is real, i.e. where a
    closed-loop pole of D + M N can cross |z| = 1 (at M = -D(z)/N(z)).
    Q = (z-1)^k Q1, Q1 = (-1)^k D z^(d-k) N1(1/z) - N1 z^d D(1/z): the k-fold
    root at z = 1 (where N = 0: no finite M) is divided out exactly, and for
    k = 2 the simple root z = 1 that Q1 keeps too (synthetic division), so
    that no ill-conditioned cluster at z = 1 hides a crossing near it.
    cases: dicts of tests/stability_oracle.random_cases; f0: (len(cases), K)
    cut-offs [Hz] (w0 = 2 pi f0). Returns per case (Q1, N, D) stacks of K rows,
    descending coefficients. Untimed set-up (scipy c2d per case, numpy over K)."""
    from scipy.signal import cont2discrete
    out = []
    for c, row_f0 in zip(cases, np.asarray(f0, dtype=float)):
        m, b, me, be, ke, T, n, delay = (c[k] for k in ("m", "b", "me", "be", "ke", "T", "n", "delay"))
        num, den, _ = cont2discrete(([1.0], [m + me, b + be, ke]), T, method="zoh")
        num = np.trim_zeros(np.atleast_1d(np.squeeze(num)), "f")
        diff, k = np.array([[1.0, -2.0, 1.0]]), 2
        if ke == 0.0:
            den, _ = np.polydiv(den, [1.0, -1.0])
            diff, k = np.array([[1.0, -1.0]]), 1
        K = len(row_f0)
        a = np.exp(-2 * math.pi * row_f0 * T)[:, None]
        cz = min(n, 2 + delay)                                  # z^cz cancels from N and D
        N1 = np.concatenate([num[None, :] * (1 - a) ** n, np.zeros((K, n - cz))], axis=1)
        D = np.broadcast_to(np.asarray(den, float)[None, :] * T * T, (K, len(den)))
        for _ in range(n):
            D = _pmul(D, np.concatenate([np.ones((K, 1)), -a], axis=1))
        D = np.concatenate([D, np.zeros((K, 2 + delay - cz))], axis=1)
        d = D.shape[1] - 1
        N1p = np.concatenate([np.zeros((K, d - k + 1 - N1.shape[1])), N1], axis=1)     # degree d - k
        Q = (-1) ** k * _pmul(D, N1p[:, ::-1]) - _pmul(N1p, D[:, ::-1])
        if k == 2:                                              # the simple root z = 1 of Q1
            q = np.empty((K, Q.shape[1] - 1))
            q[:, 0] = Q[:, 0]
            for j in range(1, q.shape[1]):
                q[:, j] = Q[:, j] + q[:, j - 1]
            Q = q
        nz = np.flatnonzero(np.any(Q != 0.0, axis=0))           # exact zeros: roots at 0 and infinity
        Q = Q[:, nz[0]:nz[-1] + 1]
        N = _pmul(N1p, np.broadcast_to(diff, (K, diff.shape[1])))
        out.append((Q, N, D))
    return out


def group_by_degree(polys) -> dict[tuple[int, int], tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """{(deg Q1, deg D): (element indices, Q1 stack, N stack, D stack)} from
    crossing_polys' per-case stacks (elements numbered row-major): one stack
    per degree, so that every batched eigvals call works on matrices of one
    size without padding (no spurious roots, no wasted work)."""
    by: dict[tuple[int, int], list] = {}
    start = 0
    for Q, N, D in polys:
        idx = np.arange(start, start + len(Q))
        start += len(Q)
        by.setdefault((Q.shape[1] - 1, D.shape[1] - 1), []).append((idx, Q, N, D))
    return {key: tuple(np.concatenate([g[i] for g in grp]) for i in range(4))
            for key, grp in sorted(by.items())}


def _polyval_stack(P: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Horner for a stack: P (B, k+1) descending, z (B, r) -> (B, r)."""
    acc = np.broadcast_to(P[:, :1], z.shape).astype(complex)
    for j in range(1, P.shape[1]):
        acc = acc * z + P[:, j:j + 1]
    return acc


def eig_bounds(groups, count: int, *, chunk: int = 8192, circle_tol: float = 1e-5
               ) -> tuple[np.ndarray, np.ndarray]:
    """(M_min, M_max) of every element by batched numpy.linalg.eigvals of the
    stacked companion matrices of Q (numpy's vectorised LAPACK geev over a
    (B, k, k) stack), in chunks of ``chunk``: the roots within circle_tol of
    |z| = 1, projected onto it, give M = -D(z)/N(z); M_max is the smallest
    positive real one, M_min the largest negative (infinite when none)."""
    lo = np.full(count, -np.inf)
    hi = np.full(count, np.inf)
    for (k, _d), (idx, Q, N, D) in groups.items():
        if k < 1:
            continue
        for s in range(0, len(idx), chunk):
            q = Q[s:s + chunk]
            B = len(q)
            C = np.zeros((B, k, k))
            C[:, 0, :] = -q[:, 1:] / q[:, :1]
            if k > 1:
                C[:, np.arange(1, k), np.arange(k - 1)] = 1.0
            r = np.linalg.eigvals(C)
            mag = np.abs(r)
            on = np.abs(mag - 1.0) < circle_tol
            z = np.where(on, r / np.where(mag > 0, mag, 1.0), 0.5)
            with np.errstate(divide="ignore", invalid="ignore"):
                Mz = -_polyval_stack(D[s:s + chunk], z) / _polyval_stack(N[s:s + chunk], z)
            ok = on & np.isfinite(Mz) & (np.abs(Mz.imag) <= 1e-3 * np.abs(Mz))
            Mr = Mz.real
            pos = np.where(ok & (Mr > 0), Mr, np.inf).min(axis=1)
            neg = np.where(ok & (Mr < 0), Mr, -np.inf).max(axis=1)
            hi[idx[s:s + chunk]] = pos
            lo[idx[s:s + chunk]] = neg
    return lo, hi


# ---------------------------------------------------------------- design
DESIGN_FAMILIES = ("cascade", "butter", "bessel")


def design_grid(device, envs, M: float, grid: np.ndarray, *, families=DESIGN_FAMILIES,
                orders=(1, 2, 3, 4), T: float = 1e-3, delay: int = 1, margin: float = 0.1,
                tolerance: float = 0.1) -> tuple[float, str, int, float]:
    """mwidth design's problem (no uncertainty) solved on its own grid of cut-offs
    with the same methods, without the search: per family one threaded grid
    call of the stability bounds over environments x orders x cut-offs with
    method "crossings" (the grid call design makes), bounds times (1 - margin);
    eq. 37 (noise_free_mass, times 1 - margin) at the stable grid points only;
    the accurate band (eq. 40, closed_loop_impedance, continuous model:
    |Im Z / w - (m + M)| <= tolerance |m + M| on 40 frequencies per decade from
    0.01 Hz to 1/(2T), the first violation refined on 64 frequencies) at
    every stable, noise-free grid point. Returns the best grid point
    (band [Hz], family, order, f0 [Hz])."""
    from mwidth import Controller, Device, Filter, closed_loop_impedance, lib, noise_free_mass
    from mwidth.stability import _bounds_grid
    kinds = {"cascade": int(lib.MW_FILTER_CASCADE), "butter": int(lib.MW_FILTER_BUTTER),
             "bessel": int(lib.MW_FILTER_BESSEL)}
    k = 1.0 - margin
    P = np.array([[device.m, device.b, e.me, e.be, e.ke] for e in envs])
    sh = (len(P), 1, 1)
    oa = np.array(orders)
    O = np.broadcast_to(oa[:, None], (len(oa), len(grid)))
    G = np.broadcast_to(grid[None, :], O.shape)
    freqs = np.logspace(math.log10(0.01), math.log10(0.5 / T),
                        max(2, int(math.ceil(math.log10(0.5 / T / 0.01) * 40)) + 1))
    dev_band = Device(device.m, device.b)
    dev_noise = Device(device.m, device.b, device.c, device.delta)
    target = device.m + M

    def ok(ctl, f):
        w = 2 * math.pi * f
        Z = closed_loop_impedance(w, dev_band, ctl)
        return np.abs(Z.imag / w - target) <= tolerance * abs(target)

    def band(ctl) -> float:
        good = ok(ctl, freqs)
        if good.all():
            return float(freqs[-1])
        i = int(np.argmin(good))
        if i == 0:
            return 0.0
        g = np.geomspace(float(freqs[i - 1]), float(freqs[i]), 66)[1:-1]
        okg = ok(ctl, g)
        j = int(np.argmin(okg)) if not okg.all() else len(g)
        return float(g[j - 1]) if j > 0 else float(freqs[i - 1])

    best = (-1.0, "", 0, 0.0)
    for kind in families:
        r = _bounds_grid(m=P[:, 0].reshape(sh), b=P[:, 1].reshape(sh), me=P[:, 2].reshape(sh),
                         be=P[:, 3].reshape(sh), ke=P[:, 4].reshape(sh), T=T, n=O[None], f0=G[None],
                         delay=delay, kind=kinds[kind], method="crossings", threads=0)
        lo = (k * np.asarray(r.M_min)).max(axis=0)
        hi = (k * np.asarray(r.M_max)).min(axis=0)
        stable = (lo < M) & (M < hi)
        for i, o in enumerate(orders):
            for j in np.flatnonzero(stable[i]):
                f0 = float(grid[j])
                ctl = Controller(T, getattr(Filter, kind)(int(o), f0), delay, M=M)
                if k * noise_free_mass(dev_noise, ctl) < abs(M):
                    continue
                bd = band(ctl)
                if bd > best[0]:
                    best = (bd, kind, int(o), f0)
    return best


def c_simulate_fn(lib_path: str):
    """float_simulate in plain C (tests/bench/sim_baseline.c, built by
    tests/bench/bench.mk), through ctypes: returns sim(duration, exc, **P) -> xs
    (a numpy array), with the output buffer allocated once per length."""
    import ctypes
    so = ctypes.CDLL(lib_path)
    f = so.mw_bench_sim_baseline
    d = ctypes.c_double
    f.argtypes = [d, d, d, d, d, d, d, d, d, d, d, d, ctypes.c_int, d, d, d, ctypes.c_void_p, ctypes.c_size_t]
    f.restype = ctypes.c_int
    bufs: dict[int, np.ndarray] = {}

    def sim(duration: float, exc, *, m, b, c, delta, me, be, ke, M, n, f0, T, F_max) -> np.ndarray:
        N = int(round(duration / T))
        xs = bufs.get(N)
        if xs is None:
            xs = bufs[N] = np.empty(N)
        rc = f(exc.amplitude, exc.f_start, exc.f_end, exc.duration, m, b, c, delta, me, be, ke, M, n, f0, T,
               F_max, xs.ctypes.data, N)
        if rc != 0:
            raise ValueError("sim_baseline: needs ke > 0 and n <= 16")
        return xs
    return sim


def stability_grid_call(points: np.ndarray, grid: np.ndarray, *, families=DESIGN_FAMILIES,
                        orders=(1, 2, 3, 4), T: float = 1e-3, delay: int = 1) -> int:
    """The stability part of a design at grid-call speed: per family one
    threaded grid call (the C mw_stability_bounds_grid, method "crossings",
    the call mwidth design makes for its grid) over the rows of ``points``
    (m, b, me, be, ke) x orders x the cut-offs ``grid`` [Hz]. Returns the
    number of stability elements evaluated."""
    from mwidth import lib
    from mwidth.stability import _bounds_grid
    kinds = {"cascade": int(lib.MW_FILTER_CASCADE), "butter": int(lib.MW_FILTER_BUTTER),
             "bessel": int(lib.MW_FILTER_BESSEL)}
    P = np.asarray(points, dtype=float)
    sh = (len(P), 1, 1)
    oa = np.array(orders)
    O = np.broadcast_to(oa[:, None], (len(oa), len(grid)))
    G = np.broadcast_to(np.asarray(grid)[None, :], O.shape)
    count = 0
    for kind in families:
        r = _bounds_grid(m=P[:, 0].reshape(sh), b=P[:, 1].reshape(sh), me=P[:, 2].reshape(sh),
                         be=P[:, 3].reshape(sh), ke=P[:, 4].reshape(sh), T=T, n=O[None], f0=G[None],
                         delay=delay, kind=kinds[kind], method="crossings", threads=0)
        count += int(np.size(r.M_min))
    return count
