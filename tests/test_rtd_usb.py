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
from pathlib import Path

import pytest


def build(root: Path, name: str) -> Path:
    subprocess.run(["make", "-s", f"build/tests/rt/{name}"], cwd=root, check=True)
    return root / "build/tests/rt" / name


def passed(out: str, name: str) -> tuple[int, int]:
    m = re.search(rf"{name}: (\d+) passed, (\d+) failed", out)
    assert m, out
    return int(m.group(1)), int(m.group(2))


def test_usb_backend_on_emulated_device(root: Path, built_lib: Path, tmp_path: Path) -> None:
    if shutil.which("umockdev-wrapper") is None:
        pytest.skip("umockdev-wrapper not installed (Debian package umockdev)")
    exe = build(root, "test_rt_usb")
    r = subprocess.run(["umockdev-wrapper", str(exe)], capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, TMPDIR=str(tmp_path)))
    if r.returncode == 77:
        pytest.skip(f"umockdev testbed unavailable: {r.stderr.strip()}")
    ok, bad = passed(r.stdout, "test_rt_usb")
    assert bad == 0 and r.returncode == 0, r.stdout + r.stderr
    assert ok >= 60
    # the closed loop delivered exactly the 2 x 0.2 N impulse to the device
    assert "sum F = 0.400000 N" in r.stdout
    for msg in ("LIBUSB_ERROR_PIPE", "transfer timed out", "short frame", "CRC mismatch",
                "sequence number did not advance", "emergency stop asserted", "device unplugged"):
        assert msg in r.stdout


def test_libgpiod_lines_on_emulated_chip(root: Path, built_lib: Path, tmp_path: Path) -> None:
    if shutil.which("umockdev-wrapper") is None:
        pytest.skip("umockdev-wrapper not installed (Debian package umockdev)")
    exe = build(root, "test_rt_gpio")
    r = subprocess.run(["umockdev-wrapper", str(exe)], capture_output=True, text=True, timeout=120,
                       env=dict(os.environ, TMPDIR=str(tmp_path)))
    if r.returncode == 77:
        pytest.skip(f"umockdev testbed unavailable: {r.stderr.strip()}")
    ok, bad = passed(r.stdout, "test_rt_gpio")
    assert bad == 0 and r.returncode == 0, r.stdout + r.stderr
    assert ok >= 40
    assert "emergency stop asserted (MW_ESTOP) at cycle 40" in r.stdout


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
    subprocess.run(["make", "-s", "build/mwidth-rtd"], cwd=root, check=True)
    chips = sorted(Path("/dev").glob("gpiochip*"))
    target = "/dev/gpiochip99" if not chips else "/dev/null"
    r = subprocess.run([str(rtd), "--set", f"gpio.chip={target}", "--set", "gpio.amp_line=0",
                        "--set", "gpio.estop_line=1", "--duration", "0.05"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2
    assert f"gpio: cannot open {target}" in r.stderr
    nm = subprocess.run(["nm", "-u", str(rtd)], capture_output=True, text=True).stdout
    for sym in ("gpiod_chip_open", "gpiod_chip_request_lines", "gpiod_line_request_read_edge_events",
                "libusb_submit_transfer"):
        assert sym in nm
