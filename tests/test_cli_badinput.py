# SPDX-License-Identifier: BSD-3-Clause
"""The bad-input matrix of the mwidth CLI, generated from its argparse
definitions: every numeric option of every subcommand with non-finite,
zero, negative, huge, tiny and non-numeric values, every path option with a
missing directory, a directory and /dev/full (and /dev/zero, a FIFO and an
oversized file where a file is read), every choice with a bad name, every
option of a valid call left out or left without its value. A value outside the
option's declared range must exit 2 with one stderr line that names the
option; no case may end in a traceback. In-process for speed (cli_inproc),
with a subprocess spot check."""
from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
from dataclasses import dataclass, field

import pytest

from cli_inproc import run_cli
from mwidth.cli import build_parser
from mwidth.commands._common import InPath, Num, OutPath
from mwidth.commands.simulate import CHIRP_FIELDS, ChirpAction

# a cheap valid call of each subcommand; the matrix varies one option at a time
BASE = {
    "analyze": ["--no-png", "--json"],
    "bounds": ["--m", "0.2", "--b", "0.15", "--T", "1e-3", "--n", "2", "--f0", "25", "--json"],
    "passivity": ["--b", "0.13", "--T", "1e-3", "--n", "2", "--f0", "25", "--json"],
    "noise": ["--c", "0.11", "--delta", "5e-5", "--T", "1e-3", "--n", "2", "--f0", "25", "--json"],
    "limit-cycle": ["--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25", "--M", "0.2", "--json"],
    "accuracy": ["--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25", "--M", "0.1",
                 "--freq", "5", "--json"],
    "simulate": ["--M", "0.05", "--duration", "0.05", "--json"],
    "sweep": ["--limit", "0.01", "--step", "0.005", "--duration", "1.2", "--json"],
    "identify": ["IDENTIFY_CSV", "--json"],
    "figure": ["12", "--json"],
    "design": ["--device", "phantom-l2", "--env", "soft", "--M", "0.1", "--families", "cascade", "--orders", "2", "--points", "8", "--json"],
    "compare": ["--device", "phantom-l2", "--added-mass", "0.05", "--Kc", "50", "--Bc", "0.05", "--no-simulate", "--json"],
    "workspace": ["--grid", "3", "--json"],
}
NUMBERS = ["nan", "inf", "-inf", "0", "-0", "-1", "-1e-2", "1e308", "-1e308", "1e-300", "2.5", "text", ""]


@dataclass
class Case:
    command: str
    option: str           # the option (or positional metavar) named by the error
    argv: list
    must_fail: bool       # outside the declared range: exit 2 with a one-line message
    id: str = field(default="")


def _subparsers() -> dict[str, argparse.ArgumentParser]:
    p = build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


def _conflicts(sp: argparse.ArgumentParser, action: argparse.Action) -> set[str]:
    out = set()
    for g in sp._mutually_exclusive_groups:
        if action in g._group_actions:
            out |= {s for a in g._group_actions if a is not action for s in a.option_strings}
    return out


def _with(sp: argparse.ArgumentParser, base: list, action: argparse.Action, values: list) -> list:
    """base with the option of ``action`` set to ``values`` (replacing it and any
    option it excludes)."""
    drop = set(action.option_strings) | _conflicts(sp, action)
    out, i = [], 0
    while i < len(base):
        a = base[i]
        if a in drop:
            i += 1
            while i < len(base) and not base[i].startswith("--"):
                i += 1
            continue
        out.append(a)
        i += 1
    return out + [action.option_strings[0], *values]


def _number_ok(typ: Num, s: str) -> bool:
    try:
        v = float(s)
    except ValueError:
        return False
    return typ.accepts(v)


