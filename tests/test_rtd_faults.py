# SPDX-License-Identifier: BSD-3-Clause
"""mwidth-rtd fault injection on the sim backend (the library's plant with the
Phantom's Coulomb friction and its 52.5 um encoder): one row per fault class,
each with the exact outcome a person holding the robot relies on: the exit
code, the one-line message, zero force commanded and the amplifier off in the
cycle that saw the fault (the log's last data row), and the accounting of what
was not logged. The frame, USB and GPIO rows are in tests/rt/test_rt_*.c
(umockdev).

The quality gates run this table again on the sanitizer build
(MWIDTH_RTD=build/gates/san/bin/mwidth-rtd, a report exits 99) and under
valgrind (MWIDTH_RTD_WRAPPER="valgrind --error-exitcode=99 ...")."""
from __future__ import annotations

import csv
import json
import os
import re
import resource
import shlex
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from conftest import make

RELAX = ["--set", "daemon.overrun_fault_us=10000000", "--set", "daemon.overrun_max_consecutive=1000000",
         "--set", "daemon.dma_latency=false"]
LIN = ["--set", "preflight.delay=0", "--set", "preflight.envs=none", "--set", "preflight.margin=0"]


WRAP = shlex.split(os.environ.get("MWIDTH_RTD_WRAPPER", ""))


def time_scale() -> float:
    """how much slower than nominal the machine runs the daemon now, for the
    wall-clock deadlines below (tests/rt/timescale.h does the same in C): the
    gate's MW_TEST_TIME_SCALE (tests/gates.mk), 4 under a wrapper (valgrind),
    or 1 + the worst lateness of 20 sleeps of 1 ms in units of 2 ms (a loaded
    machine wakes a thread tens of ms late). Counts and cycles never scale."""
    try:
        env = float(os.environ.get("MW_TEST_TIME_SCALE", "1"))
    except ValueError:
        env = 1.0
    worst = 0.0
    for _ in range(20):
        t = time.monotonic()
        time.sleep(0.001)
        worst = max(worst, time.monotonic() - t - 0.001)
    return max(env if 1 <= env <= 1000 else 1.0, 4.0 if WRAP else 1.0, 1.0 + worst * 1e3 / 2.0)


SCALE = time_scale()


@pytest.fixture(scope="module")
def rtd(root: Path, built_lib: Path) -> Path:
    if os.environ.get("MWIDTH_RTD"):
        return Path(os.environ["MWIDTH_RTD"]).resolve()
    make("build/mwidth-rtd")
    return root / "build" / "mwidth-rtd"


def cmd(rtd: Path, *args: str) -> list[str]:
    return [*WRAP, str(rtd), *args]


