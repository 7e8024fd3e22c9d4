# SPDX-License-Identifier: BSD-3-Clause
"""Parameter sensitivity of the gain margin (Tables I and II): how the stable
range moves as each parameter increases, by finite differences of the C
stability boundary. The gain margin of M L is M_max / M (M > 0) or
M_min / M (M < 0), so at fixed M its change is that of the bound."""
from __future__ import annotations

import math
from typing import Optional

from .stability import stability_bounds

#: elasticities d ln(GM) / d ln(p) below this are reported as "no significant effect" (0)
THRESHOLD = 0.05


def _sides(kw: dict) -> tuple[float, float]:
    r = stability_bounds(**kw)
    return r.M_max, -r.M_min


def elasticity(param: str, *, rel_step: float = 0.05, **kw) -> tuple[float, float]:
    """d ln(GM)/d ln(param) for +M and -M by a central difference (rel_step),
    at the loop given by stability_bounds' keywords. param: any of m, b, me, be,
    ke, T, w0 (give w0, not f0), delay (absolute step of 1 sample), or "wn" /
    "zeta" (eqs. 17-18: varied at fixed m + me, through ke and be)."""
    if param in ("wn", "zeta") and not kw.get("ke", 0.0) > 0.0:
        raise ValueError(f"{param} is defined only with an environment spring: ke must be > 0 N/m, "
                         f"got {kw.get('ke', 0.0)}")

    def at(x: float) -> tuple[float, float]:
        k = dict(kw)
        if param in ("wn", "zeta"):
            Mt = k["m"] + k.get("me", 0.0)
            wn = math.sqrt(k["ke"] / Mt)
            zeta = (k["b"] + k.get("be", 0.0)) / (2 * math.sqrt(k["ke"] * Mt))
            wn, zeta = (x, zeta) if param == "wn" else (wn, x)
            k["ke"] = wn ** 2 * Mt
            k["be"] = 2 * zeta * wn * Mt - k["b"]
            if k["be"] < 0:
                raise ValueError(f"zeta too small for this device damping: be would be {k['be']:.3g}")
        else:
            k[param] = x
        return _sides(k)
    if param == "delay":
        k0 = kw.get("delay", 0)
        lo, hi = at(k0), at(k0 + 1)
        return (math.log(hi[0] / lo[0]), math.log(hi[1] / lo[1]))
    if param == "wn":
        x0 = math.sqrt(kw["ke"] / (kw["m"] + kw.get("me", 0.0)))
    elif param == "zeta":
        x0 = (kw["b"] + kw.get("be", 0.0)) / (2 * math.sqrt(kw["ke"] * (kw["m"] + kw.get("me", 0.0))))
    else:
        x0 = kw[param]
    lo, hi = at(x0 * (1 - rel_step)), at(x0 * (1 + rel_step))
    d = math.log((1 + rel_step) / (1 - rel_step))
    return (math.log(hi[0] / lo[0]) / d, math.log(hi[1] / lo[1]) / d)


def sign(e: float, threshold: float = THRESHOLD) -> int:
    """+1 (gain margin grows), -1 (shrinks) or 0 (no significant effect)."""
    return 0 if abs(e) < threshold else (1 if e > 0 else -1)


def table_i(*, m: float, b: float, me: float, be: float, ke: float, T: float, n: int,
            w0: float, delay: int = 0, model: str = "continuous") -> dict[str, tuple[int, int]]:
    """Signs of Table I (+M, -M) at one loop: |M/(m+me)| (GM = M_max/M falls as M
    grows: -1 by definition of the margin), b, be, ke, filtering (n vs n = 0),
    T and td (delay)."""
    kw = dict(m=m, b=b, me=me, be=be, ke=ke, T=T, n=n, w0=w0, delay=delay, model=model)
    out = {"|M/(m+me)|": (-1, -1)}
    for p in ("b", "be", "ke", "T"):
        if kw[p] > 0:
            e = elasticity(p, **kw)
            out[p] = (sign(e[0]), sign(e[1]))
    e = elasticity("delay", **kw)
    out["td"] = (sign(e[0]), sign(e[1]))
    f = _sides(kw)
    u = _sides({**kw, "n": 0})
    out["low-pass filtering"] = (sign(math.log(f[0] / u[0])), sign(math.log(f[1] / u[1])))
    return out


def table_ii(*, m: float, b: float, me: float, be: float, ke: float, T: float, n: int,
             w0: float, delay: int = 0, model: str = "continuous") -> dict[str, tuple[int, int]]:
    """Signs of Table II (+M, -M) at one loop: w_n, zeta (eqs. 17-18) and w0.
    Without an environment spring (ke = 0) w_n and zeta do not exist: only w0.

    The sign of w0 on +M depends on the order (medium device, Table III
    environments, w0 = 180 rad/s, 1 kHz; elasticity d ln M_max / d ln w0,
    discrete / continuous model): n = 1, 2: -0.91 to -1.03 / -0.85 to -0.88
    (w0 weakens the margin); n = 3: -0.10 to +0.01 / -0.27 to -0.40 (much
    weaker); n = 4: +0.055 to +0.29 / -0.20 to +0.10 (the discrete margin
    grows with w0 in every environment)."""
    kw = dict(m=m, b=b, me=me, be=be, ke=ke, T=T, n=n, w0=w0, delay=delay, model=model)
    out = {}
    for p in (("wn", "zeta", "w0") if ke > 0.0 else ("w0",)):
        e = elasticity(p, **kw)
        out[p] = (sign(e[0]), sign(e[1]))
    return out
