# SPDX-License-Identifier: BSD-3-Clause
"""Parameter sensitivity of the gain margin (Tables I and II): how the stable
range moves as each parameter increases, by finite differences of the C
stability boundary. The gain margin of M L is M_max / M (M > 0) or
M_min / M (M < 0), so at fixed M its change is that of the bound.

Every function takes ``(device, controller, env)`` (mwidth.Device,
mwidth.Controller, mwidth.Environment); the keyword form of earlier releases
(m=, b=, me=, be=, ke=, T=, n=, w0=, delay=) still works, deprecated."""
from __future__ import annotations

import math
from dataclasses import replace
from typing import Optional

from .controller import Controller, legacy_keywords
from .filter import Filter
from .presets import Device, Environment
from .stability import stability_bounds

#: elasticities d ln(GM) / d ln(p) below this are reported as "no significant effect" (0)
THRESHOLD = 0.05

_DEVICE, _ENV = ("m", "b"), ("me", "be", "ke")
Loop = tuple[Device, Controller, Environment]


def _sides(loop: Loop, model: str) -> tuple[float, float]:
    r = stability_bounds(loop[0], loop[1], loop[2], model=model)
    return r.M_max, -r.M_min


def _value(loop: Loop, param: str) -> float:
    dev, ctl, env = loop
    if param in _DEVICE:
        return getattr(dev, param)
    if param in _ENV:
        return getattr(env, param)
    if param == "w0":
        return ctl.filter._w()
    if param in ("T", "delay"):
        return getattr(ctl, param)
    Mt = dev.m + env.me
    if param == "wn":
        return math.sqrt(env.ke / Mt)
    return (dev.b + env.be) / (2 * math.sqrt(env.ke * Mt))


def _with(loop: Loop, param: str, x: float) -> Loop:
    dev, ctl, env = loop
    if param in _DEVICE:
        return replace(dev, **{param: x}), ctl, env
    if param in _ENV:
        return dev, ctl, replace(env, **{param: x})
    if param == "w0":
        return dev, replace(ctl, filter=replace(ctl.filter, f0=None, w0=x)), env
    if param in ("T", "delay"):
        return dev, replace(ctl, **{param: x}), env
    Mt = dev.m + env.me      # wn, zeta: varied at fixed m + me, through ke and be
    wn, zeta = _value(loop, "wn"), _value(loop, "zeta")
    wn, zeta = (x, zeta) if param == "wn" else (wn, x)
    be = 2 * zeta * wn * Mt - dev.b
    if be < 0:
        raise ValueError(f"zeta too small for this device damping: be would be {be:.3g}")
    return dev, ctl, replace(env, ke=wn ** 2 * Mt, be=be)


@legacy_keywords(lead=1)
def elasticity(param: str, device: Device, controller: Controller, env: Optional[Environment] = None,
               *, rel_step: float = 0.05, model: str = "discrete") -> tuple[float, float]:
    """d ln(GM)/d ln(param) for +M and -M by a central difference (rel_step)
    at the loop (device, controller, env). param: any of m, b, me, be, ke, T,
    w0 (the filter's cut-off), delay (absolute step of 1 sample), or "wn" /
    "zeta" (eqs. 17-18: varied at fixed m + me, through ke and be)."""
    loop = (device, controller, Environment() if env is None else env)
    if param in ("wn", "zeta") and not loop[2].ke > 0.0:
        raise ValueError(f"{param} is defined only with an environment spring: ke must be > 0 N/m, "
                         f"got {loop[2].ke}")
    if param not in _DEVICE + _ENV + ("T", "w0", "delay", "wn", "zeta"):
        raise ValueError(f"param must be one of m, b, me, be, ke, T, w0, delay, wn, zeta, got {param!r}")
    if param == "w0" and controller.filter.kind == "sos":
        raise ValueError("param w0: a sos filter has no cut-off to vary")

    def at(x: float) -> tuple[float, float]:
        return _sides(_with(loop, param, x), model)
    x0 = _value(loop, param)
    if param == "delay":
        lo, hi = at(x0), at(x0 + 1)
        return (math.log(hi[0] / lo[0]), math.log(hi[1] / lo[1]))
    lo, hi = at(x0 * (1 - rel_step)), at(x0 * (1 + rel_step))
    d = math.log((1 + rel_step) / (1 - rel_step))
    return (math.log(hi[0] / lo[0]) / d, math.log(hi[1] / lo[1]) / d)


def sign(e: float, threshold: float = THRESHOLD) -> int:
    """+1 (gain margin grows), -1 (shrinks) or 0 (no significant effect)."""
    return 0 if abs(e) < threshold else (1 if e > 0 else -1)


@legacy_keywords(defaults={"delay": 0})
def table_i(device: Device, controller: Controller, env: Optional[Environment] = None,
            *, model: str = "continuous") -> dict[str, tuple[int, int]]:
    """Signs of Table I (+M, -M) at one loop: |M/(m+me)| (GM = M_max/M falls as M
    grows: -1 by definition of the margin), b, be, ke, filtering (the filter
    vs none), T and td (delay)."""
    env = Environment() if env is None else env
    loop = (device, controller, env)
    out = {"|M/(m+me)|": (-1, -1)}
    for p in ("b", "be", "ke", "T"):
        if _value(loop, p) > 0:
            e = elasticity(p, device, controller, env, model=model)
            out[p] = (sign(e[0]), sign(e[1]))
    e = elasticity("delay", device, controller, env, model=model)
    out["td"] = (sign(e[0]), sign(e[1]))
    f = _sides(loop, model)
    u = _sides((device, replace(controller, filter=Filter.cascade(0)), env), model)
    out["low-pass filtering"] = (sign(math.log(f[0] / u[0])), sign(math.log(f[1] / u[1])))
    return out


@legacy_keywords(defaults={"delay": 0})
def table_ii(device: Device, controller: Controller, env: Optional[Environment] = None,
             *, model: str = "continuous") -> dict[str, tuple[int, int]]:
    """Signs of Table II (+M, -M) at one loop: w_n, zeta (eqs. 17-18) and w0.
    Without an environment spring (ke = 0) w_n and zeta do not exist: only w0.

    The sign of w0 on +M depends on the order (medium device, Table III
    environments, w0 = 180 rad/s, 1 kHz; elasticity d ln M_max / d ln w0,
    discrete / continuous model): n = 1, 2: -0.91 to -1.03 / -0.85 to -0.88
    (w0 weakens the margin); n = 3: -0.10 to +0.01 / -0.27 to -0.40 (much
    weaker); n = 4: +0.055 to +0.29 / -0.20 to +0.10 (the discrete margin
    grows with w0 in every environment)."""
    env = Environment() if env is None else env
    out = {}
    for p in (("wn", "zeta", "w0") if env.ke > 0.0 else ("w0",)):
        e = elasticity(p, device, controller, env, model=model)
        out[p] = (sign(e[0]), sign(e[1]))
    return out
