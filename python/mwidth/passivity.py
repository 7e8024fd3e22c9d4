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
    """The passive virtual-mass range of the uncoupled robot and its M-Width (eqs. 11-13).

    Parameters
    ----------
    M_min : float
        Lower end [kg] (-inf if unbounded).
    M_max : float
        Upper end [kg] (+inf if unbounded).
    m_width : float
        The M-Width M_max - M_min [kg].
    omega_neg : float
        Worst-case frequency [rad/s] of the lower end.
    omega_pos : float
        Worst-case frequency [rad/s] of the upper end.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> p = mwidth.passivity_bounds(mwidth.device("phantom-l2"), ctl)
    >>> round(p.M_min, 4), round(p.M_max, 4), round(p.m_width, 4)
    (-0.0014, 0.004, 0.0054)
    """
    M_min: float
    M_max: float
    m_width: float
    omega_neg: float
    omega_pos: float

    def as_dict(self) -> dict[str, Any]:
        """The range as a dict for JSON answers.

        Returns
        -------
        dict
            "M_min", "M_max", "m_width".

        Examples
        --------
        >>> mwidth.Passivity(-0.1, 0.2, 0.3, 50.0, 80.0).as_dict()
        {'M_min': -0.1, 'M_max': 0.2, 'm_width': 0.3}
        """
        return {"M_min": self.M_min, "M_max": self.M_max, "m_width": self.m_width}


@legacy_keywords(takes=("device", "controller"), defaults={"m": 1.0})
def passivity_bounds(device: Device, controller: Controller, *, vary: Optional[str] = None) -> Any:
    """The passive range of the virtual mass for the device's damping b (eq. 11).

    Under the controller (T, filter, delay); the device's mass does not
    enter. With a renderer (Controller(..., renderer=...)) or `vary` given:
    a Range of that parameter (eq. 11 with C(z)); a spring K < 0 is never
    passive (its pole at DC), nor an indirect renderer with an unstable
    proxy.

    Parameters
    ----------
    device : Device
        The robot; its damping b [N*s/m] >= 0 enters.
    controller : Controller
        T [s], filter, delay [samples], and the renderer if any.
    vary : {"K", "B", "M", "Kc", "Bc", "Mp"}, optional
        The renderer's parameter whose range is asked (default "M" when a
        renderer is given).

    Returns
    -------
    Passivity or Range
        `Passivity` for the mass renderer without `vary`; `Range` otherwise.

    Raises
    ------
    ValueError
        A value is out of range, or `vary` is unknown.
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> p = mwidth.passivity_bounds(mwidth.device("phantom-l2"), ctl)
    >>> round(p.M_min, 4), round(p.M_max, 4)
    (-0.0014, 0.004)
    """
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
