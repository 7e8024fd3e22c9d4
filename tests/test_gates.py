# SPDX-License-Identifier: BSD-3-Clause
"""Tests of the quality gates themselves: each gate must fail on a planted
defect (and pass on the same program without it), or it is no gate.

These build instrumented copies of the library (ASan/UBSan, libFuzzer) and
take about a minute, so they run from CI through `make check-gates`
(MW_GATE_TESTS=1), not in every `make test`.
"""
from __future__ import annotations

import os
import shutil
import struct
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(os.environ.get("MW_GATE_TESTS") != "1",
                                reason="slow: run by `make check-gates` (MW_GATE_TESTS=1)")

ROOT = Path(__file__).resolve().parent.parent


def make(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(["make", "-s", "--no-print-directory", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)


def last_line(p: subprocess.CompletedProcess) -> str:
    return p.stdout.strip().splitlines()[-1]


# ---- check-sanitize and check-valgrind on tests/gates/inject.c ---------------

@pytest.fixture(scope="module")
def gate_b(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("gates")


def run_gate(gate: str, gate_b: Path, define: str) -> subprocess.CompletedProcess:
    # the library objects are shared between variants; the program is rebuilt
    for sub in ("san/bin", "vg/bin"):
        shutil.rmtree(gate_b / sub, ignore_errors=True)
    return make(gate, "GATE_C_SRC=tests/gates/inject.c", "GATE_DRIVERS=", f"GATE_B={gate_b}",
                f"GATE_DEFS={'-D' + define if define else ''}")


@pytest.mark.parametrize("define, report", [
    ("MW_TEST_INJECT_OOB", "ERROR: AddressSanitizer: heap-buffer-overflow"),
    ("MW_TEST_INJECT_UB", "runtime error: signed integer overflow"),
    ("MW_TEST_INJECT_LEAK", "ERROR: LeakSanitizer: detected memory leaks"),
])
def test_check_sanitize_fails_on_planted_defect(gate_b: Path, define: str, report: str) -> None:
    p = run_gate("check-sanitize", gate_b, define)
    assert p.returncode != 0
    assert report in p.stderr
    assert last_line(p).startswith("check-sanitize: FAILED: 1 program(s) (inject)")
    assert "1 sanitizer report(s)" in last_line(p)


def test_check_sanitize_passes_without_defect(gate_b: Path) -> None:
    p = run_gate("check-sanitize", gate_b, "")
    assert p.returncode == 0, p.stdout + p.stderr
    assert last_line(p) == ("check-sanitize: OK: 1 program(s) (inject) with -fsanitize=address,undefined, "
                            "0 sanitizer report(s)")
    log = (gate_b / "san/logs/tests_gates_inject.log").read_text()
    assert "inject: 4 passed, 0 failed" in log     # the program really ran its checks


@pytest.mark.parametrize("define, report, lost", [
    ("MW_TEST_INJECT_OOB", "Invalid read of size 8", 0),
    ("MW_TEST_INJECT_LEAK", "64 bytes in 1 blocks are definitely lost", 64),
])
def test_check_valgrind_fails_on_planted_defect(gate_b: Path, define: str, report: str, lost: int) -> None:
    p = run_gate("check-valgrind", gate_b, define)
    assert p.returncode != 0
    assert report in p.stderr
    assert last_line(p).startswith("check-valgrind: FAILED: 1 program(s) (inject)")
    assert f"{lost} bytes definitely/indirectly lost" in last_line(p)


def test_check_valgrind_passes_without_defect(gate_b: Path) -> None:
    p = run_gate("check-valgrind", gate_b, "")
    assert p.returncode == 0, p.stdout + p.stderr
    assert last_line(p) == ("check-valgrind: OK: 1 program(s) (inject) under valgrind memcheck, 0 error(s), "
                            "0 bytes definitely/indirectly lost")


# ---- fuzz ----------------------------------------------------------------------

def test_fuzz_finds_planted_crash(tmp_path: Path) -> None:
    """From a harmless seed, libFuzzer must reach the planted out-of-bounds
    read behind the 4-byte magic "MWfz" and the gate must report it."""
    (tmp_path / "corpus/planted").mkdir(parents=True)
    (tmp_path / "corpus/planted/seed").write_bytes(b"hello")
    fb = tmp_path / "fb"
    p = make("fuzz", "FUZZ_SRC=tests/gates/fuzz_planted.c", f"FUZZ_TREE={tmp_path}", f"FUZZ_B={fb}",
             "FUZZ_SECONDS=120")
    assert p.returncode != 0
    assert "ERROR: AddressSanitizer: heap-buffer-overflow" in p.stderr
    assert last_line(p).startswith("fuzz: FAILED: 1 target(s)")
    crashes = list((fb / "artifacts/planted").glob("crash-*"))
    assert len(crashes) == 1 and crashes[0].read_bytes()[:4] == b"MWfz"
    # ... and the saved input replays as a regression case
    (tmp_path / "regressions/planted").mkdir(parents=True)
    shutil.copy(crashes[0], tmp_path / "regressions/planted/oob_after_magic")
    p = make("fuzz-regress", "FUZZ_SRC=tests/gates/fuzz_planted.c", f"FUZZ_TREE={tmp_path}", f"FUZZ_B={fb}")
    assert p.returncode != 0 and "heap-buffer-overflow" in p.stderr
    assert "oob_after_magic" in p.stderr


def test_fuzz_requires_seed_corpus(tmp_path: Path) -> None:
    p = make("fuzz", "FUZZ_SRC=tests/gates/fuzz_planted.c", f"FUZZ_TREE={tmp_path}",
             f"FUZZ_B={tmp_path / 'fb'}", "FUZZ_SECONDS=1")
    assert p.returncode != 0
    assert f"fuzz_planted: no seed corpus in {tmp_path}/corpus/planted/" in p.stderr


def raw(v: float) -> bytes:
    """fuzz.h encoding of an exact double: mode byte 0, then big-endian bits."""
    return b"\x00" + struct.pack(">d", v)


def saturating_law_input(F_max: float) -> bytes:
    """fuzz_law.c input: M = 1 kg, n = 0, T = 1 ms, f0 = 100 Hz, given F_max;
    then x_q = 0 (primes) and x_q = 1 mm: D gives 1e-3/T^2 = 1000 m/s^2, so F
    = 1000 N is clipped to F_max."""
    cfg = raw(1.0) + bytes([0]) + raw(1e-3) + bytes([2]) + raw(100.0) + raw(0.0) + raw(F_max) + bytes([0])
    return cfg + bytes([0]) + raw(0.0) + bytes([0]) + raw(1e-3)


def test_fuzz_regress_reports_known_bad_input(tmp_path: Path) -> None:
    """The force-law target's bound check, built to demand |F| <= F_max/2 (as
    if the law clipped at twice its limit), must crash on a saturating input;
    the normal build must pass the same input."""
    (tmp_path / "corpus/law").mkdir(parents=True)
    (tmp_path / "corpus/law/saturates").write_bytes(saturating_law_input(2.0))
    args = ["fuzz-regress", "FUZZ_SRC=tests/fuzz/fuzz_law.c", f"FUZZ_TREE={tmp_path}"]
    bad = make(*args, f"FUZZ_B={tmp_path / 'inject'}", "FUZZ_DEFS=-DMW_TEST_INJECT_BOUND")
    assert bad.returncode != 0
    assert "invariant violated" in bad.stderr and "F = 2 N, F_max = 2 N, x = 0.001 m" in bad.stderr
    assert last_line(bad).startswith("fuzz-regress: FAILED: 1 target(s), 1 seed+regression input(s)")
    good = make(*args, f"FUZZ_B={tmp_path / 'normal'}")
    assert good.returncode == 0, good.stdout + good.stderr
    assert last_line(good) == "fuzz-regress: OK: 1 target(s), 1 seed+regression input(s) replayed (law 1)"


# ---- lint ------------------------------------------------------------------------

def test_lint_fails_on_planted_defects(tmp_path: Path) -> None:
    p = make("lint", "LINT_SRC=tests/gates/lint_planted.c", f"GATE_B={tmp_path}")
    assert p.returncode != 0
    out = p.stdout
    line = next(i for i, text in enumerate((ROOT / "tests/gates/lint_planted.c").read_text().splitlines(), 1)
                if "a[i] = x * i;" in text)
    assert f"tests/gates/lint_planted.c:{line}: error: Array 'a[4]' accessed at index 4" in out   # cppcheck
    assert "use after 'free' of 'p'" in out.replace("\u2018", "'").replace("\u2019", "'")  # -fanalyzer
    assert "[-Werror=analyzer-use-after-free]" in out
    assert last_line(p).startswith("lint: FAILED: cppcheck")


def test_lint_rejects_undocumented_and_stale_suppressions(tmp_path: Path) -> None:
    supp = tmp_path / "supp"
    base = (ROOT / "tests/gates/cppcheck.supp").read_text()
    supp.write_text(base + "\nnullPointer:lib/core/law.c\n")            # no reason above it
    p = make("lint", f"LINT_SUPP={supp}", f"GATE_B={tmp_path}")
    assert p.returncode != 0
    assert "suppression without a \"# reason:\" comment above: nullPointer:lib/core/law.c" in p.stdout
    supp.write_text(base + "\n# reason: none, planted\nnullPointer:lib/core/law.c\n")   # matches nothing
    p = make("lint", f"LINT_SUPP={supp}", f"GATE_B={tmp_path}")
    assert p.returncode != 0
    assert "Unmatched suppression: nullPointer [unmatchedSuppression]" in p.stdout


def test_lint_passes_on_the_tree(tmp_path: Path) -> None:
    p = make("lint", f"GATE_B={tmp_path}")
    assert p.returncode == 0, p.stdout + p.stderr
    assert ": 0 finding(s)," in last_line(p) and "gcc -fanalyzer: 0 finding(s)" in last_line(p)


# ---- check-abidiff on two builds of a planted library ----------------------

PLANTED_H = "typedef struct t_state {{ double a;{extra} }} t_state;\nint t_step(t_state *s);\n{more}"
PLANTED_C = '#include "t.h"\nint t_step(t_state *s) {{ return (int)s->a; }}\n{more}'


def _planted(tmp: Path, name: str, soname: str, extra: str = "", more: bool = False) -> Path:
    d = tmp / name
    (d / "inc").mkdir(parents=True)
    (d / "inc/t.h").write_text(PLANTED_H.format(extra=extra, more="int t_more(void);\n" if more else ""))
    (d / "t.c").write_text(PLANTED_C.format(more="int t_more(void) { return 1; }\n" if more else ""))
    so = d / "libt.so"
    subprocess.run(["cc", "-g", "-shared", "-fPIC", f"-Wl,-soname,{soname}", f"-I{d / 'inc'}", str(d / "t.c"),
                    "-o", str(so)], check=True)
    return so


@pytest.mark.skipif(shutil.which("abidiff") is None, reason="abigail-tools not installed")
@pytest.mark.parametrize("case, soname, extra, more, rc, verdict", [
    ("grown struct, same SONAME", "libt.so.0", " double b;", False, 1, "FAILED: the ABI changed under the unchanged"),
    ("grown struct, new SONAME", "libt.so.1", " double b;", False, 0, "announced by the SONAME libt.so.0 -> libt.so.1"),
    ("a function added", "libt.so.0", "", True, 0, "OK: compatible"),
    ("unchanged", "libt.so.0", "", False, 0, "OK: compatible"),
])
def test_check_abidiff_verdicts(tmp_path: Path, case: str, soname: str, extra: str, more: bool, rc: int,
                                verdict: str) -> None:
    base = _planted(tmp_path, "base", "libt.so.0")
    xml = tmp_path / "base.abi"
    subprocess.run(["abidw", "--headers-dir", str(tmp_path / "base/inc"), "--out-file", str(xml), str(base)],
                   check=True)
    new = _planted(tmp_path, "new", soname, extra, more)
    p = subprocess.run(["bash", str(ROOT / "scripts/check-abidiff.sh"), str(xml), str(new),
                        str(tmp_path / "new/inc"), str(tmp_path / "report.txt")], capture_output=True, text=True)
    assert p.returncode == rc, (case, p.stdout, p.stderr)
    assert verdict in p.stdout, (case, p.stdout)
    if more:
        assert "1 functions added" in p.stdout
