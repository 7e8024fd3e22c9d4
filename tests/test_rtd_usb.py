# SPDX-License-Identifier: BSD-3-Clause
"""The USB backend of mwidth-rtd against a umockdev-emulated encoder+actuator
(tests/rt/test_rt_usb.c) and the real libgpiod path against an emulated GPIO
chip (tests/rt/test_rt_gpio.c), both run under umockdev-wrapper, and the C tests of the
loop (scripted backend, GPIO seam) and of the allocation counter. Each C test
checks its own numbers; here their pass counts and messages are asserted so
that pytest reports them, and missing facilities skip with the reason."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from typing import Iterator

import pytest
from conftest import make


# the emulated devices (umockdev) and the daemon's C tests run one after the
# other on one pytest-xdist worker, as they did in one process: the GPIO
# test failed once while others of this file ran beside it
@pytest.fixture
def short_tmp() -> Iterator[str]:
    """A short TMPDIR for umockdev: its testbed forwards ioctls through unix
    sockets under TMPDIR, whose paths must fit sun_path (108 bytes); pytest's
    tmp_path under xdist (.../popen-gw1/test_..._emulated_chip0) does not, and
    every ioctl then fails with ENOTTY."""
    d = tempfile.mkdtemp(prefix="mw-umd-", dir="/tmp")
    yield d
    shutil.rmtree(d, ignore_errors=True)


pytestmark = pytest.mark.xdist_group("rt-emulated")


def build(root: Path, name: str) -> Path:
    make(f"build/tests/rt/{name}")
    return root / "build/tests/rt" / name


def passed(out: str, name: str) -> tuple[int, int]:
    m = re.search(rf"{name}: (\d+) passed, (\d+) failed", out)
    assert m, out
    return int(m.group(1)), int(m.group(2))


@pytest.mark.slow          # 65 600 emulated cycles; `make test` runs the short form in test-rt
def test_usb_backend_on_emulated_device(root: Path, built_lib: Path, short_tmp: str) -> None:
    if shutil.which("umockdev-wrapper") is None:
        pytest.skip("umockdev-wrapper not installed (Debian package umockdev)")
    if os.environ.get("MW_RT_USB_RAN"):
        pytest.skip("ran just before by `make test-rt` (its own 'test_rt_usb: N passed, 0 failed' line)")
    exe = build(root, "test_rt_usb")
    # 65 600 emulated cycles: ~40-70 s on a loaded two-core machine
    r = subprocess.run(["umockdev-wrapper", str(exe)], capture_output=True, text=True, timeout=600,
                       env=dict(os.environ, TMPDIR=short_tmp))
    if r.returncode == 77:
        pytest.skip(f"umockdev testbed unavailable: {r.stderr.strip()}")
    ok, bad = passed(r.stdout, "test_rt_usb")
    assert bad == 0 and r.returncode == 0, r.stdout + r.stderr
    assert ok >= 270
    # the closed loop delivered exactly the 2 x 0.2 N impulse to the device
    assert "sum F = 0.400000 N" in r.stdout
    for msg in ("LIBUSB_ERROR_PIPE", "transfer timed out", "short frame", "CRC mismatch",
                "sequence number did not advance", "emergency stop asserted", "device unplugged"):
        assert msg in r.stdout
    # the frame rows of the fault-injection table, each with its exit code and cycle
    rows = {
        "3 frames lost in a row (seq 112 after 108)": (1, 8),
        "sequence reversal: seq 107 is 1 behind the last seq 108": (1, 8),
        "replayed frame: seq 107 is 1 behind the last seq 108": (1, 8),
        "device time jump: frame spacing 1010000 us": (1, 8),
        "frames too fast: device-time spacing 5000 us": (1, 8),
        "frames too slow: device-time spacing 15000 us": (1, 8),
        "device amplifier disabled while commanded on, 2 frames in a row": (1, 9),
        "refused: emergency stop asserted at start": (2, 0),
        "zero-force, amplifier-off command NOT delivered (MW_EIO)": (1, 7),        # OUT stall
        "zero-force, amplifier-off command NOT delivered (MW_ETIMEDOUT)": (1, 7),  # OUT timeout
    }
    for msg, (code, cycle) in rows.items():
        line = next((ln for ln in r.stdout.splitlines() if msg in ln), None)
        assert line is not None, msg
        assert f"exit {code}, cycle {cycle}:" in line, line
    assert "usb sequence gap of 2: exit 0, 2 frames lost" in r.stdout
    assert "usb OUT stall: device watchdog zeroed the output" in r.stdout
    assert "usb OUT timeout: device watchdog zeroed the output" in r.stdout
    assert re.search(r"usb wrap( \((valgrind: )?short run\))?: \d+ cycles across the 2\^16 sequence", r.stdout)
    m = re.search(r"usb host death: \d+ OUT frames, SIGKILL, output zeroed ([0-9.]+) ms after the kill", r.stdout)
    assert m, r.stdout


def test_libgpiod_lines_on_emulated_chip(root: Path, built_lib: Path, short_tmp: str) -> None:
    if shutil.which("umockdev-wrapper") is None:
        pytest.skip("umockdev-wrapper not installed (Debian package umockdev)")
    exe = build(root, "test_rt_gpio")
    r = subprocess.run(["umockdev-wrapper", str(exe)], capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, TMPDIR=short_tmp))
    if r.returncode == 77:
        pytest.skip(f"umockdev testbed unavailable: {r.stderr.strip()}")
    ok, bad = passed(r.stdout, "test_rt_gpio")
    assert bad == 0 and r.returncode == 0, r.stdout + r.stderr
    assert ok >= 60
    assert "emergency stop asserted (MW_ESTOP) at cycle 40" in r.stdout
    assert "gpio e-stop at start: exit 2: mwidth-rtd: refused: emergency stop asserted at start" in r.stdout
    assert "gpio write error (enable): exit 1: mwidth-rtd: fault: GPIO amplifier enable line: write failed" in r.stdout
    assert "the GPIO amplifier line did NOT switch off (MW_EIO)" in r.stdout


@pytest.mark.parametrize("name", ["test_rt_loop", "test_rt_alloc", "test_rt_units"])
def test_rt_c_tests(root: Path, built_lib: Path, name: str) -> None:
    exe = build(root, name)
    r = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    ok, bad = passed(r.stdout, name)
    assert bad == 0 and r.returncode == 0, r.stdout + r.stderr
    assert ok > 0
    if name == "test_rt_alloc":
        assert "loop allocations in cycles 5..400: 0" in r.stdout


def test_gpio_real_libgpiod_path(root: Path, built_lib: Path) -> None:
    """The libgpiod v2 code is linked and reached: with no GPIO chip in this kernel
    it must refuse cleanly before enabling anything."""
    rtd = root / "build/mwidth-rtd"
    make("build/mwidth-rtd")
    chips = sorted(Path("/dev").glob("gpiochip*"))
    target = "/dev/gpiochip99" if not chips else "/dev/null"
    r = subprocess.run([str(rtd), "--set", f"gpio.chip={target}", "--set", "gpio.amp_line=0",
                        "--set", "gpio.estop_line=1", "--duration", "0.05"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2
    assert f"gpio: cannot open {target}" in r.stderr
    nm = subprocess.run(["nm", "-u", str(rtd)], capture_output=True, text=True).stdout
    # the USB backend: libusb finds the device, the cycle's transfers are usbfs URBs (ioctl)
    for sym in ("gpiod_chip_open", "gpiod_chip_request_lines", "gpiod_line_request_read_edge_events",
                "libusb_get_device_list", "ioctl"):
        assert sym in nm
