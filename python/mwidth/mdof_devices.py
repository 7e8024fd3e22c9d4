# SPDX-License-Identifier: BSD-3-Clause
"""Built-in multi-DOF devices for mwidth.mdof: a 2-DOF five-bar pantograph
and a 3-DOF Phantom Premium 1.5, each as fk(q), jacobian(q), mass_matrix(q)
and a batched form over many configurations at once (the workspace map).

Pantograph: the planar five-bar of Campion, Wang & Hayward, "The Pantograph
Mk-II: a haptic instrument", IROS 2005 (motors at (0, 0) and (-a5, 0),
proximal links a1, a4, distal links a2, a3, the handle where the distal links
meet). Every moving body is lumped: a slender link of mass m and length L
becomes two point masses m/2 at its two-point Gauss nodes (L/2 (1 -+ 1/sqrt 3)
from one end), which reproduces the link's mass, centre and transverse
inertia m L^2/12 exactly; a motor's rotor is an inertia on its joint. Then
M(q) = sum_i m_i J_i(q)^T J_i(q) + diag(I_rotor), J_i the Jacobian of point
i by complex step (exact to rounding: the kinematics are analytic). The
dimensions and masses are parameters; the defaults (a1 = a4 = 0.06 m, a2 = a3
= 0.08 m, a5 = 0.04 m, 15 g proximal, 10 g distal links, 5 g handle, rotor
2e-6 kg m^2) are a device of that size, not the published Mk-II values.

Phantom Premium 1.5 (joints 1-3): the kinematic and dynamic model of
Cavusoglu, Feygin & Tendick, "A critical study of the mechanical and
electrical properties of the PHANToM haptic interface and improvements for
high performance control", Presence 11(6):555-568, 2002:
    x = sin q1 (l1 cos q2 + l2 sin q3)
    y = l2 - l2 cos q3 + l1 sin q2
    z = -l1 + cos q1 (l1 cos q2 + l2 sin q3)
and its mass matrix (links a, c, be, df and the base, Lagrange's equations)
    M11 = 1/8 (4 Iayy + 4 Iazz + 8 Ibaseyy + 4 Ibeyy + 4 Ibezz + 4 Icyy + 4 Iczz
               + 4 Idfyy + 4 Idfzz + 4 l1^2 ma + l2^2 ma + l1^2 mc + 4 l3^2 mc)
        + 1/8 (4 Ibeyy - 4 Ibezz + 4 Icyy - 4 Iczz + l1^2 (4 ma + mc)) cos 2q2
        + 1/8 (4 Iayy - 4 Iazz + 4 Idfyy - 4 Idfzz - l2^2 ma - 4 l3^2 mc) cos 2q3
        + l1 (l2 ma + l3 mc) cos q2 sin q3
    M22 = 1/4 (4 (Ibexx + Icxx + l1^2 ma) + l1^2 mc)
    M23 = M32 = -1/2 l1 (l2 ma + l3 mc) sin(q2 - q3)
    M33 = 1/4 (4 Iaxx + 4 Idfxx + l2^2 ma + 4 l3^2 mc),  M12 = M13 = 0
with the paper's parameters: l1 = 0.215 m, l2 = 0.170 m, l3 = 0.0325 m;
ma = 0.0202, mc = 0.0249, mbe = 0.2359, mdf = 0.1906 kg; Iaxx = 0.4864e-4,
Iayy = 0.001843e-4, Iazz = 0.4864e-4, Icxx = 0.959e-4, Icyy = 0.959e-4, Iczz =
0.0051e-4, Ibexx = 11.09e-4, Ibeyy = 10.06e-4, Ibezz = 0.591e-4, Idfxx =
7.11e-4, Idfyy = 0.629e-4, Idfzz = 6.246e-4, Ibaseyy = 11.87e-4 kg m^2 (the
masses mbe, mdf enter only gravity, which the linearised loop leaves out: a
compensated device). NOT from the paper, the values used here: joint damping
b = 1e-4 N m s/rad, Coulomb friction c = 2e-3 N m and encoder resolution
delta = 1.4e-4 rad per count on each joint (0.03 mm at the 0.215 m link), no
motor-rotor inertia beyond the paper's link and base inertias, and the joint
ranges of the map (q1 in [-0.8, 0.8], q2 in [0, 0.9], q3 in [-0.3, 0.7] rad,
away from the singularity q2 - q3 = +-pi/2). Replace them with measured values
for a real device: MdofDevice takes any callables. The lumped model of this
package's first release stays as phantom_3dof_lumped() (the simulator's,
mdof_sim.h).
"""
from __future__ import annotations

