# SPDX-License-Identifier: BSD-3-Clause
"""Time-domain identification of mass, damping and Coulomb friction, Sec.
VII-C, eqs. (41)-(43): f = m x'' + b x' + c sgn(x') by l2 (least squares,
LAPACKE) or l1 (iteratively reweighted least squares); and the C CSV reader
behind ``mwidth identify FILE.csv``. SI units."""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Optional, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .errors import MwError, as_array, as_float, as_int, check, new_param_error


@dataclass(frozen=True)
class Identified:
    """m [kg], b [N*s/m], c [N] (0 when not fitted), rms residual [N], rows used,
    IRLS iterations, and the objective ('l2' or 'l1')."""
    m: float
    b: float
    c: float
    residual_rms: float
    rows: int
    iterations: int
    objective: str

    def as_dict(self) -> dict[str, float]:
        return {"m": self.m, "b": self.b, "c": self.c}


def identify(F_e: ArrayLike, x: ArrayLike, *, T: float = 1e-3, objective: str = "l2",
             friction: bool = True, f_smooth: Optional[float] = 20.0,
             v_min: Optional[float] = None, max_iter: int = 2000, tol: float = 1e-8,
             c_known: float = 0.0, force_sampling: str = "zoh") -> Identified:
    """Fit f = m x'' + b x' (+ c sgn x') to a force and position record (identify.h).

    Parameters
    ----------
    F_e : array_like
        External force [N], one per sample.
    x : array_like
        Positions [m], as many as `F_e`.
    T : float, default 1e-3
        Sample period [s], 1e-6..1.
    objective : {"l2", "l1"}, default "l2"
        Least squares (eq. 42) or least absolute deviations by IRLS (eq. 43).
    friction : bool, default True
        Fit c too; False fits eq. (41) only.
    f_smooth : float or None, default 20.0
        Cut-off [Hz] of the zero-phase low-pass applied before
        differentiating, from 1e-4/(2 pi T) to below 1/(2 T) (None or 0:
        none).
    v_min : float, optional
        Samples slower than this [m/s] (>= 0) are dropped, where static
        friction may hold; default 5 % of the rms velocity.
    max_iter : int, default 2000
        Most IRLS iterations (l1), 1..10000.
    tol : float, default 1e-8
        Relative convergence tolerance of the IRLS, in (0, 1].
    c_known : float, default 0.0
        A known Coulomb friction [N], >= 0, subtracted before the fit.
    force_sampling : {"zoh", "instant"}, default "zoh"
        'zoh' when F_e[k] is held over each sample (a commanded force, the
        simulator's F_e), 'instant' when F_e[k] is a force sensor read at
        t_k; fitting instant data as 'zoh' shifts the force half a sample:
        c 1-20 % high, b up to 10 % low on chirps to 5-20 Hz (identify.h).

    Returns
    -------
    Identified
        m [kg], b [N*s/m], c [N], the rms residual [N], rows used, IRLS
        iterations and the objective.

    Raises
    ------
    ValueError
        The lengths differ, an option is unknown or out of range, or the
        regressors are rank-deficient (the record does not move).
    MwError
        The l1 iteration did not converge in `max_iter`.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> r = mwidth.simulate(mwidth.device("phantom-l2"), ctl, duration=5.0,
    ...                     excitation=mwidth.Chirp(0.5, 5.0, 5.0, 0.5))
    >>> fit = mwidth.identify(r.F_e, r.x, T=1e-3)
    >>> round(fit.m, 3), round(fit.b, 2), round(fit.c, 2)
    (0.095, 0.13, 0.11)
    """
    f = np.ascontiguousarray(as_array("F_e", F_e)).ravel()
    xa = np.ascontiguousarray(as_array("x", x)).ravel()
    if f.size != xa.size:
        raise ValueError(f"F_e and x must have the same length, got {f.size} and {xa.size}")
    if objective not in ("l2", "l1"):
        raise ValueError(f"objective must be 'l2' or 'l1', got {objective!r}")
    if force_sampling not in ("zoh", "instant"):
        raise ValueError(f"force_sampling must be 'zoh' or 'instant', got {force_sampling!r}")
    cfg = ffi.new("mw_ident_config *")
    lib.mw_ident_config_default(cfg)
    cfg.T = as_float("T", T)
    cfg.objective = lib.MW_ID_L2 if objective == "l2" else lib.MW_ID_L1
    cfg.friction = 1 if friction else 0
    cfg.f_smooth = 0.0 if not f_smooth else as_float("f_smooth", f_smooth)
    if v_min is None:
        v = np.diff(xa) / cfg.T if xa.size > 1 else np.zeros(1)
        v_min = 0.05 * float(np.sqrt(np.mean(v**2))) if np.all(np.isfinite(v)) else 0.0
    cfg.v_min = as_float("v_min", v_min)
    cfg.max_iter = as_int("max_iter", max_iter)
    cfg.tol = as_float("tol", tol)
    cfg.c_known = as_float("c_known", c_known)
    cfg.force_sampling = lib.MW_ID_FORCE_ZOH if force_sampling == "zoh" else lib.MW_ID_FORCE_INSTANT
    res = ffi.new("mw_ident_result *")
    perr = new_param_error()
    rc = lib.mw_identify(cfg, ffi.from_buffer("double[]", f), ffi.from_buffer("double[]", xa),
                         f.size, res, perr)
    if rc == lib.MW_ENOCONV:
        raise MwError(rc, f"identify: l1 iteration did not converge in {max_iter} iterations "
                          f"(last m = {res.m}, b = {res.b}, c = {res.c})")
    if rc == lib.MW_ERANGE:
        raise ValueError("identify: the regressors are rank-deficient (does the record move?)")
    check(rc, "identify", perr)
    return Identified(float(res.m), float(res.b), float(res.c), float(res.residual_rms),
                      int(res.rows), int(res.iterations), objective)


