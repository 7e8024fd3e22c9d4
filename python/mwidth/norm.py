# SPDX-License-Identifier: BSD-3-Clause
"""The l1 norm of D(z)H(z) [1/s^2] and the noise-free mass bound, eqs. (34)-(37),
of a controller (mwidth.Controller: T [s] and its filter, the cascade H^n or any)."""
from __future__ import annotations

from typing import Any, Optional

import numpy as np
from numpy.typing import NDArray

from ._ffi import ffi, lib
from .controller import Controller, legacy_keywords
from .errors import as_float, as_int, check, new_param_error
from .presets import Device
from . import renderer as _r

_OLD = ("T", "f0", "w0", "n")


def _cascade(controller: Controller) -> Optional[tuple[float, float, int]]:
    """(T, w0, n) of a cascade for the closed forms; None for another filter."""
    if not isinstance(controller, Controller):
        raise TypeError(f"controller must be an mwidth.Controller, got {type(controller).__name__}")
    if not controller.cascade:
        return None
    loop = controller._c_loop()
    return float(loop.T), float(loop.w0), int(loop.n)


@legacy_keywords(takes=("controller",), positional=_OLD, defaults={"n": 2})
def l1_norm(controller: Controller) -> float:
    """The l1 norm ||D H||_1 [1/s^2] of eq. (36) for the controller's T and filter.

    The closed form for the cascade (norm.h); for another filter the
    certified sum at 1e-12 relative, its upper end (the truncation never
    underestimates the norm; the double-precision rounding of the sum is not
    bounded, measured up to 6e-11 relative for high-order filters at low
    cut-off: norm.h).

    Parameters
    ----------
    controller : Controller
        T [s] and the filter.

    Returns
    -------
    float
        ||D H||_1 [1/s^2].

    Raises
    ------
    ValueError
        A value is out of range.
    TypeError
        `controller` is not a Controller.

    Examples
    --------
    >>> round(mwidth.l1_norm(mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)), 1)
    68656.2
    """
    cas = _cascade(controller)
    out = ffi.new("double *")
    perr = new_param_error()
    if cas is not None:
        check(lib.mw_norm_l1(*cas, out, perr), "l1_norm", perr)
        return float(out[0])
    tail = ffi.new("double *")
    check(lib.mw_filter_norm_l1(controller.c_filter(), 1e-12, out, tail, perr), "l1_norm", perr)
    return float(out[0]) + float(tail[0])


@legacy_keywords(takes=("controller",), positional=_OLD, defaults={"n": 2})
def l1_norm_sum(controller: Controller, rel_tol: float = 1e-12, max_terms: int = 10**8
                ) -> tuple[float, float, int]:
    """The l1 norm of eq. (36) as a truncated sum of |impulse response|.

    Another filter than the cascade: the certified sum of
    mw_filter_norm_l1_sum (`max_terms` does not apply).

    Parameters
    ----------
    controller : Controller
        T [s] and the filter.
    rel_tol : float, default 1e-12
        Relative tolerance of the tail bound, in [1e-15, 1).
    max_terms : int, default 10**8
        Most terms summed (the cascade only), 1..2**31 - 1.

    Returns
    -------
    l1 : float
        The sum [1/s^2].
    tail : float
        The exact bound of the rest [1/s^2].
    terms : int
        The terms used.

    Raises
    ------
    ValueError
        `rel_tol` or `max_terms` is out of range.
    TypeError
        `controller` is not a Controller.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> l1, tail, terms = mwidth.l1_norm_sum(ctl)
    >>> round(l1, 1), tail < 1e-9 * l1
    (68656.2, True)
    """
    cas = _cascade(controller)
    l1, tail, terms = ffi.new("double *"), ffi.new("double *"), ffi.new("size_t *")
    perr = new_param_error()
    if cas is not None:
        check(lib.mw_norm_l1_sum(*cas, as_float("rel_tol", rel_tol), as_int("max_terms", max_terms),
                                 l1, tail, terms, perr), "l1_norm_sum", perr)
    else:
        check(lib.mw_filter_norm_l1_sum(controller.c_filter(), as_float("rel_tol", rel_tol), l1, tail,
                                        terms, perr), "l1_norm_sum", perr)
    return float(l1[0]), float(tail[0]), int(terms[0])


