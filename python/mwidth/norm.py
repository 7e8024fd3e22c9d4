# SPDX-License-Identifier: BSD-3-Clause
"""The l1 norm of D(z)H(z)^n [1/s^2] and the noise-free mass bound, eqs. (34)-(37),
of a controller (mwidth.Controller: T [s] and its filter)."""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._ffi import ffi, lib
from .controller import Controller, legacy_keywords
from .errors import as_float, as_int, check, new_param_error
from .presets import Device

_OLD = ("T", "f0", "w0", "n")


def _cascade(controller: Controller, what: str) -> tuple[float, float, int]:
    """(T, w0, n) of the cascade for the C norm functions, which take those."""
    if not isinstance(controller, Controller):
        raise TypeError(f"controller must be an mwidth.Controller, got {type(controller).__name__}")
    if not controller.cascade:
        # unfinished: the C norm of another filter comes with the analyses that take loop.filter
        raise NotImplementedError(f"{what}: the C l1 norm takes the cascade filter only "
                                  f"(got {controller.filter.kind})")
    loop = controller.to_c()
    return float(loop.T), float(loop.w0), int(loop.n)


@legacy_keywords(takes=("controller",), positional=_OLD, defaults={"n": 2})
def l1_norm(controller: Controller) -> float:
    """||D H^n||_1 [1/s^2] in closed form (norm.h) for the controller's T and filter."""
    T, w, n = _cascade(controller, "l1_norm")
    out = ffi.new("double *")
    perr = new_param_error()
    check(lib.mw_norm_l1(T, w, n, out, perr), "l1_norm", perr)
    return float(out[0])


@legacy_keywords(takes=("controller",), positional=_OLD, defaults={"n": 2})
def l1_norm_sum(controller: Controller, rel_tol: float = 1e-12, max_terms: int = 10**8
                ) -> tuple[float, float, int]:
    """The same norm as a truncated sum of |impulse response| of the library's
    blocks: (sum [1/s^2], exact tail bound [1/s^2], terms used)."""
    T, w, n = _cascade(controller, "l1_norm_sum")
    l1, tail, terms = ffi.new("double *"), ffi.new("double *"), ffi.new("size_t *")
    perr = new_param_error()
    check(lib.mw_norm_l1_sum(T, w, n, as_float("rel_tol", rel_tol), as_int("max_terms", max_terms),
                             l1, tail, terms, perr), "l1_norm_sum", perr)
    return float(l1[0]), float(tail[0]), int(terms[0])


@legacy_keywords(takes=("controller",), positional=("T", "length", "f0", "w0", "n"), defaults={"n": 2})
def impulse_response(controller: Controller, length: int) -> NDArray[np.float64]:
    """Analytic impulse response g[k] of D H^n [1/s^2], k < length."""
    length = as_int("length", length)
    if length < 0:
        raise ValueError(f"length must be >= 0, got {length}")
    T, w, n = _cascade(controller, "impulse_response")
    out = np.empty(length)
    perr = new_param_error()
    check(lib.mw_impulse_response(T, w, n, ffi.from_buffer("double[]", out, require_writable=True),
                                  length, perr), "impulse_response", perr)
    return out


@legacy_keywords(takes=("device", "controller"), positional=("c", "delta") + _OLD,
                 defaults={"n": 2, "m": 1.0, "b": 0.0})
def noise_free_mass(device: Device, controller: Controller) -> float:
    """Eq. (37): largest |M| [kg] free of quantization limit cycles,
    2c/(delta ||D H^n||_1), for the device's Coulomb friction c [N] and encoder
    resolution delta [m] (its m and b do not enter)."""
    T, w, n = _cascade(controller, "noise_free_mass")
    out = ffi.new("double *")
    perr = new_param_error()
    check(lib.mw_noise_free_mass(device.c, device.delta, T, w, n, out, perr), "noise_free_mass", perr)
    return float(out[0])
