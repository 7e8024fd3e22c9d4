# SPDX-License-Identifier: BSD-3-Clause
"""The daemon's real-time process holds only its own memory and threads: the
preflight gate (LAPACK, and Debian's OpenBLAS with its thread and ~190 MB of
buffers) runs in the helper mwidth-rtd-gate (rt/preflight_child.c). The
locked-memory figure itself is a benchmark row (tests/bench/bench_rtd.py)."""
from __future__ import annotations

import re
import shutil
import subprocess
import time
from pathlib import Path

import pytest

from conftest import make


@pytest.fixture(scope="module")
def rtd(root: Path) -> Path:
    make("build/mwidth-rtd")
    return root / "build" / "mwidth-rtd"


def _needed(exe: Path) -> list[str]:
    out = subprocess.run(["readelf", "-d", str(exe)], capture_output=True, text=True, check=True).stdout
    return re.findall(r"\(NEEDED\)\s+Shared library: \[([^\]]+)\]", out)


def test_daemon_links_no_lapack_or_blas(rtd: Path) -> None:
    needed = _needed(rtd)
    assert any(n.startswith("libc.so") for n in needed), needed      # the parser works
    assert not [n for n in needed if re.search(r"lapack|blas", n)], needed
    gate = rtd.parent / "mwidth-rtd-gate"
    assert [n for n in _needed(gate) if "lapack" in n], _needed(gate)  # the helper has it


def test_loop_process_has_only_its_own_threads(rtd: Path, tmp_path: Path) -> None:
    """loop thread + CSV writer; an OpenBLAS pool would add at least one"""
    p = subprocess.Popen([str(rtd), "--duration", "1.5", "--log", str(tmp_path / "run.csv"), "--set", "daemon.dma_latency=false",
                          "--set", "daemon.overrun_fault_us=10000000",
                          "--set", "daemon.overrun_max_consecutive=1000000"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    most = 0                     # the largest thread count seen while it runs
    while p.poll() is None:
        try:
            m = re.search(r"^Threads:\s+(\d+)", Path(f"/proc/{p.pid}/status").read_text(), re.M)
        except OSError:
            break
        most = max(most, int(m.group(1)) if m else 0)
        time.sleep(0.02)
    out, err = p.communicate(timeout=30)
    assert p.returncode == 0, err
    assert most == 2, (most, err)


def test_without_the_gate_helper_the_daemon_refuses(rtd: Path, tmp_path: Path) -> None:
    lone = tmp_path / "mwidth-rtd"
    shutil.copy2(rtd, lone)
    r = subprocess.run([str(lone), "--dry-run"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2, r.stderr
    assert "gate helper mwidth-rtd-gate" in r.stderr, r.stderr


def test_gate_helper_refuses_a_foreign_request(rtd: Path) -> None:
    gate = rtd.parent / "mwidth-rtd-gate"
    r = subprocess.run([str(gate)], input=b"\0" * 64, capture_output=True, timeout=30)
    assert r.returncode == 2
    assert b"not a request of mwidth-rtd" in r.stderr
    assert r.stdout == b""


def test_the_child_gate_gives_the_in_process_verdict(rtd: Path, root: Path) -> None:
    """the dry run's preflight lines (child gate) equal `mwidth analyze --config`'s
    range for the same file (in-process gate of the Python package)"""
    r = subprocess.run([str(rtd), "--dry-run", "-c", str(root / "rt/mwidth-rtd.ini.example")],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    m = re.search(r"allowed with margin \[([-0-9.e+]+), ([-0-9.e+]+)\] kg", r.stdout)
    assert m, r.stdout
    import mwidth.cli as cli  # noqa: F401  (the package is importable)
    j = subprocess.run([str(root / ".venv/bin/mwidth"), "analyze", "--config",
                        str(root / "rt/mwidth-rtd.ini.example"), "--json"], capture_output=True, text=True,
                       timeout=120)
    assert j.returncode == 0, j.stderr
    import json
    lo, hi = json.loads(j.stdout)["preflight"]["M_allowed"]
    assert float(m.group(1)) == pytest.approx(lo, rel=1e-5)
    assert float(m.group(2)) == pytest.approx(hi, rel=1e-5)


def test_install_puts_the_gate_helper_where_the_daemon_looks(root: Path, tmp_path: Path) -> None:
    dest = tmp_path / "dest"
    make("install-rt", "PREFIX=/usr", f"DESTDIR={dest}")
    gate = dest / "usr/libexec/mwidth-rtd-gate"
    assert gate.is_file() and gate.stat().st_mode & 0o111
    # the installed daemon looks for it there (its compiled-in MW_RTD_LIBEXECDIR);
    # (the build tree's daemon is relinked for this prefix: under the build lock, renamed over)
    strings = subprocess.run(["strings", str(dest / "usr/bin/mwidth-rtd")], capture_output=True, text=True,
                             check=True).stdout
    assert "/usr/libexec" in strings.split("\n")


def test_install_writes_only_inside_destdir_prefix(root: Path, tmp_path: Path) -> None:
    """`make install` stays inside DESTDIR/PREFIX; the host files (limits.d, the
    unit's /etc/mwidth-rtd.ini) come only from `make install-system`, which says so"""
    dest = tmp_path / "dest"
    make("install", "PREFIX=/usr", f"DESTDIR={dest}", capture_output=True)
    written = [p.relative_to(dest) for p in dest.rglob("*") if p.is_file()]
    assert written and all(p.parts[0] == "usr" for p in written), [str(p) for p in written if p.parts[0] != "usr"]
    for page in ("usr/share/man/man1/mwidth.1", "usr/share/man/man8/mwidth-rtd.8"):
        assert (dest / page).is_file()
    r = make("install-system", f"DESTDIR={dest}",
             capture_output=True, text=True)
    ini = dest / "etc/mwidth-rtd.ini"
    assert ini.read_text() == (root / "rt/mwidth-rtd.ini.example").read_text()
    assert (dest / "etc/security/limits.d/95-mwidth-rtd.limits.conf").is_file()
    assert f"wrote {ini}" in r.stdout and "limits.conf" in r.stdout
    ini.write_text("; mine\n")                       # an operator's file is never overwritten
    r = make("install-system", f"DESTDIR={dest}",
             capture_output=True, text=True)
    assert ini.read_text() == "; mine\n" and "kept the existing" in r.stdout
