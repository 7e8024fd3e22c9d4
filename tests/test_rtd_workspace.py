# SPDX-License-Identifier: BSD-3-Clause
"""mwidth-rtd and the device's workspace (rt/experiment.h): the default chirp
runs to its end inside half the workspace and `mwidth identify` recovers the
preset's m, b and c from its log; the other experiments (impulse, shake, hold,
sweep) stay inside too, checked by the library's plant simulator driven from
Python with the forces as rt/experiment.h defines them; an explicit amplitude
beyond the rule, or above safety.force_limit, is refused with exit 2 and one
line; leaving the workspace at run time is a fault with zero force and the
amplifier off."""
from __future__ import annotations

import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mwidth._ffi import ffi, lib
from mwidth.gate import DEFAULTS
from mwidth.presets import device, environment
from mwidth.sim import Plant

from conftest import make

T = 1e-3
RELAX = ["--set", "daemon.overrun_fault_us=10000000", "--set", "daemon.overrun_max_consecutive=1000000",
         "--set", "daemon.dma_latency=false"]
# the excitation runs keep the instability detector on (safety.monitor = on, the default): an
# excitation's own motion is no instability
PLAN = re.compile(r"# experiment: (\w+), A = (\S+) N(?:, (\S+) -> (\S+) Hz over (\S+) s| at (\S+) Hz for (\S+) s"
                  r"| for (\S+) s)?; predicted excursion (\S+) m")


@pytest.fixture(scope="module")
def rtd(root: Path, built_lib: Path) -> Path:
    make("build/mwidth-rtd")
    return root / "build" / "mwidth-rtd"