def generate(paths: dict) -> list[Case]:
    cases: list[Case] = []
    for cmd, sp in _subparsers().items():
        base = [paths.get(a, a) for a in BASE[cmd]]
        for act in sp._actions:
            if not act.option_strings:
                if isinstance(act.type, InPath):        # the file identify reads
                    for what in ("missing", "dir", "zero", "fifo", "big", "empty"):
                        argv = [paths[what]] + base[1:]
                        cases.append(Case(cmd, act.metavar, argv, True, f"{cmd}-{act.metavar}-{what}"))
                elif act.choices:
                    for bad in ("99", "", "nan"):
                        cases.append(Case(cmd, act.metavar, [bad] + base[1:], True, f"{cmd}-{act.metavar}-{bad!r}"))
                continue
            opt = act.option_strings[0]
            if isinstance(act.type, Num):
                for v in NUMBERS:
                    cases.append(Case(cmd, opt, _with(sp, base, act, [v]), not _number_ok(act.type, v),
                                      f"{cmd}{opt}={v!r}"))
            elif isinstance(act, ChirpAction):
                good = ["1", "2", "0.03", "0.1"]      # ends at 0.04 s, within the base's 0.05 s
                for k, (name, typ) in enumerate(CHIRP_FIELDS):
                    for v in NUMBERS:
                        vals = good[:k] + [v] + good[k + 1:]
                        cases.append(Case(cmd, opt, _with(sp, base, act, vals), not _number_ok(typ, v),
                                          f"{cmd}{opt}-{name}={v!r}"))
                cases.append(Case(cmd, opt, _with(sp, base, act, good[:2]), True, f"{cmd}{opt}-short"))
            elif isinstance(act.type, OutPath):
                for what in ("missing_dir", "dir", "full", "no_name", "bad_type"):
                    bad = what != "bad_type" or bool(act.type.suffixes)
                    cases.append(Case(cmd, opt, _with(sp, base, act, [paths[what]]), bad, f"{cmd}{opt}-{what}"))
            elif act.choices:
                cases.append(Case(cmd, opt, _with(sp, base, act, ["bogus"]), True, f"{cmd}{opt}-bogus"))
            elif opt in ("--device", "--env"):
                for bad in ("bogus", "1:2", "1:-2:3", "nan:0:0", "::", ""):
                    if opt == "--device" and ":" in bad:
                        continue
                    cases.append(Case(cmd, opt, _with(sp, base, act, [bad]), True, f"{cmd}{opt}={bad!r}"))
            if act.nargs != 0 and not isinstance(act, argparse._HelpAction):
                # the option last, without its value
                cases.append(Case(cmd, opt, [a for a in _with(sp, base, act, [])], True, f"{cmd}{opt}-novalue"))
        # every option of the valid call left out: fine (a default) or exit 2 naming it
        i = 0
        while i < len(base):
            a = base[i]
            j = i + 1
            while j < len(base) and not base[j].startswith("--"):
                j += 1
            if a.startswith("--") and j > i + 1:
                cases.append(Case(cmd, a, base[:i] + base[j:], False, f"{cmd}-without{a}"))
            i = j
        cases.append(Case(cmd, "--no-such-option", base + ["--no-such-option", "1"], True, f"{cmd}-unknown"))
    return cases


@pytest.fixture(scope="module")
def paths(tmp_path_factory) -> dict:
    d = tmp_path_factory.mktemp("badinput")
    csv = d / "run.csv"
    # a short record identify can read: t, F_e, x of a moving mass
    lines = ["t,F_e,x"] + [f"{k * 1e-3:.3f},{math.sin(k * 0.05):.6f},{0.01 * math.sin(k * 0.01):.9f}"
                           for k in range(400)]
    csv.write_text("\n".join(lines) + "\n")
    fifo = d / "fifo.csv"
    os.mkfifo(fifo)
    big = d / "big.csv"
    with open(big, "wb") as fh:          # sparse: no disk used
        fh.truncate((256 << 20) + 1)
    empty = d / "empty.csv"
    empty.write_text("")
    return {"IDENTIFY_CSV": str(csv), "missing": str(d / "nope.csv"), "dir": str(d), "zero": "/dev/zero",
            "fifo": str(fifo), "big": str(big), "empty": str(empty),
            "missing_dir": str(d / "no-such-dir" / "out.png"), "full": "/dev/full", "no_name": "",
            "bad_type": str(d / "out.csv.txt")}


