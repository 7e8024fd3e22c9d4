# SPDX-License-Identifier: BSD-3-Clause
"""The multi-DOF analysis (mdof.h) and its devices and workspace map
(mwidth.mdof, mwidth.mdof_devices, mwidth workspace): the two stability
methods against each other, n = 1 against the 1-DOF analyses, the devices'
kinematics and dynamics, the map against the single-configuration calls, the
CLI against the Python API, and the refusals."""
from __future__ import annotations

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from cli_inproc import run_cli
from mwidth import Controller, Device, Environment, Filter, l1_norm, noise_free_mass, passivity_bounds, stability_bounds
from mwidth.mdof import (MdofDevice, MdofModel, joint_grid, mdof_noise_free, mdof_passivity_bounds,
                         mdof_stability_bounds, workspace_map)
from mwidth.mdof_devices import CAVUSOGLU_2002, mdof_device, pantograph, phantom_3dof

CTL = Controller(1e-3, Filter.cascade(2, 25.0), 1)
ENVS = [Environment(), Environment(0.2, 5.0, 500.0)]


def _random_models(dev: MdofDevice, count: int, seed: int) -> list[MdofModel]:
    rng = np.random.default_rng(seed)
    r = np.asarray(dev.q_range)
    Q = r[:, 0] + (r[:, 1] - r[:, 0]) * rng.random((count, dev.n_joints))
    return [dev.at(q, ENVS[i % 2]) for i, q in enumerate(Q)]


def _agree(models: list[MdofModel], ctl: Controller) -> float:
    """Largest relative difference of M_min, M_max between the loci and the poles."""
    worst = 0.0
    for md in models:
        a = mdof_stability_bounds(md, ctl, method="crossings")
        b = mdof_stability_bounds(md, ctl, method="poles")
        for x, y in ((a.M_min, b.M_min), (a.M_max, b.M_max)):
            assert np.isfinite(x) == np.isfinite(y), (md, a, b)
            if np.isfinite(x):
                worst = max(worst, abs(x - y) / abs(y))
    return worst


# ---- the two stability methods -------------------------------------------------

@pytest.mark.parametrize("name", ["pantograph", "phantom-3dof"])
def test_methods_agree_fast(name: str) -> None:
    # the loci's crossing (mu = -1/lambda, lambda real) and the closed-loop
    # radius' bisection are two computations of the same boundary
    assert _agree(_random_models(mdof_device(name), 4, 1), CTL) <= 1e-8


@pytest.mark.slow
@pytest.mark.parametrize("name", ["pantograph", "phantom-3dof"])
def test_methods_agree_200_random(name: str) -> None:
    assert _agree(_random_models(mdof_device(name), 200, 7), CTL) <= 1e-8


# ---- n = 1 is the 1-DOF analysis --------------------------------------------------

@pytest.mark.parametrize("m,b,env", [(0.094, 0.13, Environment()), (0.2, 0.15, Environment(0.2, 5.0, 500.0)),
                                     (1.0, 0.5, Environment(0.0, 20.0, 0.0))])
def test_n1_is_the_1dof_stability(m: float, b: float, env: Environment) -> None:
    one = stability_bounds(Device(m, b), CTL, env)
    md = MdofModel.with_env(M=m, J=1.0, env=env, B=b)
    # not bit for bit: the 1-DOF boundary is -1/Re Lbar at the root of Im Lbar's
    # polynomial, the n-DOF one a bisection to 1e-15 in w of the loci of the
    # matrix ZOH (a different sum of the same terms): measured <= 1e-15
    # relative, held at 1e-13; the poles way compares the radius of the d x d
    # closed-loop matrix with 1, whose eigenvalue rounding (~1e-15) divided by
    # the radius' slope in mu moves the bisected mu by up to 2e-12 (measured)
    got = mdof_stability_bounds(md, CTL, method="crossings")
    assert_allclose([got.M_min, got.M_max], [one.M_min, one.M_max], rtol=1e-13)
    got = mdof_stability_bounds(md, CTL, method="poles")
    assert_allclose([got.M_min, got.M_max], [one.M_min, one.M_max], rtol=1e-11)


@pytest.mark.parametrize("b", [0.02, 0.13, 2.0])
def test_n1_is_the_1dof_passivity(b: float) -> None:
    one = passivity_bounds(Device(0.1, b), CTL)
    got = mdof_passivity_bounds(MdofModel(M=0.1, J=1.0, B=b), CTL)
    # eq. 11 is linear in b: M_max(b) = b M_max(1); the 1-DOF range is that product too
    assert_allclose([got.M_min, got.M_max], [one.M_min, one.M_max], rtol=1e-14)


