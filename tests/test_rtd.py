# SPDX-License-Identifier: BSD-3-Clause
"""mwidth-rtd end to end on the sim backend (the library's plant simulator):
SIGTERM shutdown with CSV log and latency summary, the logged forces against an
independent numpy implementation of eq. 4 and the F_act = -F sign, the
impulse displacement against the closed-form free-mass-with-friction motion,
the preflight gate against closed-loop poles computed with scipy, the M-sweep
against the predicted stability bound, configuration and CLI errors."""
from __future__ import annotations

import csv
import json
import math
import os
import re
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from scipy import signal as sps
from conftest import make

# phantom-l2 of Table IV: m, b, c, delta (lib/model/device.c)
m, b, c, delta = 0.094, 0.13, 0.11, 52.5e-6
T = 1e-3
RELAX = ["--set", "daemon.overrun_fault_us=10000000", "--set", "daemon.overrun_max_consecutive=1000000",
         "--set", "daemon.dma_latency=false"]


@pytest.fixture(scope="module")
def rtd(root: Path, built_lib: Path) -> Path:
    make("build/mwidth-rtd")
    return root / "build" / "mwidth-rtd"


def run(rtd: Path, *args: str, timeout: float = 30) -> subprocess.CompletedProcess:
    return subprocess.run([str(rtd), *args], capture_output=True, text=True, timeout=timeout)


def read_csv(path: Path) -> dict[str, np.ndarray]:
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


