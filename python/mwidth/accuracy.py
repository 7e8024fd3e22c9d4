# SPDX-License-Identifier: BSD-3-Clause
"""Accuracy of the rendered mass (Sec. VI, eq. 40, Figs. 12-13): the closed-loop
impedance Z(jw) and its effective mass / damping (Colonnese et al. 2014)."""
from __future__ import annotations

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .controller import Controller, c_structs, legacy_keywords
from .errors import as_array, check, new_param_error
from .presets import Device, Environment
from .stability import model_code
from . import renderer as _r


@legacy_keywords(lead=1)
def closed_loop_impedance(w: ArrayLike, device: Device, controller: Controller,
                          env: Optional[Environment] = None, *, model: Optional[str] = None
                          ) -> NDArray[np.complex128]:
    """The rendered impedance Z(j w) = F_e / V [N*s/m] of eq. (40).

    At M = controller.M [kg]. With a renderer (Controller(...,
    renderer=...)): eq. 40 with C(z), the discrete model only.

    Parameters
    ----------
    w : array_like
        Angular frequencies [rad/s], > 0.
    device : Device
        The robot.
    controller : Controller
        T [s], filter, delay [samples], M [kg], and the renderer if any.
    env : Environment, optional
        The coupled environment; default none.
    model : {"continuous", "discrete"}, optional
        The loop model; default "continuous" ("discrete" with a renderer).

    Returns
    -------
    numpy.ndarray of complex
        Z [N*s/m], of the shape of `w`.

    Raises
    ------
    ValueError
        A value or a frequency is out of range, or `model` is unknown.
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> Z = mwidth.closed_loop_impedance([10.0], mwidth.device("phantom-l2"), ctl)
    >>> round(float(Z.imag[0] / 10.0), 4)
    0.1434
    """
    if controller.renderer is not None:
        _r.discrete_only("closed_loop_impedance", model)
        return _r.impedance(device, controller, controller.rendering(), w, env)
    model = "continuous" if model is None else model
    dev, e, loop = c_structs(device, controller, env)
    wa = np.ascontiguousarray(np.atleast_1d(as_array("w", w)).ravel())
    re, im = np.empty_like(wa), np.empty_like(wa)
    perr = new_param_error()
    check(lib.mw_closed_loop_impedance(dev, e, loop, model_code(model), controller.M,
                                       ffi.from_buffer("double[]", wa),
                                       ffi.from_buffer("double[]", re, require_writable=True),
                                       ffi.from_buffer("double[]", im, require_writable=True),
                                       len(wa), perr), "closed_loop_impedance", perr)
    return (re + 1j * im).reshape(np.shape(w))


@legacy_keywords(lead=1)
def effective_impedance(w: ArrayLike, device: Device, controller: Controller,
                        env: Optional[Environment] = None, *, model: Optional[str] = None
                        ) -> dict[str, NDArray[np.float64]]:
    """The effective mass, damping and their parts of Z(jw) (Sec. VI).

    Signed EM = Im Z / w [kg] and ED = Re Z [N*s/m], and the paper's split
    into non-negative parts ES [N/m], ED+ [N*s/m], EM+ [kg], EJF
    [N*s^2/m *s = kg*s] with Re(F/X) = ES - w^2 EM+, Im(F/X) = w ED+ -
    w^3 EJF, F/X = j w Z.

    Parameters
    ----------
    w : array_like
        Angular frequencies [rad/s], > 0.
    device : Device
        The robot.
    controller : Controller
        T [s], filter, delay [samples], M [kg], and the renderer if any.
    env : Environment, optional
        The coupled environment; default none.
    model : {"continuous", "discrete"}, optional
        The loop model, as for `closed_loop_impedance`.

    Returns
    -------
    dict of str to numpy.ndarray
        "EM", "ED", "ES", "EM+", "ED+", "EJF", each of the shape of `w`.

    Raises
    ------
    ValueError
        A value or a frequency is out of range, or `model` is unknown.
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> e = mwidth.effective_impedance([10.0], mwidth.device("phantom-l2"), ctl)
    >>> round(float(e["EM"][0]), 4)
    0.1434
    """
    wa = as_array("w", w)
    Z = closed_loop_impedance(wa, device, controller, env, model=model)
    FX = 1j * wa * Z
    return {"EM": Z.imag / wa, "ED": Z.real,
            "ES": np.maximum(FX.real, 0.0), "EM+": np.maximum(-FX.real, 0.0) / wa ** 2,
            "ED+": np.maximum(FX.imag, 0.0) / wa, "EJF": np.maximum(-FX.imag, 0.0) / wa ** 3}
