# SPDX-License-Identifier: BSD-3-Clause
"""Accuracy of the rendered mass (Sec. VI, eq. 40, Figs. 12-13): the closed-loop
impedance Z(jw) and its effective mass / damping (Colonnese et al. 2014)."""
from __future__ import annotations

from typing import Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .errors import as_float, check, new_param_error
from .stability import c_structs, model_code


def closed_loop_impedance(w: ArrayLike, *, M: float, m: float, b: float, me: float = 0.0,
                          be: float = 0.0, ke: float = 0.0, T: float, n: int,
                          f0: Optional[float] = None, w0: Optional[float] = None, delay: int = 0,
                          model: str = "continuous") -> NDArray[np.complex128]:
    """Z(j w) = F_e / V [N*s/m] of eq. (40) at w > 0 [rad/s]."""
    dev, env, loop = c_structs(m=m, b=b, me=me, be=be, ke=ke, T=T, n=n, f0=f0, w0=w0, delay=delay)
    wa = np.ascontiguousarray(np.atleast_1d(np.asarray(w, dtype=float)).ravel())
    re, im = np.empty_like(wa), np.empty_like(wa)
    perr = new_param_error()
    check(lib.mw_closed_loop_impedance(dev, env, loop, model_code(model), as_float("M", M),
                                       ffi.from_buffer("double[]", wa),
                                       ffi.from_buffer("double[]", re, require_writable=True),
                                       ffi.from_buffer("double[]", im, require_writable=True),
                                       len(wa), perr), "closed_loop_impedance", perr)
    return (re + 1j * im).reshape(np.shape(w))


def effective_impedance(w: ArrayLike, **kw) -> dict[str, NDArray[np.float64]]:
    """Effective impedances of Z(jw) (same keywords as closed_loop_impedance):
    signed EM = Im Z / w [kg] and ED = Re Z [N*s/m], and the paper's split into
    non-negative parts ES [N/m], ED+ [N*s/m], EM+ [kg], EJF [N*s^2/m *s = kg*s]
    with Re(F/X) = ES - w^2 EM+, Im(F/X) = w ED+ - w^3 EJF, F/X = j w Z."""
    wa = np.asarray(w, dtype=float)
    Z = closed_loop_impedance(wa, **kw)
    FX = 1j * wa * Z
    return {"EM": Z.imag / wa, "ED": Z.real,
            "ES": np.maximum(FX.real, 0.0), "EM+": np.maximum(-FX.real, 0.0) / wa ** 2,
            "ED+": np.maximum(FX.imag, 0.0) / wa, "EJF": np.maximum(-FX.imag, 0.0) / wa ** 3}