def run(rtd: Path, *args: str, timeout: float = 60, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(cmd(rtd, *args), capture_output=True, text=True, timeout=timeout * SCALE,
                          **kw)


def rows(path: Path) -> dict[str, np.ndarray]:
    with open(path) as f:
        data = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return {k: np.array([float(r[k]) for r in data]) for k in data[0]}


def comments(path: Path) -> list[str]:
    return [line for line in path.read_text().splitlines() if line.startswith("#")]


def M_max(rtd: Path, *extra: str) -> float:
    r = run(rtd, "--dry-run", *LIN, *extra)
    assert r.returncode == 0, r.stderr
    return float(re.search(r"stable range M in \[\S+, (\S+)\] kg", r.stdout).group(1))


def assert_safe_fault(r: subprocess.CompletedProcess, log: Path, reason: str) -> dict[str, np.ndarray]:
    """exit 1, a one-line reason, and the fault cycle logged with zero force"""
    assert r.returncode == 1, r.stderr
    line = [s for s in r.stderr.splitlines() if "fault" in s or "M-sweep: unstable" in s][-1]
    assert reason in line and line.endswith("force zeroed, amplifier off"), line
    d = rows(log)
    # the fault cycle is the last one logged: its commanded force is exactly zero
    # and the amplifier flag (bit 0) is clear
    assert d["F_e"][-1] == 0.0 and (int(d["flags"][-1]) & 1) == 0 and (int(d["flags"][-1]) & 8) == 8
    return d


# ---- instability, however it looks -------------------------------------------------------------

def test_saturated_oscillation_is_a_fault(rtd: Path, tmp_path: Path) -> None:
    """The issue's repro: M = 5 kg (2.5 x M_max) with --force-unsafe, an impulse,
    the default F_max = 10 N: the force sits at the limit, nothing grows."""
    log = tmp_path / "sat.csv"
    r = run(rtd, "-M", "5", "--force-unsafe", "--experiment", "impulse", "--duration", "3",
            "--log", str(log), "--json", str(tmp_path / "sat.json"), *RELAX)
    d = assert_safe_fault(r, log, "saturation")
    j = json.loads((tmp_path / "sat.json").read_text())
    assert j["fault"] == "MW_EUNSTABLE" and j["unstable_reason"] == "saturation"
    assert j["force_zeroed"] and j["amplifier_line_off"]
    # caught within a second, not after 3 s of +-10 N
    assert len(d["cycle"]) <= 1001
    # the detector's rule (monitor.h): 5 windows of 100 cycles in a row (from
    # cycle 1; cycle 0 primes it) each clipped at +10 N and at -10 N in at
    # least 20 % of its cycles; the fault cycle closes the 5th
    last = int(d["cycle"][-1])
    assert last % 100 == 0
    sat = (d["flags"].astype(int) & 2) != 0
    for w in range(5):
        sl = slice(last - 100 * (w + 1) + 1, last - 100 * w + 1)
        pos, neg = sat[sl] & (d["F_N"][sl] > 0), sat[sl] & (d["F_N"][sl] < 0)
        assert pos.any() and neg.any() and pos.sum() + neg.sum() >= 20


@pytest.mark.parametrize("F_max", [10.0, 1000.0])
def test_unstable_M_is_caught_whatever_the_force_limit(rtd: Path, tmp_path: Path, F_max: float) -> None:
    """20 % past the stable range of the sim device (friction and encoder on):
    with F_max = 10 N the force saturates, with 1000 N the oscillation grows;
    either way the detector, not the force limit, stops it."""
    lim = ["--set", f"law.F_max={F_max}", "--set", f"safety.force_limit={F_max}"]
    M = 1.2 * M_max(rtd, *lim)
    log = tmp_path / "unst.csv"
    r = run(rtd, "-M", f"{M:.6f}", "--force-unsafe", "--experiment", "impulse", "--duration", "10",
            "--set", "experiment.amplitude=0.5", "--set", "safety.v_max=50", "--log", str(log),
            *lim, *LIN, *RELAX)
    assert_safe_fault(r, log, "loop unstable")
    assert "MW_EUNSTABLE" in r.stderr


def test_slow_growth_is_caught_by_the_envelope(rtd: Path, tmp_path: Path) -> None:
    """5 % past M_max (no friction, so the linear bound holds; encoder on) the
    oscillation grows slowly; the detector stops it before the force limit,
    while the motion is still below 5 mm (issue 18's bound)."""
    lim = ["--set", "law.F_max=1000", "--set", "safety.force_limit=1000", "--set", "device.c=0"]
    M = 1.05 * M_max(rtd, *lim)
    log = tmp_path / "slow.csv"
    r = run(rtd, "-M", f"{M:.6f}", "--force-unsafe", "--experiment", "impulse", "--duration", "60",
            "--set", "experiment.amplitude=0.5", "--set", "safety.v_max=50", "--log", str(log),
            *lim, *LIN, *RELAX, timeout=120)
    d = assert_safe_fault(r, log, "loop unstable")
    assert re.search(r"MW_EUNSTABLE: (rumble|energy)", r.stderr)
    # a real oscillation, of the force: it reversed at least 8 times in the last 100 cycles
    F = d["F_N"][-100:]
    assert np.count_nonzero(np.diff(np.sign(np.diff(F))) != 0) >= 8
    # caught small: the position spans less than 5 mm, the force stays below its limit
    assert np.ptp(d["x"]) < 5e-3 and np.max(np.abs(d["F_N"])) < 1000


def test_sweep_stops_at_the_first_unstable_M(rtd: Path, tmp_path: Path) -> None:
    """The issue's repro: a sweep to 5 kg in 0.5 kg steps with 2 N impulses used
    to report "no instability up to M = 5 kg"."""
    log, js = tmp_path / "sweep.csv", tmp_path / "sweep.json"
    r = run(rtd, "--experiment", "sweep", "--set", "experiment.sweep_M_stop=5",
            "--set", "experiment.sweep_M_step=0.5", "--set", "experiment.amplitude=2",
            "--duration", "0", "--log", str(log), "--json", str(js), *RELAX, timeout=120)
    assert r.returncode == 1, r.stderr
    found = float(re.search(r"^# M-sweep: unstable at M = (\S+) kg$", r.stdout, re.M).group(1))
    assert json.loads(js.read_text())["sweep_unstable_M_kg"] == pytest.approx(found)
    # within one step of the linear bound of the sim backend's loop (lock-step: delay 0);
    # friction may hold it a little past, saturation may flag it a little before
    bound = M_max(rtd, "--set", "preflight.envs=none")
    assert bound - 0.5 < found <= bound + 0.5 + 1e-9
    d = rows(log)
    assert d["M_kg"][-1] == pytest.approx(found) and d["F_e"][-1] == 0.0


def test_sweep_without_instability_reports_null(rtd: Path, tmp_path: Path) -> None:
    js = tmp_path / "ok.json"
    r = run(rtd, "--experiment", "sweep", "--set", "experiment.sweep_M_stop=0.2",
            "--set", "experiment.sweep_M_step=0.1", "--set", "experiment.sweep_dwell_s=0.6",
            "--duration", "0", "--json", str(js), *RELAX)
    assert r.returncode == 0, r.stderr
    assert "# M-sweep: no unstable M in the swept range" in r.stdout
    assert json.loads(js.read_text())["sweep_unstable_M_kg"] is None


def test_force_limit_above_F_max_is_refused(rtd: Path) -> None:
    r = run(rtd, "--dry-run", "--set", "safety.force_limit=12")
    assert r.returncode == 2
    assert "force_limit" in r.stderr and "F_max" in r.stderr


# ---- the log ----------------------------------------------------------------------------------

def test_log_file_size_limit_stops_safely(rtd: Path, tmp_path: Path) -> None:
    """A write error mid-run (here EFBIG from RLIMIT_FSIZE; ENOSPC takes the same
    path): zero force, amplifier off, exit 1 naming the log and the error, and
    every record not written counted as lost."""
    log, js = tmp_path / "full.csv", tmp_path / "full.json"

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (20000, 20000))

    r = run(rtd, "--duration", "5", "--log", str(log), "--json", str(js), *RELAX, preexec_fn=limit)
    assert r.returncode == 1, r.stderr
    assert re.search(rf"fault: log {re.escape(str(log))}: write failed: File too large .*force zeroed, "
                     r"amplifier off; \d+ records lost", r.stderr)
    j = json.loads(js.read_text())
    written, lost = j["log_written"], j["log_records_lost"]
    assert lost > 0 and written + lost + j["log_dropped"] == j["cycles"]
    assert log.stat().st_size <= 20000
    assert j["cycles"] < 3000          # stopped well before the 5 s


