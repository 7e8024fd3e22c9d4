# SPDX-License-Identifier: BSD-3-Clause
"""Extended-precision oracle of the discrete stability boundary (eq. 22), built
independently of the library: the ZOH plant from mpmath's matrix exponential,
Lbar(z) = G(z) D(z) H(z)^n z^-k as polynomials in z at 60 digits, the z = 1
cancellation by polynomial division, and the closed-loop pole radius of
Den + M Num from mpmath.polyroots. A bound is the M where that radius
reaches 1, bisected.

Also the random case sets of the stability tests and benchmarks."""
from __future__ import annotations

import inspect
import math
from typing import Any

import mpmath as mp
import numpy as np
from values import options, values

DPS = 60
_ASC = "asc" in inspect.signature(mp.polyroots).parameters   # mpmath >= 1.4 wants ascending
ENVS = {"none": (0.0, 0.0, 0.0), "soft": (0.1, 1.0, 10.0), "medium": (0.2, 5.0, 500.0),
        "rigid": (0.05, 1.0, 1000.0)}           # Table III (me, be, ke)


def _loguni(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def random_cases(count: int, seed: int, *, T=(1e-4, 1e-2), n=(0, 4), delay=(0, 2),
                 envs=tuple(ENVS)) -> list[dict[str, Any]]:
    """Random cases: m 0.01-5 kg, b 0.01-5 N*s/m, f0 5-100 Hz (below 0.45/T),
    T, n, delay in the given ranges, the environment one of the presets;
    log-uniform in m, b, f0, T."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        Ts = _loguni(rng, *T)
        env = ENVS[envs[int(rng.integers(len(envs)))]]
        out.append(dict(m=_loguni(rng, 0.01, 5.0), b=_loguni(rng, 0.01, 5.0), me=env[0], be=env[1],
                        ke=env[2], T=Ts, n=int(rng.integers(n[0], n[1] + 1)),
                        f0=min(_loguni(rng, 5.0, 100.0), 0.45 / Ts),
                        delay=int(rng.integers(delay[0], delay[1] + 1))))
    return out


def stress_cases(count: int = 200, seed: int = 12) -> list[dict[str, Any]]:
    """Fast sampling, high order: T 1e-4-3e-4, n 3-4, delay 0-2, every environment."""
    return random_cases(count, seed, T=(1e-4, 3e-4), n=(3, 4))


def _pmul(p: list, q: list) -> list:          # ascending coefficients
    r = [mp.mpf(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            r[i + j] += a * b
    return r


def _pdiv_z1(p: list) -> list:
    """p(z) / (z - 1), asserting the remainder vanishes to the working precision."""
    d = len(p) - 1
    q = [mp.mpf(0)] * d
    acc = mp.mpf(0)
    for j in range(d, 0, -1):                  # synthetic division, descending
        acc = acc + p[j]
        q[j - 1] = acc
    rem = acc + p[0]
    assert abs(rem) <= mp.mpf(10) ** (-DPS + 10) * max(abs(c) for c in p), rem
    return q


class Loop:
    """Num(z), Den(z) of Lbar = Num/Den [1/kg] at DPS digits (ascending)."""

    def __init__(self, m, b, T, n, f0, delay=0, me=0.0, be=0.0, ke=0.0):
        with mp.workdps(DPS):
            Mt, Bt, K, T = mp.mpf(m) + mp.mpf(me), mp.mpf(b) + mp.mpf(be), mp.mpf(ke), mp.mpf(T)
            X = mp.matrix([[0, T, 0], [-K / Mt * T, -Bt / Mt * T, T], [0, 0, 0]])
            E = mp.expm(X)
            Phi = [[E[0, 0], E[0, 1]], [E[1, 0], E[1, 1]]]
            Gam = [E[0, 2] / Mt, E[1, 2] / Mt]
            num = [Phi[0][1] * Gam[1] - Phi[1][1] * Gam[0], Gam[0]]          # G numerator
            den = [Phi[0][0] * Phi[1][1] - Phi[0][1] * Phi[1][0], -(Phi[0][0] + Phi[1][1]), mp.mpf(1)]
            a = mp.exp(-2 * mp.pi * mp.mpf(f0) * T) if n > 0 else mp.mpf(0)
            num = _pmul(num, [mp.mpf(1) / T ** 2, -2 / T ** 2, mp.mpf(1) / T ** 2])   # (z-1)^2 / T^2
            for _ in range(n):
                num = _pmul(num, [mp.mpf(0), 1 - a])                          # (1-a) z
                den = _pmul(den, [-a, mp.mpf(1)])                             # (z - a)
            den = _pmul(den, [mp.mpf(0)] * (2 + delay) + [mp.mpf(1)])         # z^(2+k)
            r = 2 if ke > 0 else (1 if b + be > 0 else 0)
            for _ in range(2 - r):                                            # the z = 1 cancellation
                num, den = _pdiv_z1(num), _pdiv_z1(den)
            while den[0] == 0 and num[0] == 0:                                # common powers of z
                num, den = num[1:], den[1:]
            self.num, self.den = num, den

    def radius(self, M) -> mp.mpf:
        """Closed-loop pole radius at DPS digits for the virtual mass M [kg]."""
        with mp.workdps(DPS):
            M = mp.mpf(M)
            d = max(len(self.num), len(self.den))
            c = [(self.den[j] if j < len(self.den) else 0) + M * (self.num[j] if j < len(self.num) else 0)
                 for j in range(d)]
            while c and c[-1] == 0:
                c.pop()
            lo = 0
            while lo < len(c) - 1 and c[lo] == 0:
                lo += 1
            c = c[lo:]
            if len(c) <= 1:
                return mp.mpf(0)
            try:
                roots = (mp.polyroots(c, maxsteps=400, extraprec=2 * DPS, asc=True) if _ASC
                         else mp.polyroots(list(reversed(c)), maxsteps=400, extraprec=2 * DPS))
            except mp.NoConvergence:                  # clustered roots: companion QR instead
                d = len(c) - 1
                C = mp.matrix(d, d)
                for j in range(d):
                    C[0, j] = -c[d - 1 - j] / c[d]
                for j in range(1, d):
                    C[j, j - 1] = 1
                roots = mp.eig(C, left=False, right=False)
            return max(abs(z) for z in roots)

    def bound(self, guess: float, rel: float = 1e-6, tol: float = 1e-13) -> mp.mpf:
        """The M where the radius reaches 1, bisected in guess*(1 -+ rel) (which
        must bracket it: asserted) to tol relative."""
        with mp.workdps(DPS):
            lo, hi = mp.mpf(guess) * (1 - mp.mpf(rel)), mp.mpf(guess) * (1 + mp.mpf(rel))
            assert self.radius(lo) < 1 < self.radius(hi), (guess, self.radius(lo), self.radius(hi))
            while abs(hi - lo) > tol * abs(hi):
                mid = (lo + hi) / 2
                if self.radius(mid) < 1:
                    lo = mid
                else:
                    hi = mid
            return (lo + hi) / 2


DATA = "data/stability_stress_oracle.json"


def main() -> None:
    """Write the oracle bounds of stress_cases() to tests/DATA (slow: minutes).
    The library's bounds only seed the +-1e-6 brackets, which are asserted."""
    import json
    import os
    import mwidth
    rows = []
    for c in stress_cases():
        r = mwidth.stability_bounds(*values(c), **options(c))
        L = Loop(**c)
        rows.append({"case": c, "M_min": mp.nstr(L.bound(r.M_min, tol=1e-16), 25),
                     "M_max": mp.nstr(L.bound(r.M_max, tol=1e-16), 25)})
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), DATA)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump({"what": "60-digit pole-radius bisection of the stress set (tests/stability_oracle.py)",
                   "dps": DPS, "rows": rows}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