def test_matrix_size(paths) -> None:
    cases = generate(paths)
    assert len(cases) >= 500
    assert {c.command for c in cases} == set(BASE) == set(_subparsers())
    assert sum(c.must_fail for c in cases) >= 500


def _check(c: Case) -> None:
    r = run_cli(c.command, *c.argv)
    lines = r.stderr.strip().splitlines()
    assert "Traceback" not in r.stderr, (c.id, r.stderr)
    assert r.returncode in (0, 1, 2), (c.id, r.returncode, r.stderr)
    if c.must_fail:
        assert r.returncode == 2 and r.stdout == "", (c.id, r.returncode, r.stdout[:200])
    if r.returncode == 2:
        assert len(lines) == 1, (c.id, r.stderr)
        assert lines[0].startswith(f"mwidth {c.command}: "), (c.id, lines[0])
        assert c.option.split()[0] in lines[0], (c.id, lines[0])


def _failures(cases: list[Case]) -> list[str]:
    failures = []
    for c in cases:
        try:
            _check(c)
        except AssertionError as e:
            failures.append(str(e))
        except Exception as e:          # an exception out of main(): the traceback a user would see
            failures.append(f"{c.id}: {type(e).__name__}: {e}")
    return failures


def _sample(cases: list[Case]) -> list[Case]:
    """The first case of every (option, must_fail) pair: each option once
    inside and once outside its range, in the order generate() gives."""
    seen: set[tuple[str, bool]] = set()
    out = []
    for c in cases:
        if (c.option, c.must_fail) not in seen:
            seen.add((c.option, c.must_fail))
            out.append(c)
    return out


# one test per command (xdist spreads them); the fast suite checks a sample
# of each command's matrix, `make test-all` every case
@pytest.mark.parametrize("command", sorted(BASE))
def test_matrix_sample_no_traceback(paths, command: str) -> None:
    cases = _sample([c for c in generate(paths) if c.command == command])
    assert cases
    failures = _failures(cases)
    assert not failures, f"{len(failures)} cases:\n" + "\n".join(failures[:40])


@pytest.mark.slow
@pytest.mark.parametrize("command", sorted(BASE))
def test_matrix_no_traceback(paths, command: str) -> None:
    failures = _failures([c for c in generate(paths) if c.command == command])
    assert not failures, f"{len(failures)} cases:\n" + "\n".join(failures[:40])


SPOT = [["simulate", "--M", "0.01", "--T", "0"],
        ["simulate", "--M", "0.01", "--duration", "1e6"],
        ["bounds", "--m", "0.2", "--b", "0.15", "--T", "1e-3", "--n", "2", "--f0", "25", "--delay", "-1e-2"],
        ["identify", "/dev/zero"],
        ["sweep", "--step", "1e-300"],
        ["figure", "12", "--out", "/no/such/dir/f.png"]]


@pytest.mark.parametrize("argv", SPOT, ids=[a[0] + "-" + a[-1] for a in SPOT])
def test_subprocess_matches_inprocess(argv: list) -> None:
    """The installed entry point behaves as the in-process calls do."""
    r = subprocess.run([sys.executable, "-m", "mwidth", *argv], capture_output=True, text=True, timeout=60)
    ref = run_cli(*argv)
    assert (r.returncode, r.stdout, r.stderr) == (ref.returncode, ref.stdout, ref.stderr) and r.returncode == 2
    assert len(r.stderr.splitlines()) == 1 and "Traceback" not in r.stderr


# ---- --filter: every refused filter is one line naming its option -------------

FILTER_COMMANDS = ["analyze", "bounds", "passivity", "noise", "limit-cycle", "accuracy", "simulate", "sweep",
                   "compare"]


