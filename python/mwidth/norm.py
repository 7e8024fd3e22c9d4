# SPDX-License-Identifier: BSD-3-Clause
"""The l1 norm of D(z)H(z)^n [1/s^2] and the noise-free mass bound, eqs. (34)-(37)."""
from __future__ import annotations

from typing import Optional

import numpy as np
from numpy.typing import NDArray

from ._ffi import ffi, lib
from .errors import as_float, as_int, check, cutoff, new_param_error


def _w0(T: float, f0: Optional[float], w0: Optional[float], n: int) -> float:
    if n == 0 and f0 is None and w0 is None:
        return 0.0
    f, w = cutoff(f0, w0)
    out = ffi.new("double *")
    perr = new_param_error()
    check(lib.mw_cutoff_w0(f, w, as_float("T", T), out, perr), "cut-off", perr)
    return float(out[0])


def l1_norm(T: float, f0: Optional[float] = None, w0: Optional[float] = None, n: int = 2) -> float:
    """||D H^n||_1 [1/s^2] in closed form (norm.h): T [s], f0 [Hz] or w0 [rad/s], n 0..8."""
    n = as_int("n", n)
    w = _w0(T, f0, w0, n)
    out = ffi.new("double *")
    perr = new_param_error()
    check(lib.mw_norm_l1(as_float("T", T), w, n, out, perr), "l1_norm", perr)
    return float(out[0])


def l1_norm_sum(T: float, f0: Optional[float] = None, w0: Optional[float] = None, n: int = 2,
                rel_tol: float = 1e-12, max_terms: int = 10**8) -> tuple[float, float, int]:
    """The same norm as a truncated sum of |impulse response| of the library's
    blocks: (sum [1/s^2], exact tail bound [1/s^2], terms used)."""
    n = as_int("n", n)
    w = _w0(T, f0, w0, n)
    l1, tail, terms = ffi.new("double *"), ffi.new("double *"), ffi.new("size_t *")
    perr = new_param_error()
    check(lib.mw_norm_l1_sum(as_float("T", T), w, n, as_float("rel_tol", rel_tol),
                             as_int("max_terms", max_terms), l1, tail, terms, perr), "l1_norm_sum", perr)
    return float(l1[0]), float(tail[0]), int(terms[0])


def impulse_response(T: float, length: int, f0: Optional[float] = None, w0: Optional[float] = None,
                     n: int = 2) -> NDArray[np.float64]:
    """Analytic impulse response g[k] of D H^n [1/s^2], k < length."""
    n = as_int("n", n)
    length = as_int("length", length)
    if length < 0:
        raise ValueError(f"length must be >= 0, got {length}")
    w = _w0(T, f0, w0, n)
    out = np.empty(length)
    perr = new_param_error()
    check(lib.mw_impulse_response(as_float("T", T), w, n,
                                  ffi.from_buffer("double[]", out, require_writable=True), length, perr),
          "impulse_response", perr)
    return out


def noise_free_mass(c: float, delta: float, T: float, f0: Optional[float] = None,
                    w0: Optional[float] = None, n: int = 2) -> float:
    """Eq. (37): largest |M| [kg] free of quantization limit cycles,
    2c/(delta ||D H^n||_1); c Coulomb friction [N] >= 0, delta [m] > 0."""
    n = as_int("n", n)
    w = _w0(T, f0, w0, n)
    out = ffi.new("double *")
    perr = new_param_error()
    check(lib.mw_noise_free_mass(as_float("c", c), as_float("delta", delta), as_float("T", T), w, n,
                                 out, perr), "noise_free_mass", perr)
    return float(out[0])
