# SPDX-License-Identifier: BSD-3-Clause
"""mwidth-rtd's output files and signals, as an attacker or a full disk meets
them: --log and --json never follow a symbolic link (also one planted by
another user, also one swapped in while the daemon checks), an existing file
is refused unless --overwrite, which replaces it by rename (a hard link to the
old file keeps the old bytes: nothing was truncated in place), the two outputs
may not be the same file, a failed JSON write exits 1, a failed log write
counts exactly the records that did not reach the file and leaves no cut line,
the shutdown deadline is wall-clock time, and a stop signal at any point of
start-up ends the run with exit 0 and no cycle run with force."""
from __future__ import annotations

import fcntl
import json
import os
import re
import resource
import select
import shlex
import signal
import subprocess
import threading
import time
from pathlib import Path

import pytest

from conftest import make

RELAX = ["--set", "daemon.overrun_fault_us=10000000", "--set", "daemon.overrun_max_consecutive=1000000",
         "--set", "daemon.dma_latency=false"]
WRAP = shlex.split(os.environ.get("MWIDTH_RTD_WRAPPER", ""))


def time_scale() -> float:
    """the slowness factor of test_rtd_faults.py: the gate's MW_TEST_TIME_SCALE,
    4 under a wrapper, or the measured wake-up lateness (for deadlines only)"""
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


SLOW = time_scale()
NOBODY = 65534


@pytest.fixture(scope="module")
def rtd(root: Path, built_lib: Path) -> Path:
    if os.environ.get("MWIDTH_RTD"):
        return Path(os.environ["MWIDTH_RTD"]).resolve()
    make("build/mwidth-rtd")
    return root / "build" / "mwidth-rtd"


