#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Mutation gate of the daemon's safety paths (make check-mutants).

Each comparison operator in rt/safety.c, and in the fault paths of rt/rtd.c
(the functions in RTD_FUNCS), is replaced one at a time by its boundary shift
and by its negation (relational operator replacement):

    <  -> <=, >=      >  -> >=, <=      <= -> <, >      >= -> >, <
    == -> !=          != -> ==

For each mutant only the mutated object is rebuilt and the fast daemon tests
(tests/rt/test_rt_units, test_rt_bounds, test_rt_alloc, test_rt_loop; the
umockdev tests are left out: minutes, and the scripted backend of
test_rt_loop drives the same paths) are relinked against it and run until
one fails. A mutant no test kills is a missing test, unless it is listed in
EQUIVALENT with the reason why no behaviour can tell it apart.

Prints one line per surviving mutant and a summary line with the kill ratio;
exits 1 when a non-equivalent mutant survives. The build commands are the
ones make would run (make -n), so flags and libraries stay those of rt/rt.mk.
Options: --list (print the mutants and exit), --only FILE:LINE, -v."""
from __future__ import annotations

import argparse
import re
import shlex
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "build" / "mutants"
TESTS = ["test_rt_units", "test_rt_bounds", "test_rt_alloc", "test_rt_loop"]   # fastest first
SOURCES = {"rt/safety.c": None,
           # the fault paths: read and check, the stop, the cycle's fault branches, the loop's exits
           "rt/rtd.c": ("read_checked", "safe_stop", "fault_stop", "enable_when_ready", "cycle", "loop")}
SWAP = {"<": ("<=", ">="), ">": (">=", "<="), "<=": ("<", ">"), ">=": (">", "<"), "==": ("!=",), "!=": ("==",)}
OP = re.compile(r"<=|>=|==|!=|(?<![<>\-])<(?![<=])|(?<![<>\-])>(?![>=])")

# (file, line text stripped, original op, replacement): why no test can kill it
EQUIVALENT: dict[tuple[str, str, str, str], str] = {
    ("rt/safety.c", "fc->jump_counts = j > 2e9 ? (int64_t)2000000000 : (int64_t)j;", ">", ">="):
        "at j = 2e9 both branches give 2 000 000 000",
    ("rt/safety.c", "if (d > 1) {", ">", ">="):
        "d = 1 adds 0 lost frames, and 0 > max_lost is false (max_lost >= 0, checked by frame_init)",
    ("rt/safety.c", "periods = d > fc->cycles ? d : fc->cycles;", ">", ">="):
        "the larger of two equal values is either",
    ("rt/rtd.c", "if (rc == MW_OK && r->log_fd >= 0 && mw_logger_error(r->lg))", ">=", ">"):
        "the log's descriptor is never 0: mw_outfile_open opens the directory first and holds it, so a "
        "closed stdin gives 0 to the directory; \"-\" is 1",
    ("rt/rtd.c", "while (ts_ns(&next) < t_now)", "<", "<="):
        "differs only when the wake-up is read at exactly the deadline's nanosecond (then one more "
        "period is skipped, as for a late one); the loop reads the real clock, which no test can pin",
}


def sanitize(lines: list[str]) -> list[str]:
    """the lines with comments, strings, character constants and preprocessor
    lines blanked (same length, so that columns still match)"""
    out, in_comment = [], False
    for line in lines:
        s = list(line)
        i = 0
        if not in_comment and line.lstrip().startswith("#"):
            out.append(" " * len(line))
            continue
        while i < len(s):
            if in_comment:
                if line.startswith("*/", i):
                    s[i] = s[i + 1] = " "
                    in_comment = False
                    i += 2
                    continue
                s[i] = " "
                i += 1
            elif line.startswith("/*", i):
                in_comment = True
                s[i] = s[i + 1] = " "
                i += 2
            elif line.startswith("//", i):
                for j in range(i, len(s)):
                    s[j] = " "
                break
            elif s[i] in "\"'":
                q, j = s[i], i + 1
                while j < len(s) and s[j] != q:
                    j += 2 if s[j] == "\\" else 1
                for k in range(i, min(j + 1, len(s))):
                    s[k] = " "
                i = j + 1
            else:
                i += 1
        out.append("".join(s))
    return out


def in_functions(lines: list[str], names: tuple[str, ...] | None) -> set[int]:
    """line indexes inside the bodies of the named functions (all when None)"""
    if names is None:
        return set(range(len(lines)))
    keep, inside = set(), False
    head = re.compile(r"^(?:static\s+)?[A-Za-z_][\w\s\*]*\b(" + "|".join(names) + r")\s*\(")
    for i, line in enumerate(lines):
        if not inside and head.match(line) and not line.rstrip().endswith(";"):
            inside = True
        if inside:
            keep.add(i)
            if line.startswith("}"):
                inside = False
    return keep


def mutants(text: dict[str, str]) -> list[tuple[str, int, int, str, str]]:
    """(file, line number, column, original, replacement) of the sources as read once"""
    found = []
    for rel, funcs in SOURCES.items():
        lines = text[rel].splitlines()
        clean = sanitize(lines)
        keep = in_functions(lines, funcs)
        for i, line in enumerate(clean):
            if i not in keep:
                continue
            for m in OP.finditer(line):
                for rep in SWAP[m.group(0)]:
                    found.append((rel, i + 1, m.start(), m.group(0), rep))
    return found


def make_commands(src: str) -> tuple[str, dict[str, str]]:
    """make's compile command of src and the link command of each test"""
    targets = [f"build/tests/rt/{t}" for t in TESTS]
    r = subprocess.run(["make", "-n", "-W", src, *targets], cwd=ROOT, capture_output=True, text=True, check=True)
    cmds = r.stdout.replace("\\\n", " ").splitlines()
    obj = "build/" + src[:-2] + ".o"
    compile_cmd = next(c for c in cmds if f" -c {src} " in f"{c} " and f"-o {obj}" in c)
    links = {}
    for t in TESTS:
        links[t] = next(c for c in cmds if f" tests/rt/{t}.c -o build/tests/rt/{t} " in f"{c} ")
    return compile_cmd, links