from typing import Callable, Optional, Sequence

import numpy as np
from numpy.typing import NDArray

from .mdof import MdofDevice

__all__ = ["pantograph", "phantom_3dof", "phantom_3dof_lumped", "mdof_device", "MDOF_DEVICES",
           "lumped_mass_matrix", "complex_step_jacobian", "CAVUSOGLU_2002"]

_G = 0.5 * (1.0 - 1.0 / np.sqrt(3.0))       # Gauss node fraction from one end

# Cavusoglu, Feygin & Tendick (2002): lengths [m], masses [kg], inertias [kg m^2]
CAVUSOGLU_2002 = dict(l1=0.215, l2=0.170, l3=0.0325, ma=0.0202, mc=0.0249,
                      Iaxx=0.4864e-4, Iayy=0.001843e-4, Iazz=0.4864e-4,
                      Icxx=0.959e-4, Icyy=0.959e-4, Iczz=0.0051e-4,
                      Ibexx=11.09e-4, Ibeyy=10.06e-4, Ibezz=0.591e-4,
                      Idfxx=7.11e-4, Idfyy=0.629e-4, Idfzz=6.246e-4, Ibaseyy=11.87e-4)


def complex_step_jacobian(f: Callable[[NDArray], NDArray], q: NDArray[np.float64], h: float = 1e-20) -> NDArray[np.float64]:
    """d f / d q of an analytic f by complex step (no subtraction: exact to
    rounding). q of shape (n,) gives f's shape + (n,); q of shape (n, N) (N
    configurations, f vectorised over the last axis) gives (N,) + f's
    per-configuration shape + (n,)."""
    q = np.asarray(q, dtype=float)
    cols = []
    for j in range(q.shape[0]):
        dq = q.astype(complex)
        dq[j] += 1j * h
        cols.append(np.imag(np.asarray(f(dq))) / h)
    Jb = np.stack(cols, axis=-1)
    return Jb if q.ndim == 1 else np.moveaxis(Jb, -2, 0)


def lumped_mass_matrix(points: Callable[[NDArray], NDArray], masses: Sequence[float],
                       rotor: Sequence[float], q: NDArray[np.float64]) -> NDArray[np.float64]:
    """M(q) = sum_i m_i J_i^T J_i + diag(rotor); points(q) -> (k, dim) positions
    (q (n,)), or (k, dim, N) for q (n, N), then M of shape (N, n, n)."""
    Jp = complex_step_jacobian(points, q)            # ([N,] k, dim, n)
    mk = np.asarray(masses, dtype=float)
    M = np.einsum("k,...kdi,...kdj->...ij", mk, Jp, Jp) + np.diag(np.asarray(rotor, dtype=float))
    return 0.5 * (M + np.swapaxes(M, -1, -2))


def _positive(**kw: float) -> None:
    for name, v in kw.items():
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a length > 0 m, got {v!r}")


def _nonneg(**kw: float) -> None:
    for name, v in kw.items():
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{name} must be >= 0, got {v!r}")


def _batched(fk: Callable, jac: Callable, mass: Callable) -> Callable:
    def batch(Q: NDArray[np.float64]) -> tuple[NDArray, NDArray, NDArray]:
        """Q (N, n) -> x (N, m), J (N, m, n), M (N, n, n)."""
        Qt = np.ascontiguousarray(np.asarray(Q, dtype=float).T)
        return np.moveaxis(np.asarray(fk(Qt)), -1, 0), jac(Qt), mass(Qt)
    return batch