@pytest.mark.parametrize("sig, seconds", [(signal.SIGTERM, 2.5), (signal.SIGINT, 1.0)])
def test_sim_signal_csv_summary(rtd: Path, tmp_path: Path, sig: int, seconds: float) -> None:
    log = tmp_path / "run.csv"
    p = subprocess.Popen([str(rtd), "--log", str(log), "-M", "0.03", *RELAX],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(seconds)
    p.send_signal(sig)
    out, err = p.communicate(timeout=10)
    assert p.returncode == 0, err
    assert "stopped (signal)" in err
    cycles = int(re.search(r"stopped \(signal\) after (\d+) cycles", err).group(1))
    total = int(re.search(r"# Total: (\d+)", out).group(1))
    written, dropped = map(int, re.search(r"# Log: (\d+) records written, (\d+) dropped", out).groups())
    assert dropped == 0
    assert written == total == cycles
    # never more cycles than periods elapsed; how many fewer depends on start-up
    # and on the machine's load, so only "it ran" is asserted below that
    assert 100 < total <= seconds / T + 100
    for key in ("Min Latencies", "Avg Latencies", "Max Latencies", "Histogram Overflows"):
        assert f"# {key}:" in out
    d = read_csv(log)
    assert len(d["cycle"]) == total
    assert np.array_equal(d["cycle"], np.arange(total))
    # wake-ups one period apart: the median spacing is T within 2 %
    assert abs(np.median(np.diff(d["t_wake_s"])) - T) < 0.02 * T
    assert np.all(np.diff(d["t_wake_s"]) > 0)
    amp = (d["flags"].astype(int) & 1) == 1
    # amplifier off for the first valid_frames - 1 = 2 cycles, commanded force 0 there
    assert not amp[:2].any() and amp[2:].all()
    assert np.all(d["F_e"][~amp] == 0.0)
    # device at rest at x0 = 0: the law was reset there, so every force is exactly zero
    assert np.all(d["F_N"] == 0.0)


def law_numpy(x: np.ndarray, M: float, n: int, f0: float, F_max: float) -> np.ndarray:
    """eq. 4 independently: D(z) double back-difference primed at x[0] (device at
    rest), n first-order sections y = a y + (1-a) u, a = exp(-w0 T), saturation."""
    xp = np.concatenate([[x[0], x[0]], x])
    acc = (xp[2:] - 2 * xp[1:-1] + xp[:-2]) / T**2
    a = math.exp(-2 * math.pi * f0 * T)
    y = acc
    for _ in range(n):
        y = sps.lfilter([1 - a], [1, -a], y)
    return np.clip(M * y, -F_max, F_max)


def test_sim_impulse_law_and_displacement(rtd: Path, tmp_path: Path) -> None:
    log = tmp_path / "imp.csv"
    A, w, t0, M = 1.0, 0.020, 0.100, 0.03
    r = run(rtd, "--duration", "1.0", "--log", str(log), "-M", str(M), "--experiment", "impulse",
            "--set", f"experiment.amplitude={A}", "--set", f"experiment.width_s={w}",
            "--set", f"experiment.start_s={t0}", *RELAX)
    assert r.returncode == 0, r.stderr
    d = read_csv(log)
    x = d["counts"] * delta
    assert np.allclose(d["x"], x, rtol=1e-8, atol=1e-12)
    F = law_numpy(x, M, 2, 30.0, 10.0)
    assert np.allclose(d["F_N"], F, rtol=1e-6, atol=1e-9)
    exo = np.where((d["flags"].astype(int) & 0x10) != 0, A, 0.0)
    assert int(np.count_nonzero(exo)) == round(w / T)           # 20 samples of 1 N
    assert np.argmax(exo > 0) == round(t0 / T)
    # actuator sign (eq. 40): F_act = -F + F_exo
    assert np.allclose(d["F_e"], -F + exo, rtol=1e-6, atol=1e-9)


def test_sim_chirp_excitation(rtd: Path, tmp_path: Path) -> None:
    log = tmp_path / "chirp.csv"
    A, f1, f2, D, t0 = 0.2, 1.0, 5.0, 0.5, 0.1
    r = run(rtd, "--log", str(log), "-M", "0", "--experiment", "chirp", "--set", f"experiment.amplitude={A}",
            "--set", f"experiment.chirp_f1={f1}", "--set", f"experiment.chirp_f2={f2}",
            "--set", f"experiment.chirp_duration_s={D}", "--set", f"experiment.start_s={t0}", *RELAX)
    assert r.returncode == 0, r.stderr
    assert "stopped (experiment finished)" in r.stderr
    d = read_csv(log)
    k = d["cycle"]
    tp = k * T - t0
    # linear chirp f1 -> f2 over D in cosine phase: phase 2 pi (f1 t' + (f2 - f1) t'^2 / (2 D)); M = 0 so F_act
    # is the excitation
    want = np.where((tp >= 0) & (tp < D), A * np.cos(2 * np.pi * (f1 * tp + (f2 - f1) * tp**2 / (2 * D))), 0.0)
    assert np.allclose(d["F_e"], want, atol=1e-8)
    assert len(k) == round((t0 + D) / T) + 1          # ends in the first cycle after the chirp


def free_mass_stop(A: float, w: float) -> float:
    """Distance of m x'' = A - c - b x' for w seconds from rest, then
    m x'' = -c - b x' until it stops (closed form; x' > 0 throughout)."""
    tau = m / b
    v1 = (A - c) / b * (1 - math.exp(-w / tau))
    x1 = (A - c) / b * (w - tau * (1 - math.exp(-w / tau)))
    ts = tau * math.log(1 + b * v1 / c)
    x2 = tau * (v1 + c / b) * (1 - math.exp(-ts / tau)) - c / b * ts
    return x1 + x2


def test_sim_impulse_moves_free_mass_as_physics_says(rtd: Path, tmp_path: Path) -> None:
    log = tmp_path / "free.csv"
    A, w = 1.0, 0.020
    r = run(rtd, "--duration", "0.8", "--log", str(log), "-M", "0", "--experiment", "impulse",
            "--set", f"experiment.amplitude={A}", "--set", f"experiment.width_s={w}",
            "--set", "experiment.start_s=0.05", *RELAX)
    assert r.returncode == 0, r.stderr
    d = read_csv(log)
    moved = (d["counts"][-1] - d["counts"][0]) * delta
    want = free_mass_stop(A, w)          # about 17 mm
    assert abs(moved - want) <= 2 * delta, (moved, want)
    assert np.all(np.diff(d["counts"][-100:]) == 0)   # stopped by Coulomb friction


def closed_loop_radius(M: float, n: int = 2, f0: float = 30.0, k: int = 1) -> float:
    """Largest |pole| of 1 + M G(z) D(z) H(z)^n z^-k (eq. 22), G the ZOH of
    1/(m s^2 + b s) (scipy), excluding the position mode at z = 1."""
    a = math.exp(-2 * math.pi * f0 * T)
    # H^n = (1 - a)^n z^n / (z - a)^n: coefficients in powers of z, highest first
    return closed_loop_radius_ba(M, (1 - a) ** n * np.eye(1, n + 1, 0).ravel(),
                                 np.polynomial.polynomial.polypow([-a, 1], n)[::-1], k)


def closed_loop_radius_ba(M: float, bz: np.ndarray, az: np.ndarray, k: int = 1) -> float:
    """The same for any low-pass H = B(z)/A(z) of equal degree (scipy's b, a:
    z^-1 coefficients, i.e. those of z^N, z^(N-1), ...)."""
    num, den, _ = sps.cont2discrete(([1.0], [m, b, 0.0]), T, method="zoh")
    Ng, Dg = np.trim_zeros(np.ravel(num), "f"), np.ravel(den)
    zk = np.zeros(k + 1); zk[0] = 1.0                       # z^k
    lhs = np.polymul(np.polymul(Dg, [T**2, 0, 0]), np.polymul(az, zk))
    rhs = M * np.polymul(np.polymul(Ng, [1, -2, 1]), bz)
    p = np.polyadd(lhs, rhs)
    roots = np.roots(p)
    roots = roots[np.abs(roots - 1) > 1e-6]
    return float(np.max(np.abs(roots)))


def preflight(out: str) -> tuple[float, float, float, float, float]:
    s = re.search(r"stable range M in \[(\S+), (\S+)\] kg.*allowed with margin \[(\S+), (\S+)\] kg", out)
    nf = re.search(r"noise-free \|M\| <= (\S+) kg", out)
    return (*map(float, s.groups()), float(nf.group(1)))


def test_dry_run_preflight_numbers(rtd: Path) -> None:
    r = run(rtd, "--dry-run", "--set", "preflight.envs=none", "--set", "preflight.margin=0.1")
    assert r.returncode == 0, r.stderr
    assert "# verdict: OK" in r.stdout
    M_min, M_max, lo, hi, nf = preflight(r.stdout)
    # the positive bound for env none: closed-loop poles (scipy ZOH, numpy roots) cross |z| = 1 there
    assert closed_loop_radius(0.99 * M_max) < 1.0 < closed_loop_radius(1.01 * M_max)
    assert hi == pytest.approx(0.9 * M_max, rel=1e-5)
    # eq. 37: 2 c / (delta ||D H^n||_1), the l1 norm summed from the impulse response here
    imp = np.zeros(20000); imp[0] = 1.0
    a = math.exp(-2 * math.pi * 30.0 * T)
    h = sps.lfilter([(1 - a) ** 2], np.polymul([1, -a], [1, -a]), imp)
    gk = np.diff(np.concatenate([[0.0, 0.0], h]), 2) / T**2
    l1 = float(np.sum(np.abs(gk)))
    assert nf == pytest.approx(2 * c / (delta * l1), rel=1e-6)
    # the effective configuration parses back to the same configuration
    cfg = r.stdout.split("# effective configuration\n", 1)[1].split("\n\n# preflight")[0]
    assert "[law]" in cfg and "M = 0" in cfg


def test_preflight_refuses_and_force_unsafe(rtd: Path) -> None:
    r = run(rtd, "--dry-run")
    M_min, M_max, lo, hi, nf = preflight(r.stdout)
    M = round(hi + 0.5 * (M_max - hi), 4)          # stable, but inside the margin
    r = run(rtd, "-M", str(M), "--duration", "0.1", *RELAX)
    assert r.returncode == 2
    assert f"M = {M:g} kg is outside the allowed range" in r.stderr
    assert "--force-unsafe overrides" in r.stderr
    r = run(rtd, "-M", str(M), "--duration", "0.1", "--force-unsafe", *RELAX)
    assert r.returncode == 0, r.stderr
    assert "WARNING: --force-unsafe" in r.stderr
    assert "exceeds the noise-free bound" in r.stderr


def test_m_sweep_stops_at_the_predicted_bound(rtd: Path, tmp_path: Path) -> None:
    # eq. 22 is the linear, friction-free loop, so the simulated device is exactly that
    # model here: no Coulomb friction (c = 0), lock-step sim backend (force from x[k]
    # held over [kT, (k+1)T]: delay 0) and no saturation of the law (a clipped force
    # bounds the growth)
    lin = ["--set", "device.c=0", "--set", "preflight.delay=0", "--set", "preflight.envs=none",
           "--set", "preflight.margin=0", "--set", "law.F_max=1000", "--set", "safety.force_limit=1000"]
    r = run(rtd, "--dry-run", *lin)
    M_max = preflight(r.stdout)[1]
    assert closed_loop_radius(0.99 * M_max, k=0) < 1.0 < closed_loop_radius(1.01 * M_max, k=0)
    step = 0.1
    start = round(M_max - 2.5 * step, 4)       # steps 2.5, 1.5, 0.5 below and 0.5 above M_max
    log = tmp_path / "sweep.csv"
    r = run(rtd, "--experiment", "sweep", "--log", str(log),
            "--set", f"experiment.sweep_M_start={start}", "--set", f"experiment.sweep_M_stop={start + 5 * step:.4f}",
            "--set", f"experiment.sweep_M_step={step}", "--set", "experiment.sweep_dwell_s=0.6",
            "--set", "experiment.amplitude=0.4", "--set", "experiment.width_s=0.005",
            "--set", "safety.v_max=20", "--duration", "10", "--json", str(tmp_path / "s.json"),
            *lin, *RELAX, timeout=60)
    # an unstable M is a fault: exit 1, zero force and the amplifier off
    assert r.returncode == 1, r.stderr
    assert "force zeroed, amplifier off" in r.stderr
    found = float(re.search(r"# M-sweep: unstable at M = (\S+) kg", r.stdout).group(1))
    assert json.loads((tmp_path / "s.json").read_text())["sweep_unstable_M_kg"] == pytest.approx(found)
    # the JSON's M_kg is the text's: the law's M at the end, not the configured law.M
    M_text = float(re.search(r"# mwidth-rtd sim backend, T = \d+ us, M = (\S+) kg", r.stdout).group(1))
    M_json = json.loads((tmp_path / "s.json").read_text())["M_kg"]
    assert M_json == pytest.approx(M_text, rel=1e-5) and M_json == pytest.approx(found)
    # the first M above the analysis bound M_max is where the sweep must stop
    assert found == pytest.approx(start + 3 * step)
    assert M_max < found <= M_max + step
    d = read_csv(log)
    assert d["M_kg"][-1] == pytest.approx(found)


def test_config_example_documents_every_key(rtd: Path, root: Path) -> None:
    keys = [line.split("\t")[0] for line in run(rtd, "--print-keys").stdout.splitlines()]
    assert len(keys) > 40
    text = (root / "rt/mwidth-rtd.ini.example").read_text()
    section = None
    seen = set()
    for line in text.splitlines():
        if line.startswith("["):
            section = line.strip("[]")
        elif line and not line.startswith(";"):
            seen.add(f"{section}.{line.split('=')[0].strip()}")
    assert seen == set(keys)
    r = run(rtd, "--dry-run", "-c", str(root / "rt/mwidth-rtd.ini.example"))
    d = run(rtd, "--dry-run")
    assert r.returncode == 0 and r.stdout == d.stdout     # the example holds the defaults


def test_config_example_is_generated(rtd: Path, root: Path) -> None:
    """rt/mwidth-rtd.ini.example and its fuzz-corpus copy are --print-config of the
    defaults (`make rt-config-example`), with rounded numbers."""
    r = run(rtd, "--print-config")
    assert r.returncode == 0, r.stderr
    spdx = "; SPDX-License-Identifier: BSD-3-Clause\n"      # the shipped file's licence line
    for f, head in (("rt/mwidth-rtd.ini.example", spdx), ("tests/fuzz/corpus/rt_config/example.ini", "")):
        assert (root / f).read_text() == head + r.stdout, f"{f} is stale: run make rt-config-example"
    assert "margin = 0.1\n" in r.stdout and "width_s = 0.005\n" in r.stdout
    values = "\n".join(line for line in r.stdout.splitlines() if not line.startswith(";"))
    assert not re.search(r"\d{12}", values)           # no 0.10000000000000001 (law.sos's doc quotes scipy's digits)
    # the default force limit is reachable: force_limit <= F_max
    fl = float(re.search(r"^force_limit = (\S+)$", r.stdout, re.M).group(1))
    fm = float(re.search(r"^F_max = (\S+)$", r.stdout, re.M).group(1))
    assert fl <= fm


def test_print_config_is_the_effective_configuration(rtd: Path, tmp_path: Path) -> None:
    r = run(rtd, "--print-config", "-M", "0.03", "--set", "experiment.width_s=0.003", "--period-us", "2000")
    assert r.returncode == 0, r.stderr
    assert "\nM = 0.03\n" in r.stdout and "\nwidth_s = 0.003\n" in r.stdout and "\nperiod_us = 2000\n" in r.stdout
    # the library's f0 range follows the period: Nyquist 1/(2T) = 250 Hz at T = 2 ms
    assert "250) Hz" in r.stdout
    ini = tmp_path / "eff.ini"
    ini.write_text(r.stdout)
    again = run(rtd, "--print-config", "-c", str(ini))
    assert again.returncode == 0 and again.stdout == r.stdout


def one_line_refusal(r: subprocess.CompletedProcess) -> str:
    assert r.returncode == 2, (r.returncode, r.stdout, r.stderr)
    lines = r.stderr.splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("mwidth-rtd: refused: ")
    return lines[0][len("mwidth-rtd: refused: "):]


def test_config_surprises_are_refused(rtd: Path, tmp_path: Path) -> None:
    """The configuration repros of issue 9: each is one line on stderr and exit 2."""
    ini = tmp_path / "zero.ini"
    ini.write_text("[daemon]\nperiod_us=01000\n")
    assert one_line_refusal(run(rtd, "--dry-run", "-c", str(ini))) == (
        f"{ini}: line 2: daemon.period_us must be a decimal integer in [50, 100000] us without leading zeros "
        '(numbers are not octal), got "01000"')
    assert "leading zeros" in one_line_refusal(run(rtd, "--dry-run", "--period-us", "01000"))
    ini = tmp_path / "dup.ini"
    ini.write_text("[law]\nM = 0.01\nn = 2\n[daemon]\n[law]\nM = 0.02\n")
    assert one_line_refusal(run(rtd, "--dry-run", "-c", str(ini))) == (
        f"{ini}: line 6: duplicate key law.M (first set on line 2)")
    assert one_line_refusal(run(rtd, "--dry-run", "-c", "/dev/zero")) == (
        "/dev/zero: not a regular file (a configuration must be a file, not a device, FIFO or directory)")
    fifo = tmp_path / "cfg.fifo"
    os.mkfifo(fifo)
    # a blocking open would wait for a writer forever: the timeout fails the test then
    assert "not a regular file" in one_line_refusal(run(rtd, "--dry-run", "-c", str(fifo), timeout=10))
    assert one_line_refusal(run(rtd, "--dry-run", "-c", str(tmp_path))).endswith("not a regular file "
                                                                               "(a configuration must be a file, "
                                                                               "not a device, FIFO or directory)")
    big = tmp_path / "big.ini"
    big.write_text("; x\n" * (1 << 18) + "[law]\nM = 0\n")
    assert one_line_refusal(run(rtd, "--dry-run", "-c", str(big))) == f"{big}: larger than 1 MiB"
    assert one_line_refusal(run(rtd, "--dry-run", "--experiment", "chirp", "--set", "experiment.chirp_f1=600")) == (
        "experiment.chirp_f1 must be below the Nyquist frequency 1/(2T) = 500 Hz at daemon.period_us = 1000, got 600")
    assert one_line_refusal(run(rtd, "--dry-run", "--experiment", "chirp", "--period-us", "4000",
                                "--set", "experiment.chirp_f2=125")).startswith(
        "experiment.chirp_f2 must be below the Nyquist frequency 1/(2T) = 125 Hz")
    assert one_line_refusal(run(rtd, "--dry-run", "--set", "safety.force_limit=12")) == (
        "safety.force_limit (12 N) must be <= law.F_max (10 N): the law saturates at F_max, so a larger limit "
        "never trips")
    assert one_line_refusal(run(rtd, "--dry-run", "--set", "sim.env=nosuch")) == (
        'sim.env must be none, soft, medium or rigid, got "nosuch"')
    # a law value the library refuses is refused at configuration time, naming the key
    assert one_line_refusal(run(rtd, "--dry-run", "--set", "law.f0=600")) == (
        "law.f0 must be in [0.0159155, 500) Hz at daemon.period_us = 1000, got 600")
    assert one_line_refusal(run(rtd, "--dry-run", "--set", "device.m=1e-5")) == (
        "device.m must be in [0.0001, 10000] kg, got 1e-05")


@pytest.mark.parametrize("args, message", [
    (["--set", "law.n=12"], "law.n must be in [0, 8], got 12"),
    (["--set", "law.nope=1"], "unknown key law.nope"),
    (["--set", "law.f0=600"], "law.f0 must be in [0.0159155, 500) Hz"),
    (["--set", "daemon.ring_records=1000"], "daemon.ring_records must be a power of two"),
    (["--backend", "can"], 'daemon.backend must be sim, usb or serial, got "can"'),
    (["--backend", "serial", "--set", "serial.path=/nonexistent/tty"],
     "serial: /nonexistent/tty: No such file or directory"),
    (["--bogus"], '"--bogus" (--help lists them)'),
    (["--set", "gpio.chip=/dev/null", "--set", "gpio.amp_line=3"], "gpio: cannot open /dev/null"),
    (["--backend", "usb"], "usb: no device 1209:4d57 found"),
])
def test_refusals_name_the_problem(rtd: Path, args: list[str], message: str) -> None:
    r = run(rtd, *args, "--duration", "0.05", *RELAX)
    assert r.returncode == 2
    assert message in r.stderr, r.stderr
    assert r.stderr.count("\n") <= 6


def test_bad_ini_line_number(rtd: Path, tmp_path: Path) -> None:
    ini = tmp_path / "bad.ini"
    ini.write_text("[law]\nM = 0.01\nn = two\n")
    r = run(rtd, "-c", str(ini), "--dry-run")
    assert r.returncode == 2
    assert f"{ini}: line 3: law.n must be a decimal integer" in r.stderr


# the options the daemon has always had, with an argument that is valid for each
KNOWN_OPTIONS = {
    "--config": None, "--set": "law.M=0.01", "--backend": "sim", "--period-us": "1000", "--duration": "0.01",
    "--priority": "80", "--cpu": "-1", "--log": "", "--mass": "0.01", "--experiment": "none",
    "--require-rt": None, "--force-unsafe": None, "--histogram": None, "--dry-run": None, "--json": "-",
    "--print-keys": None, "--print-config": None, "--help": None, "--version": None,
}


def test_help_describes_every_option(rtd: Path, root: Path, tmp_path: Path) -> None:
    r = run(rtd, "--help")
    assert r.returncode == 0 and r.stderr == ""
    helped = re.findall(r"^  (?:-(\w), | {4})--([a-z][a-z-]*)(?:[ =](\S+))?", r.stdout, re.M)
    names = {f"--{n}" for _, n, _ in helped}
    assert set(KNOWN_OPTIONS) <= names, set(KNOWN_OPTIONS) - names
    assert {s for s, _, _ in helped if s} >= {"c", "M", "h"}
    # every option --help describes is one the parser accepts (with its argument)
    ini = tmp_path / "ok.ini"
    ini.write_text("[law]\nM = 0.01\n")
    for short, name, arg in helped:
        value = str(ini) if name == "config" else KNOWN_OPTIONS.get(f"--{name}", "0")
        args = [f"--{name}"] + ([value] if arg else []) + ["--dry-run"]
        out = run(rtd, *args)
        assert "unknown" not in out.stderr and "needs" not in out.stderr, (args, out.stderr)
        assert out.returncode == 0, (args, out.stderr)
        # and a value option without its value is a one-line error naming the option
        if arg:
            missing = run(rtd, "--dry-run", f"--{name}")
            assert missing.returncode == 2 and f"--{name} needs {arg}" in one_line_refusal(missing)
    # and the options it does not describe are refused
    for bad in ("--bogus", "--print", "-x"):
        assert "--help lists them" in one_line_refusal(run(rtd, bad))
    # a key option's help text is the key table's (range and default)
    assert ("--period-us=N [daemon.period_us] loop period T; integer in [50, 100000] us; default 1000"
            in " ".join(r.stdout.split()))


def test_require_rt(rtd: Path) -> None:
    rt_kernel = Path("/sys/kernel/realtime").exists() or "PREEMPT_RT" in os.uname().version
    if rt_kernel and os.geteuid() == 0:
        pytest.skip("kernel is PREEMPT_RT and we are root: --require-rt would be granted")
    r = run(rtd, "--require-rt", "--duration", "0.05")
    assert r.returncode == 2
    assert "--require-rt" in r.stderr
    if not rt_kernel:
        assert "kernel is not PREEMPT_RT" in r.stderr


def test_install_layout(root: Path, tmp_path: Path) -> None:
    dest = tmp_path / "dest"
    make("install-rt", "PREFIX=/usr", f"DESTDIR={dest}")
    exe = dest / "usr/bin/mwidth-rtd"
    assert os.access(exe, os.X_OK)
    unit = (dest / "usr/lib/systemd/system/mwidth-rtd.service").read_text()
    for line in ("ExecStart=/usr/bin/mwidth-rtd --config /etc/mwidth-rtd.ini --require-rt",
                 "LimitRTPRIO=99", "LimitMEMLOCK=infinity", "KillSignal=SIGTERM"):
        assert line in unit
    rule = (dest / "usr/lib/udev/rules.d/60-mwidth-rtd.rules").read_text()
    assert 'ATTR{idVendor}=="1209", ATTR{idProduct}=="4d57"' in rule
    assert (dest / "usr/share/mwidth-rtd/mwidth-rtd.ini.example").is_file()
    r = run(exe, "--version")
    assert r.returncode == 0 and r.stdout.startswith("mwidth-rtd ")


def test_json_summary_consistent_with_its_histogram(rtd: Path, tmp_path: Path) -> None:
    import json
    js = tmp_path / "s.json"
    r = run(rtd, "--duration", "0.5", "--json", str(js), *RELAX)
    assert r.returncode == 0, r.stderr
    d = json.loads(js.read_text())
    assert d["return_code"] == 0 and d["fault"] == "MW_OK" and d["cycles"] == 500
    assert d["filter"] == {"kind": "cascade", "order": 2, "f0": 30}     # the defaults of the key table
    bins = {int(k): v for k, v in d["histogram_us"].items()}
    assert sum(bins.values()) + d["histogram_overflows"] == 500
    # p50 from the bins, recomputed here: the smallest bin holding the 250th sample
    acc, p50 = 0, None
    for b in sorted(bins):
        acc += bins[b]
        if acc >= 250:
            p50 = b
            break
    assert d["p50_latency_us"] == p50
    assert d["min_latency_us"] <= d["avg_latency_us"] <= d["max_latency_us"]
    assert min(bins) == int(d["min_latency_us"])
    assert d["log_dropped"] == 0


def test_help_lists_the_backend_registry(rtd: Path) -> None:
    """--help ends with the registry's backends, one line each, and they are the
    choices the configuration accepts (daemon.backend)."""
    out = run(rtd, "--help").stdout
    listed = re.findall(r"^  (\w+)\s{2,}\S.*$", out.split("from the registry:\n", 1)[1], re.M)
    key = [ln for ln in run(rtd, "--print-keys").stdout.splitlines() if ln.startswith("daemon.backend\t")][0]
    assert listed and all(name in key for name in listed)
    for name in listed:
        assert run(rtd, "--dry-run", "--backend", name).returncode == 0      # every check but the device
    assert run(rtd, "--dry-run", "--backend", "nosuch").returncode == 2


# ---- [law] filter (issue 10): the configured low-pass, built once by the daemon ----

# (the gate's analyses take loop.filter on main since the analysis branch; the law does not yet)
# scipy.signal.butter(4, 25, fs=1000, output='sos') as Python prints it: the example syntax of law.sos
BUTTER4_SOS = ("3.123897691708262e-05, 6.247795383416523e-05, 3.123897691708262e-05, 1.0, -1.7259333950369407, "
               "0.7474473719077911, 1.0, 2.0, 1.0, 1.0, -1.863800492075235, 0.8870329996526946")


def design(kind: str, order: int, f0: float) -> tuple[np.ndarray, np.ndarray]:
    """The filter as scipy designs it (b, a in z^-1)."""
    if kind == "butter":
        return sps.butter(order, f0, fs=1 / T)
    return sps.bessel(order, f0, norm="phase", fs=1 / T)


def test_designed_filter_coefficients_are_scipys() -> None:
    """The example rows of law.sos are scipy's design, and mwidth.Filter's (the
    library's, which the daemon builds) agree with both."""
    import mwidth
    rows = np.array([float(v) for v in BUTTER4_SOS.split(",")]).reshape(-1, 6)
    assert np.array_equal(rows, sps.butter(4, 25.0, fs=1 / T, output="sos"))
    assert np.allclose(mwidth.Filter.butter(4, 25.0).sos_coefficients(T), rows, rtol=0, atol=1e-12)


@pytest.mark.parametrize("kind", ["butter", "bessel", "sos"])
def test_dry_run_analyses_the_configured_filter(rtd: Path, tmp_path: Path, kind: str) -> None:
    """--dry-run with law.filter = butter / bessel (order 2 at 25 Hz) or the sos
    rows of a 4th-order Butterworth in an INI file: accepted, the preflight names
    the filter, and its bounds are those of that filter's loop: closed-loop poles
    of eq. 22 with scipy's H (|z| = 1 crossed at M_max) and eq. 37 from scipy's
    impulse response; they differ from the cascade's at the same n and f0."""
    ini = tmp_path / "law.ini"
    if kind == "sos":
        ini.write_text(f"[law]\nfilter = sos\nsos = {BUTTER4_SOS}\n")
        bz, az = sps.butter(4, 25.0, fs=1 / T)
        named = "filter sos, order 4, 2 sections"
    else:
        ini.write_text(f"[law]\nfilter = {kind}\nn = 2\nf0 = 25\n")
        bz, az = design(kind, 2, 25.0)
        named = f"filter {kind}, order 2, f0 = 25 Hz"
    r = run(rtd, "--dry-run", "-c", str(ini), "--set", "preflight.envs=none", "--set", "preflight.margin=0.1")
    assert r.returncode == 0, r.stderr
    assert "# verdict: OK" in r.stdout
    assert f"# preflight: loop T = 1000 us, {named}, delay 1 sample\n" in r.stdout
    assert f"\nfilter = {kind}\n" in r.stdout                    # the effective configuration
    M_min, M_max, lo, hi, nf = preflight(r.stdout)
    assert closed_loop_radius_ba(0.99 * M_max, bz, az) < 1.0 < closed_loop_radius_ba(1.01 * M_max, bz, az)
    assert hi == pytest.approx(0.9 * M_max, rel=1e-5)
    imp = np.zeros(20000); imp[0] = 1.0
    gk = np.diff(np.concatenate([[0.0, 0.0], sps.lfilter(bz, az, imp)]), 2) / T**2
    assert nf == pytest.approx(2 * c / (delta * float(np.sum(np.abs(gk)))), rel=5e-6)   # printed with %.6g
    cascade = preflight(run(rtd, "--dry-run", "--set", "law.f0=25", "--set", f"law.n={len(az) - 1}",
                            "--set", "preflight.envs=none").stdout)[1]
    assert abs(M_max - cascade) > 0.1 * cascade      # Butterworth order 2: 0.38 kg, the cascade 0.86 kg


def test_dry_run_bounds_are_the_python_apis(rtd: Path) -> None:
    """The gate's stable range for butter is mwidth.stability_bounds of the same
    loop (device phantom-l2, one sample of delay) over the same environments."""
    import mwidth
    r = run(rtd, "--dry-run", "--set", "law.filter=butter", "--set", "law.f0=25", "--set", "preflight.envs=none,rigid")
    assert r.returncode == 0, r.stderr
    M_min, M_max = preflight(r.stdout)[:2]
    ctrl = mwidth.Controller(T=T, filter=mwidth.Filter.butter(2, 25.0), delay=1)
    bs = [mwidth.stability_bounds(mwidth.device("phantom-l2"), ctrl, env=mwidth.environment(e))
          for e in ("none", "rigid")]
    assert M_max == pytest.approx(min(x.M_max for x in bs), rel=1e-5)      # printed with %.6g
    assert M_min == pytest.approx(max(x.M_min for x in bs), rel=1e-5)


def test_sim_butter_impulse_forces_are_sosfilt(rtd: Path, tmp_path: Path) -> None:
    """A 1 s impulse experiment with law.filter = butter: every logged force is
    M sosfilt(sos, D x_q) recomputed here from the logged counts (D the double
    back-difference primed at rest, sos scipy's = mwidth.Filter's), clipped at
    F_max, within the log's 9 significant digits; the cascade's forces are not."""
    import mwidth
    log, js = tmp_path / "butter.csv", tmp_path / "butter.json"
    A, w, t0, M, f0 = 1.0, 0.020, 0.100, 0.03, 25.0
    r = run(rtd, "--duration", "1.0", "--log", str(log), "--json", str(js), "-M", str(M), "--experiment", "impulse",
            "--set", "law.filter=butter", "--set", "law.n=2", "--set", f"law.f0={f0}",
            "--set", f"experiment.amplitude={A}", "--set", f"experiment.width_s={w}",
            "--set", f"experiment.start_s={t0}", *RELAX)
    assert r.returncode == 0, r.stderr
    assert json.loads(js.read_text())["filter"] == {"kind": "butter", "order": 2, "f0": 25}
    d = read_csv(log)
    x = d["counts"] * delta
    sos = mwidth.Filter.butter(2, f0).sos_coefficients(T)
    assert np.allclose(sos, sps.butter(2, f0, fs=1 / T, output="sos"), rtol=0, atol=1e-12)
    xp = np.concatenate([[x[0], x[0]], x])
    acc = (xp[2:] - 2 * xp[1:-1] + xp[:-2]) / T**2
    F = np.clip(M * sps.sosfilt(sos, acc), -10.0, 10.0)
    assert np.abs(F).max() > 0.1                        # the impulse moved the device: forces to compare
    assert np.allclose(d["F_N"], F, rtol=1e-8, atol=1e-9)
    assert not np.allclose(law_numpy(x, M, 2, f0, 10.0), F, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("sets, want", [
    (["law.filter=chebyshev"], 'law.filter must be cascade, butter, bessel or sos, got "chebyshev"'),
    (["law.filter=butter", "law.n=0"], "law.n must be in [1, 8], got 0"),
    (["law.filter=bessel", "law.n=9"], "law.n must be in [1, 8], got 9"),
    # f0 at Nyquist 1/(2T); the lowest cut-off is w0 T = 1e-4
    (["law.filter=butter", f"law.f0={1 / (2 * T):g}"],
     f"law.f0 must be in [{1e-4 / (2 * math.pi * T):g}, {1 / (2 * T):g}) Hz at daemon.period_us = 1000, got 500"),
    (["law.filter=bessel", "law.f0=0"], "law.f0 must be in [0.0159155, 500) Hz at daemon.period_us = 1000, got 0"),
    # scipy's 25 Hz section with a2 = 1.2: complex poles of radius sqrt(1.2) > 1
    (["law.filter=sos", "law.sos=0.005542717210280682 0.011085434420561363 0.005542717210280682 1 "
      "-1.7786317778245846 1.2"], "law.sos row 1: a pole outside |p| <= 1 - 1e-6 (unstable section)"),
    (["law.filter=sos", f"law.sos={BUTTER4_SOS.replace('0.8870329996526946', '1.0001')}"],
     "law.sos row 2: a pole outside |p| <= 1 - 1e-6 (unstable section)"),
    # b0 + b1 + b2 = 0: a zero at z = 1
    (["law.filter=sos", "law.sos=1, -1, 0, 1, -0.5, 0"], "law.sos row 1: a zero at z = 1: DC gain 0"),
    # DC gain 0.5 / (1 - 0.25) = 2/3: not a unit-gain low-pass
    (["law.filter=sos", "law.sos=0.5, 0, 0, 1, -0.25, 0"], "law.sos"),
    (["law.filter=sos", "law.sos=1, 2"], "law.sos must be 6, 12, 18 or 24 decimal numbers"),
    (["law.filter=sos"], "law.sos must give the sections (6 numbers per row) with law.filter = sos"),
    (["law.filter=butter", f"law.sos={BUTTER4_SOS}"], "law.sos is given, but law.filter = butter: set "
     "law.filter = sos to use the sections, or remove law.sos"),
    (["law.sos=0.5 0 0 1 -0.5 0"], "law.sos is given, but law.filter = cascade"),
])
def test_filter_refusals_name_the_key(rtd: Path, sets: list[str], want: str) -> None:
    args = [a for kv in sets for a in ("--set", kv)]
    got = one_line_refusal(run(rtd, "--dry-run", *args))
    assert got.startswith(want), got


def test_filter_refusals_in_a_file_name_the_line(rtd: Path, tmp_path: Path) -> None:
    ini = tmp_path / "sos.ini"
    ini.write_text("[law]\nfilter = sos\nsos = 0.5, 0, 0, 1, -0.5,\n")
    assert one_line_refusal(run(rtd, "--dry-run", "-c", str(ini))).startswith(
        f"{ini}: line 3: law.sos must be 6, 12, 18 or 24 decimal numbers")
    ini.write_text("[law]\nfilter = bessel\nn = 9\n")
    assert one_line_refusal(run(rtd, "--dry-run", "-c", str(ini))) == "law.n must be in [1, 8], got 9"


@pytest.mark.parametrize("order", [6, 8])
@pytest.mark.parametrize("digits", [None, 9, 7])
def test_scipy_butter_sos_in_a_file(rtd: Path, tmp_path: Path, order: int, digits) -> None:
    """scipy's butter(6) / butter(8) sections on one line of the file: with every
    digit repr prints (up to 23 characters a number), and as numpy prints them
    (9 significant digits) or shorter. Rounded rows have a DC gain off 1 by what
    their rounding explains: normalised, and the gain of the rows as given
    (computed here from the numbers written) is reported."""
    sos = sps.butter(order, 25, fs=1 / T, output="sos")
    if digits is None:
        nums = [repr(float(v)) for v in sos.ravel()]
    else:
        nums = [np.format_float_scientific(v, precision=digits - 1, unique=False) for v in sos.ravel()]
    line = ", ".join(nums)
    assert len(line) > 197                         # past libinih's own line buffer
    ini = tmp_path / "sos.ini"
    ini.write_text(f"[law]\nfilter = sos\nsos = {line}   ; scipy butter({order})\n")
    r = run(rtd, "--dry-run", "-c", str(ini))
    assert r.returncode == 0, r.stderr
    text = r.stdout + r.stderr
    assert f"filter sos, order {order}, {order // 2} sections" in text
    rows = np.array([float(v) for v in nums]).reshape(-1, 6)
    gain = float(np.prod(rows[:, :3].sum(axis=1) / rows[:, 3:].sum(axis=1)))
    m = re.search(r"DC gain ([0-9.e+-]+) of the rounded rows normalised to 1", text)
    if abs(gain - 1.0) > 1e-8:
        assert m, text
        assert float(m.group(1)) == pytest.approx(gain, rel=1e-8)
    elif digits is None:
        assert m is None
    # 100 times the gain error rounding explains is not rounding: refused
    rows[0, :3] *= 1.0 + 1e-3
    ini.write_text("[law]\nfilter = sos\nsos = " + ", ".join(repr(float(v)) for v in rows.ravel()) + "\n")
    assert "law.sos: DC gain must be 1" in one_line_refusal(run(rtd, "--dry-run", "-c", str(ini)))


def test_indirect_default_refusal_names_Bc(rtd: Path) -> None:
    """law.Bc defaults to 0: the proxy on an undamped coupling has its poles on
    the unit circle (z^2 + (Kc T^2/Mp - 2) z + 1), and the refusal says so."""
    got = one_line_refusal(run(rtd, "--dry-run", "--set", "law.renderer=indirect"))
    assert "(Bc: must be > 0" in got and "Kc" not in got.split("(Bc")[1], got
    # damped, it runs; Bc T/Mp = 2 puts a pole at z = -1: Bc named again
    assert run(rtd, "--dry-run", "--set", "law.renderer=indirect", "--set", "law.Bc=5").returncode == 0
    got = one_line_refusal(run(rtd, "--dry-run", "--set", "law.renderer=indirect", "--set", "law.Bc=2000"))
    assert "(Bc: the proxy on its coupling is unstable: Bc T/Mp must be < 2" in got, got
    # Kc T^2/Mp = 5 > 4 - 2 Bc T/Mp: too stiff for the period, Kc named
    got = one_line_refusal(run(rtd, "--dry-run", "--set", "law.renderer=indirect", "--set", "law.Bc=5",
                               "--set", "law.Kc=5e6"))
    assert "(Kc: the proxy on its coupling is unstable" in got and "got 5)" in got, got


@pytest.mark.parametrize("K", ["1e6", "-2000"])
def test_no_nan_and_the_wall_named_when_nothing_is_stable(rtd: Path, K: str) -> None:
    """A wall for which no M is stable: the preflight says the range is empty
    (no "[nan, nan]") and names the renderer, not "M = 0 kg" alone."""
    for extra in ((), ("--force-unsafe",)):
        r = run(rtd, "--dry-run", "--set", f"law.K={K}", *extra)
        text = r.stdout + r.stderr
        assert "nan" not in text.lower(), text
        assert "stable range of M empty" in text
        assert f"K = {float(K):g} N/m, B = 0 N*s/m, M = 0 kg: OUTSIDE the stable range" in text
        said = [ln for ln in r.stderr.splitlines() if "mwidth-rtd:" in ln and "M = 0 kg" in ln]
        assert said and all(f"K = {float(K):g} N/m" in ln for ln in said), said


def test_report_header_names_the_wall(rtd: Path, tmp_path: Path) -> None:
    js = tmp_path / "w.json"
    r = run(rtd, "--set", "law.K=500", "--set", "law.B=1", "--duration", "0.05", "--json", str(js))
    assert r.returncode == 0, r.stderr
    assert "# mwidth-rtd sim backend, T = 1000 us, K = 500 N/m, B = 1 N*s/m, M = 0 kg, filter" in r.stdout
    d = json.loads(js.read_text())
    assert d["renderer"] == {"kind": "direct", "K": 500.0, "B": 1.0, "M": 0.0} and d["M_kg"] == 0.0