def test_mimo_passivity_is_the_weakest_joint() -> None:
    # B = diag(b_i), Pj = J^T J = diag(j_i^2): joint i passive for mu j_i^2 < b_i M_max(1)
    b, j = np.array([0.02, 0.5]), np.array([0.3, 1.2])
    got = mdof_passivity_bounds(MdofModel(M=np.diag([0.1, 0.2]), J=np.diag(j), B=np.diag(b)), CTL)
    unit = passivity_bounds(Device(0.1, 1.0), CTL)
    assert_allclose(got.M_max, min(b / j ** 2) * unit.M_max, rtol=1e-14)
    assert_allclose(got.M_min, max(b / j ** 2 * unit.M_min), rtol=1e-14)
    assert got.M_max == pytest.approx(0.02 / 0.09 * unit.M_max)     # joint 0 binds


def test_n1_is_the_1dof_noise() -> None:
    c, delta = 0.11, 52.5e-6
    mu, joint = mdof_noise_free(MdofModel(M=0.094, J=1.0, B=0.13, c=c, delta=delta), CTL)
    assert joint == 0
    assert_allclose(mu, noise_free_mass(Device(0.094, 0.13, c, delta), CTL), rtol=1e-12)
    assert_allclose(mu, 2 * c / (delta * l1_norm(CTL)), rtol=1e-12)           # eq. 37


def test_noise_binding_joint() -> None:
    # J = I, P = I: joint i is noise-free for |mu| <= 2 c_i / (||D H||_1 delta_i); c_1 is ten times smaller
    c, delta = np.array([1e-3, 1e-4]), np.array([1e-4, 2e-4])
    mu, joint = mdof_noise_free(MdofModel(M=np.eye(2) * 0.1, J=np.eye(2), B=0.1, c=c, delta=delta), CTL)
    assert joint == 1
    assert_allclose(mu, 2 * 1e-4 / (l1_norm(CTL) * 2e-4), rtol=1e-12)
    # a coupled Pj: row i sums |Pj_ij| delta_j; P = [[1, .5], [.5, 1]], J = I
    P = np.array([[1.0, 0.5], [0.5, 1.0]])
    mu, joint = mdof_noise_free(MdofModel(M=np.eye(2) * 0.1, J=np.eye(2), B=0.1, c=[1e-3, 1e-3],
                                          delta=[1e-4, 1e-3], P=P), CTL)
    rows = np.abs(P) @ np.array([1e-4, 1e-3])          # (6e-4, 1.05e-3): joint 1 binds
    assert joint == 1
    assert_allclose(mu, 2e-3 / (l1_norm(CTL) * rows[1]), rtol=1e-12)


def test_decoupled_joints_give_the_lighter_axis() -> None:
    # M = diag, B = b I, J = I: two 1-DOF loops; mu I is first unstable on the lighter joint
    M = np.diag([0.05, 0.2])
    md = MdofModel(M=M, J=np.eye(2), B=0.01)
    got = mdof_stability_bounds(md, CTL)
    one = stability_bounds(Device(0.05, 0.01), CTL)
    assert_allclose(got.M_max, one.M_max, rtol=1e-12)
    dev = MdofDevice(fk=lambda q: q, jacobian=lambda q: np.eye(2), mass_matrix=lambda q: M, n_joints=2,
                     n_cart=2, B=0.01, c=0.01, delta=1e-5, q_range=((0, 1), (0, 1)))
    w = workspace_map(dev, CTL, grid=2, points=0)
    assert_allclose(w.M_max, one.M_max, rtol=1e-12)
    assert_allclose(np.abs(w.u[0, 0]), [1.0, 0.0], atol=1e-9)       # the mode moves joint 0 only


# ---- the devices ---------------------------------------------------------------------

