# SPDX-License-Identifier: BSD-3-Clause
"""mwidth-rtd as operators deploy it: the systemd unit verified by
systemd-analyze, the unit, udev rule and sysusers file naming the same group,
the sd_notify protocol (READY=1 only after the preflight gate and the device
open, never for a refused start; STOPPING=1 at shutdown), and journal
priorities on stderr under systemd (JOURNAL_STREAM)."""
from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
from pathlib import Path

import pytest
from conftest import make

RELAX = ["--set", "daemon.dma_latency=false", "--set", "daemon.overrun_fault_us=10000000",
         "--set", "daemon.overrun_max_consecutive=1000000"]


@pytest.fixture(scope="module")
def rtd(root: Path, built_lib: Path) -> Path:
    make("build/mwidth-rtd")
    return root / "build" / "mwidth-rtd"


def unit_text(root: Path, bindir: Path) -> str:
    return (root / "rt/mwidth-rtd.service.in").read_text().replace("@BINDIR@", str(bindir))


@pytest.mark.skipif(shutil.which("systemd-analyze") is None, reason="systemd-analyze not installed")
def test_unit_verifies(root: Path, rtd: Path, tmp_path: Path) -> None:
    unit = tmp_path / "mwidth-rtd.service"
    unit.write_text(unit_text(root, rtd.parent))
    # --man=no: the unit names man:mwidth-rtd(8), installed by `make install`, not here
    r = subprocess.run(["systemd-analyze", "verify", "--man=no", str(unit)], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.strip() == "" and r.stderr.strip() == "", r.stderr


@pytest.mark.skipif(shutil.which("systemd-analyze") is None, reason="systemd-analyze not installed")
def test_unit_exposure_is_at_most_3(root: Path, tmp_path: Path) -> None:
    """`systemd-analyze security` (offline, on the file): at most 3.0 ("OK"); the
    score is systemd's own sum over its checks, recomputed here from its table"""
    unit = tmp_path / "mwidth-rtd.service"
    unit.write_text(unit_text(root, Path("/usr/bin")))
    r = subprocess.run(["systemd-analyze", "security", "--offline=yes", "--no-pager", str(unit)],
                       capture_output=True, text=True)
    m = re.search(r"Overall exposure level for mwidth-rtd.service: ([0-9.]+)", r.stdout)
    if m is None and "--offline" in r.stderr:
        pytest.skip("systemd-analyze without --offline (systemd < 250)")
    assert m, r.stdout + r.stderr
    assert float(m.group(1)) <= 3.0, r.stdout
    # what the daemon needs is still granted
    d = directives(unit.read_text())
    assert "CAP_SYS_NICE" in d["AmbientCapabilities"][0] and "CAP_IPC_LOCK" in d["AmbientCapabilities"][0]
    assert "RestrictRealtime" not in d and "PrivateDevices" not in d and "PrivateUsers" not in d
    assert d["LogsDirectory"] == ["mwidth-rtd"]


def directives(text: str) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for line in text.splitlines():
        if "=" in line and not line.startswith("#"):
            k, v = line.split("=", 1)
            out.setdefault(k.strip(), []).append(v.strip())
    return out


def test_unit_rule_and_sysusers_agree(root: Path) -> None:
    d = directives(unit_text(root, Path("/usr/bin")))
    assert d["Type"] == ["notify"]
    assert d["DevicePolicy"] == ["closed"]
    # devices by class (nodes appear at plug time) and the latency knob
    assert set(d["DeviceAllow"]) == {"char-usb_device rw", "char-ttyACM rw", "char-gpiochip rw",
                                     "/dev/cpu_dma_latency rw"}
    assert "systemd-udev-settle.service" not in unit_text(root, Path("/usr/bin"))   # deprecated
    user, group = d["User"][0], d["Group"][0]
    assert user != "root"
    sysusers = (root / "rt/mwidth-rtd.sysusers").read_text().splitlines()
    assert f"g {group} -" in sysusers
    assert any(line.startswith(f"u {user} -:{group} ") for line in sysusers)
    rules = [line for line in (root / "rt/60-mwidth-rtd.rules").read_text().splitlines()
             if line and not line.startswith("#")]
    # every device the unit allows is granted to that group by a rule
    for match in ('SUBSYSTEM=="usb"', 'SUBSYSTEM=="gpio"', 'KERNEL=="cpu_dma_latency"'):
        rule = [r for r in rules if match in r]
        assert len(rule) == 1 and f'GROUP="{group}"' in rule[0] and 'MODE="0660"' in rule[0]
    # the board's tty (char-ttyACM): the project's CDC-ACM id and the ST-LINK virtual COM port
    tty = [r for r in rules if 'SUBSYSTEM=="tty"' in r]
    assert {re.search(r'ATTRS\{idVendor\}=="(\w+)", ATTRS\{idProduct\}=="(\w+)"', r).groups() for r in tty} == \
        {("1209", "4d57"), ("0483", "374b")}
    assert all('KERNEL=="ttyACM*"' in r and f'GROUP="{group}"' in r and 'MODE="0660"' in r for r in tty)
    limits = (root / "rt/95-mwidth-rtd.limits.conf").read_text()
    assert re.search(rf"^@{group}\s+-\s+rtprio\s+99$", limits, re.M)
    assert re.search(rf"^@{group}\s+-\s+memlock\s+unlimited$", limits, re.M)


def notify_run(rtd: Path, tmp_path: Path, *args: str) -> tuple[subprocess.CompletedProcess, list[str]]:
    path = str(tmp_path / "notify.sock")
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    s.bind(path)
    s.settimeout(0.2)
    env = dict(os.environ, NOTIFY_SOCKET=path)
    r = subprocess.run([str(rtd), *args, *RELAX], capture_output=True, text=True, timeout=30, env=env)
    msgs = []
    try:
        while True:
            msgs.append(s.recv(4096).decode())
    except socket.timeout:
        pass
    s.close()
    return r, msgs


def test_sd_notify_ready_then_stopping(rtd: Path, tmp_path: Path) -> None:
    r, msgs = notify_run(rtd, tmp_path, "--duration", "0.3")
    assert r.returncode == 0, r.stderr
    assert len(msgs) == 2, msgs
    assert msgs[0].split("\n")[0] == "READY=1" and "STATUS=rendering" in msgs[0]
    assert msgs[1] == "STOPPING=1"


def test_sd_notify_not_ready_when_refused(rtd: Path, tmp_path: Path) -> None:
    r, msgs = notify_run(rtd, tmp_path, "-M", "50", "--duration", "0.3")   # outside the stable range
    assert r.returncode == 2
    assert msgs == []


def test_journal_priorities(rtd: Path) -> None:
    env = dict(os.environ, JOURNAL_STREAM="8:12345")
    r = subprocess.run([str(rtd), "-M", "50", *RELAX], capture_output=True, text=True, env=env, timeout=30)
    lines = r.stderr.splitlines()
    assert r.returncode == 2
    assert any(line.startswith("<6># preflight:") for line in lines)
    assert any(line.startswith("<4>mwidth-rtd: warning:") for line in lines)
    assert lines[-1].startswith("<3>mwidth-rtd: refused:")
    assert all(re.match(r"<[346]>", line) for line in lines), lines
    plain = subprocess.run([str(rtd), "-M", "50", *RELAX], capture_output=True, text=True, timeout=30,
                           env={k: v for k, v in os.environ.items() if k != "JOURNAL_STREAM"})
    assert not any(line.startswith("<") for line in plain.stderr.splitlines())