@legacy_keywords(takes=("controller",), positional=("T", "length", "f0", "w0", "n"), defaults={"n": 2})
def impulse_response(controller: Controller, length: int) -> NDArray[np.float64]:
    """The impulse response g[k] of D H [1/s^2], k < length.

    Analytic for the cascade; otherwise D = (1 - z^-1)^2 / T^2 applied to
    the filter's own.

    Parameters
    ----------
    controller : Controller
        T [s] and the filter.
    length : int
        Number of samples, >= 0.

    Returns
    -------
    numpy.ndarray
        g[0], ..., g[length-1] [1/s^2].

    Raises
    ------
    ValueError
        `length` < 0.
    TypeError
        `length` is not an integer, or `controller` not a Controller.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> mwidth.impulse_response(ctl, 3).round(1)
    array([ 29513.8, -10140.7,  -7527.5])
    """
    length = as_int("length", length)
    if length < 0:
        raise ValueError(f"length must be >= 0, got {length}")
    cas = _cascade(controller)
    if cas is None:
        h = controller.filter.impulse(length, controller.T)
        return np.diff(np.concatenate(([0.0, 0.0], h)), 2) / controller.T ** 2
    out = np.empty(length)
    perr = new_param_error()
    check(lib.mw_impulse_response(*cas, ffi.from_buffer("double[]", out, require_writable=True),
                                  length, perr), "impulse_response", perr)
    return out


@legacy_keywords(takes=("device", "controller"), positional=("c", "delta") + _OLD,
                 defaults={"n": 2, "m": 1.0, "b": 0.0})
def noise_free_mass(device: Device, controller: Controller) -> float:
    """The largest |M| [kg] free of quantization limit cycles, eq. (37).

    2c/(delta ||D H^n||_1), for the device's Coulomb friction c [N] and
    encoder resolution delta [m] (its m and b do not enter). The mass
    renderer's question; for any renderer, `noise` gives the condition
    itself.

    Parameters
    ----------
    device : Device
        The robot; its c [N] and delta [m] enter.
    controller : Controller
        T [s] and the filter; the mass renderer.

    Returns
    -------
    float
        The noise-free bound of |M| [kg].

    Raises
    ------
    ValueError
        The controller's renderer is not the mass renderer, or a value is
        out of range.
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> round(mwidth.noise_free_mass(mwidth.device("phantom-l2"), ctl), 4)
    0.061
    """
    if isinstance(controller, Controller) and not controller.mass_renderer:
        raise ValueError("noise_free_mass: the controller's renderer is not the mass renderer "
                         "(K or B is set, or indirect); mwidth.noise gives its noise condition")
    cas = _cascade(controller)
    out = ffi.new("double *")
    perr = new_param_error()
    if cas is not None:
        check(lib.mw_noise_free_mass(device.c, device.delta, *cas, out, perr), "noise_free_mass", perr)
    else:   # the norm's certified upper end (truncation; rounding <= ~6e-11: norm.h)
        check(lib.mw_noise_free_mass_filter(device.c, device.delta, controller.c_filter(), out, perr),
              "noise_free_mass", perr)
    return float(out[0])


def noise(device: Device, controller: Controller, *, rel_tol: float = 1e-12) -> Any:
    """The quantization noise condition of the controller's renderer (eqs. 34-37 with C(z)).

    (delta/2) ||C||_1 <= c [N], with the norm's certified upper end
    (l1 + tail). For the mass renderer ||C||_1 = |M| ||D H||_1, which
    `noise_free_mass` solves for M.

    Parameters
    ----------
    device : Device
        The robot; its c [N] and delta [m] enter.
    controller : Controller
        T [s], the filter and the renderer (the mass renderer of M [kg]
        without one).
    rel_tol : float, default 1e-12
        Relative tolerance of the norm's tail, in [1e-15, 1).

    Returns
    -------
    Noise
        The norm, the worst quantization force and the verdict.

    Raises
    ------
    ValueError
        A value is out of range.
    TypeError
        `device` or `controller` has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> mwidth.noise(mwidth.device("phantom-l2"), ctl).noise_free
    True
    """
    if not isinstance(device, Device):
        raise TypeError(f"device must be an mwidth.Device, got {type(device).__name__}")
    if not isinstance(controller, Controller):
        raise TypeError(f"controller must be an mwidth.Controller, got {type(controller).__name__}")
    return _r.noise(device, controller, controller.rendering(), rel_tol)