def parse_csv(data: Union[bytes, str]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(t [s], F_e [N], x [m]) from CSV text, parsed in C (mw_csv_parse): a header
    naming t, x and F_e (or f, F, F_ext), or columns t, F_e, x; '#' comments."""
    buf = data.encode() if isinstance(data, str) else bytes(data)
    rows = ffi.new("size_t *")
    bad = ffi.new("size_t *")
    rc = lib.mw_csv_parse(buf, len(buf), ffi.NULL, ffi.NULL, ffi.NULL, 0, rows, bad)
    if rc == lib.MW_EPROTO:
        raise ValueError(f"CSV line {bad[0]}: expected numbers in columns t, F_e, x "
                         f"(or a first-line header naming them)")
    n = int(rows[0])
    t, f, x = np.empty(n), np.empty(n), np.empty(n)
    rc = lib.mw_csv_parse(buf, len(buf), ffi.from_buffer("double[]", t, require_writable=True),
                          ffi.from_buffer("double[]", f, require_writable=True),
                          ffi.from_buffer("double[]", x, require_writable=True), n, rows, bad)
    check(rc, "parse_csv")
    return t, f, x


def sample_period(t: ArrayLike) -> float:
    """T [s] of a uniformly sampled time column (ValueError if not uniform)."""
    ta = np.ascontiguousarray(as_array("t", t)).ravel()
    out = ffi.new("double *")
    if lib.mw_sample_period(ffi.from_buffer("double[]", ta), ta.size, out) != 0:
        raise ValueError("t must have at least 2 uniformly spaced increasing samples")
    return float(out[0])


def identify_csv(path: Union[str, os.PathLike], **kw) -> Identified:
    """Run `identify` on a CSV file of columns t, F_e, x (T taken from t).

    Parameters
    ----------
    path : str or os.PathLike
        The file: a header naming t, x and F_e (or f, F, F_ext), or columns
        t [s], F_e [N], x [m]; '#' comments; t uniformly sampled.
    **kw
        The keywords of `identify` but `T`.

    Returns
    -------
    Identified
        As `identify`.

    Raises
    ------
    ValueError
        A line is not numbers, t is not uniform, or as `identify`.
    OSError
        The file cannot be read.

    Examples
    --------
    >>> import os, tempfile
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> r = mwidth.simulate(mwidth.device("phantom-l2"), ctl, duration=5.0,
    ...                     excitation=mwidth.Chirp(0.5, 5.0, 5.0, 0.5))
    >>> with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
    ...     np.savetxt(f, np.column_stack([r.t, r.F_e, r.x]), header="t,F_e,x", delimiter=",", comments="")
    >>> round(mwidth.identify_csv(f.name).m, 3)
    0.095
    >>> os.remove(f.name)
    """
    with open(path, "rb") as fh:
        t, f, x = parse_csv(fh.read())
    return identify(f, x, T=sample_period(t), **kw)
