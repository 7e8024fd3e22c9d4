# SPDX-License-Identifier: BSD-3-Clause
"""Passivity and M-Width of the uncoupled robot (Sec. III, eqs. 11-13, Fig. 2),
in Colgate & Schenkel's sign convention; see lib/include/mwidth/passivity.h
for why the printed eq. 11 (1 - e^{+jwT}) cannot be the intended one."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .controller import Controller, legacy_keywords
from .errors import as_array, check, new_param_error
from .presets import Device
from . import renderer as _r


@dataclass(frozen=True)
class Passivity:
    """Passive range of M [kg] (+-inf if unbounded), the M-Width M_max - M_min
    [kg] and the worst-case frequencies [rad/s] of each side."""
    M_min: float
    M_max: float
    m_width: float
    omega_neg: float
    omega_pos: float

    def as_dict(self) -> dict[str, Any]:
        return {"M_min": self.M_min, "M_max": self.M_max, "m_width": self.m_width}


@legacy_keywords(takes=("device", "controller"), defaults={"m": 1.0})
def passivity_bounds(device: Device, controller: Controller, *, vary: Optional[str] = None) -> Any:
    """Passive range of virtual mass for the device's damping b [N*s/m] (eq. 11)
    under the controller (T, filter, delay); the device's mass does not enter.

    With a renderer (Controller(..., renderer=...)) or ``vary`` given ("K", "B", "M"; "Kc", "Bc", "Mp"; default "M"): an
    mwidth.Range of that parameter (eq. 11 with C(z)); a spring K < 0 is never
    passive (its pole at DC), nor an indirect renderer with an unstable proxy."""
    if vary is not None or controller.renderer is not None:
        r = controller.rendering()
        vary = "M" if vary is None else vary
        _r.check_vary(r, vary)
        return _r.passivity(device, controller, r, vary)
    loop = controller.to_c()
    out = ffi.new("mw_passivity *")
    perr = new_param_error()
    check(lib.mw_passivity_bounds(device.b, loop, out, perr), "passivity_bounds", perr)
    return Passivity(out.M_min, out.M_max, out.m_width, out.omega_neg, out.omega_pos)


@legacy_keywords(takes=("controller",), lead=1)
def passivity_rhs(w: ArrayLike, controller: Controller) -> NDArray[np.float64]:
    """R(w) [1/s]: the right side of eq. 11 for M = 1 kg; passive iff b > M R(w)."""
    loop = controller.to_c()
    wa = np.ascontiguousarray(np.atleast_1d(as_array("w", w)).ravel())
    R = np.empty_like(wa)
    perr = new_param_error()
    check(lib.mw_passivity_rhs(loop, ffi.from_buffer("double[]", wa),
                               ffi.from_buffer("double[]", R, require_writable=True), len(wa), perr),
          "passivity_rhs", perr)
    return R.reshape(np.shape(w))
