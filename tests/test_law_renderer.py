# SPDX-License-Identifier: BSD-3-Clause
"""The force law's renderers (law.h): the direct law K + B (1 - z^-1)/T + M H D
and the indirect virtual coupling, against their equations recomputed here
(numpy, scipy.signal.sosfilt for the mass term, the coupling's recurrence
written out); the simulator on the linear model against scipy.signal.dlsim of
the closed loop assembled here; and the daemon's [law] renderer keys."""
from __future__ import annotations

import json
import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.signal as sps
from numpy.testing import assert_array_equal

import mwidth
from mwidth.law import ForceLaw
from mwidth.sim import simulate

from conftest import make

T = 1e-3
DELTA = 52.5e-6


def records(seed: int, n: int = 6000) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.normal(0, 3e-4, n))
    sine = 4e-3 * np.sin(2 * np.pi * 3.0 * T * np.arange(n)) + rng.normal(0, 2e-5, n)
    return [mwidth.quantize(walk, DELTA), mwidth.quantize(sine, DELTA)]


def mass_term(x: np.ndarray, M: float, n: int, f0: float) -> np.ndarray:
    """M H(z)^n D(z) x, history primed at x[0]: D from the padded record, H^n as
    n first-order sections (1 - a)/(1 - a z^-1) through sosfilt."""
    a = math.exp(-2 * math.pi * f0 * T)
    xp = np.concatenate([[x[0], x[0]], x])
    u = (xp[2:] - 2 * xp[1:-1] + xp[:-2]) / T**2
    if n == 0:
        return M * u
    sos = np.tile([1 - a, 0.0, 0.0, 1.0, -a, 0.0], (n, 1))
    return M * sps.sosfilt(sos, u)


@pytest.mark.parametrize("n", [0, 2, 5])
@pytest.mark.parametrize("K,B,M", [(800.0, 1.2, 0.05), (-150.0, 0.0, -0.03), (0.0, 2.5, 0.0), (3000.0, -0.4, 0.2)])
def test_direct_law_is_the_formula(n: int, K: float, B: float, M: float) -> None:
    for x in records(n + 7):
        law = ForceLaw(M=M, n=n, f0=25.0, F_max=1e9, K=K, B=B)
        F = law.run(x)
        x1 = np.concatenate([[x[0]], x[:-1]])
        want = K * (x - x[0]) + B * (x - x1) / T + mass_term(x, M, n, 25.0)
        assert np.max(np.abs(F - want)) <= 1e-9 * np.max(np.abs(want))
        again = ForceLaw(M=M, n=n, f0=25.0, F_max=1e9, K=K, B=B)
        assert_array_equal(np.array([again.step(v) for v in x]).view(np.uint64), F.view(np.uint64))


def test_zero_wall_is_the_mass_law_bit_for_bit() -> None:
    """K = B = 0 given explicitly is the law of eq. 4 as it was: same bits as
    the default configuration, and as the scalar recurrence of law.c's
    arithmetic (diff2, then n sections a y + b u) in IEEE doubles."""
    x = records(3)[0]
    a = math.exp(-2 * math.pi * 30.0 * T)
    b = -math.expm1(-2 * math.pi * 30.0 * T)
    inv_T2 = 1.0 / (T * T)
    y = [0.0, 0.0]
    x1 = x2 = float(x[0])
    want = []
    for v in x.tolist():
        u = ((v - x1) - (x1 - x2)) * inv_T2
        x2, x1 = x1, v
        for i in range(2):
            u = a * y[i] + b * u
            y[i] = u
        want.append(0.07 * u)
    plain = ForceLaw(M=0.07, n=2, f0=30.0, F_max=1e9).run(x)
    zero = ForceLaw(M=0.07, n=2, f0=30.0, F_max=1e9, renderer="direct", K=0.0, B=0.0).run(x)
    assert_array_equal(zero.view(np.uint64), plain.view(np.uint64))
    # the flush to exact 0 at rest may drop < 1e-27 N (law.h): compare before the record rests
    assert_array_equal(plain.view(np.uint64), np.array(want).view(np.uint64))


def indirect_recurrence(x: np.ndarray, Mp: float, Kc: float, Bc: float) -> np.ndarray:
    """renderer.h's discretisation, proxy at rest at x[0]."""
    xp, vp, x1 = float(x[0]), 0.0, float(x[0])
    out = np.empty(len(x))
    for k, v in enumerate(x.tolist()):
        Fc = Kc * (v - xp) + Bc * ((v - x1) / T - vp)
        vp = vp + T * Fc / Mp
        xp = xp + T * vp
        x1 = v
        out[k] = Fc
    return out