def sh(cmd: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, shell=True, cwd=ROOT, capture_output=True, text=True, timeout=timeout)


def run_test(exe: Path, timeout: float) -> bool:
    """True when the test fails (or hangs: a mutant that spins is a detected change);
    a hung test is killed itself, not only a shell around it"""
    p = subprocess.Popen([str(exe)], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        return p.wait(timeout=timeout) != 0
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
        return True


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--only", default="")
    ap.add_argument("-v", action="store_true")
    a = ap.parse_args()
    text = {f: (ROOT / f).read_text() for f in SOURCES}   # one snapshot: later edits change nothing
    ms = mutants(text)
    if a.only:
        f, ln = a.only.split(":")
        ms = [m for m in ms if m[0] == f and m[1] == int(ln)]
    if a.list:
        for f, ln, col, op, rep in ms:
            print(f"{f}:{ln}:{col + 1}: {op} -> {rep}")
        return 0
    t_start = time.monotonic()
    OUT.mkdir(parents=True, exist_ok=True)
    # the tests as they are: built (make), then each compiled once to an object
    r = sh("make -s " + " ".join(f"build/tests/rt/{t}" for t in TESTS))
    if r.returncode:
        print(r.stdout + r.stderr)
        print("check-mutants: FAILED: the rt tests do not build")
        return 1
    plans = {}
    for src in SOURCES:
        compile_cmd, links = make_commands(src)
        plans[src] = (compile_cmd, links)
    _, links = plans["rt/safety.c"]
    test_objs = {}
    for t, link in links.items():
        pre, post = link.split(f" tests/rt/{t}.c -o build/tests/rt/{t} ", 1)
        obj = OUT / f"{t}.o"
        r = sh(f"{pre} -c tests/rt/{t}.c -o {obj}")
        if r.returncode:
            print(r.stderr)
            return 1
        test_objs[t] = (pre, str(obj), post)
    timeouts = {}
    for t in TESTS:                      # the unmutated tests pass; a mutant gets 5 times their time
        t0 = time.monotonic()
        if run_test(ROOT / "build" / "tests" / "rt" / t, 600):
            print(f"check-mutants: FAILED: {t} fails without any mutant")
            return 1
        timeouts[t] = max(10.0, 5 * (time.monotonic() - t0))
    killed, survived, equivalent = 0, [], []
    for f, ln, col, op, rep in ms:
        lines = text[f].splitlines(keepends=True)
        line = lines[ln - 1]
        lines[ln - 1] = line[:col] + rep + line[col + len(op):]
        msrc = OUT / "src" / f
        msrc.parent.mkdir(parents=True, exist_ok=True)
        msrc.write_text("".join(lines))
        mobj = OUT / (Path(f).stem + ".mut.o")
        compile_cmd, _ = plans[f]
        orig_obj = "build/" + f[:-2] + ".o"
        r = sh(compile_cmd.replace(f" -c {f} ", f" -c {msrc} ").replace(f"-o {orig_obj}", f"-o {mobj}"))
        tag = f"{f}:{ln}:{col + 1}: {op} -> {rep}: {line.strip()}"
        if r.returncode:                 # a mutant that does not compile is no mutant
            print(f"check-mutants: {tag}: does not compile (skipped)")
            continue
        by = None
        for t in TESTS:
            pre, obj, post = test_objs[t]
            post_m = f" {post} ".replace(f" {orig_obj} ", f" {mobj} ")
            exe = OUT / t
            r = sh(f"{pre} {obj} -o {exe} {post_m}")
            if r.returncode:
                print(r.stderr)
                return 1
            if run_test(exe, timeouts[t]):
                by = t
                break
        key = (f, line.strip(), op, rep)
        if by:
            killed += 1
            if a.v:
                print(f"killed by {by}: {tag}")
        elif key in EQUIVALENT:
            equivalent.append(tag)
            print(f"equivalent: {tag} ({EQUIVALENT[key]})")
        else:
            survived.append(tag)
            print(f"SURVIVED: {tag}")
    n = len(ms)
    what = (f"{n} comparison mutants of {', '.join(SOURCES)}: {killed} killed, {len(equivalent)} equivalent, "
            f"{len(survived)} survived; kill ratio {killed}/{n - len(equivalent)} "
            f"({time.monotonic() - t_start:.0f} s)")
    if survived:
        print(f"check-mutants: FAILED: {what}")
        return 1
    print(f"check-mutants: OK: {what}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