def _fd_jacobian(fk, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    cols = [(fk(q + h * e) - fk(q - h * e)) / (2 * h) for e in np.eye(q.size)]
    return np.stack(cols, axis=-1)


@pytest.mark.parametrize("name", ["pantograph", "phantom-3dof"])
def test_jacobian_is_the_derivative_of_fk(name: str) -> None:
    dev = mdof_device(name)
    rng = np.random.default_rng(3)
    r = np.asarray(dev.q_range)
    for _ in range(20):
        q = r[:, 0] + (r[:, 1] - r[:, 0]) * rng.random(dev.n_joints)
        J = dev.jacobian(q)
        # central differences: O(h^2) = 1e-12 truncation, 1e-10 rounding (|x| ~ 0.1 m / 1e-6)
        assert_allclose(J, _fd_jacobian(dev.fk, q), atol=1e-8)
    # the batched path is the same numbers
    Q = r[:, 0] + (r[:, 1] - r[:, 0]) * rng.random((5, dev.n_joints))
    x, J, M = dev.evaluate(Q)
    for i, q in enumerate(Q):
        assert_allclose(J[i], dev.jacobian(q), rtol=1e-14, atol=1e-16)
        assert_allclose(M[i], dev.mass_matrix(q), rtol=1e-14, atol=1e-18)
        assert_allclose(x[i], dev.fk(q), rtol=1e-14, atol=1e-16)


@pytest.mark.parametrize("name", ["pantograph", "phantom-3dof"])
def test_mass_matrix_spd_over_the_workspace(name: str) -> None:
    dev = mdof_device(name)
    Q, _, _ = joint_grid(dev, 25)
    if dev.n_joints == 3:        # the whole box, not only the map's slice
        g = [np.linspace(lo, hi, 9) for lo, hi in dev.q_range]
        Q = np.stack(np.meshgrid(*g, indexing="ij"), -1).reshape(-1, 3)
    _, _, M = dev.evaluate(Q)
    assert np.max(np.abs(M - np.swapaxes(M, 1, 2))) == 0.0
    assert np.min(np.linalg.eigvalsh(M)[:, 0]) > 1e-5          # kg m^2: above the smallest rotor/link term


def test_phantom_mass_matrix_is_the_papers() -> None:
    p = CAVUSOGLU_2002
    l1, l2, l3, ma, mc = p["l1"], p["l2"], p["l3"], p["ma"], p["mc"]
    M = phantom_3dof().mass_matrix(np.array([0.0, 0.0, 0.0]))
    # q = 0: cos 2q = 1, sin q3 = 0: M11 = Iayy + Ibaseyy + Ibeyy + Icyy + Idfyy + l1^2 (ma + mc/4)
    m11 = p["Iayy"] + p["Ibaseyy"] + p["Ibeyy"] + p["Icyy"] + p["Idfyy"] + l1 ** 2 * (ma + mc / 4)
    m22 = p["Ibexx"] + p["Icxx"] + l1 ** 2 * ma + l1 ** 2 * mc / 4
    m33 = p["Iaxx"] + p["Idfxx"] + l2 ** 2 * ma / 4 + l3 ** 2 * mc
    assert_allclose(np.diag(M), [m11, m22, m33], rtol=1e-14)
    assert M[1, 2] == 0.0 and M[0, 1] == 0.0
    # q2 - q3 = pi/2 - 0.3: M23 = -l1 (l2 ma + l3 mc) sin(q2 - q3) / 2
    q = np.array([0.1, 0.2, 0.2 - (np.pi / 2 - 0.3)])
    assert_allclose(phantom_3dof().mass_matrix(q)[1, 2], -0.5 * l1 * (l2 * ma + l3 * mc) * np.sin(np.pi / 2 - 0.3),
                    rtol=1e-14)
    # home: the handle at the origin of Cavusoglu et al.'s frame
    assert_allclose(phantom_3dof().fk(np.zeros(3)), [0.0, 0.0, 0.0], atol=1e-17)


def test_pantograph_closes_its_loop() -> None:
    a = dict(a1=0.05, a2=0.09, a3=0.07, a4=0.06, a5=0.03)
    dev = pantograph(**a)
    for q in ([0.9, 2.0], [1.2, 2.3], [0.6, 1.9]):
        t1, t5 = q
        p2 = np.array([a["a1"] * np.cos(t1), a["a1"] * np.sin(t1)])
        p4 = np.array([a["a4"] * np.cos(t5) - a["a5"], a["a4"] * np.sin(t5)])
        x = dev.fk(np.array(q))
        assert_allclose([np.linalg.norm(x - p2), np.linalg.norm(x - p4)], [a["a2"], a["a3"]], rtol=1e-13)
        assert x[1] > max(p2[1], p4[1])          # the working branch: the handle above the elbows


def test_one_dof_device_as_mdof() -> None:
    d = Device(0.094, 0.13, 0.11, 52.5e-6)
    md = MdofDevice.from_device(d).at([0.0])
    assert_allclose(mdof_stability_bounds(md, CTL).M_max, stability_bounds(d, CTL).M_max, rtol=1e-12)
    assert_allclose(mdof_noise_free(md, CTL)[0], noise_free_mass(d, CTL), rtol=1e-12)


# ---- the workspace map ----------------------------------------------------------------

@pytest.mark.parametrize("name", ["pantograph", "phantom-3dof"])
def test_map_is_the_single_calls(name: str) -> None:
    dev = mdof_device(name)
    env = Environment(0.2, 5.0, 500.0)
    w = workspace_map(dev, CTL, env, grid=3, points=0)
    for i in np.ndindex(w.valid.shape):
        md = dev.at(w.q[i], env)
        s = mdof_stability_bounds(md, CTL)
        p = mdof_passivity_bounds(md, CTL)
        mu, j = mdof_noise_free(md, CTL)
        # points = 0 is the same scan: bit for bit
        assert (w.M_min[i], w.M_max[i]) == (s.M_min, s.M_max)
        assert (w.P_min[i], w.P_max[i]) == (p.M_min, p.M_max)
        assert (w.noise_free[i], w.noise_joint[i]) == (mu, j)
        assert w.G_max[i] == min(s.M_max, p.M_max, mu)
        assert w.G_min[i] == max(s.M_min, p.M_min, -mu)
        assert_allclose(np.linalg.norm(w.u[i]), 1.0, rtol=1e-12)
    wk = w.weakest
    assert wk["G_max"] == np.min(w.G_max)
    assert wk["G_max"] == w.G_max[tuple(wk["index"])]


FAST_CASES = [(ctl, env) for ctl in (CTL, Controller(1e-3, Filter.butter(3, 40.0), 2),
                                     Controller(5e-4, Filter.cascade(1, 60.0), 0))
              for env in (Environment(), Environment(0.2, 5.0, 500.0), Environment(0.0, 0.0, 100.0))]


def _fast_vs_full(name: str, ctl: Controller, env: Environment, grid: int, points: int, rtol: float) -> None:
    dev = mdof_device(name)
    a = workspace_map(dev, ctl, env, grid=grid, points=points, least=False)
    b = workspace_map(dev, ctl, env, grid=grid, points=0, least=False)
    assert_allclose(a.M_max, b.M_max, rtol=rtol)
    assert_allclose(a.M_min, b.M_min, rtol=rtol)


@pytest.mark.parametrize("name", ["pantograph", "phantom-3dof"])
def test_fast_scan_agrees_with_the_full_one(name: str) -> None:
    # the cascade at 25 Hz, one sample of delay, coupled: 512 points measured <= 3e-13
    # (before the subscan of near-tangencies they missed a pair of crossings on the
    # Phantom: -69 kg for -0.136 kg)
    _fast_vs_full(name, CTL, Environment(0.2, 5.0, 500.0), 6, 512, 1e-11)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["pantograph", "phantom-3dof"])