@pytest.mark.parametrize("Mp,Kc,Bc", [(0.1, 1000.0, 0.0), (0.02, 300.0, 0.8), (1.5, 5000.0, 3.0)])
def test_indirect_law_is_the_recurrence(Mp: float, Kc: float, Bc: float) -> None:
    for x in records(11):
        law = ForceLaw(M=0.0, n=2, f0=25.0, F_max=1e9, renderer="indirect", Mp=Mp, Kc=Kc, Bc=Bc)
        F = law.run(x)
        want = indirect_recurrence(x, Mp, Kc, Bc)
        assert np.max(np.abs(F - want)) <= 1e-9 * np.max(np.abs(want))
        again = ForceLaw(M=0.0, n=2, f0=25.0, F_max=1e9, renderer="indirect", Mp=Mp, Kc=Kc, Bc=Bc)
        assert_array_equal(np.array([again.step(v) for v in x]).view(np.uint64), F.view(np.uint64))


def test_reset_semantics() -> None:
    wall = ForceLaw(M=0.1, n=2, f0=25.0, F_max=1e9, K=500.0, B=2.0)
    wall.reset(0.01)
    assert all(wall.step(0.01) == 0.0 for _ in range(50))
    F = wall.run(np.full(4000, 0.012))
    assert F[-1] == pytest.approx(500.0 * 0.002, rel=1e-9)      # K (x - x0) once the rest has died out
    assert F[0] == pytest.approx(500.0 * 0.002 + 2.0 * 0.002 / T + 0.1 * mass_term(np.array([0.01, 0.012]), 1.0, 2, 25.0)[1],
                                 rel=1e-12)
    proxy = ForceLaw(M=0.0, n=2, f0=25.0, F_max=1e9, renderer="indirect", Mp=0.1, Kc=800.0, Bc=1.0)
    proxy.reset(-0.2)
    assert np.all(proxy.run(np.full(1000, -0.2)) == 0.0)
    proxy.reset(0.0)
    F = proxy.run(np.full(20000, 1e-3))
    assert F[0] == pytest.approx(800.0 * 1e-3 + 1.0 * 1e-3 / T, rel=1e-12)
    assert abs(F[-1]) < 1e-9                                        # the proxy has caught up


@pytest.mark.parametrize("kw", [dict(K=2000.0, B=0.5), dict(renderer="indirect", Mp=0.05, Kc=2000.0, Bc=0.5)])
def test_saturation_and_fault_latch(kw: dict) -> None:
    law = ForceLaw(M=0.0, n=2, f0=25.0, F_max=0.3, **kw)
    law.reset(0.0)
    F = law.run(np.array([0.0, 0.01, -0.01, 0.0]))
    assert F[1] == 0.3 and F[2] == -0.3
    assert law.saturations >= 2
    assert np.all(law.run(np.array([np.nan, 0.0, 0.01])) == 0.0)
    assert law.faulted
    assert law.step(0.02) == 0.0
    law.reset(0.0)
    assert not law.faulted and law.step(0.0) == 0.0


@pytest.mark.parametrize("kw,field", [
    (dict(renderer="indirect", Mp=0.0, Kc=100.0), "Mp"),
    (dict(renderer="indirect", Mp=-1.0, Kc=100.0), "Mp"),
    (dict(renderer="indirect", Mp=0.1, Kc=0.0), "Kc"),
    (dict(renderer="indirect", Mp=0.1, Kc=100.0, Bc=-0.1), "Bc"),
    (dict(renderer="indirect", Mp=math.nan, Kc=100.0), "Mp"),
    (dict(K=math.inf), "K"),
    (dict(B=math.nan), "B"),
])
def test_bad_values_name_the_field(kw: dict, field: str) -> None:
    with pytest.raises(ValueError, match=rf"\b{field}\b"):
        ForceLaw(M=0.0, n=2, f0=25.0, **kw)


def test_bad_renderer_name() -> None:
    with pytest.raises(ValueError, match="renderer"):
        ForceLaw(M=0.0, n=2, f0=25.0, renderer="virtual")


# ---- the simulator on the linear model --------------------------------------

m, b = 0.094, 0.13


