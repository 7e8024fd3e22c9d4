# SPDX-License-Identifier: BSD-3-Clause
"""mwidth-rtd --backend serial, the real binary, against a device written here
in Python from the layout in rt/link.h alone (COBS, CRC-16/CCITT-FALSE, the
IN/OUT frames of rt/frame.h, HELLO/IDENT), on the master side of a pty: a
second, independent implementation of the protocol. The device answers each
OUT frame with the next IN frame (lock-step, so the run does not depend on
timing). Checked: a run of 100 cycles with every frame accounted for and the
summary's frame counts; a period mismatch refused with exit 2 and one line; a
hangup mid-run is exit 1 with the output reported as not stopped by the host;
damaged frames on the line are counted and the run goes on."""
from __future__ import annotations

import os
import pty
import re
import select
import shutil
import struct
import subprocess
import threading
import tty
from pathlib import Path

import pytest

from conftest import make

RELAX = ["--set", "daemon.dma_latency=false", "--set", "daemon.overrun_fault_us=10000000",
         "--set", "daemon.overrun_max_consecutive=1000000", "--set", "daemon.overrun_us=1000000",
         "--set", "serial.wait_us=300000"]       # lock-step: a frame comes when the Python device has run
T_US = 2000
DELTA = 52.5e-6            # the default device, phantom-l2 (Table IV)


@pytest.fixture(scope="module")
def rtd(root: Path, built_lib: Path) -> Path:
    make("build/mwidth-rtd")
    return root / "build" / "mwidth-rtd"


def crc16(data: bytes) -> int:
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc


def cobs(data: bytes) -> bytes:
    """COBS as its definition says: blocks of at most 254 non-zero bytes, each led by its length + 1."""
    out, block = bytearray(), bytearray()
    for b in data:
        if b == 0:
            out += bytes([len(block) + 1]) + block
            block = bytearray()
        else:
            block.append(b)
            if len(block) == 254:
                out += b"\xff" + block
                block = bytearray()
    out += bytes([len(block) + 1]) + block
    return bytes(out) + b"\x00"


def uncobs(p: bytes) -> bytes | None:
    out, i = bytearray(), 0
    while i < len(p):
        code = p[i]
        if code == 0 or i + code > len(p):
            return None
        out += p[i + 1:i + code]
        i += code
        if code != 0xFF and i < len(p):
            out.append(0)
    return bytes(out)


def sealed(body: bytes) -> bytes:
    return body + struct.pack("<H", crc16(body))


def ident(nonce: int, period_us: int, watchdog_us: int) -> bytes:
    return sealed(struct.pack("<BBHIIdIIII24sH", 0x49, 1, nonce, period_us, 100, DELTA, 1, watchdog_us, 2,
                              0x1234ABCD, b"py-device 1", 0))


def in_frame(seq: int, counts: int, t_us: int, status: int) -> bytes:
    return sealed(struct.pack("<BBHiIH", 0x4D, 1, seq & 0xFFFF, counts, t_us & 0xFFFFFFFF, status))


class Device(threading.Thread):
    """The device on the pty master: IDENT on HELLO, then one IN frame per OUT frame."""

    def __init__(self, period_us: int = T_US, hangup_after: int = 0, damage: set[int] | None = None,
                 watchdog_us: int = 500000):
        super().__init__(daemon=True)
        self.master, slave = pty.openpty()
        tty.setraw(slave)
        self.path = os.ttyname(slave)
        os.close(slave)
        self.period_us, self.hangup_after, self.damage = period_us, hangup_after, damage or set()
        self.outs: list[tuple[int, int, int, int]] = []     # seq, force_un, flags, echo
        self.sent: list[int] = []                           # seq of each IN frame sent
        self.seq, self.t, self.amp, self.started, self.quit = 100, 0, 0, False, False
        self.bad_out, self.watchdog_us = 0, watchdog_us

    def send_in(self) -> None:
        wire = b""
        while True:
            self.seq += 1
            self.t += self.period_us
            m = in_frame(self.seq, 2000 + len(self.sent), self.t, self.amp)
            self.sent.append(self.seq)
            if len(self.sent) in self.damage:        # one bit of its counts flipped: a CRC error
                wire += cobs(m[:4] + bytes([m[4] ^ 0x04]) + m[5:])
                continue                             # and the next period's frame along with it
            wire += cobs(m)
            break
        os.write(self.master, wire)

    def on_msg(self, m: bytes) -> bool:
        if len(m) == 8 and m[0] == 0x48 and crc16(m[:6]) == struct.unpack("<H", m[6:])[0]:
            os.write(self.master, cobs(ident(struct.unpack("<H", m[2:4])[0], self.period_us, self.watchdog_us)))
            if not self.started:
                self.started = True
                self.send_in()
        elif len(m) == 16 and m[0] == 0x46:
            if crc16(m[:14]) != struct.unpack("<H", m[14:])[0]:
                self.bad_out += 1
                return True
            _, _, seq, force, flags, echo, _ = struct.unpack("<BBHiHHH", m[:14])
            self.outs.append((seq, force, flags, echo))
            self.amp = flags & 1
            if self.hangup_after and len(self.outs) == self.hangup_after:
                return False
            self.send_in()
        return True

    def run(self) -> None:
        buf = b""
        while not self.quit:
            r, _, _ = select.select([self.master], [], [], 0.05)
            if not r:
                continue
            try:
                buf += os.read(self.master, 4096)
            except OSError:          # no slave open (yet, or any more)
                continue
            while b"\x00" in buf:
                packet, buf = buf.split(b"\x00", 1)
                m = uncobs(packet) if packet else None
                if m is not None and not self.on_msg(m):
                    os.close(self.master)
                    return
        os.close(self.master)


