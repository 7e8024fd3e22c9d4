# SPDX-License-Identifier: BSD-3-Clause
"""The embeddable core (lib/core.mk): libmwidth-core.a alone renders the law of
eq. 4 through its installed mwidth-core.pc, libmwidth contains the very same
objects, and the checks behind `make check-embedded` catch what they claim to
(a libm call on the per-sample path; a build whose rounding differs)."""
from __future__ import annotations

import math
import os
import shutil
import re
import subprocess
import sys
from contextlib import nullcontext
from pathlib import Path

import pytest

from conftest import build_lock

CORE = ("law", "law_n", "filter_core", "lowpass", "diff", "quantize", "errors")

CONSUMER = r"""
#include <stdio.h>
#include <mwidth/law.h>
#include <mwidth/quantize.h>
static mw_law law;
int main(void)
{
    mw_law_config cfg;
    int k;
    mw_law_config_default(&cfg);
    cfg.M = 0.3; cfg.n = 2; cfg.f0 = 25.0; cfg.T = 1e-3; cfg.F_max = 100.0;
    if (mw_law_init(&law, &cfg, NULL) != MW_OK)
        return 1;
    mw_law_reset(&law, 0.0);
    for (k = 0; k < 200; k++) {
        double xq;
        /* constant acceleration 2 m/s^2 from rest, on a 1 um encoder */
        if (mw_quantize(0.5 * 2.0 * (k * 1e-3) * (k * 1e-3), 1e-6, &xq) != MW_OK)
            return 1;
        printf("%.17g %.17g\n", xq, mw_law_step(&law, xq));
    }
    return 0;
}
"""


# `make install PREFIX=/opt/mw` rewrites build/mwidth.pc: on test_build.py's
# xdist worker, and every make in the repository under the build/ lock
pytestmark = pytest.mark.xdist_group("build-prefix")


def run(cmd, **kw) -> subprocess.CompletedProcess:
    lock = build_lock() if cmd[:1] == ["make"] and kw.get("cwd") is not None else nullcontext()
    with lock:
        return subprocess.run(cmd, capture_output=True, text=True, **kw)


def test_core_archive_alone_renders_eq4(root: Path, built_lib: Path, tmp_path: Path) -> None:
    dest = tmp_path / "dest"
    for prefix in ("/usr/local", "/opt/mw"):    # the .pc follows PREFIX
        p = run(["make", "-s", "install", f"PREFIX={prefix}", f"DESTDIR={dest}"], cwd=root)
        assert p.returncode == 0, p.stderr
    pcdir = dest / "opt/mw/lib/pkgconfig"
    pc = (pcdir / "mwidth-core.pc").read_text()
    assert "prefix=/opt/mw" in pc and "lapacke" not in pc
    env = dict(os.environ, PKG_CONFIG_PATH=str(pcdir), PKG_CONFIG_SYSROOT_DIR=str(dest))
    flags = run(["pkg-config", "--static", "--cflags", "--libs", "mwidth-core"], env=env, check=True).stdout.split()
    assert "-llapacke" not in flags and "-lmwidth" not in flags
    src = tmp_path / "consumer.c"
    src.write_text(CONSUMER)
    exe = tmp_path / "consumer"
    libs = [f for f in flags if not f.startswith("-lmwidth-core")]
    p = run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", str(src), "-o", str(exe),
             str(dest / "opt/mw/lib/libmwidth-core.a"), *libs])
    assert p.returncode == 0, p.stderr
    rows = [tuple(map(float, line.split())) for line in run([str(exe)], check=True).stdout.splitlines()]
    # eqs. 2-3 written out here: D(z) then two first-order sections
    T, M, a = 1e-3, 0.3, math.exp(-2 * math.pi * 25.0 * 1e-3)
    x1 = x2 = 0.0
    y = [0.0, 0.0]
    for xq, F in rows:
        u = (xq - 2 * x1 + x2) / T**2
        x2, x1 = x1, xq
        for i in range(2):
            y[i] = a * y[i] + (1 - a) * u
            u = y[i]
        assert F == pytest.approx(M * u, rel=1e-9, abs=1e-9)
    # after the filters settle the law renders M times the 2 m/s^2 (to the
    # encoder's rounding of the parabola)
    assert rows[-1][1] == pytest.approx(M * 2.0, rel=0.02)


def test_libmwidth_contains_the_core_objects(built_lib: Path, tmp_path: Path) -> None:
    core = subprocess.run(["ar", "t", str(built_lib / "libmwidth-core.a")], check=True,
                          capture_output=True, text=True).stdout.split()
    assert sorted(core) == sorted(f"{c}.o" for c in CORE)
    for c in CORE:
        a = subprocess.run(["ar", "p", str(built_lib / "libmwidth.a"), f"{c}.o"], check=True,
                           capture_output=True).stdout
        b = subprocess.run(["ar", "p", str(built_lib / "libmwidth-core.a"), f"{c}.o"], check=True,
                           capture_output=True).stdout
        assert a and a == b, c


def test_symbol_check_rejects_libm_and_stdio(root: Path, built_lib: Path, tmp_path: Path) -> None:
    script = root / "tests/embedded/run_qemu.py"
    good = [str(built_lib / "lib" / "core" / f"{c}.o") for c in CORE]
    p = run([sys.executable, str(script), "symbols", "--host", *good])
    assert p.returncode == 0, p.stdout
    # libm only at init (exp, expm1 for the pole); the compiler may emit memcpy/memset for a copy or a
    # zeroing loop (the flush of the state at rest), which the checker allows
    needs = set(re.search(r"core needs only ([^;]*);", p.stdout).group(1).split(", "))
    assert {"exp", "expm1"} <= needs <= {"exp", "expm1", "memcpy", "memset"}, p.stdout
    planted = tmp_path / "planted.c"
    planted.write_text('#include <math.h>\n#include <stdio.h>\n'
                       'double mw_law_step(double x) { return exp(x) + sin(x); }\n'
                       'void mw_law_init(void) { puts("init"); }\n')
    obj = tmp_path / "planted.o"
    subprocess.run(["cc", "-O2", "-c", str(planted), "-o", str(obj)], check=True)
    p = run([sys.executable, str(script), "symbols", "--host", str(obj)])
    assert p.returncode == 1
    assert "the core needs puts, sin" in p.stdout   # exp is allowed, at init
    assert "the per-sample path calls exp, sin" in p.stdout


@pytest.mark.skipif(not (shutil.which("arm-none-eabi-gcc") and shutil.which("qemu-system-arm")),
                    reason="needs gcc-arm-none-eabi and qemu-system-arm")
@pytest.mark.slow          # two cross builds and qemu runs of the core
def test_check_embedded_sees_a_rounding_difference(root: Path, built_lib: Path, tmp_path: Path) -> None:
    """With fused multiply-add allowed, the M7 (VFMA.F64) rounds differently
    from the host and the comparison must fail there; the M4F has no double
    FMA, so it stays bit-identical."""
    flags = ("-std=c99 -O2 -ffreestanding -ffp-contract=fast -ffunction-sections "
             "-fstack-usage -Ilib/include -Ilib/core")
    p = run(["make", "-s", "check-embedded", f"EMB={tmp_path}/emb", f"EMB_CORE_CFLAGS={flags}"], cwd=root)
    assert p.returncode != 0
    assert "check-embedded m4 (mps2-an386): ok" in p.stdout
    assert "check-embedded m7 (mps2-an500): FAILED" in p.stdout