def run(rtd: Path, *args: str, timeout: float = 60, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([*WRAP, str(rtd), *args], capture_output=True, text=True, timeout=timeout * SLOW, **kw)


def refusal(r: subprocess.CompletedProcess) -> str:
    """exit 2 and exactly one line on stderr, the refusal"""
    assert r.returncode == 2, (r.returncode, r.stderr)
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("mwidth-rtd: refused: "), r.stderr
    return lines[0]


def data_rows(path: Path) -> list[str]:
    return [ln for ln in path.read_text().splitlines()[1:] if not ln.startswith("#")]


# ---- links ------------------------------------------------------------------------------------

@pytest.mark.parametrize("opt", ["--log", "--json"])
@pytest.mark.parametrize("overwrite", [False, True])
def test_symlink_is_never_followed(rtd: Path, tmp_path: Path, opt: str, overwrite: bool) -> None:
    target = tmp_path / "target"
    target.write_text("precious\n")
    link = tmp_path / "out"
    link.symlink_to(target)
    dangling = tmp_path / "dangling"
    dangling.symlink_to(tmp_path / "nowhere")
    for path in (link, dangling):
        for dry in ([], ["--dry-run"]):
            r = run(rtd, "--duration", "0.05", opt, str(path), *(["--overwrite"] if overwrite else []), *dry, *RELAX)
            assert "symbolic link" in refusal(r) and str(path) in r.stderr
    assert target.read_text() == "precious\n"
    assert not (tmp_path / "nowhere").exists()         # a dangling link is not created through either
    assert link.is_symlink() and dangling.is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dangling", "out", "target"]   # no temporary left


@pytest.mark.skipif(os.geteuid() != 0, reason="needs root: a directory owned by another user")
def test_link_planted_by_another_user(rtd: Path, tmp_path: Path) -> None:
    """The attack of the issue: root runs the daemon with --log (and --overwrite)
    into a directory another user owns; that user has planted a symlink (and a
    hard link, where the kernel allows it) to a root-owned file under the log's
    name. The root-owned file must not change, whatever the daemon does."""
    victim = tmp_path / "shadow"
    victim.write_text("root:secret\n")
    os.chmod(victim, 0o600)
    evil = tmp_path / "evil"
    evil.mkdir()
    os.chown(evil, NOBODY, NOBODY)
    os.chmod(evil, 0o755)
    link = evil / "run.csv"
    link.symlink_to(victim)
    os.lchown(link, NOBODY, NOBODY)
    for extra in ([], ["--overwrite"]):
        for opt in ("--log", "--json"):
            r = run(rtd, "--duration", "0.05", opt, str(link), *extra, *RELAX)
            assert "symbolic link" in refusal(r)
    assert victim.read_text() == "root:secret\n"
    # a hard link (what fs.protected_hardlinks forbids to the user, root may make it here):
    # --overwrite replaces the name, the linked inode keeps its bytes
    link.unlink()
    os.link(victim, link)
    r = run(rtd, "--duration", "0.05", "--log", str(link), *RELAX)
    assert "exists" in refusal(r) and "--overwrite" in r.stderr
    r = run(rtd, "--duration", "0.05", "--log", str(link), "--overwrite", *RELAX)
    assert r.returncode == 0, r.stderr
    assert victim.read_text() == "root:secret\n"
    assert link.stat().st_ino != victim.stat().st_ino and len(data_rows(link)) == 50


def test_link_swapped_in_during_the_checks(rtd: Path, tmp_path: Path) -> None:
    """A name that flips between a regular file and a symlink to a precious file
    while the daemon starts again and again (--overwrite): each run either
    refuses or writes its own new file; the target never changes."""
    target = tmp_path / "target"
    target.write_text("precious\n")
    name = tmp_path / "log.csv"
    stop = threading.Event()

    def flip() -> None:
        tmp_file, tmp_link = tmp_path / ".f", tmp_path / ".l"
        while not stop.is_set():
            tmp_file.write_text("plain\n")
            os.replace(tmp_file, name)
            tmp_link.unlink(missing_ok=True)
            tmp_link.symlink_to(target)
            os.replace(tmp_link, name)

    th = threading.Thread(target=flip)
    th.start()
    outcomes = set()
    try:
        for _ in range(3 if WRAP else 12):
            r = run(rtd, "--duration", "0.02", "--log", str(name), "--overwrite", *RELAX)
            assert r.returncode in (0, 2), r.stderr
            outcomes.add(r.returncode)
    finally:
        stop.set()
        th.join()
    assert target.read_text() == "precious\n"
    assert 2 in outcomes or WRAP                        # the link was met, and refused (3 tries under a wrapper)
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


# ---- existing files ---------------------------------------------------------------------------

def test_existing_file_refused_then_replaced_by_rename(rtd: Path, tmp_path: Path) -> None:
    log, js = tmp_path / "run.csv", tmp_path / "run.json"
    log.write_text("old log\n")
    js.write_text('{"old": true}\n')
    keep_log, keep_js = tmp_path / "keep.csv", tmp_path / "keep.json"
    os.link(log, keep_log)
    os.link(js, keep_js)
    for opt, path in (("--log", log), ("--json", js)):
        for dry in ([], ["--dry-run"]):
            line = refusal(run(rtd, "--duration", "0.05", opt, str(path), *dry, *RELAX))
            assert f"{path}: exists" in line and "--overwrite" in line
    assert log.read_text() == "old log\n" and js.read_text() == '{"old": true}\n'
    r = run(rtd, "--duration", "0.1", "--log", str(log), "--json", str(js), "--overwrite", *RELAX)
    assert r.returncode == 0, r.stderr
    # new files under the names: 100 rows, the summary of this run
    assert len(data_rows(log)) == 100 and json.loads(js.read_text())["cycles"] == 100
    # the old inodes were never written: the hard links still hold the old bytes
    assert keep_log.read_text() == "old log\n" and keep_js.read_text() == '{"old": true}\n'
    assert log.stat().st_ino != keep_log.stat().st_ino
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.csv", "keep.json", "run.csv", "run.json"]


def test_refused_run_leaves_the_old_files(rtd: Path, tmp_path: Path) -> None:
    """A run refused after the files were opened (--require-rt on a machine
    without PREEMPT_RT or the privileges for SCHED_FIFO): the old files are
    left as they were, and no new or temporary file remains."""
    if Path("/sys/kernel/realtime").exists():
        pytest.skip("a PREEMPT_RT kernel: --require-rt may pass")
    log, js = tmp_path / "old.csv", tmp_path / "old.json"
    log.write_text("old\n")
    js.write_text("{}\n")
    r = run(rtd, "--duration", "0.1", "--require-rt", "--log", str(log), "--json", str(js), "--overwrite", *RELAX)
    assert r.returncode == 2 and "--require-rt" in r.stderr, r.stderr
    assert log.read_text() == "old\n" and js.read_text() == "{}\n"
    new = tmp_path / "new.csv"
    r = run(rtd, "--duration", "0.1", "--require-rt", "--log", str(new), *RELAX)
    assert r.returncode == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.csv", "old.json"]


def test_overwrite_refuses_a_log_in_use(rtd: Path, tmp_path: Path) -> None:
    log = tmp_path / "busy.csv"
    p = subprocess.Popen([*WRAP, str(rtd), "--log", str(log), *RELAX], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 10 * SLOW
        while (not log.exists() or log.stat().st_size < 200) and time.monotonic() < deadline:
            time.sleep(0.02)
        ino = log.stat().st_ino
        line = refusal(run(rtd, "--log", str(log), "--overwrite", "--duration", "0.05", *RELAX))
        assert "in use by another mwidth-rtd" in line
        assert log.stat().st_ino == ino
    finally:
        p.send_signal(signal.SIGTERM)
        p.communicate(timeout=10 * SLOW)
    assert p.returncode == 0


# ---- the two outputs --------------------------------------------------------------------------

def test_log_and_json_must_differ(rtd: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sub").mkdir()
    (tmp_path / "a.csv").write_text("x\n")
    os.link(tmp_path / "a.csv", tmp_path / "b.csv")
    same = [("-", "-"), ("x.csv", "x.csv"), ("x.csv", "./x.csv"), ("sub/x.csv", str(tmp_path / "sub" / "x.csv")),
            ("sub/../x.csv", "x.csv"), ("a.csv", "b.csv")]
    for log, js in same:
        for dry in ([], ["--dry-run"]):
            line = refusal(run(rtd, "--duration", "0.05", "--log", log, "--json", js, "--overwrite", *dry, *RELAX))
            assert "same output" in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.csv", "b.csv", "sub"]
    r = run(rtd, "--duration", "0.05", "--log", "x.csv", "--json", "-", *RELAX)
    assert r.returncode == 0 and json.loads(r.stdout[r.stdout.index("{"):])["cycles"] == 50


# ---- write errors -----------------------------------------------------------------------------

def test_json_write_error_exits_1(rtd: Path, tmp_path: Path) -> None:
    """RLIMIT_FSIZE below the summary's size: the JSON write fails (EFBIG); the
    run itself was fine, but an output asked for is missing: exit 1, one line
    naming it, and no half-written JSON left behind."""
    js = tmp_path / "s.json"

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (300, 300))

    r = run(rtd, "--duration", "0.05", "--json", str(js), *RELAX, preexec_fn=limit)
    assert r.returncode == 1, r.stderr
    assert re.search(rf"^mwidth-rtd: error: --json {re.escape(str(js))}: File too large$", r.stderr, re.M)
    assert "stopped (duration) after 50 cycles" in r.stderr
    assert not js.exists()
    # the same on a replacement: the old summary stays, whole
    js.write_text('{"old": 1}\n')
    r = run(rtd, "--duration", "0.05", "--json", str(js), "--overwrite", *RELAX, preexec_fn=limit)
    assert r.returncode == 1 and js.read_text() == '{"old": 1}\n'
    assert [p.name for p in tmp_path.iterdir()] == ["s.json"]


@pytest.mark.parametrize("limit_bytes", [20000, 20037, 20071])
def test_failed_log_write_counts_exactly(rtd: Path, tmp_path: Path, limit_bytes: int) -> None:
    """A file-size limit cuts the log inside a record (three limits: three cut
    points). Every record is either wholly in the file or counted lost; the
    file has no cut line (each line ends with its newline and every data row
    has its 11 fields), its last line says it was truncated when that still
    fits, and written + lost + dropped = cycles."""
    log, js = tmp_path / "full.csv", tmp_path / "full.json"

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit_bytes, limit_bytes))

    r = run(rtd, "--duration", "5", "--log", str(log), "--json", str(js), *RELAX, preexec_fn=limit)
    assert r.returncode == 1, r.stderr
    j = json.loads(js.read_text())
    raw = log.read_bytes()
    assert len(raw) <= limit_bytes and raw.endswith(b"\n")
    lines = raw.decode().splitlines()
    assert lines[0].startswith("cycle,t,x,F_e")
    rows = [ln for ln in lines[1:] if not ln.startswith("#")]
    assert all(len(ln.split(",")) == 11 for ln in rows)
    # the rows are the cycles 0 .. written-1 in order: none missing, none cut
    assert [int(ln.split(",")[0]) for ln in rows] == list(range(len(rows)))
    assert len(rows) == j["log_written"]
    assert j["log_written"] + j["log_records_lost"] + j["log_dropped"] == j["cycles"]
    assert j["log_records_lost"] >= 1
    marks = [ln for ln in lines[1:] if ln.startswith("#")]
    if marks:                          # the marker ends the file
        assert len(marks) == 1 and marks[0] == lines[-1] and "truncated" in marks[0]
    else:                              # only when not even the short one fitted
        assert len(raw) + len("# truncated\n") > limit_bytes
    # the first lost record did not fit: the whole rows plus one more row (rows differ in
    # length by a few characters of the latency column) are beyond the limit
    whole = len(raw) - (len(marks[0]) + 1 if marks else 0)
    assert whole + len(rows[-1]) + 8 > limit_bytes