def run(rtd: Path, *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([str(rtd), *args], capture_output=True, text=True, timeout=timeout)


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def workspace(name: str) -> float:
    out = ffi.new("double *")
    assert lib.mw_device_preset_workspace(name.encode(), out) == 0
    return float(out[0])


def plan(rtd: Path, *args: str) -> dict:
    """The experiment the daemon chose (its --dry-run line: A, f1 and lengths
    to 6 digits, the prediction to 4)."""
    r = run(rtd, "--dry-run", *args)
    assert r.returncode == 0, r.stderr
    m = PLAN.search(r.stdout)
    assert m, r.stdout
    g = m.groups()
    out = {"mode": g[0], "A": float(g[1]), "pred": float(g[8])}
    if g[2]:
        out.update(f1=float(g[2]), f2=float(g[3]), D=float(g[4]))
    if g[5]:
        out.update(f=float(g[5]), D=float(g[6]))
    if g[7]:
        out.update(D=float(g[7]))
    return out


def one_line_refusal(r: subprocess.CompletedProcess) -> str:
    assert r.returncode == 2, r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("mwidth-rtd: refused: ")
    return lines[0][len("mwidth-rtd: refused: "):]


def force(p: dict, t0: float, n: int) -> np.ndarray:
    """F_exo of rt/experiment.h over n cycles, written from its text."""
    tp = np.arange(n) * T - t0
    on = tp >= 0
    if p["mode"] == "chirp":
        f1, f2, D = p["f1"], p["f2"], p["D"]
        on &= tp < D
        return np.where(on, p["A"] * np.cos(2 * np.pi * (f1 * tp + (f2 - f1) * tp**2 / (2 * D))), 0.0)
    if p["mode"] == "shake":
        on &= tp < p["D"]
        return np.where(on, p["A"] * np.cos(2 * np.pi * p["f"] * tp), 0.0)
    if p["mode"] == "hold":
        on &= tp < p["D"]
        return np.where(on, p["A"], 0.0)
    raise ValueError(p["mode"])


def simulate(dev, env, F: np.ndarray, tail_s: float) -> np.ndarray:
    """The library's plant under F and then tail_s of zero force (the coast
    after the run): the true position."""
    pl = Plant(m=dev.m, b=dev.b, c=dev.c, delta=dev.delta, me=env.me, be=env.be, ke=env.ke, T=T,
               x_max=100.0, v_max=1000.0)
    x, _ = pl.run(np.concatenate([F, np.zeros(int(tail_s / T))]))
    return x


@pytest.mark.slow
def test_default_chirp_runs_20_s_and_identifies_the_preset(rtd: Path, tmp_path: Path) -> None:
    """The acceptance run: the default chirp on the default device for 20 s
    ends by its duration, inside half the workspace, and identify gives the
    preset's m, b and c within 2 %."""
    log = tmp_path / "run.csv"
    r = run(rtd, "--experiment", "chirp", "--duration", "20", "--log", str(log), *RELAX)
    assert r.returncode == 0, r.stderr
    assert "stopped (duration) after 20000 cycles" in r.stderr
    d = read_csv(log)
    name = DEFAULTS["device"]
    assert np.abs(d["x"] - d["x"][0]).max() <= 0.5 * workspace(name)
    idn = subprocess.run([sys.executable, "-m", "mwidth", "identify", str(log), "--json"],
                         capture_output=True, text=True, timeout=120)
    assert idn.returncode == 0, idn.stderr
    got = json.loads(idn.stdout)
    want = device(name)
    for k in ("m", "b", "c"):
        assert got[k] == pytest.approx(getattr(want, k), rel=0.02), (k, got, want)


def test_default_chirp_short_run_stays_inside(rtd: Path, tmp_path: Path) -> None:
    """The same chirp cut at 4 s: exit 0, within half the workspace, and the
    logged force is the documented cosine-phase chirp."""
    log = tmp_path / "run.csv"
    r = run(rtd, "--experiment", "chirp", "--duration", "4", "--log", str(log), *RELAX)
    assert r.returncode == 0, r.stderr
    d = read_csv(log)
    name = DEFAULTS["device"]
    assert len(d["x"]) == 4000
    assert np.abs(d["x"] - d["x"][0]).max() <= 0.5 * workspace(name)
    p = plan(rtd, "--experiment", "chirp", "--duration", "4")
    assert p["f2"] == 5.0 and 0.1 <= p["f1"] <= 0.8 * p["f2"]
    amp = (d["flags"].astype(int) & 1) == 1
    F = force(p, 0.5, len(d["x"]))
    # the printed A and f1 carry 6 digits (a phase error below 1e-4 rad by 3.5 s); a sine would be A off
    assert np.allclose(d["F_e"][amp], F[amp], atol=1e-3 * p["A"])


def test_amplitude_above_force_limit_is_refused(rtd: Path) -> None:
    assert one_line_refusal(run(rtd, "--dry-run", "--experiment", "impulse", "--set", "safety.force_limit=2",
                                "--set", "experiment.amplitude=2.5")) == (
        "experiment.amplitude (2.5 N) must be <= safety.force_limit (2 N): a larger excitation would trip "
        "the force limit")
    assert run(rtd, "--dry-run", "--experiment", "impulse", "--set", "safety.force_limit=2",
               "--set", "experiment.amplitude=2").returncode == 0


@pytest.mark.parametrize("mode", ["chirp", "shake", "hold", "impulse"])
def test_explicit_amplitude_beyond_the_rule_is_refused_with_the_largest(rtd: Path, mode: str) -> None:
    """A too-large amplitude names the key and the largest allowed value; that
    value passes, 2 % more does not."""
    extra = {"impulse": ["--set", "device.workspace_m=0.002"],     # a 9 N tap coasts 7 cm
             "hold": ["--set", "experiment.hold_duration_s=1"]}.get(mode, [])   # else the hold shortens
    msg = one_line_refusal(run(rtd, "--dry-run", "--experiment", mode, "--set", "experiment.amplitude=9", *extra))
    m = re.fullmatch(r"experiment\.amplitude = 9 N: the (\w+)'s predicted excursion (\S+) m exceeds half of "
                     r"device\.workspace_m = (\S+) m; at most (\S+) N \(rt/experiment\.h states the rule\)", msg)
    assert m, msg
    assert m.group(1) == mode and float(m.group(2)) > 0.5 * float(m.group(3))
    a_max = float(m.group(4))
    assert 0 < a_max < 9
    f1 = []
    if mode == "chirp":   # the start frequency the 9 N chose, so that only the amplitude changes
        f1 = ["--set", f"experiment.chirp_f1={0.8 * 5}"]
    ok = run(rtd, "--dry-run", "--experiment", mode, "--set", f"experiment.amplitude={a_max * 0.999}", *f1, *extra)
    assert ok.returncode == 0, ok.stderr
    assert one_line_refusal(run(rtd, "--dry-run", "--experiment", mode, "--set",
                                f"experiment.amplitude={a_max * 1.02}", *f1, *extra)).startswith(
        "experiment.amplitude = ")
    # --force-unsafe: a warning, and the run-time workspace check still holds
    w = run(rtd, "--dry-run", "--force-unsafe", "--experiment", mode, "--set", "experiment.amplitude=9", *extra)
    assert w.returncode == 0, w.stderr
    assert "WARNING: --force-unsafe: experiment.amplitude = 9 N" in w.stderr


# devices with and without friction, free and coupled to a spring (sim.env = soft: its resonance,
# 1.1 Hz with the Phantom, lies inside a chirp band)
CASES = [("phantom-l2", "none"), ("phantom-l1", "none"), ("small", "none"), ("large", "none"),
         ("phantom-l2", "soft"), ("medium", "soft")]


@pytest.mark.parametrize("name, env", CASES)
@pytest.mark.parametrize("mode", ["chirp", "shake", "hold"])
def test_default_experiments_stay_inside_half_the_workspace(rtd: Path, name: str, env: str, mode: str) -> None:
    """The daemon's defaults by the rule, simulated independently (the
    library's plant under the documented force, then 3 s of coasting): the
    device stays within half the workspace, and the rule's prediction is at
    least what the simulation shows (the rule is conservative)."""
    dur = ["--duration", "6"] if mode == "chirp" else []
    p = plan(rtd, "--experiment", mode, "--set", f"device.preset={name}", "--set", f"sim.env={env}", *dur)
    half = 0.5 * workspace(name)
    assert p["pred"] <= half * (1 + 1e-9)
    n = int((6.0 if mode == "chirp" else 0.5 + p["D"] + T) / T)
    x = simulate(device(name), environment(env), force(p, 0.5, n), tail_s=3.0)
    excursion = float(np.abs(x).max())
    assert excursion <= half * (1 + 1e-5)          # A, f1 and D as printed: 6 digits
    assert excursion <= p["pred"] * (1 + 5e-4)      # the prediction printed to 4 digits
    assert excursion > 0 or p["A"] <= device(name).c   # it moved, unless friction holds it


@pytest.mark.parametrize("name", ["phantom-l2", "small"])
def test_default_impulse_and_sweep_stay_inside(rtd: Path, name: str) -> None:
    """The impulse, and the sweep's impulse per M step, on the free device:
    the rule's amplitude, simulated (impulses of the sweep repeated every
    dwell, each pushing the same way) within half the workspace."""
    half = 0.5 * workspace(name)
    dev = device(name)
    p = plan(rtd, "--experiment", "impulse", "--set", f"device.preset={name}")
    n_pulse = round(0.005 / T)
    F = np.zeros(int(1.0 / T))
    F[round(0.5 / T):round(0.5 / T) + n_pulse] = p["A"]
    x = simulate(dev, environment("none"), F, tail_s=5.0)
    assert np.abs(x).max() <= min(half * (1 + 1e-5), p["pred"] * (1 + 5e-4))   # the printed digits
    s = plan(rtd, "--experiment", "sweep", "--set", f"device.preset={name}")
    steps = round(0.5 / 0.01) + 1            # the default sweep: 0 -> 0.5 kg by 0.01 kg
    w = round(0.25 / T)                      # dwell: the impulse and whole windows of 0.25 s within 1 s
    dwell = n_pulse + (round(1.0 / T) - n_pulse) // w * w
    F = np.zeros(steps * dwell)              # at M = 0 throughout: the plant alone (M > 0 adds mass)
    for i in range(steps):
        F[i * dwell:i * dwell + n_pulse] = s["A"]
    x = simulate(dev, environment("none"), F, tail_s=5.0)
    assert np.abs(x).max() <= min(half * (1 + 1e-5), s["pred"] * (1 + 5e-4))
    assert s["A"] <= p["A"]


# the shake from t = 0: the growth rule of the live detector compares each 0.5 s window with the one
# before, and a shake after a quiet window "grows" (it is an exogenous oscillation)
@pytest.mark.parametrize("mode, extra", [("shake", ["--set", "experiment.start_s=0"]), ("hold", [])])
def test_shake_and_hold_run_to_their_end(rtd: Path, tmp_path: Path, mode: str, extra: list[str]) -> None:
    """The daemon runs the shake and the hold to their end (exit 0) inside
    half the workspace, with the documented force."""
    log = tmp_path / "run.csv"
    r = run(rtd, "--experiment", mode, "--log", str(log), *RELAX, *extra)
    assert r.returncode == 0, r.stderr
    assert "stopped (experiment finished)" in r.stderr
    p = plan(rtd, "--experiment", mode, *extra)
    t0 = 0.0 if extra else 0.5
    d = read_csv(log)
    name = DEFAULTS["device"]
    assert np.abs(d["x"] - d["x"][0]).max() <= 0.5 * workspace(name)
    assert abs(len(d["x"]) - (t0 + p["D"]) / T) <= 2          # ends in the cycle after it (D printed to 4 digits)
    F = force(p, t0, len(d["x"]))
    amp = (d["flags"].astype(int) & 1) == 1
    assert np.allclose(d["F_e"][amp][:-1], F[amp][:-1], atol=1e-3 * p["A"])


def test_leaving_the_workspace_is_a_fault_with_zero_force(rtd: Path, tmp_path: Path) -> None:
    """A forced 1 N hold for 1 s (at 1 N the rule allows 55 ms) against a 5 cm
    workspace: the run stops with the workspace fault in the first cycle
    beyond 5 cm, that cycle's command is zero force with the amplifier off,
    and every cycle before was inside."""
    log = tmp_path / "run.csv"
    ws = 0.05
    r = run(rtd, "--experiment", "hold", "--force-unsafe", "--set", "experiment.amplitude=1",
            "--set", "experiment.hold_duration_s=1", "--set", f"device.workspace_m={ws}", "--log", str(log),
            *RELAX)
    assert r.returncode == 1, r.stderr
    assert "WARNING: --force-unsafe: experiment.amplitude = 1 N" in r.stderr
    m = re.search(r"fault: left the workspace: x = (\S+) m is (\S+) m from the start (\S+) m, outside \+-(\S+) m "
                  r"\(device\.workspace_m\) \(MW_ERANGE\) at cycle (\d+); force zeroed, amplifier off", r.stderr)
    assert m, r.stderr
    assert float(m.group(4)) == ws
    d = read_csv(log)
    k = int(m.group(5))
    dist = np.abs(d["x"] - d["x"][0])
    assert dist[k] > ws and np.all(dist[:k] <= ws)
    assert float(m.group(1)) == pytest.approx(d["x"][k], rel=1e-6)
    assert d["F_e"][k] == 0.0 and (int(d["flags"][k]) & 1) == 0
    # the free mass under 1 N - c from rest: x = (A - c)/b (t - tau (1 - e^(-t/tau))), tau = m/b; the
    # encoder's floor and the 3 cycles before the amplifier are within a few counts of it
    dev = device(DEFAULTS["device"])
    tau = dev.m / dev.b
    t = (k - round(0.5 / T)) * T
    x_pred = (1 - dev.c) / dev.b * (t - tau * (1 - math.exp(-t / tau)))
    assert dist[k] == pytest.approx(x_pred, abs=0.003)


def test_the_rule_as_documented(rtd: Path) -> None:
    """The chosen chirp start and the impulse's prediction for the free
    Phantom, recomputed from the text of rt/experiment.h (scipy's root finder
    on the chirp's prediction = W/2)."""
    from scipy.optimize import brentq
    dev = device("phantom-l2")
    m, b, c = dev.m, dev.b, dev.c
    half = 0.5 * workspace("phantom-l2")

    def coast(v: float) -> float:
        return m / b * (v - c / b * math.log1p(b * v / c))

    def V(A: float, w: float) -> float:      # no spring: |Z|^2 = b^2 + (m w)^2
        z2 = b * b + (m * w) ** 2
        return (math.sqrt(b * b * c * c + z2 * (A * A - c * c)) - b * c) / z2

    def chirp(f1: float, A: float = 1.0, f2: float = 5.0, D: float = 20.0, t_end: float = 19.5) -> float:
        fe = f1 + (f2 - f1) * min(t_end, D) / D
        w1 = 2 * math.pi * f1                # the free mass's amplitude falls with frequency
        return 2 * V(A, w1) / w1 + coast(V(A, 2 * math.pi * fe))

    f1 = brentq(lambda f: chirp(f) - half, 0.1, 4.0, xtol=1e-9)
    p = plan(rtd, "--experiment", "chirp", "--duration", "20")
    assert p["A"] == 1.0 and p["f1"] == pytest.approx(f1, rel=1e-5)     # printed to 6 digits
    v0 = 1.0 * 0.005 / m
    q = plan(rtd, "--experiment", "impulse")
    assert q["pred"] == pytest.approx(v0 * 0.005 + coast(v0), rel=6e-4)  # printed to 4 digits
    w = 2 * math.pi * 5.0                    # the shake: 1 N at 5 Hz
    q = plan(rtd, "--experiment", "shake")
    assert q["A"] == 1.0 and q["pred"] == pytest.approx(2 * V(1.0, w) / w + coast(V(1.0, w)), rel=6e-4)
    # the hold: 0.5 s (the shortest default), its amplitude the one whose push of ceil(D/T) + 1
    # periods and coast reach W/2
    q = plan(rtd, "--experiment", "hold")
    A, D = q["A"], (math.ceil(q["D"] / T - 1e-9) + 1) * T
    tau, An = m / b, q["A"] - c
    v = An / b * (1 - math.exp(-D / tau))
    assert q["D"] == 0.5 and c < A < 1.0
    assert An / b * (D - tau * (1 - math.exp(-D / tau))) + coast(v) == pytest.approx(half, rel=1e-4)