@pytest.fixture(scope="module")
def sos_files(tmp_path_factory) -> dict:
    d = tmp_path_factory.mktemp("sos")
    files = {"unstable": "1 0 0 1 -2.5 1.2\n",                  # poles at |z| = 1.10
             "dc0": "1 -2 1 1 -0.5 0\n",                        # zeros at z = 1: DC gain 0
             "short": "0.5 0 0 1 -0.5\n", "text": "0.5 0 0 one -0.5 0\n", "empty": "# nothing\n",
             "json_shape": "[[1, 2, 3]]"}
    out = {k: str(d / (k + (".json" if k.startswith("json") else ".sos"))) for k in files}
    for k, text in files.items():
        with open(out[k], "w") as fh:
            fh.write(text)
    return {**out, "missing": str(d / "nope.sos"), "dir": str(d)}


BAD_FILTERS = [  # (filter argv, option named, what)
    (["--filter", "cheby"], "--filter", "unknown family"),
    (["--filter", ""], "--filter", "empty"),
    (["--filter", "butter", "--n", "0"], "--n", "order 0"),
    (["--filter", "bessel", "--n", "9"], "--n", "order 9"),
    (["--filter", "butter", "--f0", "500"], "--f0", "f0 at Nyquist"),
    (["--filter", "bessel", "--w0", "3141.6"], "--w0", "w0 beyond Nyquist"),
    (["--filter", "sos:unstable"], "--filter", "unstable sections"),
    (["--filter", "sos:dc0"], "--filter", "DC gain 0"),
    (["--filter", "sos:missing"], "--filter", "missing file"),
    (["--filter", "sos:dir"], "--filter", "a directory"),
    (["--filter", "sos:/dev/zero"], "--filter", "a device"),
    (["--filter", "sos:short"], "--filter", "five numbers"),
    (["--filter", "sos:text"], "--filter", "not a number"),
    (["--filter", "sos:empty"], "--filter", "no section"),
    (["--filter", "sos:json_shape"], "--filter", "json of the wrong shape"),
    (["--filter", "sos:"], "--filter", "no file name"),
]


@pytest.mark.parametrize("command", FILTER_COMMANDS)
@pytest.mark.parametrize("extra,option,what", BAD_FILTERS, ids=[w for _, _, w in BAD_FILTERS])
def test_bad_filter_is_one_line_naming_the_option(sos_files, command, extra, option, what) -> None:
    base = list(BASE[command])
    # the base's own order and cut-off give way to the case's
    for opt in ("--n", "--f0", "--w0"):
        if opt in extra and opt in base:
            i = base.index(opt)
            del base[i:i + 2]
    if "--f0" in base and "--w0" in extra:
        i = base.index("--f0")
        del base[i:i + 2]
    argv = [a if not a.startswith("sos:") or a[4:] not in sos_files else "sos:" + sos_files[a[4:]]
            for a in extra]
    r = run_cli(command, *base, *argv)
    lines = r.stderr.strip().splitlines()
    assert "Traceback" not in r.stderr, r.stderr
    assert r.returncode == 2 and r.stdout == "", (what, r.returncode, r.stdout[:200], r.stderr)
    assert len(lines) == 1 and lines[0].startswith(f"mwidth {command}: "), r.stderr
    assert option in lines[0], (what, lines[0])


def test_sos_refuses_a_cutoff_and_a_different_order(sos_files, tmp_path) -> None:
    ok = tmp_path / "ok.sos"
    ok.write_text("0.5, 0, 0, 1, -0.5, 0\n")
    r = run_cli("bounds", "--device", "phantom-l2", "--T", "1e-3", "--filter", f"sos:{ok}", "--f0", "25")
    assert r.returncode == 2 and "--f0" in r.stderr and len(r.stderr.splitlines()) == 1
    r = run_cli("bounds", "--device", "phantom-l2", "--T", "1e-3", "--filter", f"sos:{ok}", "--n", "2")
    assert r.returncode == 2 and "--n" in r.stderr and "order 1" in r.stderr
    r = run_cli("bounds", "--device", "phantom-l2", "--T", "1e-3", "--filter", f"sos:{ok}", "--n", "1")
    assert r.returncode == 0, r.stderr
