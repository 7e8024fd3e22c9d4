# SPDX-License-Identifier: BSD-3-Clause
"""The multibody simulator (mdof_sim.h) and the n-axis law (law_n.h).

- the C devices are mdof_devices' lumpings (M, J, fk to rounding), and their
  C(q, qd) qd is the Christoffel form of dM/dq (finite differences);
- the integrator keeps the energy of a free device without friction to
  1e-9 per second (RK4, 10 substeps at 1 kHz);
- at small amplitude about a configuration, mu a step of 2 % below the
  linearised bound of mdof.h is stable in the nonlinear simulation and a
  step above it unstable, and the envelope grows as the closed-loop spectral
  radius says, in 6 configurations per device, one near a singularity (slow;
  two in the fast suite);
- the n-axis law is mw_law bit for bit at n = 1, and J^T F of m mw_law
  channels (in that summation order) at n = 3.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from mwidth import Controller
from mwidth._ffi import ffi, lib
from mwidth.mdof import MdofModel, mdof_closed_loop_radius, mdof_stability_bounds
from mwidth.mdof_sim import mdof_simulate, sim_device, sim_device_from
from mwidth import mdof_devices

CTRL = Controller(T=1e-3)                      # the paper's cascade n = 2, 25 Hz
# joint damping of the flip tests [N m s/rad]: the devices' defaults (2e-5,
# 1e-4) leave the spring modes so lightly damped (~1e-6 per sample) that the
# M_min side needs 1e6-1e7 samples to show, so more here
DAMPING = {"planar2": 1e-3, "pantograph": 2e-3, "phantom-3dof": 5e-2}
KE = 100.0                                     # [N/m]: holds the handle at q0

# 6 configurations per device; the last of each is near a singularity
# (cond J: planar2 100 at q2 = 0.05, pantograph 23, Phantom 41)
CONFIGS = {
    "planar2": [(0.3, 1.2), (1.0, 2.5), (-0.5, 0.8), (0.0, 1.57), (2.0, 1.0), (0.3, 0.05)],
    "pantograph": [(np.pi / 3, 2 * np.pi / 3), (1.2, 1.9), (0.8, 2.2), (1.4, 2.6), (0.6, 1.7),
                   (0.05, np.pi - 0.05)],
    "phantom-3dof": [(0.0, 0.0, 0.0), (0.2, 0.3, -0.1), (0.0, -0.5, 0.5), (0.4, 1.2, 0.3),
                     (-0.3, 0.2, 0.8), (0.0, 0.0, 1.5)],
}


# ---- devices --------------------------------------------------------------
@pytest.mark.parametrize("name,py", [("pantograph", mdof_devices.pantograph),
                                     ("phantom-3dof", mdof_devices.phantom_3dof),
                                     ("phantom-3dof-lumped", mdof_devices.phantom_3dof_lumped)])
def test_c_devices_are_the_python_devices(name: str, py) -> None:
    d, p = sim_device(name), py()
    rng = np.random.default_rng(1)
    for q in CONFIGS[name.replace("-lumped", "")]:
        q = np.asarray(q) + 0.01 * rng.standard_normal(len(q))
        M, Mp = d.mass_matrix(q), p.mass_matrix(q)
        assert np.max(np.abs(M - Mp)) <= 1e-14 * np.max(np.abs(Mp))
        assert np.max(np.abs(d.jacobian(q) - p.jacobian(q))) <= 1e-15
        assert np.max(np.abs(d.fk(q) - p.fk(q))) <= 1e-15


@pytest.mark.parametrize("name", ["planar2", "pantograph", "phantom-3dof", "phantom-3dof-lumped"])
def test_bias_is_the_christoffel_form_of_dM(name: str) -> None:
    """h_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) qd_j qd_k, dM by central
    differences of the C M(q)."""
    d = sim_device(name)
    q = np.asarray(CONFIGS[name.replace("-lumped", "")][1], dtype=float)
    qd = np.array([1.3, -0.7, 0.4])[: d.n]
    eps = 1e-6
    dM = np.stack([(d.mass_matrix(q + eps * e) - d.mass_matrix(q - eps * e)) / (2 * eps)
                   for e in np.eye(d.n)], axis=-1)            # dM[i, j, k] = dM_ij / dq_k
    h = np.einsum("ijk,j,k->i", dM, qd, qd) - 0.5 * np.einsum("jki,j,k->i", dM, qd, qd)
    got = d.bias(q, qd)
    assert np.max(np.abs(got - h)) <= 1e-7 * np.max(np.abs(h))


def test_custom_device_from_python_callables_matches_builtin() -> None:
    b = sim_device("planar2")
    c = sim_device("custom", n=2, m=2, mass=b.mass_matrix, bias=b.bias, jacobian=b.jacobian, fk=b.fk)
    kw = dict(q0=(0.3, 1.2), qd0=(0.5, -0.2), samples=200, mu=0.2, B=1e-3, Ke=KE, quantize=False)
    r1, r2 = mdof_simulate(b, CTRL, **kw), mdof_simulate(c, CTRL, **kw)
    assert np.array_equal(r1.q, r2.q) and np.array_equal(r1.tau, r2.tau)


def test_any_mdof_device_through_python_callbacks() -> None:
    """The paper's Phantom from mdof_devices, its Coriolis terms by differences
    of M, follows the C Phantom (exact Christoffel symbols) closely."""
    c = sim_device("phantom-3dof")
    p = sim_device_from(mdof_devices.phantom_3dof())
    kw = dict(q0=(0.2, 0.3, -0.1), qd0=(1.0, -2.0, 1.5), samples=100, mu=0.1, B=1e-4, Ke=KE,
              quantize=False, substeps=4)
    r1, r2 = mdof_simulate(c, CTRL, **kw), mdof_simulate(p, CTRL, **kw)
    err = np.max(np.abs(r1.q - r2.q))
    assert 0.0 < err < 1e-9 and np.ptp(r1.q, axis=0).max() > 0.01


def test_device_parameters_are_checked() -> None:
    with pytest.raises(ValueError, match="a2"):
        sim_device("pantograph", a2=-1.0)
    with pytest.raises(ValueError, match="no parameter"):
        sim_device("pantograph", l1=0.1)


# ---- integrator -------------------------------------------------------------
def _drift_per_second(name: str, Ke: float) -> float:
    d = sim_device(name)
    q0 = CONFIGS[name.replace("-lumped", "")][1]
    qd0 = np.array([0.4, -0.3]) if name == "pantograph" else np.array([3.0, -2.0, 1.5])[: d.n]
    r = mdof_simulate(d, CTRL, q0=q0, qd0=qd0, duration=1.0, control=False, Ke=Ke)
    assert r.diverged_at is None and np.ptp(r.q, axis=0).max() > 0.01   # it really moved
    E = r.energy
    return float(np.max(np.abs(E - E[0])) / E[0] / (r.t[-1]))


@pytest.mark.parametrize("name", ["planar2", "pantograph", "phantom-3dof", "phantom-3dof-lumped"])
@pytest.mark.parametrize("Ke", [0.0, KE])
def test_energy_of_the_free_device_is_kept(name: str, Ke: float) -> None:
    drift = _drift_per_second(name, Ke)
    print(f"{name} Ke={Ke:g}: relative energy drift {drift:.2e} per second")
    assert drift < 1e-9


def test_energy_drift_shrinks_as_the_fourth_power_of_the_substep() -> None:
    """RK4: halving dt divides the energy error by ~16 (checks the method's
    order, so the 1e-9 above is not luck)."""
    d = sim_device("planar2")
    err = []
    for sub in (1, 2):
        r = mdof_simulate(d, CTRL, q0=(0.3, 1.2), qd0=(3.0, -2.0), samples=500, control=False,
                          Ke=2e4, substeps=sub)
        err.append(np.max(np.abs(r.energy - r.energy[0])))
    assert 8.0 < err[0] / err[1] < 40.0


def test_friction_only_dissipates() -> None:
    d = sim_device("pantograph")
    r = mdof_simulate(d, CTRL, q0=CONFIGS["pantograph"][0], qd0=(2.0, -1.0), duration=0.5,
                      control=False, c=5e-4, v_c=1e-3, substeps=20)
    E = r.energy
    assert np.all(np.diff(E) <= 1e-15 * E[0])
    assert E[-1] < 1e-6 * E[0]            # Coulomb friction stops it in finite time


def test_encoders_and_delay() -> None:
    d = sim_device("planar2")
    delta = 2 * np.pi / 4000
    r = mdof_simulate(d, Controller(T=1e-3, delay=3), q0=(0.3, 1.2), qd0=(1.0, 0.5), samples=300,
                      mu=0.1, B=1e-3, Ke=KE, delta=delta)
    assert np.array_equal(r.qq, delta * np.floor(r.q / delta))
    assert np.all(r.tau[:3] == 0.0) and np.any(r.tau[3:] != 0.0)


# ---- stability flips at the linearised bound ------------------------------
STEP = 0.02     # the sweep's step, relative to the bound


def _envelope_growth(name: str, q0, mu: float, N: int, delay: int = 0) -> float:
    """ln of the envelope's growth from [0.5 N, 0.6 N) to [0.9 N, N): late, so
    that the mode of largest |z| dominates both windows."""
    d = sim_device(name)
    ctrl = Controller(T=1e-3, delay=delay)
    qd0 = 1e-4 * np.array([1.0, -0.7, 0.4])[: d.n]
    r = mdof_simulate(d, ctrl, q0=q0, qd0=qd0, mu=mu, samples=N, B=DAMPING[name], Ke=KE,
                      quantize=False, substeps=4)
    assert r.diverged_at is None
    dq = np.linalg.norm(r.q - np.asarray(q0), axis=1)
    w = N // 10
    return math.log(np.max(dq[N - w:]) / np.max(dq[5 * w:6 * w]))


def _flip(name: str, q0, side: str, delay: int = 0, N_max: int = 40000) -> dict:
    """The bound of mdof.h (the closed-loop spectral radius, MW_BOUNDS_POLES),
    and the nonlinear run one step below and one step above it: (measured,
    predicted) ln growth and whether the run was long enough for the
    prediction (5 time constants of the critical mode)."""
    d = sim_device(name)
    model = MdofModel(M=d.mass_matrix(q0), J=d.jacobian(q0), B=DAMPING[name], Ke=KE)
    ctrl = Controller(T=1e-3, delay=delay)
    b = mdof_stability_bounds(model, ctrl, method="poles")
    bound = b.M_max if side == "max" else b.M_min
    assert math.isfinite(bound) and bound != 0.0
    out = {"bound": bound}
    for tag, mu in (("below", bound * (1 - STEP)), ("above", bound * (1 + STEP))):
        rad = mdof_closed_loop_radius(model, ctrl, mu)
        want = math.ceil(5.0 / abs(math.log(rad)))
        N = int(np.clip(want, 3000, N_max))
        out[tag] = (_envelope_growth(name, q0, mu, N, delay), 0.4 * N * math.log(rad), N >= want)
    return out


def _check_flip(res: dict) -> None:
    """Stable a step inside, unstable a step outside; and at the rates the
    closed-loop radius r gives: no mode decays slower nor grows faster than r
    allows (ln g <= 0.4 N ln r + tolerance, both sides), and a long enough
    unstable run grows at that rate (the growing mode dominates late; a
    stable run may decay faster, its slowest mode being weakly excited)."""
    (lb, pb, _), (la, pa, oka) = res["below"], res["above"]
    assert lb < 0.0 < la, res
    for got, want in ((lb, pb), (la, pa)):
        assert got <= want + 0.2 * abs(want) + 0.3, res
    if oka:
        assert la >= pa - 0.2 * abs(pa) - 0.3, res


@pytest.mark.parametrize("name,q0,side", [("planar2", CONFIGS["planar2"][0], "max"),
                                          ("pantograph", CONFIGS["pantograph"][-1], "max")])
def test_flip_at_the_bound_fast(name: str, q0, side: str) -> None:
    res = _flip(name, q0, side, N_max=8000)
    print(name, q0, side, res)
    _check_flip(res)


@pytest.mark.slow
@pytest.mark.parametrize("side", ["max", "min"])
@pytest.mark.parametrize("name,q0", [(n, q) for n in CONFIGS for q in CONFIGS[n]])
def test_flip_at_the_bound(name: str, q0, side: str) -> None:
    res = _flip(name, q0, side)
    print(name, q0, side, res)
    _check_flip(res)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["planar2", "pantograph"])
def test_flip_at_the_bound_with_delay(name: str) -> None:
    _check_flip(_flip(name, CONFIGS[name][0], "max", delay=1))


@pytest.mark.parametrize("name,q0,b", [("planar2", CONFIGS["planar2"][0], DAMPING["planar2"]),
                                       ("pantograph", CONFIGS["pantograph"][0], DAMPING["pantograph"]),
                                       ("pantograph", (0.8, 2.2), 2e-5),
                                       ("phantom-3dof", CONFIGS["phantom-3dof"][1], DAMPING["phantom-3dof"]),
                                       ("phantom-3dof", CONFIGS["phantom-3dof"][1], 1e-4)])
def test_crossings_bound_agrees_with_the_poles_bound(name: str, q0, b: float) -> None:
    """The characteristic loci's bounds (the default method) are the poles'
    bounds, which the simulations above confirm; with the devices' own light
    damping (zeta ~ 5e-4) the loci once missed the spring modes: M_max 0.0035
    kg for 0.58 on the pantograph at (0.8, 2.2), M_min -0.096 kg for -8.1e-5
    on the Phantom at (0.2, 0.3, -0.1)."""
    d = sim_device(name)
    model = MdofModel(M=d.mass_matrix(q0), J=d.jacobian(q0), B=b, Ke=KE)
    a = mdof_stability_bounds(model, CTRL)
    p = mdof_stability_bounds(model, CTRL, method="poles")
    assert (a.M_min, a.M_max) == pytest.approx((p.M_min, p.M_max), rel=1e-6)


# ---- the n-axis law ---------------------------------------------------------
def _law_cfg(M: float, renderer: int = 0, K: float = 0.0, Bw: float = 0.0) -> object:
    cfg = ffi.new("mw_law_config *")
    lib.mw_law_config_default(cfg)
    cfg.M, cfg.F_max, cfg.renderer, cfg.K, cfg.B = M, 5.0, renderer, K, Bw
    if renderer == 1:
        cfg.Mp, cfg.Kc, cfg.Bc = 0.5, 800.0, 2.0
    return cfg


def _positions(N: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.cumsum(rng.standard_normal(N)) * 1e-5
    x[N // 3] = -0.0                               # a signed zero must pass through
    x[N // 2] = x[N // 2 - 1] + 0.05               # a jump: saturation
    return 1e-6 * np.floor(x / 1e-6)


@pytest.mark.parametrize("M,renderer,K,Bw", [(0.3, 0, 0.0, 0.0), (-0.05, 0, 0.0, 0.0),
                                             (0.2, 0, 500.0, 1.0), (0.0, 1, 0.0, 0.0)])
def test_law_n_is_mw_law_bit_for_bit_at_n1(M: float, renderer: int, K: float, Bw: float) -> None:
    cfg = _law_cfg(M, renderer, K, Bw)
    one = ffi.new("mw_law *")
    assert lib.mw_law_init(one, cfg, ffi.NULL) == 0
    ch = ffi.new("mw_law[1]")
    ln = ffi.new("mw_law_n *")
    assert lib.mw_law_n_init(ln, ch, 1, 1, cfg, ffi.NULL) == 0
    J = ffi.new("double[1]", [1.0])
    q = ffi.new("double[1]")
    tau = ffi.new("double[1]")
    xs = _positions(3000, 7)
    for i, x in enumerate(xs):
        q[0] = float(x)
        st = lib.mw_law_n_step(ln, J, q, ffi.NULL, tau)
        f = lib.mw_law_step(one, float(x))
        assert np.float64(tau[0]).tobytes() == np.float64(f).tobytes(), i
        assert st == lib.mw_law_status(one)
    x = ffi.new("double[1]")              # the x-given form too
    lib.mw_law_n_reset(ln, ffi.new("double[1]", [0.0]))
    lib.mw_law_reset(one, 0.0)
    for v in xs[:500]:
        x[0] = float(v)
        lib.mw_law_n_step(ln, J, q, x, tau)
        assert np.float64(tau[0]).tobytes() == np.float64(lib.mw_law_step(one, float(v))).tobytes()


def test_law_n_is_jt_of_m_channels_at_n3() -> None:
    cfg = _law_cfg(0.4)
    ch = ffi.new("mw_law[3]")
    ln = ffi.new("mw_law_n *")
    assert lib.mw_law_n_init(ln, ch, 3, 3, cfg, ffi.NULL) == 0
    refs = [ffi.new("mw_law *") for _ in range(3)]
    for r in refs:
        lib.mw_law_init(r, cfg, ffi.NULL)
    rng = np.random.default_rng(3)
    Jb, qb, tau = ffi.new("double[9]"), ffi.new("double[3]"), ffi.new("double[3]")
    qs = np.stack([_positions(2000, s) for s in (1, 2, 3)], axis=1) * 10
    for q in qs:
        J = np.eye(3) + 0.2 * rng.standard_normal((3, 3))       # a new Jacobian every step
        for i in range(9):
            Jb[i] = float(J.ravel()[i])
        for i in range(3):
            qb[i] = float(q[i])
        lib.mw_law_n_step(ln, Jb, qb, ffi.NULL, tau)
        x = [(J[k, 0] * q[0] + J[k, 1] * q[1]) + J[k, 2] * q[2] for k in range(3)]
        F = [lib.mw_law_step(refs[k], float(x[k])) for k in range(3)]
        want = [(J[0, i] * F[0] + J[1, i] * F[1]) + J[2, i] * F[2] for i in range(3)]
        assert [tau[i] for i in range(3)] == want


def test_law_n_checks_and_set_M() -> None:
    cfg = _law_cfg(0.1)
    ch = ffi.new("mw_law[6]")
    ln = ffi.new("mw_law_n *")
    assert lib.mw_law_n_init(ln, ch, 7, 3, cfg, ffi.NULL) == lib.MW_EINVAL
    assert lib.mw_law_n_init(ln, ch, 3, 0, cfg, ffi.NULL) == lib.MW_EINVAL
    assert lib.mw_law_n_init(ln, ch, 3, 3, cfg, ffi.NULL) == 0
    assert lib.mw_law_n_set_M(ln, 2000.0, ffi.NULL) == lib.MW_EINVAL
    assert lib.mw_law_n_set_M(ln, 0.7, ffi.NULL) == 0
    # a NaN on one axis latches that channel's fault: 0 N there, the others act
    J = ffi.new("double[9]", list(np.eye(3).ravel()))
    x, tau = ffi.new("double[3]"), ffi.new("double[3]")
    for k in range(5):
        x[0], x[1], x[2] = 1e-3 * k * k, 1e-3 * k * k, float("nan") if k == 3 else 0.0
        st = lib.mw_law_n_step(ln, J, x, x, tau)
    assert st & lib.MW_LAW_FAULT and tau[2] == 0.0 and tau[0] != 0.0
