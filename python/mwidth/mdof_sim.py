# SPDX-License-Identifier: BSD-3-Clause
"""Closed-loop simulation of a nonlinear n-DOF device (mdof_sim.h): the
device's M(q), Coriolis and centrifugal torque, joint damping, regularised
Coulomb friction and quantized encoders, integrated by RK4 with substeps,
with the library's n-axis law (law_n.h: F = M H D x per Cartesian channel on
x = fk(q_q), tau = J(q_q)^T F) held over each period, after a delay.

``sim_device(name, **params)`` gives a device the C simulator evaluates:
"planar2" (a 2-link arm for tests), "pantograph", "phantom-3dof" (the mass
matrix of Cavusoglu et al. 2002, Coriolis terms from its Christoffel symbols)
and "phantom-3dof-lumped" (``mdof_devices``' models, same parameters and
defaults; the Phantom's link inertias as flat keywords), or "custom"
with Python callables ``mass(q)``, ``bias(q, qd)``, ``jacobian(q)``,
``fk(q)`` called back from C (slow; for trying a device out), and
``sim_device_from(mdof_device)`` any ``mwidth.MdofDevice`` that way.
Units: rad, rad/s, N m, kg m^2 at the joints; m, N, kg at the handle.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .controller import Controller
from .errors import as_float, as_int, check, new_param_error

__all__ = ["SimDevice", "sim_device", "sim_device_from", "MdofSimResult", "mdof_simulate", "SIM_DEVICES"]

_PARAMS = {
    "planar2": ("mw_mdof_planar2", lib.mw_mdof_planar2_default, lib.mw_mdof_dev_planar2, 2, 2),
    "pantograph": ("mw_mdof_pantograph", lib.mw_mdof_pantograph_default, lib.mw_mdof_dev_pantograph, 2, 2),
    "phantom-3dof": ("mw_mdof_phantom", lib.mw_mdof_phantom_default, lib.mw_mdof_dev_phantom, 3, 3),
    "phantom-3dof-lumped": ("mw_mdof_phantom_lumped", lib.mw_mdof_phantom_lumped_default,
                            lib.mw_mdof_dev_phantom_lumped, 3, 3),
}
SIM_DEVICES = tuple(_PARAMS) + ("custom",)
_FIELDS = {
    "planar2": ("l1", "l2", "m1", "m2", "m_handle", "rotor"),
    "pantograph": ("a1", "a2", "a3", "a4", "a5", "m_prox", "m_dist", "m_handle", "rotor"),
    "phantom-3dof": ("l1", "l2", "l3", "ma", "mc", "Iaxx", "Iayy", "Iazz", "Icxx", "Icyy", "Iczz",
                     "Ibexx", "Ibeyy", "Ibezz", "Idfxx", "Idfyy", "Idfzz", "Ibaseyy", "rotor"),
    "phantom-3dof-lumped": ("l1", "l2", "m1", "m2", "m_handle", "rotor"),
}


class SimDevice:
    """A device table of mdof_sim.h and the memory it points to. Its
    ``mass_matrix(q)``, ``bias(q, qd)`` (C(q, qd) qd), ``jacobian(q)`` and
    ``fk(q)`` evaluate the C functions the simulator integrates."""

    def __init__(self, name: str, **params: Any) -> None:
        if name not in SIM_DEVICES:
            raise ValueError(f"device must be one of {', '.join(SIM_DEVICES)}, got {name!r}")
        self.name = name
        self._keep: list[Any] = []
        self.dev = ffi.new("mw_mdof_dev *")
        if name == "custom":
            self._custom(**params)
            return
        ctype, default, make, _, _ = _PARAMS[name]
        self._p = ffi.new(ctype + " *")
        default(self._p)
        for k, v in params.items():
            if k not in _FIELDS[name]:
                raise ValueError(f"{name} has no parameter {k!r} (it has {', '.join(_FIELDS[name])})")
            if k == "rotor" and name != "pantograph":
                vals = np.broadcast_to(np.asarray(v, dtype=float), (len(self._p.rotor),))
                for i, x in enumerate(vals):
                    self._p.rotor[i] = float(x)
            else:
                setattr(self._p, k, as_float(k, v))
        perr = new_param_error()
        check(make(self.dev, self._p, perr), name, perr)

    def _custom(self, *, n: int, m: int, mass: Callable, bias: Callable, jacobian: Callable,
                fk: Callable) -> None:
        n, m = as_int("n", n), as_int("m", m)
        if not (1 <= n <= 6 and 1 <= m <= 6):
            raise ValueError(f"n and m must be 1..6, got {n}, {m}")

        def wrap(fn: Callable, shape: tuple[int, ...], two: bool) -> Any:
            size = int(np.prod(shape))

            def one(ctx: Any, q: Any, out: Any) -> int:
                qa = np.frombuffer(ffi.buffer(q, 8 * n), dtype=np.float64).copy()
                r = np.asarray(fn(qa), dtype=float).reshape(size)
                ffi.memmove(out, r.tobytes(), 8 * size)
                return 0 if np.all(np.isfinite(r)) else int(lib.MW_ERANGE)

            def pair(ctx: Any, q: Any, qd: Any, out: Any) -> int:
                qa = np.frombuffer(ffi.buffer(q, 8 * n), dtype=np.float64).copy()
                va = np.frombuffer(ffi.buffer(qd, 8 * n), dtype=np.float64).copy()
                r = np.asarray(fn(qa, va), dtype=float).reshape(size)
                ffi.memmove(out, r.tobytes(), 8 * size)
                return 0 if np.all(np.isfinite(r)) else int(lib.MW_ERANGE)

            sig = ("int(*)(const void *, const double *, const double *, double *)" if two
                   else "int(*)(const void *, const double *, double *)")
            cb = ffi.callback(sig, pair if two else one, error=int(lib.MW_EINVAL))
            self._keep.append(cb)
            return cb

        self.dev.n, self.dev.m = n, m
        self.dev.mass = wrap(mass, (n, n), False)
        self.dev.bias = wrap(bias, (n,), True)
        self.dev.jacobian = wrap(jacobian, (m, n), False)
        self.dev.fk = wrap(fk, (m,), False)

    @property
    def n(self) -> int:
        return int(self.dev.n)

    @property
    def m(self) -> int:
        return int(self.dev.m)

    def _q(self, q: ArrayLike) -> Any:
        qa = np.ascontiguousarray(q, dtype=np.float64).ravel()
        if qa.size != self.n:
            raise ValueError(f"q must have {self.n} elements, got {qa.size}")
        return qa

    def _call(self, fn: Any, shape: tuple[int, ...], *args: ArrayLike) -> NDArray[np.float64]:
        out = np.empty(shape)
        bufs = [ffi.from_buffer("double[]", self._q(a)) for a in args]
        rc = fn(self.dev.ctx, *bufs, ffi.from_buffer("double[]", out, require_writable=True))
        check(rc, self.name)
        return out

    def mass_matrix(self, q: ArrayLike) -> NDArray[np.float64]:
        """M(q) [kg m^2]."""
        return self._call(self.dev.mass, (self.n, self.n), q)

    def bias(self, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
        """C(q, qd) qd [N m]."""
        return self._call(self.dev.bias, (self.n,), q, qd)

    def jacobian(self, q: ArrayLike) -> NDArray[np.float64]:
        """J(q) = dx/dq, m x n [m/rad]."""
        return self._call(self.dev.jacobian, (self.m, self.n), q)

    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        """The handle x = fk(q) [m]."""
        return self._call(self.dev.fk, (self.m,), q)


def sim_device_from(device: Any, h: float = 1e-6) -> SimDevice:
    """A "custom" SimDevice from an ``mwidth.MdofDevice`` (its fk, jacobian and
    mass_matrix callables), with C(q, qd) qd from the Christoffel symbols of
    M by central differences of step h [rad]: h_i = sum_jk (dM_ij/dq_k -
    dM_jk/dq_i / 2) qd_j qd_k (error ~ h^2; the built-in C devices are exact)."""
    n, m = int(device.n_joints), int(device.n_cart)
    Mf = device.mass_matrix

    def bias(q: NDArray[np.float64], qd: NDArray[np.float64]) -> NDArray[np.float64]:
        dM = np.stack([(np.asarray(Mf(q + h * e)) - np.asarray(Mf(q - h * e))) / (2 * h)
                       for e in np.eye(n)], axis=-1)              # dM[i, j, k] = dM_ij / dq_k
        return np.einsum("ijk,j,k->i", dM, qd, qd) - 0.5 * np.einsum("jki,j,k->i", dM, qd, qd)

    return SimDevice("custom", n=n, m=m, mass=Mf, bias=bias,
                     jacobian=lambda q: np.asarray(device.jacobian(q), dtype=float).reshape(m, n),
                     fk=device.fk)


def sim_device(name: str, **params: Any) -> SimDevice:
    """A device for mdof_simulate: "planar2", "pantograph", "phantom-3dof",
    "phantom-3dof-lumped" (parameters as mw_mdof_planar2 / _pantograph /
    _phantom / _phantom_lumped, the defaults those of mdof_devices), or
    "custom" (n, m, mass, bias,
    jacobian, fk: Python callables)."""
    return SimDevice(name, **params)


@dataclass
class MdofSimResult:
    """Per-sample outputs (rows at t_k = k T): q, qd, qq (what the law read),
    tau (the actuator torque held over sample k) as N x n; x (the handle) as
    N x m; energy [J] (kinetic + environment spring); diverged_at: the sample
    after which the state broke qd_max, or None."""
    t: NDArray[np.float64]
    q: NDArray[np.float64]
    qd: NDArray[np.float64]
    qq: NDArray[np.float64]
    tau: NDArray[np.float64]
    x: NDArray[np.float64]
    energy: NDArray[np.float64]
    diverged_at: Optional[int]


def _square(a: Any, d: int, name: str) -> NDArray[np.float64]:
    x = np.asarray(a, dtype=float)
    if x.ndim == 0:
        x = x * np.eye(d)
    elif x.ndim == 1:
        x = np.diag(x)
    if x.shape != (d, d):
        raise ValueError(f"{name} must be {d} x {d}, got shape {x.shape}")
    return x


def _fill(arr: Any, v: NDArray[np.float64]) -> None:
    for i, x in enumerate(np.asarray(v, dtype=float).ravel()):
        arr[i] = float(x)


def mdof_simulate(device: SimDevice, controller: Controller, *, q0: ArrayLike, mu: Optional[float] = None,
                  qd0: ArrayLike = 0.0, samples: Optional[int] = None, duration: Optional[float] = None,
                  B: Any = 0.0, c: Any = 0.0, delta: Any = 1e-6, v_c: float = 1e-3, Ke: Any = 0.0,
                  Be: Any = 0.0, x_rest: Optional[ArrayLike] = None, substeps: int = 10,
                  quantize: bool = True, control: bool = True, qd_max: float = 1e3) -> MdofSimResult:
    """Runs the device from (q0, qd0) under the controller's law (T, filter,
    delay, F_max; M_v = mu I with mu [kg], default the controller's M) for
    ``samples`` samples or ``duration`` [s]. B joint damping [N m s/rad]
    (scalar, diagonal or n x n), c Coulomb friction [N m] and delta encoder
    resolution [rad] per joint, v_c [rad/s] the friction's regularisation;
    Ke [N/m], Be [N s/m] a Cartesian spring and damper at the handle, at rest
    at x_rest (default fk(q0)). control=False: no actuator (the free device);
    quantize=False: the law reads q itself. A diverging run returns what it
    computed."""
    if not isinstance(device, SimDevice):
        raise TypeError(f"device must be an mwidth.mdof_sim.SimDevice, got {type(device).__name__}")
    if not isinstance(controller, Controller):
        raise TypeError(f"controller must be an mwidth.Controller, got {type(controller).__name__}")
    n, m, T = device.n, device.m, controller.T
    if (duration is None) == (samples is None):
        raise ValueError("give exactly one of duration [s] or samples")
    N = as_int("samples", samples) if samples is not None else int(round(as_float("duration", duration) / T))
    if N < 1:
        raise ValueError(f"the run must have at least 1 sample, got {N}")
    cfg = ffi.new("mw_mdof_sim_config *")
    lib.mw_mdof_sim_config_default(cfg)
    controller.fill_law(cfg.law)
    if mu is not None:
        cfg.law.M = as_float("mu", mu)
    cfg.T = T
    cfg.delay = controller.delay
    cfg.substeps = as_int("substeps", substeps)
    cfg.quantize = 1 if quantize else 0
    cfg.control = 1 if control else 0
    cfg.v_c = as_float("v_c", v_c)
    cfg.qd_max = as_float("qd_max", qd_max)
    q0a = device._q(q0)
    _fill(cfg.q0, q0a)
    _fill(cfg.qd0, np.broadcast_to(np.asarray(qd0, dtype=float), (n,)))
    _fill(cfg.B, _square(B, n, "B"))
    _fill(cfg.c, np.broadcast_to(np.asarray(c, dtype=float), (n,)))
    _fill(cfg.delta, np.broadcast_to(np.asarray(delta, dtype=float), (n,)))
    _fill(cfg.Ke, _square(Ke, m, "Ke"))
    _fill(cfg.Be, _square(Be, m, "Be"))
    _fill(cfg.x_rest, device.fk(q0a) if x_rest is None else np.broadcast_to(np.asarray(x_rest, dtype=float), (m,)))
    arrs = {"q": np.empty((N, n)), "qd": np.empty((N, n)), "qq": np.empty((N, n)),
            "tau": np.empty((N, n)), "x": np.empty((N, m)), "energy": np.empty(N)}
    out = ffi.new("mw_mdof_sim_out *")
    for k, a in arrs.items():
        setattr(out, k, ffi.from_buffer("double[]", a, require_writable=True))
    done = ffi.new("size_t *")
    perr = new_param_error()
    rc = lib.mw_mdof_simulate(device.dev, cfg, N, out, done, perr)
    k = int(done[0])
    t = np.arange(N) * T
    if rc == lib.MW_EDIVERGED:
        return MdofSimResult(t=t[:k], **{n_: a[:k] for n_, a in arrs.items()}, diverged_at=k)
    check(rc, "mdof_simulate", perr)
    return MdofSimResult(t=t, **arrs, diverged_at=None)
