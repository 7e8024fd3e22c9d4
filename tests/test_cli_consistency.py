# SPDX-License-Identifier: BSD-3-Clause
"""One command line: every command that uses device parameters takes
--device NAME, every one that couples an environment takes --env, the
analyses take the daemon's controller (gate.h) for the options not given and
say so, no filter order is required, and the docs' commands x options table
is the parser's."""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import pytest

import mwidth
from mwidth import Controller, Device, Filter
from mwidth.cli import build_parser
from mwidth.gate import DEFAULTS
from cli_inproc import run_cli

ROOT = Path(__file__).resolve().parents[1]


def _commands() -> dict[str, set[str]]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {n: {s for a in sp._actions for s in a.option_strings} for n, sp in sub.choices.items()}


def test_device_and_environment_options_go_together():
    for name, opts in _commands().items():
        if opts & {"--m", "--b", "--c", "--delta"}:
            assert "--device" in opts, name
        if opts & {"--me", "--be", "--ke"}:
            assert "--env" in opts, name
    assert {"--device", "--c", "--delta"} <= _commands()["noise"]
    assert {"--device", "--b", "--delay"} <= _commands()["passivity"]


def _json(*args: str) -> dict:
    r = run_cli(*args, "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_noise_takes_c_and_delta_from_the_device():
    d = mwidth.device("phantom-l2")
    out = _json("noise", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "30")
    l1 = mwidth.l1_norm(Controller(1e-3, Filter.cascade(2, 30.0)))
    assert out["M_max"] == pytest.approx(2 * d.c / (d.delta * l1), rel=1e-12)     # eq. 37
    # an override replaces the preset's value: twice the friction, twice the mass
    out2 = _json("noise", "--device", "phantom-l2", "--c", str(2 * d.c), "--T", "1e-3", "--n", "2", "--f0", "30")
    assert out2["M_max"] == pytest.approx(2 * out["M_max"], rel=1e-12)


def test_passivity_takes_the_device_and_the_delay():
    d = mwidth.device("phantom-l2")
    ctl = ["--T", "1e-3", "--n", "2", "--f0", "30"]
    for k in (0, 1, 3):
        out = _json("passivity", "--device", "phantom-l2", *ctl, "--delay", str(k))
        ref = mwidth.passivity_bounds(Device(1.0, d.b), Controller(1e-3, Filter.cascade(2, 30.0), k))
        assert (out["M_min"], out["M_max"]) == (ref.M_min, ref.M_max)
    # the delay matters: one sample narrows the positive side (issue: 7.36 g at 0, 3.96 g at 1)
    a = _json("passivity", "--device", "phantom-l2", *ctl, "--delay", "0")
    b = _json("passivity", "--device", "phantom-l2", *ctl, "--delay", "1")
    assert b["M_max"] < 0.6 * a["M_max"]


def test_missing_controller_options_are_the_daemons_and_named():
    d = mwidth.device("phantom-l2")
    r = run_cli("passivity", "--device", "phantom-l2")
    assert r.returncode == 0, r.stderr
    assert "T = 0.001 s, n = 2, f0 = 30 Hz, delay = 1 samples" in r.stdout
    out = _json("passivity", "--device", "phantom-l2")
    daemon = Controller(DEFAULTS["T"], Filter.cascade(DEFAULTS["n"], DEFAULTS["f0"]), DEFAULTS["delay"])
    assert (DEFAULTS["T"], DEFAULTS["n"], DEFAULTS["f0"], DEFAULTS["delay"]) == (1e-3, 2, 30.0, 1)
    assert out["M_max"] == mwidth.passivity_bounds(Device(1.0, d.b), daemon).M_max
    # the same controller that analyze reports
    an = _json("analyze", "--no-png")
    assert an["passivity"]["M_max"] == out["M_max"] and an["controller"]["delay"] == 1
    out = _json("bounds", "--device", "phantom-l2", "--env", "soft")
    ref = mwidth.stability_bounds(d, daemon, mwidth.environment("soft"))
    assert (out["M_min"], out["M_max"]) == (ref.M_min, ref.M_max)
    # all three given: the delay stays 0 unless given, as before
    out = _json("bounds", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "30")
    ref = mwidth.stability_bounds(d, Controller(1e-3, Filter.cascade(2, 30.0), 0))
    assert out["M_max"] == ref.M_max


def test_no_filter_order_where_no_filter_enters():
    # a K + B wall: M = 0, the filter does not enter; --n is not asked for
    out = _json("passivity", "--b", "0.1", "--T", "1e-3", "--delay", "0", "--B", "0.02", "--vary", "K")
    assert out["min"] == 0.0 and out["max"] == pytest.approx(2 * (0.1 - 0.02) / 1e-3, rel=1e-12)
    out = _json("bounds", "--device", "phantom-l2", "--K", "50", "--B", "0.1", "--vary", "K")
    assert out["vary"] == "K" and out["min"] <= 50.0 <= out["max"]


@pytest.mark.parametrize("cmd", ["bounds", "limit-cycle", "accuracy", "simulate"])
def test_env_takes_me_be_ke(cmd):
    extra = {"limit-cycle": ["--M", "0.1"], "accuracy": ["--M", "0.1", "--freq", "1"],
             "simulate": ["--M", "0.1", "--duration", "0.05"]}.get(cmd, [])
    a = run_cli(cmd, "--device", "phantom-l2", "--env", "0.01:0.5:800", *extra, "--json")
    b = run_cli(cmd, "--device", "phantom-l2", "--me", "0.01", "--be", "0.5", "--ke", "800", *extra, "--json")
    assert a.returncode == 0, a.stderr
    assert json.loads(a.stdout) == json.loads(b.stdout)


def test_docs_table_is_the_parsers():
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        import cli_parser
    finally:
        sys.path.pop(0)
    cmds = _commands()
    table = dict(cli_parser.options_table())
    every = {o for opts in cmds.values() for o in opts if o.startswith("--") and o != "--help"}
    assert set(table) == every
    for opt, takes in table.items():
        assert set(takes) == {c for c, opts in cmds.items() if opt in opts}
    rst = cli_parser.options_table_rst()
    assert all(f"``{c}``" in rst for c in cmds) and all(f"``{o}``" in rst for o in every)
    assert ".. include:: _generated/cli_options.rst" in (ROOT / "docs" / "cli.rst").read_text()
