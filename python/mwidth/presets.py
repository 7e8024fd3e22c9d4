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
    """The robot: its mass, damping, Coulomb friction and encoder resolution.

    Each field may be an array for the array form of `stability_bounds`
    (C then checks each element there).

    Parameters
    ----------
    m : float or array_like
        Mass [kg], 1e-4..1e4.
    b : float or array_like
        Viscous damping [N*s/m], 0..1e5.
    c : float or array_like, default 0.0
        Coulomb friction [N], 0..1e4.
    delta : float or array_like, default 52.5e-6
        Encoder resolution [m] (one count), 1e-12..1.

    Raises
    ------
    ValueError
        A field is outside its range (the message names it).
    TypeError
        A field is not a real number.

    See Also
    --------
    device : The presets of Tables III and IV by name.

    Examples
    --------
    >>> d = mwidth.Device(m=0.1, b=0.5, c=0.02)
    >>> d.delta
    5.25e-05
    """
    m: float
    b: float
    c: float = 0.0
    delta: float = 52.5e-6

    def __post_init__(self) -> None:
        # fields may be arrays (stability_bounds broadcasts them); C checks each element then
        if _fields(self, ("m", "b", "c", "delta")):
            self.to_c()

    def to_c(self):
        """The C ``mw_device *`` of these values, checked by ``mw_device_check``.

        Returns
        -------
        cffi.FFI.CData
            A new ``mw_device *`` (owned by the returned object).

        Raises
        ------
        ValueError
            A field is outside its range.

        Examples
        --------
        >>> mwidth.device("phantom-l2").to_c().m
        0.094
        """
        d = ffi.new("mw_device *", {"m": self.m, "b": self.b, "c": self.c, "delta": self.delta})
        perr = new_param_error()
        check(lib.mw_device_check(d, perr), "device", perr)
        return d


@dataclass(frozen=True)
class Environment:
    """The environment coupled to the robot, Z_e = me s + be + ke/s.

    Each field may be an array for the array form of `stability_bounds`.

    Parameters
    ----------
    me : float or array_like, default 0.0
        Mass [kg], 0..1e4.
    be : float or array_like, default 0.0
        Damping [N*s/m], 0..1e5.
    ke : float or array_like, default 0.0
        Stiffness [N/m], 0..1e9.

    Raises
    ------
    ValueError
        A field is outside its range (the message names it).
    TypeError
        A field is not a real number.

    See Also
    --------
    environment : The presets of Table III by name.

    Examples
    --------
    >>> mwidth.Environment(ke=1000.0)
    Environment(me=0.0, be=0.0, ke=1000.0)
    """
    me: float = 0.0
    be: float = 0.0
    ke: float = 0.0

    def __post_init__(self) -> None:
        if _fields(self, ("me", "be", "ke")):
            self.to_c()

    def to_c(self):
        """The C ``mw_env *`` of these values, checked by ``mw_env_check``.

        Returns
        -------
        cffi.FFI.CData
            A new ``mw_env *`` (owned by the returned object).

        Raises
        ------
        ValueError
            A field is outside its range.

        Examples
        --------
        >>> mwidth.Environment(ke=1000.0).to_c().ke
        1000.0
        """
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
    """The names `device` accepts.

    Returns
    -------
    list of str
        small, medium, large (Table III), phantom-l2, phantom-l1 (Table IV).

    Examples
    --------
    >>> "phantom-l2" in mwidth.device_names()
    True
    """
    return _names(lib.mw_device_preset_name)


def environment_names() -> list[str]:
    """The names `environment` accepts.

    Returns
    -------
    list of str
        none, soft, medium, rigid (Table III).

    Examples
    --------
    >>> mwidth.environment_names()
    ['none', 'soft', 'medium', 'rigid']
    """
    return _names(lib.mw_env_preset_name)


def device(name: str) -> Device:
    """A preset device by name (Table III; the Phantom Premium 1.5 of Table IV).

    Parameters
    ----------
    name : str
        One of `device_names`: small, medium, large, phantom-l2, phantom-l1.

    Returns
    -------
    Device
        The preset's m [kg], b [N*s/m], c [N] and delta [m].

    Raises
    ------
    ValueError
        `name` is not a preset (the message lists them).

    Examples
    --------
    >>> d = mwidth.device("phantom-l2")
    >>> d.m, d.b
    (0.094, 0.13)
    """
    d = ffi.new("mw_device *")
    if not isinstance(name, str) or lib.mw_device_preset(name.encode(), d) != 0:
        raise ValueError(f"device must be one of {', '.join(device_names())}, got {name!r}")
    return Device(d.m, d.b, d.c, d.delta)


def environment(name: str) -> Environment:
    """A preset environment by name (Table III, or 'none').

    Parameters
    ----------
    name : str
        One of `environment_names`: none, soft, medium, rigid.

    Returns
    -------
    Environment
        The preset's me [kg], be [N*s/m] and ke [N/m].

    Raises
    ------
    ValueError
        `name` is not a preset (the message lists them).

    Examples
    --------
    >>> mwidth.environment("soft").ke
    10.0
    """
    e = ffi.new("mw_env *")
    if not isinstance(name, str) or lib.mw_env_preset(name.encode(), e) != 0:
        raise ValueError(f"environment must be one of {', '.join(environment_names())}, got {name!r}")
    return Environment(e.me, e.be, e.ke)