def pantograph(a1: float = 0.06, a2: float = 0.08, a3: float = 0.08, a4: float = 0.06,
               a5: float = 0.04, m_prox: float = 0.015, m_dist: float = 0.010,
               m_handle: float = 0.005, rotor: float = 2e-6, b: float = 2e-5,
               c: float = 5e-4, delta: float = 2 * np.pi / 40000) -> MdofDevice:
    """The five-bar pantograph: q = (theta1, theta5) [rad], the motor angles of
    the proximal links a1 (motor at the origin) and a4 (motor at (-a5, 0)); x
    the handle [m]. Lengths [m], masses [kg], rotor [kg m^2], b [N m s/rad], c
    [N m], delta [rad/count]. The map's joint ranges: theta1 in [0.3, 1.6],
    theta5 in [1.5, 2.8] rad (assembled, cond J <= 5 with the defaults)."""
    _positive(a1=a1, a2=a2, a3=a3, a4=a4, a5=a5)
    _nonneg(m_prox=m_prox, m_dist=m_dist, m_handle=m_handle, rotor=rotor)

    def joints(q: NDArray) -> tuple[NDArray, NDArray, NDArray]:
        p2 = np.array([a1 * np.cos(q[0]), a1 * np.sin(q[0])])
        p4 = np.array([a4 * np.cos(q[1]) - a5, a4 * np.sin(q[1])])
        d = p4 - p2
        L = np.sqrt(d[0] * d[0] + d[1] * d[1])
        # the circles a2 about p2 and a3 about p4 meet at p2 + A d/L + h n, n the
        # unit normal (d[1], -d[0])/L: with p4 left of p2 (d pointing to -x) it
        # points up, the handle above the elbows (the working branch)
        A = (a2 * a2 - a3 * a3 + L * L) / (2 * L)
        h = np.sqrt(a2 * a2 - A * A)
        p3 = p2 + A * d / L + h * np.array([d[1], -d[0]]) / L
        return p2, p3, p4

    def fk(q: NDArray) -> NDArray:
        return joints(q)[1]

    def points(q: NDArray) -> NDArray:
        p2, p3, p4 = joints(q)
        o1 = np.zeros_like(p2)
        o5 = np.zeros_like(p2)
        o5[0] = -a5
        return np.stack([o1 + _G * (p2 - o1), o1 + (1 - _G) * (p2 - o1),
                         o5 + _G * (p4 - o5), o5 + (1 - _G) * (p4 - o5),
                         p2 + _G * (p3 - p2), p2 + (1 - _G) * (p3 - p2),
                         p4 + _G * (p3 - p4), p4 + (1 - _G) * (p3 - p4), p3])

    masses = [m_prox / 2] * 4 + [m_dist / 2] * 4 + [m_handle]

    def jac(q: NDArray) -> NDArray:
        return complex_step_jacobian(fk, q)

    def mass(q: NDArray) -> NDArray:
        return lumped_mass_matrix(points, masses, [rotor, rotor], q)

    return MdofDevice(fk=fk, jacobian=jac, mass_matrix=mass, n_joints=2, n_cart=2, B=b, c=c,
                      delta=delta, name="pantograph", q_home=(np.pi / 3, 2 * np.pi / 3),
                      q_range=((0.3, 1.6), (1.5, 2.8)), batch=_batched(fk, jac, mass),
                      axes=("x", "y"))