def closed_loop(Mt: float, Bt: float, ke: float, delay: int, step) -> sps.StateSpace:
    """State z = [x, v, renderer state..., F[k-1] .. F[k-delay]]; one sample of
    the loop is `step` (the renderer: force and next state from x and its own
    state), the delay line, and the plant's exact ZOH (cont2discrete). Linear
    in (z, F_e): its matrices are its columns on the unit vectors."""
    A = np.array([[0.0, 1.0], [-ke / Mt, -Bt / Mt]])
    Ad, Bd, *_ = sps.cont2discrete((A, np.array([[0.0], [1.0 / Mt]]), np.eye(2), np.zeros((2, 1))), T, "zoh")
    nr = step.size

    def one(z: np.ndarray, Fe: float) -> np.ndarray:
        s, r, line = z[:2], z[2:2 + nr], z[2 + nr:]
        F, r_next = step(s[0], r)
        Fa = -(line[-1] if delay else F)
        s_next = Ad @ s + Bd[:, 0] * (Fa + Fe)
        line_next = np.concatenate([[F], line[:-1]]) if delay else line
        return np.concatenate([s_next, r_next, line_next])

    N = 2 + nr + delay
    Acl = np.column_stack([one(e, 0.0) for e in np.eye(N)])
    Bcl = one(np.zeros(N), 1.0)[:, None]
    C = np.zeros((1, N)); C[0, 0] = 1.0
    return sps.StateSpace(Acl, Bcl, C, np.zeros((1, 1)), dt=T)


def direct_step(K: float, B: float, M: float, f0: float):
    a = math.exp(-2 * math.pi * f0 * T)

    def step(x: float, r: np.ndarray):
        x1, x2, y1, y2 = r
        u = (x - 2 * x1 + x2) / T**2
        y1n = a * y1 + (1 - a) * u
        y2n = a * y2 + (1 - a) * y1n
        F = K * x + B * (x - x1) / T + M * y2n
        return F, np.array([x, x1, y1n, y2n])
    step.size = 4
    return step


def indirect_step(Mp: float, Kc: float, Bc: float):
    def step(x: float, r: np.ndarray):
        xp, vp, x1 = r
        F = Kc * (x - xp) + Bc * ((x - x1) / T - vp)
        vpn = vp + T * F / Mp
        return F, np.array([xp + T * vpn, vpn, x])
    step.size = 3
    return step


@pytest.mark.parametrize("renderer,kw,env,delay", [
    ("direct", dict(K=300.0, B=0.4, M=0.03), (0.0, 0.0, 0.0), 1),
    ("direct", dict(K=-50.0, B=0.0, M=0.05), (0.02, 0.5, 800.0), 2),
    ("indirect", dict(Mp=0.01, Kc=400.0, Bc=0.2), (0.0, 0.0, 0.0), 1),
    ("indirect", dict(Mp=0.02, Kc=800.0, Bc=0.0), (0.01, 0.3, 500.0), 0),
])
def test_simulator_against_dlsim(renderer: str, kw: dict, env: tuple, delay: int) -> None:
    me, be, ke = env
    N = 3000
    Fe = np.zeros(N); Fe[100:105] = 0.2
    dev, e = mwidth.Device(m, b, 0.0), mwidth.Environment(me, be, ke)
    if renderer == "direct":
        ctl = mwidth.Controller(T, mwidth.Filter.cascade(2, 25.0), delay, M=kw["M"], F_max=1e6)
        res = simulate(dev, ctl, e, samples=N, F_act_max=1e6, quantize=False, excitation=Fe,
                       K=kw["K"], B=kw["B"])
        step = direct_step(kw["K"], kw["B"], kw["M"], 25.0)
    else:
        ctl = mwidth.Controller(T, mwidth.Filter.cascade(2, 25.0), delay, M=0.0, F_max=1e6)
        res = simulate(dev, ctl, e, samples=N, F_act_max=1e6, quantize=False, excitation=Fe,
                       renderer="indirect", **kw)
        step = indirect_step(kw["Mp"], kw["Kc"], kw["Bc"])
    assert res.diverged_at is None
    sys = closed_loop(m + me, b + be, ke, delay, step)
    _, y, _ = sps.dlsim(sys, Fe[:, None])
    x = y[:, 0]
    assert np.max(np.abs(x)) > 1e-5                       # it moved
    assert np.max(np.abs(res.x - x)) <= 1e-9 * np.max(np.abs(x))


def radius(sys: sps.StateSpace) -> float:
    z = np.linalg.eigvals(sys.A)
    return float(np.max(np.abs(z[np.abs(z - 1.0) > 1e-7])))


# ---- the daemon ----------------------------------------------------------------

@pytest.fixture(scope="module")
def rtd(root: Path, built_lib: Path) -> Path:
    make("build/mwidth-rtd")
    return root / "build" / "mwidth-rtd"


def run(rtd: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(rtd), *args], capture_output=True, text=True, timeout=60)


def sets(**kv: object) -> list[str]:
    return [a for k, v in kv.items() for a in ("--set", f"law.{k}={v}")]


def stable_range(out: str, p: str) -> tuple[float, float]:
    s = re.search(rf"stable range {p} in \[(\S+), (\S+)\] kg", out)
    return float(s.group(1)), float(s.group(2))