def run(rtd: Path, dev: Device, *args: str) -> subprocess.CompletedProcess:
    dev.start()
    try:
        return subprocess.run([str(rtd), "--backend", "serial", "--set", f"serial.path={dev.path}",
                               "--period-us", str(T_US), *RELAX, *args],
                              capture_output=True, text=True, timeout=60)
    finally:
        dev.quit = True
        dev.join(timeout=5)


def test_clean_run_every_frame(rtd: Path) -> None:
    dev = Device()
    r = run(rtd, dev, "--duration", "0.2", "-M", "0")
    assert r.returncode == 0, r.stderr
    assert "stopped (duration) after 100 cycles" in r.stderr
    # 100 answers and the final zero command; each echoes the IN frame it answers
    assert len(dev.outs) == 101
    assert [o[0] for o in dev.outs] == list(range(1, 102))
    assert [o[3] for o in dev.outs[:100]] == dev.sent[:100]
    assert dev.outs[-1][1:3] == (0, 0) and dev.bad_out == 0
    assert [o[2] for o in dev.outs[:3]] == [0, 0, 1]       # enabled after valid_frames = 3
    assert "serial" not in r.stderr.split("stopped")[-1]    # no link-error line: nothing was bad


def test_period_mismatch_refused(rtd: Path) -> None:
    dev = Device(period_us=1000)
    r = run(rtd, dev, "--duration", "0.2")
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.splitlines() if "refused" in ln]
    assert lines == [f"mwidth-rtd: refused: serial: {dev.path}: the device's period T = 1000 us differs from "
                     "daemon.period_us = 2000 us: refused"]
    assert dev.outs == []


def test_short_watchdog_warns(rtd: Path) -> None:
    """A device watchdog not longer than the host's longest gap between commands, T +
    serial.wait_us = 2 ms + 300 ms, can trip on a wait: a warning (short is the safe side)."""
    dev = Device(watchdog_us=100000)
    r = run(rtd, dev, "--duration", "0.02")
    assert r.returncode == 0, r.stderr
    assert (f"mwidth-rtd: warning: serial {dev.path}: the device's watchdog of 100000 us is not longer than the "
            "host's longest gap between commands, T + serial.wait_us = 302000 us") in r.stderr


def test_hangup_is_a_fault(rtd: Path) -> None:
    dev = Device(hangup_after=30)
    r = run(rtd, dev, "--duration", "1")
    assert r.returncode == 1
    assert "fault: device unplugged (MW_ENODEV; serial" in r.stderr and "device gone" in r.stderr
    assert "only the device watchdog can stop the output" in r.stderr
    assert len(dev.outs) == 30


def test_damaged_frames_counted(rtd: Path) -> None:
    dev = Device(damage={20, 40, 41})          # one frame, then two in a row: 3 lost, 3 CRC errors
    r = run(rtd, dev, "--duration", "0.2")
    assert r.returncode == 0, r.stderr
    assert "# Frames: 3 lost, 0 repeated" in r.stdout
    assert "3 bad packets (COBS 0, overlong 0, type 0, length 0, CRC 3)" in r.stderr
    assert len(dev.outs) == 101 and len(dev.sent) == 100 + 3 + 2


@pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None, reason="arm-none-eabi-gcc not installed")
def test_link_builds_freestanding_for_cortex_m4(root: Path, tmp_path: Path) -> None:
    """rt/link.c is the firmware's too: freestanding C99 for a Cortex-M4, calling
    nothing but memcpy, memset and the CRC-16 of rt/frame.c."""
    obj = tmp_path / "link.o"
    subprocess.run(["arm-none-eabi-gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Os",
                    "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-ffreestanding",
                    f"-I{root / 'rt'}", f"-I{root / 'lib/include'}", "-c", str(root / "rt/link.c"),
                    "-o", str(obj)], check=True)
    nm = subprocess.run(["arm-none-eabi-nm", "-u", str(obj)], capture_output=True, text=True, check=True)
    assert sorted(line.split()[-1] for line in nm.stdout.splitlines()) == ["memcpy", "memset", "mw_crc16"]
    data = subprocess.run(["arm-none-eabi-size", "-A", str(obj)], capture_output=True, text=True, check=True)
    sizes = {f[0]: int(f[1]) for f in (ln.split() for ln in data.stdout.splitlines()) if len(f) >= 2
             and f[1].isdigit()}
    assert sizes.get(".data", 0) == 0 and sizes.get(".bss", 0) == 0       # no globals


class FreeRunningDevice(Device):
    """A device on its own clock: one IN frame every period_s whatever the host does
    (the OUT frames only set the amplifier state it reports)."""

    def __init__(self, period_s: float):
        super().__init__()
        self.period_s, self.frames = period_s, 0

    def send_in(self) -> None:              # the clock thread sends, not the OUT frames
        pass

    def clock(self) -> None:
        import time
        while not self.started and not self.quit:
            time.sleep(0.001)
        t = time.monotonic()
        while not self.quit:
            t += self.period_s
            time.sleep(max(0.0, t - time.monotonic()))
            self.seq += 1
            self.t += self.period_us
            try:
                os.write(self.master, cobs(in_frame(self.seq, 2000, self.t, self.amp)))
            except OSError:
                return
            self.frames += 1


@pytest.mark.slow
def test_slower_device_clock_costs_repeats_not_latency(rtd: Path) -> None:
    """A device whose clock runs 10 % slow (2.2 ms frames against the host's 2 ms): each
    read waits at most T/2, then repeats the last frame, so the loop keeps the host's
    clock; every cycle is a new frame or a repeat, and the frames between the first and
    the last used are each used or counted lost."""
    dev = FreeRunningDevice(0.0022)
    clock = threading.Thread(target=dev.clock, daemon=True)
    clock.start()
    # overruns tolerated: on a loaded machine they are the load's; what shows the design is
    # that the loop keeps the host's pace (a read that waited for each frame would make
    # no repeats and run at the device's)
    args = ["--duration", "3", "-M", "0", "--set", "serial.wait_us=0",
            "--set", "safety.stale_frames=50", "--set", "safety.max_lost_frames=50",
            "--set", "safety.frame_dt_tol_us=900", "--set", "daemon.overrun_fault_us=10000000",
            "--set", "daemon.overrun_max_consecutive=1000000"]
    dev.start()
    try:
        r = subprocess.run([str(rtd), "--backend", "serial", "--set", f"serial.path={dev.path}",
                            "--period-us", str(T_US), "--set", "daemon.dma_latency=false", *args],
                           capture_output=True, text=True, timeout=60)
    finally:
        dev.quit = True
        dev.join(timeout=5)
        clock.join(timeout=5)
    assert r.returncode == 0, r.stderr
    assert "stopped (duration) after 1500 cycles" in r.stderr
    lost, repeated = map(int, re.search(r"^# Frames: (\d+) lost, (\d+) repeated$", r.stdout, re.M).groups())
    cycles = 1500
    # 1500 host periods hold 1500 * 2 / 2.2 = 1364 device periods: 136 cycles more than
    # frames. The device's jitter (a Python thread) adds as many repeats as it loses
    # frames (two frames in one period: the older is skipped), so repeats - lost is 136,
    # less where a loaded machine stretched the host's run (more device frames in it);
    # a read that waited for every frame would make no repeat at all
    assert 68 <= repeated - lost <= 136 + 15, (repeated, lost)
    # what the device saw: one OUT frame per cycle (and the final zero), each echoing
    # the IN frame it answers; a repeat echoes the same one again
    echoes = [o[3] for o in dev.outs[:cycles]]
    assert len(dev.outs) == cycles + 1
    assert sum(a == b for a, b in zip(echoes, echoes[1:])) == repeated
    assert len(set(echoes)) == cycles - repeated
    assert echoes[-1] - echoes[0] + 1 == cycles - repeated + lost     # every frame in between used or lost