def phantom_3dof(l1: float = CAVUSOGLU_2002["l1"], l2: float = CAVUSOGLU_2002["l2"],
                 l3: float = CAVUSOGLU_2002["l3"], ma: float = CAVUSOGLU_2002["ma"],
                 mc: float = CAVUSOGLU_2002["mc"], inertia: Optional[dict[str, float]] = None,
                 rotor: Sequence[float] = (0.0, 0.0, 0.0), b: float = 1e-4, c: float = 2e-3,
                 delta: float = 1.4e-4) -> MdofDevice:
    """The Phantom Premium 1.5's first three joints, Cavusoglu et al. (2002):
    q = (q1, q2, q3) [rad] (base yaw, the l1 link's pitch, the l2 link's angle
    from vertical); x the handle [m]. Lengths [m], masses [kg]; inertia: any of
    the paper's link inertias by name (Iaxx, ..., Ibaseyy) [kg m^2] in place of
    its value; rotor: extra inertia on each joint [kg m^2] (not in the paper:
    0); b [N m s/rad], c [N m], delta [rad/count] (not in the paper: the values
    stated in the module docstring)."""
    _positive(l1=l1, l2=l2, l3=l3)
    _nonneg(ma=ma, mc=mc)
    I_ = {k: v for k, v in CAVUSOGLU_2002.items() if k.startswith("I")}
    for k, v in (inertia or {}).items():
        if k not in I_:
            raise ValueError(f"inertia must name one of {', '.join(I_)}, got {k!r}")
        _nonneg(**{k: v})
        I_[k] = float(v)
    rot = np.asarray(rotor, dtype=float)
    if rot.shape != (3,) or not np.all(np.isfinite(rot)) or np.any(rot < 0):
        raise ValueError(f"rotor must be 3 inertias >= 0 kg m^2, got {rotor!r}")
    k0 = (4 * I_["Iayy"] + 4 * I_["Iazz"] + 8 * I_["Ibaseyy"] + 4 * I_["Ibeyy"] + 4 * I_["Ibezz"]
          + 4 * I_["Icyy"] + 4 * I_["Iczz"] + 4 * I_["Idfyy"] + 4 * I_["Idfzz"]
          + 4 * l1 ** 2 * ma + l2 ** 2 * ma + l1 ** 2 * mc + 4 * l3 ** 2 * mc) / 8
    k2 = (4 * I_["Ibeyy"] - 4 * I_["Ibezz"] + 4 * I_["Icyy"] - 4 * I_["Iczz"] + l1 ** 2 * (4 * ma + mc)) / 8
    k3 = (4 * I_["Iayy"] - 4 * I_["Iazz"] + 4 * I_["Idfyy"] - 4 * I_["Idfzz"] - l2 ** 2 * ma
          - 4 * l3 ** 2 * mc) / 8
    kx = l1 * (l2 * ma + l3 * mc)
    m22 = (4 * (I_["Ibexx"] + I_["Icxx"] + l1 ** 2 * ma) + l1 ** 2 * mc) / 4
    m33 = (4 * I_["Iaxx"] + 4 * I_["Idfxx"] + l2 ** 2 * ma + 4 * l3 ** 2 * mc) / 4

    def fk(q: NDArray) -> NDArray:
        r = l1 * np.cos(q[1]) + l2 * np.sin(q[2])
        return np.array([np.sin(q[0]) * r, l2 - l2 * np.cos(q[2]) + l1 * np.sin(q[1]),
                         -l1 + np.cos(q[0]) * r])

    def jac(q: NDArray) -> NDArray:
        q = np.asarray(q, dtype=float)
        s1, c1, s2, c2, s3, c3 = np.sin(q[0]), np.cos(q[0]), np.sin(q[1]), np.cos(q[1]), np.sin(q[2]), np.cos(q[2])
        r = l1 * c2 + l2 * s3
        z = np.zeros_like(r)
        J = np.array([[c1 * r, -l1 * s1 * s2, l2 * s1 * c3],
                      [z, l1 * c2, l2 * s3],
                      [-s1 * r, -l1 * c1 * s2, l2 * c1 * c3]])
        return J if q.ndim == 1 else np.moveaxis(J, -1, 0)

    def mass(q: NDArray) -> NDArray:
        q = np.asarray(q, dtype=float)
        m11 = k0 + k2 * np.cos(2 * q[1]) + k3 * np.cos(2 * q[2]) + kx * np.cos(q[1]) * np.sin(q[2])
        m23 = -0.5 * kx * np.sin(q[1] - q[2])
        z = np.zeros_like(m11)
        M = np.array([[m11 + rot[0], z, z], [z, m22 + rot[1] + z, m23], [z, m23, m33 + rot[2] + z]])
        return M if q.ndim == 1 else np.moveaxis(M, -1, 0)

    return MdofDevice(fk=fk, jacobian=jac, mass_matrix=mass, n_joints=3, n_cart=3, B=b, c=c,
                      delta=delta, name="phantom-3dof", q_home=(0.0, 0.0, 0.0),
                      q_range=((-0.8, 0.8), (0.0, 0.9), (-0.3, 0.7)), batch=_batched(fk, jac, mass),
                      axes=("x", "y", "z"))