@pytest.mark.parametrize("case", range(len(FAST_CASES)))
def test_fast_scan_agrees_over_controllers_and_environments(name: str, case: int) -> None:
    # the CLI's default 2048 points over 3 controllers x 3 environments: measured
    # <= 1.2e-7 (at grid 15: the pantograph, coupled, cascade n = 1 at 60 Hz, 0.5 ms), the rest
    # <= 2e-11; 512 points miss crossings of the pantograph under butter n = 3 at
    # 40 Hz, 2 samples of delay (8 % on M_max): the fast scan is not the default
    _fast_vs_full(name, *FAST_CASES[case], 8, 2048, 2e-7)


# ---- refusals ----------------------------------------------------------------------------

def test_bad_input() -> None:
    dev = pantograph()
    with pytest.raises(ValueError, match=r"grid must be in \[2, 1000\]"):
        workspace_map(dev, CTL, grid=1)
    with pytest.raises(TypeError, match="grid must be an int"):
        workspace_map(dev, CTL, grid=2.5)               # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"points must be 0 \(4096\) or in \[64, 65536\]"):
        workspace_map(dev, CTL, points=10)
    with pytest.raises(ValueError, match=r"threads must be in \[0, 256\]"):
        workspace_map(dev, CTL, threads=-1)
    with pytest.raises(TypeError, match="device must be an mwidth.mdof.MdofDevice"):
        workspace_map(Device(0.1, 0.1), CTL)             # type: ignore[arg-type]
    with pytest.raises(TypeError, match="controller must be an mwidth.Controller"):
        workspace_map(dev, 1e-3)                         # type: ignore[arg-type]
    with pytest.raises(ValueError, match="a1 must be a length > 0 m, got -0.01"):
        pantograph(a1=-0.01)
    with pytest.raises(ValueError, match="inference|inertia must name one of"):
        phantom_3dof(inertia={"Iqq": 1.0})
    with pytest.raises(ValueError, match="rotor must be 3 inertias"):
        phantom_3dof(rotor=(1.0, 2.0))
    with pytest.raises(ValueError, match="device must be one of pantograph, phantom-3dof"):
        mdof_device("omni")
    with pytest.raises(ValueError, match=r"n_joints must be in \[1, 6\], got 7"):
        MdofDevice(fk=abs, jacobian=abs, mass_matrix=abs, n_joints=7, n_cart=2)
    with pytest.raises(TypeError, match="fk must be callable"):
        MdofDevice(fk=1, jacobian=abs, mass_matrix=abs, n_joints=2, n_cart=2)   # type: ignore[arg-type]
    with pytest.raises(ValueError, match="q_range must be 2 finite"):
        MdofDevice(fk=abs, jacobian=abs, mass_matrix=abs, n_joints=2, n_cart=2, q_range=((0, 1),))
    # a model's field out of range: the C check names it
    with pytest.raises(ValueError, match="delta"):
        mdof_noise_free(MdofModel(M=0.1, J=1.0, delta=0.0), CTL)