def test_log_stdout_closed_pipe(rtd: Path) -> None:
    """--log - into a pipe whose reader is gone: EPIPE, not death by SIGPIPE."""
    p = subprocess.Popen([*WRAP, str(rtd), "--duration", "5", "--log", "-", *RELAX],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    p.stdout.read(2000)
    p.stdout.close()
    err = p.stderr.read()
    assert p.wait(timeout=30 * SCALE) == 1, err
    assert "write failed: Broken pipe" in err and "force zeroed, amplifier off" in err


def test_log_stdout_stalled_pipe_does_not_hang(rtd: Path) -> None:
    """--log - into a pipe nobody reads: SIGTERM still ends the run within the
    writer deadline (2 s), and the records the writer could not write are lost."""
    r_fd, w_fd = os.pipe()
    p = subprocess.Popen([*WRAP, str(rtd), "--log", "-", *RELAX], stdout=w_fd, stderr=subprocess.PIPE, text=True)
    os.close(w_fd)
    time.sleep(3)                      # ~3000 rows: more than a 64 KiB pipe holds
    t0 = time.monotonic()
    p.send_signal(signal.SIGTERM)
    err = p.communicate(timeout=20 * SCALE)[1]
    assert time.monotonic() - t0 < 10 * SCALE
    os.close(r_fd)
    assert p.returncode in (0, 1), err
    assert "stopped (signal)" in err or "write failed" in err
    assert re.search(r"\d+ log records lost|records lost", err), err


@pytest.mark.parametrize("kind", ["fifo", "device", "dir"])
def test_log_not_a_regular_file_is_refused(rtd: Path, tmp_path: Path, kind: str) -> None:
    if kind == "fifo":
        path = tmp_path / "log.fifo"
        os.mkfifo(path)               # no reader: a blocking open would hang
    elif kind == "device":
        path = Path("/dev/full")
    else:
        path = tmp_path
    for opt in (["--log", str(path)], ["--json", str(path)]):
        r = run(rtd, "--duration", "1", *opt, *RELAX, timeout=10)
        assert r.returncode == 2, r.stderr
        assert "refused" in r.stderr and str(path) in r.stderr
        assert "not a regular file" in r.stderr or "Is a directory" in r.stderr
        # the dry run makes the same check
        r = run(rtd, "--dry-run", *opt, timeout=10)
        assert r.returncode == 2, r.stderr


def test_second_instance_on_the_same_log_is_refused(rtd: Path, tmp_path: Path) -> None:
    log = tmp_path / "one.csv"
    p = subprocess.Popen([*WRAP, str(rtd), "--log", str(log), *RELAX], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 10 * SCALE
        while (not log.exists() or log.stat().st_size < 200) and time.monotonic() < deadline:
            time.sleep(0.05)
        size = log.stat().st_size
        r = run(rtd, "--log", str(log), "--duration", "1", *RELAX)
        assert r.returncode == 2
        assert "in use by another mwidth-rtd" in r.stderr
        assert log.stat().st_size >= size      # the first instance's log was not truncated
    finally:
        p.send_signal(signal.SIGTERM)
        p.communicate(timeout=10 * SCALE)
    assert p.returncode == 0


# ---- signals ----------------------------------------------------------------------------------

@pytest.mark.parametrize("sig", [signal.SIGHUP, signal.SIGQUIT, signal.SIGTERM, signal.SIGINT])
def test_stop_signals_zero_force_and_summarise(rtd: Path, tmp_path: Path, sig: int) -> None:
    log = tmp_path / "sig.csv"
    p = subprocess.Popen([*WRAP, str(rtd), "--log", str(log), "-M", "0.03", *RELAX],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = p.stderr.readline()        # the handlers are in place before the preflight prints
    time.sleep(1.0)
    p.send_signal(sig)
    out, err = p.communicate(timeout=30 * SCALE)
    err = first + err
    assert p.returncode == 0, err
    assert "stopped (signal)" in err and "# Exit: 0 MW_OK" in out
    n = int(re.search(r"stopped \(signal\) after (\d+) cycles", err).group(1))
    assert len(rows(log)["cycle"]) == n


def test_sigterm_during_start_up(rtd: Path) -> None:
    """SIGTERM as soon as the preflight line appears (before the loop runs):
    exit 0 with the summary, no cycle run with force."""
    p = subprocess.Popen([*WRAP, str(rtd), "-M", "0.03", *RELAX], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    first = p.stderr.readline()
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(timeout=10 * SCALE)
    assert "preflight" in first
    assert p.returncode == 0, err
    assert "stopped (signal)" in err and "# Exit: 0 MW_OK" in out
    # ~1 cycle a millisecond from the line to the signal's arrival: 50 ms, as slow as the machine
    assert int(re.search(r"after (\d+) cycles", err).group(1)) < 50 * SCALE