def phantom_3dof_lumped(l1: float = 0.215, l2: float = 0.215, m1: float = 0.040, m2: float = 0.035,
                        m_handle: float = 0.010, rotor: Sequence[float] = (5e-4, 3.5e-4, 3.5e-4),
                        b: float = 1e-4, c: float = 2e-3, delta: float = 1.4e-4) -> MdofDevice:
    """The lumped Phantom of the simulator (mdof_sim.h; Gauss-node point masses,
    NOT the paper's inertias): Cavusoglu et al.'s kinematics with l1 = l2 =
    0.215 m, links of 40 g and 35 g, a 10 g handle, rotor-and-capstan inertias
    5e-4, 3.5e-4, 3.5e-4 kg m^2 (about 0.09 kg at the handle near home)."""
    _positive(l1=l1, l2=l2)

    def at(q: NDArray, s1: float, s2: float) -> NDArray:
        r = s1 * l1 * np.cos(q[1]) + s2 * l2 * np.sin(q[2])
        h = s1 * l1 * np.sin(q[1]) - s2 * l2 * np.cos(q[2])
        return np.array([np.sin(q[0]) * r, h + l2, np.cos(q[0]) * r - l1])

    def fk(q: NDArray) -> NDArray:
        return at(q, 1.0, 1.0)

    def points(q: NDArray) -> NDArray:
        return np.stack([at(q, _G, 0.0), at(q, 1 - _G, 0.0), at(q, 1.0, _G), at(q, 1.0, 1 - _G),
                         at(q, 1.0, 1.0)])

    masses = [m1 / 2, m1 / 2, m2 / 2, m2 / 2, m_handle]

    def jac(q: NDArray) -> NDArray:
        return complex_step_jacobian(fk, q)

    def mass(q: NDArray) -> NDArray:
        return lumped_mass_matrix(points, masses, rotor, q)

    return MdofDevice(fk=fk, jacobian=jac, mass_matrix=mass, n_joints=3, n_cart=3, B=b, c=c,
                      delta=delta, name="phantom-3dof-lumped", q_home=(0.0, 0.0, 0.0),
                      q_range=((-0.8, 0.8), (0.0, 0.9), (-0.3, 0.7)), batch=_batched(fk, jac, mass),
                      axes=("x", "y", "z"))


MDOF_DEVICES = {"pantograph": pantograph, "phantom-3dof": phantom_3dof}


def mdof_device(name: str) -> MdofDevice:
    """A built-in n-DOF device by name.

    Parameters
    ----------
    name : str
        "pantograph" or "phantom-3dof" (Cavusoglu, Feygin & Tendick 2002).

    Returns
    -------
    MdofDevice
        The device with its default parameters.

    Examples
    --------
    >>> mwidth.mdof_device("phantom-3dof").n_joints
    3
    """
    if name not in MDOF_DEVICES:
        raise ValueError(f"device must be one of {', '.join(MDOF_DEVICES)}, got {name!r}")
    return MDOF_DEVICES[name]()