def test_daemon_indirect_dry_run(rtd: Path) -> None:
    r = run(rtd, "--dry-run", "--set", "preflight.envs=none", "--set", "preflight.margin=0",
            *sets(renderer="indirect", Mp=0.002, Kc=800, Bc=0.3))
    assert r.returncode == 0, r.stderr
    assert "renderer indirect, Mp = 0.002 kg, Kc = 800 N/m, Bc = 0.3 N*s/m" in r.stdout
    lo, hi = stable_range(r.stdout, "Mp")
    assert 0 < lo < 0.002 < hi
    # each bound is where the closed loop assembled here (the daemon's default
    # device, delay 1) crosses |z| = 1, the free translation's z = 1 left out
    for bound in (lo, hi):
        rad = [radius(closed_loop(m, b, 0.0, 1, indirect_step(f * bound, 800.0, 0.3))) for f in (0.99, 1.01)]
        assert (rad[0] - 1) * (rad[1] - 1) < 0, (bound, rad)
    # past the limit: refused
    r = run(rtd, "--dry-run", "--set", "preflight.envs=none", *sets(renderer="indirect", Mp=1.2 * hi, Kc=800, Bc=0.3))
    assert r.returncode == 2
    assert "Mp = " in r.stderr and "unstable" in r.stderr


def test_daemon_wall_dry_run(rtd: Path) -> None:
    r = run(rtd, "--dry-run", "--set", "preflight.envs=none", "--set", "preflight.margin=0",
            *sets(K=500, B=0.5, M=0.05))
    assert r.returncode == 0, r.stderr
    assert "renderer direct, K = 500 N/m, B = 0.5 N*s/m, M = 0.05 kg" in r.stdout
    lo, hi = stable_range(r.stdout, "M")
    assert lo < 0.05 < hi
    r = run(rtd, "--dry-run", "--set", "preflight.envs=none", "--set", "preflight.margin=0", *sets(K=500, B=0.5, M=1.1 * hi))
    assert r.returncode == 2
    assert "M = " in r.stderr and "unstable" in r.stderr
    r = run(rtd, "--dry-run", "--set", "preflight.envs=none", "--set", "preflight.margin=0.2", *sets(K=500, B=0.5, M=0.95 * hi))
    assert r.returncode == 2
    assert "is outside the allowed range" in r.stderr
    r = run(rtd, "--dry-run", "--set", "preflight.envs=none", *sets(K=1e6))
    assert r.returncode == 2 and "unstable" in r.stderr


def test_daemon_pure_mass_unchanged(rtd: Path) -> None:
    r = run(rtd, "--dry-run", "--set", "preflight.envs=none")
    assert r.returncode == 0, r.stderr
    assert "renderer" not in r.stdout.split("# preflight", 1)[1]
    assert "noise-free |M| <=" in r.stdout


@pytest.mark.parametrize("kv,key", [
    (dict(renderer="indirect", Mp=0), "law.Mp"),
    (dict(renderer="indirect", Mp=-1), "law.Mp"),
    (dict(renderer="indirect", Kc=0), "law.Kc"),
    (dict(renderer="indirect", Bc=-1), "law.Bc"),
    (dict(renderer="indirect", Kc="inf"), "law.Kc"),
    (dict(K="nan"), "law.K"),
    (dict(B="1e12"), "law.B"),
    (dict(renderer="virtual"), "law.renderer"),
])
def test_daemon_bad_values_exit_2_naming_the_key(rtd: Path, kv: dict, key: str) -> None:
    r = run(rtd, "--dry-run", *sets(**kv))
    assert r.returncode == 2
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and key in lines[0], r.stderr


def test_daemon_report_names_the_renderer(rtd: Path, tmp_path: Path) -> None:
    out = tmp_path / "r.json"
    r = run(rtd, "--duration", "0.05", "--json", str(out), "--set", "daemon.overrun_fault_us=10000000",
            "--set", "daemon.overrun_max_consecutive=1000000", "--set", "daemon.dma_latency=false",
            *sets(renderer="indirect", Mp=0.002, Kc=800, Bc=0.3))
    assert r.returncode == 0, r.stderr
    rep = json.loads(out.read_text())
    assert rep["renderer"] == {"kind": "indirect", "Mp": 0.002, "Kc": 800.0, "Bc": 0.3}


def test_daemon_sweep_needs_the_direct_renderer(rtd: Path) -> None:
    r = run(rtd, "--dry-run", "--set", "experiment.mode=sweep", *sets(renderer="indirect", Mp=0.002, Kc=800))
    assert r.returncode == 2
    assert "experiment.mode = sweep" in r.stderr and "law.renderer" in r.stderr