# ---- the shutdown deadline and the signals ----------------------------------------------------

@pytest.mark.skipif(bool(WRAP), reason="a wall-clock bound; under valgrind the rest of the shutdown dominates")
def test_shutdown_deadline_is_wall_clock(rtd: Path) -> None:
    """A writer stuck on a stdout pipe nobody reads: SIGTERM -> exit takes the
    deadline (1500 ms), not the deadline stretched by a loaded machine (1 ms
    naps counted as 1 ms each made 2000 ms last 2.9 s)."""
    r_fd, w_fd = os.pipe()
    fcntl.fcntl(w_fd, 1031, 4096)          # F_SETPIPE_SZ: one page, full after ~90 rows
    p = subprocess.Popen([str(rtd), "--log", "-", "--set", "daemon.shutdown_timeout_ms=1500", *RELAX],
                         stdout=w_fd, stderr=subprocess.PIPE, text=True)
    os.close(w_fd)
    try:
        # the loop runs once rows come (start-up takes ~1 s on a loaded machine); then nobody reads
        got = b""
        deadline = time.monotonic() + 30 * SLOW
        while got.count(b"\n") < 3 and time.monotonic() < deadline:
            if select.select([r_fd], [], [], 0.1)[0]:
                got += os.read(r_fd, 256)
        assert got.count(b"\n") >= 3, got
        time.sleep(0.5)                    # ~500 rows: far more than the 4 KiB pipe holds
        t0 = time.monotonic()
        p.send_signal(signal.SIGTERM)
        err = p.communicate(timeout=20 * SLOW)[1]
        dt = time.monotonic() - t0
    finally:
        os.close(r_fd)
    assert p.returncode == 0, err
    assert "writer did not finish within 1500 ms" in err
    # the rest of the shutdown takes a few ms; 0.3 s of slack, stretched on a loaded machine
    # (the old count of 1500 naps overshot by ~0.3 ms each on an idle one: 1.95 s)
    assert 1.5 <= dt < 1.5 + 0.3 * SLOW, (dt, SLOW)


