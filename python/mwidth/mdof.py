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
``workspace_map(device, controller)`` runs the analyses over a grid of
configurations on all cores (mw_mdof_map): the stable, passive (eq. 11) and
noise-free (eq. 37) ranges of mu, their intersection and the unstable mode's
direction at each, and the weakest point.

A device of another kind than ``mwidth.Device`` (the 1-DOF presets, which
stay as they are): ``MdofDevice.from_device(d)`` is the 1-DOF device as an
n = m = 1 ``MdofDevice`` (J = 1, M = m), whose analyses give the 1-DOF ones.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable, Optional, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .controller import Controller
from .errors import check, new_param_error
from .presets import Device, Environment
from .stability import Bounds, METHODS
from .passivity import Passivity

__all__ = ["MdofDevice", "MdofModel", "mdof_stability_bounds", "mdof_closed_loop_radius",
           "mdof_passivity_bounds", "mdof_noise_free", "mdof_weakest_direction",
           "mdof_loop_eigs", "MAX_DOF", "WorkspaceMap", "workspace_map", "joint_grid"]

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
    """The n-DOF loop linearised at one configuration (C mw_mdof_model).

    Matrices may be given as scalars (times the identity) or diagonals.

    Parameters
    ----------
    M : array_like
        Joint mass matrix M(q), n x n, symmetric positive definite [kg m^2 or kg].
    J : array_like
        Jacobian dx/dq, m x n [m/rad or 1].
    B : array_like
        Joint damping, n x n, symmetric positive semidefinite [N m s/rad or N s/m].
    c : array_like
        Coulomb friction per joint (n) [N m or N].
    delta : array_like
        Encoder resolution per joint (n), > 0 [rad or m per count].
    Me, Be, Ke : array_like
        Cartesian environment, m x m each [kg], [N s/m], [N/m].
    P : array_like, optional
        Direction matrix of M_v = mu P, m x m symmetric (None: the identity).

    Examples
    --------
    >>> md = mwidth.MdofModel(M=np.diag([0.01, 0.02]), J=np.eye(2) * 0.1, B=1e-3)
    >>> (md.n, md.m)
    (2, 2)
    """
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
        """Number of joints (the columns of J).

        Examples
        --------
        >>> mwidth.MdofModel(M=np.eye(3), J=np.ones((2, 3))).n
        3
        """
        return int(np.atleast_2d(np.asarray(self.J, dtype=float)).shape[1])

    @property
    def m(self) -> int:
        """Number of Cartesian axes (the rows of J).

        Examples
        --------
        >>> mwidth.MdofModel(M=np.eye(3), J=np.ones((2, 3))).m
        2
        """
        return int(np.atleast_2d(np.asarray(self.J, dtype=float)).shape[0])

    @staticmethod
    def with_env(M: ArrayLike, J: ArrayLike, env: Optional[Environment] = None, **kw: Any) -> "MdofModel":
        """The model with the 1-DOF environment on every Cartesian axis.

        Parameters
        ----------
        M : array_like
            Joint mass matrix, n x n [kg m^2 or kg].
        J : array_like
            Jacobian, m x n [m/rad or 1].
        env : mwidth.Environment, optional
            me, be, ke on each axis (None: no environment).
        **kw
            The other fields of MdofModel (B, c, delta, P).

        Returns
        -------
        MdofModel
            The model, Me = me I, Be = be I, Ke = ke I.

        Examples
        --------
        >>> md = mwidth.MdofModel.with_env(M=0.1, J=1.0, env=mwidth.Environment(0.2, 5.0, 500.0), B=0.1)
        >>> float(md.Ke)
        500.0
        """
        e = env or Environment()
        return MdofModel(M=M, J=J, Me=e.me, Be=e.be, Ke=e.ke, **kw)

    def to_c(self) -> Any:
        """The C mw_mdof_model, checked.

        Returns
        -------
        cdata
            An ``mw_mdof_model *`` (ValueError naming a field out of its range).

        Examples
        --------
        >>> int(mwidth.MdofModel(M=0.1, J=1.0).to_c().n)
        1
        """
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
    """An n-DOF device: its kinematics and dynamics behind three callables.

    Parameters
    ----------
    fk : callable
        fk(q) -> x, the handle's position (m) [m] at the joints q (n) [rad or m].
    jacobian : callable
        jacobian(q) -> J, dx/dq (m x n).
    mass_matrix : callable
        mass_matrix(q) -> M, the joint mass matrix (n x n) [kg m^2 or kg].
    n_joints : int
        Number of joints n, 1..6.
    n_cart : int
        Number of Cartesian axes m, 1..6.
    B : array_like
        Joint damping (n x n, or a scalar or diagonal) [N m s/rad or N s/m].
    c : array_like
        Coulomb friction per joint [N m or N].
    delta : array_like
        Encoder resolution per joint [rad or m per count].
    name : str
        A name for answers and figures.
    q_home : sequence of float
        A home configuration [rad or m].
    q_range : sequence of (float, float), optional
        A (lo, hi) per joint: the grid of the workspace map.
    batch : callable, optional
        batch(Q (N, n)) -> (x (N, m), J (N, m, n), M (N, n, n)), the map's fast
        path; without it the three callables are called per configuration.
    axes : sequence of str, optional
        Names of the m Cartesian axes.

    Examples
    --------
    >>> d = mwidth.MdofDevice(fk=lambda q: 0.1 * q, jacobian=lambda q: 0.1 * np.eye(2),
    ...                       mass_matrix=lambda q: np.diag([0.01, 0.02]), n_joints=2, n_cart=2, B=1e-3)
    >>> d.at([0.0, 0.0]).m
    2
    """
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
    q_range: Optional[Sequence[tuple[float, float]]] = None
    batch: Optional[Callable[[NDArray[np.float64]], tuple[NDArray, NDArray, NDArray]]] = None
    axes: Optional[Sequence[str]] = None

    def __post_init__(self) -> None:
        for nm in ("fk", "jacobian", "mass_matrix"):
            if not callable(getattr(self, nm)):
                raise TypeError(f"{nm} must be callable, got {type(getattr(self, nm)).__name__}")
        for nm in ("n_joints", "n_cart"):
            v = getattr(self, nm)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool):
                raise TypeError(f"{nm} must be an int, got {type(v).__name__}")
            if not 1 <= v <= MAX_DOF:
                raise ValueError(f"{nm} must be in [1, {MAX_DOF}], got {v}")
        if self.q_range is not None:
            r = np.asarray(self.q_range, dtype=float)
            if r.shape != (self.n_joints, 2) or not np.all(np.isfinite(r)) or np.any(r[:, 1] < r[:, 0]):
                raise ValueError(f"q_range must be {self.n_joints} finite (lo, hi) pairs with lo <= hi, "
                                 f"got {self.q_range!r}")

    @staticmethod
    def from_device(d: Device) -> "MdofDevice":
        """The 1-DOF device as an n = m = 1 MdofDevice.

        Parameters
        ----------
        d : mwidth.Device
            The device: J = 1, M = m [kg], B = b, c and delta as given.

        Returns
        -------
        MdofDevice
            The prismatic one-joint device, the 1-DOF analyses' units.

        Examples
        --------
        >>> mwidth.MdofDevice.from_device(mwidth.device("phantom-l2")).n_joints
        1
        """
        if not isinstance(d, Device):
            raise TypeError(f"d must be an mwidth.Device, got {type(d).__name__}")
        return MdofDevice(fk=lambda q: np.asarray(q, dtype=float).copy(),
                          jacobian=lambda q: np.ones((1, 1)),
                          mass_matrix=lambda q: np.full((1, 1), float(d.m)),
                          n_joints=1, n_cart=1, B=d.b, c=d.c, delta=d.delta, name="1-dof",
                          q_home=(0.0,), q_range=((0.0, 0.0),))

    def at(self, q: ArrayLike, env: Optional[Environment] = None, P: Optional[ArrayLike] = None) -> MdofModel:
        """The linearised model at configuration q.

        Parameters
        ----------
        q : array_like
            The configuration (n) [rad or m].
        env : mwidth.Environment, optional
            The environment on every Cartesian axis (None: none).
        P : array_like, optional
            Direction matrix of M_v = mu P (None: the identity).

        Returns
        -------
        MdofModel
            M(q), J(q), the device's B, c, delta and the environment.

        Examples
        --------
        >>> md = mwidth.mdof_device("pantograph").at([1.0, 2.1])
        >>> md.M.shape
        (2, 2)
        """
        qq = np.asarray(q, dtype=float)
        if qq.shape != (self.n_joints,):
            raise ValueError(f"q must have {self.n_joints} elements, got shape {qq.shape}")
        e = env or Environment()
        return MdofModel(M=np.asarray(self.mass_matrix(qq), dtype=float),
                         J=np.asarray(self.jacobian(qq), dtype=float).reshape(self.n_cart, self.n_joints),
                         B=self.B, c=self.c, delta=self.delta, Me=e.me, Be=e.be, Ke=e.ke, P=P)

    def evaluate(self, Q: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The kinematics and dynamics at many configurations.

        Parameters
        ----------
        Q : array_like
            Configurations, N x n [rad or m].

        Returns
        -------
        tuple of ndarray
            x (N, m) [m], J (N, m, n), M (N, n, n): batch when given, else
            the three callables per configuration.

        Examples
        --------
        >>> x, J, M = mwidth.mdof_device("phantom-3dof").evaluate(np.zeros((4, 3)))
        >>> J.shape
        (4, 3, 3)
        """
        QQ = np.atleast_2d(np.asarray(Q, dtype=float))
        if QQ.ndim != 2 or QQ.shape[1] != self.n_joints:
            raise ValueError(f"Q must have shape (N, {self.n_joints}), got {np.shape(Q)}")
        n, m, N = self.n_joints, self.n_cart, QQ.shape[0]
        if self.batch is not None:
            x, J, M = self.batch(QQ)
        else:
            x = np.array([np.asarray(self.fk(q), dtype=float).reshape(m) for q in QQ]).reshape(N, m)
            J = np.array([np.asarray(self.jacobian(q), dtype=float).reshape(m, n) for q in QQ]).reshape(N, m, n)
            M = np.array([np.asarray(self.mass_matrix(q), dtype=float).reshape(n, n) for q in QQ]).reshape(N, n, n)
        return (np.asarray(x, dtype=float).reshape(N, m), np.asarray(J, dtype=float).reshape(N, m, n),
                np.asarray(M, dtype=float).reshape(N, n, n))


def _struct_dtype(ctype: str, fields: dict[str, tuple[str, int]]) -> np.dtype:
    """A numpy dtype laid out as the C struct (offsets from the compiler)."""
    names, formats, offsets = [], [], []
    for f, (fmt, cnt) in fields.items():
        names.append(f)
        formats.append((fmt, cnt) if cnt > 1 else fmt)
        offsets.append(ffi.offsetof(ctype, f))
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": ffi.sizeof(ctype)})


_MODEL_FIELDS = {"n": ("i4", 1), "m": ("i4", 1), "M": ("f8", 36), "B": ("f8", 36), "c": ("f8", 6),
                 "delta": ("f8", 6), "J": ("f8", 36), "Me": ("f8", 36), "Be": ("f8", 36),
                 "Ke": ("f8", 36), "P": ("f8", 36)}


def _pad(a: NDArray, r: int, c: int) -> NDArray:
    """(N, r, c) row-major into the first r*c of 36 doubles per row."""
    out = np.zeros((a.shape[0], 36))
    out[:, : r * c] = a.reshape(a.shape[0], r * c)
    return out


def _models_c(J: NDArray, M: NDArray, dev: MdofDevice, env: Environment, P: Optional[ArrayLike]) -> Any:
    """An mw_mdof_model[N] filled by numpy (one copy), for mw_mdof_map."""
    N, m, n = J.shape
    arr = ffi.new("mw_mdof_model[]", max(N, 1))
    dt = _struct_dtype("mw_mdof_model", _MODEL_FIELDS)
    v = np.frombuffer(ffi.buffer(arr), dtype=dt, count=max(N, 1))
    v["n"] = n
    v["m"] = m
    if N:
        v["M"] = _pad(M, n, n)
        v["J"] = _pad(J, m, n)
        v["B"] = _pad(np.broadcast_to(_mat(dev.B, (n, n), "B"), (N, n, n)), n, n)
        v["c"][:, :n] = _vec(dev.c, n, "c")
        v["delta"][:, :n] = _vec(dev.delta, n, "delta")
        for k, val in (("Me", env.me), ("Be", env.be), ("Ke", env.ke)):
            v[k] = _pad(np.broadcast_to(float(val) * np.eye(m), (N, m, m)), m, m)
        Pm = np.eye(m) if P is None else _mat(P, (m, m), "P")
        v["P"] = _pad(np.broadcast_to(Pm, (N, m, m)), m, m)
    return arr


def joint_grid(device: MdofDevice, grid: int = 50, q_range: Optional[Sequence[tuple[float, float]]] = None,
               fixed: Optional[dict[int, float]] = None) -> tuple[NDArray[np.float64], tuple[int, int], tuple[int, int]]:
    """The map's configurations: a grid x grid lattice over two joints (the
    last two for n >= 3; both for n = 2), the others at fixed (joint index ->
    value; default the middle of its range, q1 = 0 for the Phantom: the y-z
    slice). Returns Q (grid*grid, n), the lattice shape and the two joints."""
    if not isinstance(grid, (int, np.integer)) or isinstance(grid, bool):
        raise TypeError(f"grid must be an int, got {type(grid).__name__}")
    if not 2 <= grid <= 1000:
        raise ValueError(f"grid must be in [2, 1000] points per side, got {grid}")
    rng = q_range if q_range is not None else device.q_range
    if rng is None:
        raise ValueError("q_range must be given for a device without one (a (lo, hi) per joint)")
    r = np.asarray(rng, dtype=float)
    n = device.n_joints
    if r.shape != (n, 2) or not np.all(np.isfinite(r)) or np.any(r[:, 1] < r[:, 0]):
        raise ValueError(f"q_range must be {n} finite (lo, hi) pairs with lo <= hi, got {rng!r}")
    ja, jb = (0, 1) if n == 2 else ((0, 0) if n == 1 else (n - 2, n - 1))
    base = 0.5 * (r[:, 0] + r[:, 1])
    for k, val in (fixed or {}).items():
        if not 0 <= k < n:
            raise ValueError(f"fixed joint must be in [0, {n - 1}], got {k}")
        base[k] = float(val)
    a = np.linspace(r[ja, 0], r[ja, 1], grid)
    b = np.linspace(r[jb, 0], r[jb, 1], grid) if n > 1 else np.zeros(1)
    A, Bm = np.meshgrid(a, b, indexing="ij")
    Q = np.tile(base, (A.size, 1))
    Q[:, ja] = A.ravel()
    if n > 1:
        Q[:, jb] = Bm.ravel()
    return Q, (grid, grid if n > 1 else 1), (ja, jb)


@dataclass(frozen=True)
class WorkspaceMap:
    """The workspace map over a lattice of configurations (workspace_map).

    Arrays have the lattice's shape; masses are [kg].

    Parameters
    ----------
    device : str
        The device's name.
    q, x : ndarray
        Configurations (..., n) [rad or m] and handle positions (..., m) [m].
    M_min, M_max : ndarray
        The stable range of mu (M_v = mu P).
    P_min, P_max : ndarray
        The passive range of mu (eq. 11).
    noise_free : ndarray
        The noise-free |mu| (eq. 37 per joint).
    noise_joint : ndarray
        The joint that binds it (-1: none).
    G_min, G_max : ndarray
        The guaranteed range: stable, passive and noise-free at once.
    u : ndarray
        Unit Cartesian direction (..., m) of the mode unstable at M_max.
    valid : ndarray
        The configurations the device evaluated (finite, M positive definite).
    joints : tuple of int
        The two joints of the lattice.
    threads : int
        Threads that ran.
    seconds : float
        Wall time of the map [s].
    u_least : ndarray, optional
        At the weakest configuration, the rank-one direction of least margin.
    M_least : float
        Its M_max [kg].

    Examples
    --------
    >>> w = mwidth.workspace_map(mwidth.mdof_device("pantograph"), mwidth.Controller(1e-3), grid=2)
    >>> w.G_max.shape
    (2, 2)
    """
    device: str
    q: NDArray[np.float64]
    x: NDArray[np.float64]
    M_min: NDArray[np.float64]
    M_max: NDArray[np.float64]
    P_min: NDArray[np.float64]
    P_max: NDArray[np.float64]
    noise_free: NDArray[np.float64]
    noise_joint: NDArray[np.int64]
    G_min: NDArray[np.float64]
    G_max: NDArray[np.float64]
    u: NDArray[np.float64]
    valid: NDArray[np.bool_]
    joints: tuple[int, int]
    threads: int
    seconds: float
    u_least: Optional[NDArray[np.float64]] = None
    M_least: float = float("nan")

    @property
    def weakest(self) -> dict[str, Any]:
        """The configuration of the smallest guaranteed M_max and its answers.

        Examples
        --------
        >>> w = mwidth.workspace_map(mwidth.mdof_device("pantograph"), mwidth.Controller(1e-3), grid=2)
        >>> sorted(w.weakest)[:3]
        ['G_max', 'G_min', 'M_least']
        """
        g = np.where(self.valid, self.G_max, np.inf)
        i = np.unravel_index(int(np.argmin(g)), g.shape)
        return {"index": [int(k) for k in i], "q": self.q[i].tolist(), "x": self.x[i].tolist(),
                "G_min": float(self.G_min[i]), "G_max": float(self.G_max[i]),
                "M_min": float(self.M_min[i]), "M_max": float(self.M_max[i]),
                "P_min": float(self.P_min[i]), "P_max": float(self.P_max[i]),
                "noise_free": float(self.noise_free[i]), "noise_joint": int(self.noise_joint[i]),
                "u": self.u[i].tolist(),
                "u_least": None if self.u_least is None else self.u_least.tolist(), "M_least": self.M_least}


_POINT_DTYPE: Optional[np.dtype] = None


def _point_dtype() -> np.dtype:
    global _POINT_DTYPE
    if _POINT_DTYPE is None:
        ob = ffi.offsetof("mw_mdof_map_point", "stable")
        op = ffi.offsetof("mw_mdof_map_point", "passive")
        names = ["M_min", "M_max", "w_neg", "w_pos", "P_min", "P_max", "noise_free", "noise_joint",
                 "G_min", "G_max", "u"]
        formats = ["f8"] * 7 + ["i4", "f8", "f8", ("f8", MAX_DOF)]
        offsets = [ob + ffi.offsetof("mw_bounds", "M_min"), ob + ffi.offsetof("mw_bounds", "M_max"),
                   ob + ffi.offsetof("mw_bounds", "omega_star_neg"), ob + ffi.offsetof("mw_bounds", "omega_star_pos"),
                   op + ffi.offsetof("mw_passivity", "M_min"), op + ffi.offsetof("mw_passivity", "M_max"),
                   ffi.offsetof("mw_mdof_map_point", "noise_free"), ffi.offsetof("mw_mdof_map_point", "noise_joint"),
                   ffi.offsetof("mw_mdof_map_point", "M_min"), ffi.offsetof("mw_mdof_map_point", "M_max"),
                   ffi.offsetof("mw_mdof_map_point", "u")]
        _POINT_DTYPE = np.dtype({"names": names, "formats": formats, "offsets": offsets,
                                 "itemsize": ffi.sizeof("mw_mdof_map_point")})
    return _POINT_DTYPE


def workspace_map(device: MdofDevice, controller: Controller, env: Optional[Environment] = None, *,
                  grid: int = 50, q_range: Optional[Sequence[tuple[float, float]]] = None,
                  fixed: Optional[dict[int, float]] = None, P: Optional[ArrayLike] = None,
                  points: int = 0, threads: int = 0, least: bool = True) -> WorkspaceMap:
    """The workspace map of a device under a controller, on all cores.

    Over a grid x grid lattice of configurations (joint_grid), mw_mdof_map
    gives the stable, passive and noise-free ranges of mu (M_v = mu P), their
    intersection and the unstable mode's direction. Configurations where M is
    not symmetric positive definite or J not finite are invalid (NaN).

    Parameters
    ----------
    device : MdofDevice
        The device.
    controller : mwidth.Controller
        T, filter and delay.
    env : mwidth.Environment, optional
        The environment on every Cartesian axis.
    grid : int
        Configurations per side, 2..1000.
    q_range : sequence of (float, float), optional
        A (lo, hi) per joint (default the device's).
    fixed : dict, optional
        Joint index -> value for the joints not gridded.
    P : array_like, optional
        Direction matrix (None: the identity).
    points : int
        The loci's frequencies: 0 (4096, the single analysis bit for bit) or 64..65536.
    threads : int
        0: one per core; k: at most k.
    least : bool
        Also the rank-one direction of least margin at the weakest configuration.

    Returns
    -------
    WorkspaceMap
        The map and its weakest configuration.

    Examples
    --------
    >>> w = mwidth.workspace_map(mwidth.mdof_device("pantograph"), mwidth.Controller(1e-3), grid=2)
    >>> bool(np.all(w.G_max <= w.M_max))
    True
    """
    import time
    if not isinstance(device, MdofDevice):
        raise TypeError(f"device must be an mwidth.mdof.MdofDevice, got {type(device).__name__}")
    if not isinstance(controller, Controller):
        raise TypeError(f"controller must be an mwidth.Controller, got {type(controller).__name__}")
    if env is not None and not isinstance(env, Environment):
        raise TypeError(f"env must be an mwidth.Environment, got {type(env).__name__}")
    for nm, v in (("points", points), ("threads", threads)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool):
            raise TypeError(f"{nm} must be an int, got {type(v).__name__}")
    if points != 0 and not 64 <= points <= 65536:
        raise ValueError(f"points must be 0 (4096) or in [64, 65536] frequencies, got {points}")
    if not 0 <= threads <= 256:
        raise ValueError(f"threads must be in [0, 256] (0: one per core), got {threads}")
    e = env or Environment()
    t0 = time.perf_counter()
    Q, shape, joints = joint_grid(device, grid, q_range, fixed)
    x, J, M = device.evaluate(Q)
    Ms = 0.5 * (M + np.swapaxes(M, 1, 2))
    finite = np.all(np.isfinite(J.reshape(len(Q), -1)), axis=1) & np.all(np.isfinite(M.reshape(len(Q), -1)), axis=1)
    ok = finite.copy()
    if np.any(finite):
        ev = np.full(len(Q), -1.0)
        ev[finite] = np.linalg.eigvalsh(Ms[finite])[:, 0]
        ok &= ev > 0
        ok &= np.all(np.abs(M - Ms) <= 1e-12 * np.abs(M).max(axis=(1, 2), keepdims=True), axis=(1, 2))
    idx = np.flatnonzero(ok)
    arr = _models_c(J[idx], Ms[idx], device, e, P)
    out = ffi.new("mw_mdof_map_point[]", max(len(idx), 1))
    index = ffi.new("size_t *")
    used = ffi.new("int *")
    perr = new_param_error()
    check(lib.mw_mdof_map(arr, len(idx), controller._c_loop(), points, threads, out, index, used, perr),
          "workspace_map", perr)
    r = np.frombuffer(ffi.buffer(out), dtype=_point_dtype(), count=max(len(idx), 1))[: len(idx)]
    m = device.n_cart

    def full(name: str, fill: float = np.nan) -> NDArray:
        a = np.full(len(Q), fill)
        a[idx] = r[name]
        return a.reshape(shape)

    u = np.full((len(Q), m), np.nan)
    u[idx] = r["u"][:, :m]
    nj = np.full(len(Q), -1, dtype=np.int64)
    nj[idx] = r["noise_joint"]
    wm = WorkspaceMap(device=device.name, q=Q.reshape(shape + (device.n_joints,)), x=x.reshape(shape + (m,)),
                        M_min=full("M_min"), M_max=full("M_max"), P_min=full("P_min"), P_max=full("P_max"),
                        noise_free=full("noise_free"), noise_joint=nj.reshape(shape), G_min=full("G_min"),
                        G_max=full("G_max"), u=u.reshape(shape + (m,)), valid=ok.reshape(shape),
                        joints=joints, threads=int(used[0]), seconds=time.perf_counter() - t0)
    if least and len(idx):
        wk = wm.weakest
        u_l, b_l = mdof_weakest_direction(device.at(np.asarray(wk["q"]), e, P), controller)
        wm = replace(wm, u_least=u_l, M_least=b_l.M_max, seconds=time.perf_counter() - t0)
    return wm