def test_map_c_refuses_points() -> None:
    from mwidth import ffi, lib
    from mwidth.errors import new_param_error
    md = ffi.new("mw_mdof_model[1]")
    assert lib.mw_mdof_init(md, 1, 1, ffi.NULL) == 0
    out = ffi.new("mw_mdof_map_point[1]")
    perr = new_param_error()
    assert lib.mw_mdof_map(md, 1, CTL._c_loop(), 63, 0, out, ffi.NULL, ffi.NULL, perr) == lib.MW_EINVAL
    assert ffi.string(perr.field) == b"points"


def test_cli_refuses() -> None:
    r = run_cli("workspace", "--grid", "1")
    assert r.returncode == 2 and "--grid" in r.stderr
    r = run_cli("workspace", "--points", "10")
    assert r.returncode == 2 and "--points" in r.stderr
    r = run_cli("workspace", "--device", "omni")
    assert r.returncode == 2 and "--device" in r.stderr


# ---- the direction of least margin ----------------------------------------------------

def test_weakest_direction_decoupled() -> None:
    # M = diag(0.2, 0.05), J = I: the rank-one mu u u^T on axis 1 is the 1-DOF loop of m = 0.05
    from mwidth.mdof import mdof_weakest_direction
    md = MdofModel(M=np.diag([0.2, 0.05]), J=np.eye(2), B=0.01)
    u, b = mdof_weakest_direction(md, CTL)
    assert_allclose(np.abs(u), [0.0, 1.0], atol=1e-5)
    assert_allclose(b.M_max, stability_bounds(Device(0.05, 0.01), CTL).M_max, rtol=1e-9)


@pytest.mark.parametrize("name", ["pantograph", "phantom-3dof"])
def test_weakest_direction_is_the_least(name: str) -> None:
    # no random direction's rank-one bound (P = u u^T, the exact loci) is below the one found
    from mwidth.mdof import mdof_weakest_direction
    dev = mdof_device(name)
    md = dev.at(np.asarray(dev.q_home, dtype=float) + 0.1)
    u, b = mdof_weakest_direction(md, CTL)
    assert_allclose(np.linalg.norm(u), 1.0, rtol=1e-12)
    P = np.outer(u, u)
    same = mdof_stability_bounds(MdofModel(M=md.M, J=md.J, B=md.B, c=md.c, delta=md.delta, P=P), CTL)
    assert_allclose(same.M_max, b.M_max, rtol=1e-12)
    rng = np.random.default_rng(5)
    for _ in range(30):
        v = rng.normal(size=dev.n_cart)
        v /= np.linalg.norm(v)
        r = mdof_stability_bounds(MdofModel(M=md.M, J=md.J, B=md.B, c=md.c, delta=md.delta, P=np.outer(v, v)), CTL)
        assert r.M_max >= b.M_max * (1 - 1e-6), (v, r.M_max, b.M_max)
