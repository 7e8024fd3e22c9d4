# SPDX-License-Identifier: BSD-3-Clause
"""Multi-DOF devices (mdof.h): the M-Width loop of an n-DOF device linearised
at one configuration q. A Cartesian virtual mass M_v = mu P (P the identity
by default) is rendered by tau = -J^T M_v (D H z^-k)(J q_q); the analyses give
the range of the scalar mu [kg]. Joint quantities are SI for their kind
(rad, N m, kg m^2 for revolute joints); Cartesian ones are m, N, kg.

``MdofDevice`` holds the kinematics and dynamics behind one interface: three
callables ``fk(q) -> x``, ``jacobian(q) -> J`` (m x n) and ``mass_matrix(q)
-> M`` (n x n), plus joint damping, Coulomb friction and encoder resolution.
``MdofDevice.at(q, env)`` gives the C model (``MdofModel``) the analyses take.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .controller import Controller
from .errors import check, new_param_error
from .presets import Environment
from .stability import Bounds, METHODS
from .passivity import Passivity

__all__ = ["MdofDevice", "MdofModel", "mdof_stability_bounds", "mdof_closed_loop_radius",
           "mdof_passivity_bounds", "mdof_noise_free", "mdof_weakest_direction",
           "mdof_loop_eigs", "MAX_DOF"]

MAX_DOF = 6


def _mat(a: ArrayLike, shape: tuple[int, int], name: str) -> NDArray[np.float64]:
    x = np.asarray(a, dtype=float)
    if x.ndim == 0:
        x = x * np.eye(shape[0]) if shape[0] == shape[1] else np.full(shape, float(x))
    if x.ndim == 1 and shape[0] == shape[1] and x.shape[0] == shape[0]:
        x = np.diag(x)
    if x.shape != shape:
        raise ValueError(f"{name} must be {shape[0]} x {shape[1]}, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite")
    return x


def _vec(a: ArrayLike, n: int, name: str) -> NDArray[np.float64]:
    x = np.broadcast_to(np.asarray(a, dtype=float), (n,)).copy() if np.ndim(a) == 0 else np.asarray(a, dtype=float)
    if x.shape != (n,):
        raise ValueError(f"{name} must have {n} elements, got shape {x.shape}")
    return x


@dataclass(frozen=True)
class MdofModel:
    """The loop at one configuration: M (n x n), B (n x n), c (n), delta (n),
    J (m x n), Me, Be, Ke, P (m x m). Matrices may be given as scalars
    (times the identity) or diagonals."""
    M: Any
    J: Any
    B: Any = 0.0
    c: Any = 0.0
    delta: Any = 1e-6
    Me: Any = 0.0
    Be: Any = 0.0
    Ke: Any = 0.0
    P: Any = None

    @property
    def n(self) -> int:
        return int(np.atleast_2d(np.asarray(self.J, dtype=float)).shape[1])

    @property
    def m(self) -> int:
        return int(np.atleast_2d(np.asarray(self.J, dtype=float)).shape[0])

    @staticmethod
    def with_env(M: ArrayLike, J: ArrayLike, env: Optional[Environment] = None, **kw: Any) -> "MdofModel":
        """The model with the 1-DOF environment on every Cartesian axis."""
        e = env or Environment()
        return MdofModel(M=M, J=J, Me=e.me, Be=e.be, Ke=e.ke, **kw)

    def to_c(self) -> Any:
        n, m = self.n, self.m
        if not (1 <= n <= MAX_DOF and 1 <= m <= MAX_DOF):
            raise ValueError(f"J must be m x n with 1 <= m, n <= {MAX_DOF}, got {m} x {n}")
        md = ffi.new("mw_mdof_model *")
        perr = new_param_error()
        check(lib.mw_mdof_init(md, n, m, perr), "model", perr)
        J = np.atleast_2d(np.asarray(self.J, dtype=float))
        vals = {"M": _mat(self.M, (n, n), "M"), "B": _mat(self.B, (n, n), "B"),
                "J": _mat(J, (m, n), "J"), "Me": _mat(self.Me, (m, m), "Me"),
                "Be": _mat(self.Be, (m, m), "Be"), "Ke": _mat(self.Ke, (m, m), "Ke"),
                "P": np.eye(m) if self.P is None else _mat(self.P, (m, m), "P")}
        for k, v in vals.items():
            flat = v.ravel()
            arr = getattr(md, k)
            for i, x in enumerate(flat):
                arr[i] = float(x)
        for k, v in (("c", _vec(self.c, n, "c")), ("delta", _vec(self.delta, n, "delta"))):
            arr = getattr(md, k)
            for i, x in enumerate(v):
                arr[i] = float(x)
        check(lib.mw_mdof_check(md, perr), "model", perr)
        return md


def _args(model: MdofModel, controller: Controller) -> tuple[Any, Any]:
    if not isinstance(model, MdofModel):
        raise TypeError(f"model must be an mwidth.MdofModel, got {type(model).__name__}")
    if not isinstance(controller, Controller):
        raise TypeError(f"controller must be an mwidth.Controller, got {type(controller).__name__}")
    return model.to_c(), controller._c_loop()


def mdof_stability_bounds(model: MdofModel, controller: Controller, *, method: str = "default") -> Bounds:
    """The stable range of mu [kg] (M_v = mu P): method "crossings" (the
    characteristic loci; also "default") or "poles" (the closed-loop state
    matrix's spectral radius, bisected)."""
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    md, loop = _args(model, controller)
    out = ffi.new("mw_bounds *")
    perr = new_param_error()
    check(lib.mw_mdof_stability_bounds(md, loop, METHODS[method], out, perr), "mdof_stability_bounds", perr)
    return Bounds(out.M_min, out.M_max, out.omega_star_neg, out.omega_star_pos, "discrete")


def mdof_closed_loop_radius(model: MdofModel, controller: Controller, mu: float) -> float:
    """The spectral radius of the closed-loop state matrix at mu [kg]."""
    md, loop = _args(model, controller)
    r = ffi.new("double *")
    perr = new_param_error()
    check(lib.mw_mdof_closed_loop_radius(md, loop, float(mu), r, ffi.NULL, perr), "mu", perr)
    return float(r[0])


def mdof_loop_eigs(model: MdofModel, controller: Controller, w: float) -> NDArray[np.complex128]:
    """The eigenvalues of the loop matrix at w [rad/s] (mu = -1/lambda is critical where real)."""
    md, loop = _args(model, controller)
    re = ffi.new("double[6]")
    im = ffi.new("double[6]")
    perr = new_param_error()
    check(lib.mw_mdof_loop_eigs(md, loop, float(w), re, im, perr), "w", perr)
    return np.array([complex(re[i], im[i]) for i in range(model.n)])


def mdof_passivity_bounds(model: MdofModel, controller: Controller) -> Passivity:
    """The passive range of mu [kg] (eq. 11 with B - mu R(w) J^T P J >= 0)."""
    md, loop = _args(model, controller)
    out = ffi.new("mw_passivity *")
    perr = new_param_error()
    check(lib.mw_mdof_passivity_bounds(md, loop, out, perr), "mdof_passivity_bounds", perr)
    return Passivity(out.M_min, out.M_max, out.m_width, out.omega_neg, out.omega_pos)


def mdof_noise_free(model: MdofModel, controller: Controller) -> tuple[float, int]:
    """The largest noise-free |mu| [kg] (eq. 37 per joint) and the binding joint (-1: none)."""
    md, loop = _args(model, controller)
    mu = ffi.new("double *")
    j = ffi.new("int *")
    perr = new_param_error()
    check(lib.mw_mdof_noise_free(md, loop, mu, j, perr), "mdof_noise_free", perr)
    return float(mu[0]), int(j[0])


def mdof_weakest_direction(model: MdofModel, controller: Controller) -> tuple[NDArray[np.float64], Bounds]:
    """The Cartesian unit direction u whose M_v = mu u u^T is first unstable, and its bounds."""
    md, loop = _args(model, controller)
    u = ffi.new("double[6]")
    out = ffi.new("mw_bounds *")
    perr = new_param_error()
    check(lib.mw_mdof_weakest_direction(md, loop, u, out, perr), "mdof_weakest_direction", perr)
    return (np.array([u[i] for i in range(model.m)]),
            Bounds(out.M_min, out.M_max, out.omega_star_neg, out.omega_star_pos, "discrete"))


@dataclass(frozen=True)
class MdofDevice:
    """An n-DOF device: fk(q) -> x (m), jacobian(q) -> J (m x n), mass_matrix(q)
    -> M (n x n); B joint damping (n x n, or a scalar / diagonal), c Coulomb
    friction and delta encoder resolution per joint."""
    fk: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    jacobian: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    mass_matrix: Callable[[NDArray[np.float64]], NDArray[np.float64]]
    n_joints: int
    n_cart: int
    B: Any = 0.0
    c: Any = 0.0
    delta: Any = 1e-6
    name: str = "custom"
    q_home: Sequence[float] = field(default_factory=tuple)

    def at(self, q: ArrayLike, env: Optional[Environment] = None, P: Optional[ArrayLike] = None) -> MdofModel:
        """The linearised model at configuration q, in the environment env on every axis."""
        qq = np.asarray(q, dtype=float)
        if qq.shape != (self.n_joints,):
            raise ValueError(f"q must have {self.n_joints} elements, got shape {qq.shape}")
        e = env or Environment()
        return MdofModel(M=np.asarray(self.mass_matrix(qq), dtype=float),
                         J=np.asarray(self.jacobian(qq), dtype=float).reshape(self.n_cart, self.n_joints),
                         B=self.B, c=self.c, delta=self.delta, Me=e.me, Be=e.be, Ke=e.ke, P=P)
