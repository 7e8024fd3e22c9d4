# SPDX-License-Identifier: BSD-3-Clause
"""Device and environment parameters and the built-in presets (Tables III, IV),
read from the C library so the daemon and Python share one table."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._ffi import ffi, lib
from .errors import as_array, as_float, check, new_param_error


def _fields(obj: Any, names: tuple[str, ...]) -> bool:
    """Makes each field a float (or, array-like, a float array: the array form
    of stability_bounds); True if all are scalars. TypeError naming a bad one."""
    scalar = True
    for k in names:
        v = getattr(obj, k)
        if type(v) is float:
            continue
        if np.ndim(v) == 0 and not isinstance(v, np.ndarray):
            v = as_float(k, v)
        else:
            v, scalar = as_array(k, v), False
        object.__setattr__(obj, k, v)
    return scalar


@dataclass(frozen=True)
class Device:
    """Robot: m [kg] > 0, b [N*s/m] >= 0, Coulomb c [N] >= 0, encoder delta [m] > 0
    (ValueError naming a field out of its range)."""
    m: float
    b: float
    c: float = 0.0
    delta: float = 52.5e-6

    def __post_init__(self) -> None:
        # fields may be arrays (stability_bounds broadcasts them); C checks each element then
        if _fields(self, ("m", "b", "c", "delta")):
            self.to_c()

    def to_c(self):
        d = ffi.new("mw_device *", {"m": self.m, "b": self.b, "c": self.c, "delta": self.delta})
        perr = new_param_error()
        check(lib.mw_device_check(d, perr), "device", perr)
        return d


@dataclass(frozen=True)
class Environment:
    """Coupling Z_e = me s + be + ke/s: me [kg], be [N*s/m], ke [N/m], all >= 0
    (ValueError naming a field out of its range)."""
    me: float = 0.0
    be: float = 0.0
    ke: float = 0.0

    def __post_init__(self) -> None:
        if _fields(self, ("me", "be", "ke")):
            self.to_c()

    def to_c(self):
        e = ffi.new("mw_env *", {"me": self.me, "be": self.be, "ke": self.ke})
        perr = new_param_error()
        check(lib.mw_env_check(e, perr), "environment", perr)
        return e


def _names(fn) -> list[str]:
    out, i = [], 0
    while (p := fn(i)) != ffi.NULL:
        out.append(ffi.string(p).decode())
        i += 1
    return out


def device_names() -> list[str]:
    """Names accepted by device(): small, medium, large, phantom-l2, phantom-l1."""
    return _names(lib.mw_device_preset_name)


def environment_names() -> list[str]:
    """Names accepted by environment(): none, soft, medium, rigid."""
    return _names(lib.mw_env_preset_name)


def device(name: str) -> Device:
    """A preset device by name (Table III devices, Phantom Premium 1.5 of Table IV)."""
    d = ffi.new("mw_device *")
    if not isinstance(name, str) or lib.mw_device_preset(name.encode(), d) != 0:
        raise ValueError(f"device must be one of {', '.join(device_names())}, got {name!r}")
    return Device(d.m, d.b, d.c, d.delta)


def environment(name: str) -> Environment:
    """A preset environment by name (Table III, or 'none')."""
    e = ffi.new("mw_env *")
    if not isinstance(name, str) or lib.mw_env_preset(name.encode(), e) != 0:
        raise ValueError(f"environment must be one of {', '.join(environment_names())}, got {name!r}")
    return Environment(e.me, e.be, e.ke)