def caught(pid: int, sig: int) -> bool:
    """the process has a handler for sig (SigCgt of /proc/PID/status)"""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except FileNotFoundError:
        return False
    mask = int(re.search(r"^SigCgt:\s*([0-9a-f]+)$", status, re.M).group(1), 16)
    return bool(mask >> (sig - 1) & 1)


@pytest.mark.skipif(bool(WRAP), reason="the wrapper (valgrind) catches every signal itself: SigCgt says nothing")
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
@pytest.mark.parametrize("after_ms", [0, 5, 20, 50])
def test_signal_during_start_up_ends_cleanly(rtd: Path, tmp_path: Path, sig: int, after_ms: int) -> None:
    """A stop signal from the moment the handlers exist (before the shared
    libraries' initializers and main()) through the configuration, the
    preflight gate and the set-up: exit 0, the summary, and no cycle run with
    the amplifier on (it needs 3 valid frames first)."""
    log = tmp_path / "s.csv"
    p = subprocess.Popen([*WRAP, str(rtd), "-M", "0.03", "--log", str(log), *RELAX], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 10 * SLOW
    while not caught(p.pid, sig) and time.monotonic() < deadline and p.poll() is None:
        time.sleep(0.0002)
    time.sleep(after_ms / 1000)
    p.send_signal(sig)
    out, err = p.communicate(timeout=30 * SLOW)
    assert p.returncode == 0, (p.returncode, err)
    assert "stopped (signal)" in err and "# Exit: 0 MW_OK" in out
    n = int(re.search(r"stopped \(signal\) after (\d+) cycles", err).group(1))
    rows = data_rows(log) if log.exists() else []
    assert len(rows) == n
    # the amplifier goes on in the cycle whose frame is the 3rd valid one (safety.valid_frames), not before
    assert all(int(r.split(",")[10]) & 1 == 0 for r in rows[:2])
    assert all(int(r.split(",")[10]) & 1 == 1 for r in rows[2:3])


# ---- --dry-run --json: the verdict as a file ----------------------------------

@pytest.mark.parametrize("M,verdict,code", [("0.3", "OK", 0), ("5", "REFUSE", 2)])
def test_dry_run_json_writes_the_verdict(rtd: Path, tmp_path: Path, M: str, verdict: str, code: int) -> None:
    out = tmp_path / "dry.json"
    r = subprocess.run([*WRAP, str(rtd), "--dry-run", "-M", M, "--json", str(out)], capture_output=True, text=True,
                       timeout=60 * SLOW)
    assert r.returncode == code, r.stderr
    d = json.loads(out.read_text())
    assert d["dry_run"] is True and d["verdict"] == verdict and d["M_kg"] == float(M)
    # the same ranges the text prints (6 digits there)
    m = re.search(r"stable range M in \[(\S+), (\S+)\] kg .*allowed with margin \[(\S+), (\S+)\] kg", r.stdout)
    pf = d["preflight"]
    for got, text in zip(pf["stable_range"] + pf["allowed"], m.groups()):
        assert got == pytest.approx(float(text), rel=1e-5)
    assert pf["allowed"][0] > pf["stable_range"][0] and pf["allowed"][1] < pf["stable_range"][1]
    assert pf["stable"] is (verdict == "OK")
    # the file rules hold as for a run: an existing file is refused without --overwrite
    again = subprocess.run([*WRAP, str(rtd), "--dry-run", "-M", M, "--json", str(out)], capture_output=True,
                           text=True, timeout=60 * SLOW)
    assert again.returncode == 2 and "exists" in again.stderr
