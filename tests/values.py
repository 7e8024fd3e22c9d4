# SPDX-License-Identifier: BSD-3-Clause
"""The analyses' values from a test's parameter table.

Many tests keep a case as one dict of numbers (m, b, c, delta of the device;
me, be, ke of the environment; T, n, f0 or w0, delay, M, F_max of the
controller), varied key by key. ``values(p)`` builds the Device, Controller
and Environment of such a dict, so that every call passes the values
(``stability_bounds(*values(p), **options(p))``, or
``values(p, M=0.1)`` for a changed parameter); ``options(p)`` is the rest
of the dict (model=, method=, ...). SI units as in mwidth.Controller."""
from __future__ import annotations

from typing import Any

import numpy as np

from mwidth import Controller, Device, Environment, Filter

DEVICE_KEYS = ("m", "b", "c", "delta")
ENV_KEYS = ("me", "be", "ke")
CONTROLLER_KEYS = ("T", "n", "f0", "w0", "delay", "M", "F_max")
KEYS = DEVICE_KEYS + ENV_KEYS + CONTROLLER_KEYS


def device(p: dict[str, Any]) -> Device:
    return Device(**{k: p[k] for k in DEVICE_KEYS if k in p})


def environment(p: dict[str, Any]) -> Environment:
    return Environment(**{k: p[k] for k in ENV_KEYS if k in p})


def cascade(n: Any, f0: Any = None, w0: Any = None) -> Filter:
    """H(z)^n with its cut-off f0 [Hz] or w0 [rad/s]; n = 0 needs none."""
    if n == 0 and f0 is None and w0 is None:
        return Filter.cascade(0)
    return Filter.cascade(n, f0, w0=w0)


def controller(p: dict[str, Any], **change: Any) -> Any:
    """The Controller of p (with ``change`` set); where n, f0 or w0 is an array,
    the broadcast array of Controllers (one filter each) that stability_bounds takes."""
    p = {**p, **change}
    extra = {k: p[k] for k in ("M", "F_max") if k in p}
    grid = [np.ndim(p.get(k)) > 0 for k in ("n", "f0", "w0")]
    if not any(grid):
        return Controller(p["T"], cascade(p["n"], p.get("f0"), p.get("w0")), p.get("delay", 0), **extra)
    T, n, f0, w0, delay = np.broadcast_arrays(*(np.asarray(v, dtype=object) for v in (
        p["T"], p["n"], p.get("f0"), p.get("w0"), p.get("delay", 0))))
    out = np.empty(T.shape, dtype=object)
    for i in np.ndindex(T.shape):
        out[i] = Controller(float(T[i]), cascade(int(n[i]), f0[i], w0[i]), int(delay[i]), **extra)
    return out


def values(p: dict[str, Any], **change: Any) -> tuple[Device, Any, Environment]:
    """(Device, Controller, Environment) of the parameter dict p, with the
    parameters in ``change`` set (added or replaced)."""
    p = {**p, **change}
    return device(p), controller(p), environment(p)


def sim_keywords(p: dict[str, Any], **change: Any) -> dict[str, Any]:
    """device=, controller=, env= of p (with ``change`` set): the keywords
    m_sweep and apparent_impedance pass on to simulate; T = 1 ms and n = 2
    where p gives none, as simulate's defaults were."""
    dev, ctl, env = values({"T": 1e-3, "n": 2, **p}, **change)
    return {"device": dev, "controller": ctl, "env": env}


def options(p: dict[str, Any]) -> dict[str, Any]:
    """The keys of p that are not parameters of the device, environment or controller."""
    return {k: v for k, v in p.items() if k not in KEYS}
