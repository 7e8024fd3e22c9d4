# SPDX-License-Identifier: BSD-3-Clause
"""One source of truth from the analysis to the daemon: `mwidth analyze` and
`mwidth-rtd` share their defaults (lib/include/mwidth/gate.h), and
`mwidth analyze --config FILE.ini` runs the daemon's own preflight gate
(mw_gate_run) on the file's device, environments, loop, margin and mass, so
its `preflight.M_allowed` equals the range `mwidth-rtd --dry-run` prints."""
from __future__ import annotations

import json
import os
import re
import subprocess
from pathlib import Path

import pytest

from cli_inproc import run_cli
from mwidth.gate import DEFAULTS, read_daemon_config
from conftest import make


@pytest.fixture(scope="module")
def rtd(root: Path, built_lib: Path) -> Path:
    make("build/mwidth-rtd")
    return root / "build" / "mwidth-rtd"


def dry_run(rtd: Path, *args: str) -> tuple[list[float], list[float], float]:
    r = subprocess.run([str(rtd), *args, "--dry-run"], capture_output=True, text=True, timeout=60)
    assert r.returncode in (0, 2), r.stderr
    m = re.search(r"stable range M in \[(\S+), (\S+)\] kg.*allowed with margin \[(\S+), (\S+)\] kg", r.stdout)
    nf = re.search(r"noise-free \|M\| <= (\S+) kg", r.stdout)
    v = [float(x) for x in m.groups()]
    return v[:2], v[2:], float(nf.group(1))


def analyze(*args: str) -> dict:
    r = run_cli("analyze", "--json", *args)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


CONFIGS = {
    "example": None,
    "fast_n3": "[daemon]\nperiod_us = 250\n[law]\nn = 3\nf0 = 40\nM = 0.1\n[preflight]\nenvs = soft,rigid\n"
               "margin = 0.2\ndelay = 2\n",
    "custom_device": "[device]\npreset = custom\nm = 0.5\nb = 2\nc = 0.3\ndelta = 1e-5\nworkspace_m = 0.3\n[law]\nf0 = 15\n"
                     "[preflight]\nenvs = none,medium\ndelay = 0\nmargin = 0\n",
    "override_sweep": "[device]\nm = 0.2\n[law]\nn = 1\nf0 = 8\n[experiment]\nmode = sweep\n"
                      "sweep_M_start = -0.05\nsweep_M_stop = 0.3\n[preflight]\nenvs = none\n",
}


@pytest.mark.parametrize("name", sorted(CONFIGS))
def test_analyze_config_equals_dry_run(rtd: Path, root: Path, tmp_path: Path, name: str) -> None:
    text = CONFIGS[name]
    path = root / "rt/mwidth-rtd.ini.example" if text is None else tmp_path / f"{name}.ini"
    if text is not None:
        path.write_text(text)
    stable, allowed, nf = dry_run(rtd, "-c", str(path))
    pf = analyze("--config", str(path))["preflight"]
    # the daemon prints 6 significant digits
    assert pf["M_stable"] == pytest.approx(stable, rel=1e-5)
    assert pf["M_allowed"] == pytest.approx(allowed, rel=1e-5)
    assert pf["noise_free_M_max"] == pytest.approx(nf, rel=1e-5)
    cfg = read_daemon_config(path)
    assert pf["M"] == cfg.M and pf["config"] == str(path)


def test_defaults_are_the_daemons(rtd: Path) -> None:
    """With no options, analyze analyses what the daemon runs with no configuration."""
    d = analyze()
    stable, allowed, nf = dry_run(rtd)
    assert d["controller"] == {"T": DEFAULTS["T"], "n": DEFAULTS["n"], "f0": DEFAULTS["f0"],
                               "delay": DEFAULTS["delay"]}
    assert d["device"]["preset"] == DEFAULTS["device"]
    assert d["preflight"]["environments"] == list(DEFAULTS["envs"])
    assert d["preflight"]["M_allowed"] == pytest.approx(allowed, rel=1e-5)
    assert d["preflight"]["noise_free_M_max"] == pytest.approx(nf, rel=1e-5)
    # and the daemon's printed effective configuration has the same values
    r = subprocess.run([str(rtd), "--print-config"], capture_output=True, text=True)
    conf = dict(re.findall(r"^(\w+) = (.*)$", r.stdout, re.M))
    assert int(conf["period_us"]) * 1e-6 == DEFAULTS["T"]
    assert float(conf["f0"]) == DEFAULTS["f0"] and int(conf["n"]) == DEFAULTS["n"]
    assert int(conf["delay"]) == DEFAULTS["delay"] and float(conf["margin"]) == DEFAULTS["margin"]
    assert conf["preset"] == DEFAULTS["device"] and conf["envs"] == ",".join(DEFAULTS["envs"])


@pytest.mark.parametrize("text, what", [
    ("[daemon]\nperiod_us = 01000\n", "leading zeros"),
    ("[law]\nM = 0.1\nM = 0.2\n", "M"),
    ("[device]\npreset = custom\nm = 0.5\n", "device.b"),
    ("[preflight]\nenvs = none,nosuch\n", "preflight.envs"),
])
def test_bad_config_is_one_line(tmp_path: Path, rtd: Path, text: str, what: str) -> None:
    path = tmp_path / "bad.ini"
    path.write_text(text)
    r = run_cli("analyze", "--config", str(path), "--json")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert what in r.stderr
    # the daemon refuses the same file
    assert subprocess.run([str(rtd), "-c", str(path), "--dry-run"], capture_output=True).returncode == 2


def test_config_is_not_mixed_with_options(root: Path) -> None:
    r = run_cli("analyze", "--config", str(root / "rt/mwidth-rtd.ini.example"), "--device", "small", "--json")
    assert r.returncode == 2 and "--config cannot be combined with --device" in r.stderr


def test_config_fifo_is_refused(tmp_path: Path) -> None:
    fifo = tmp_path / "c.fifo"
    os.mkfifo(fifo)
    r = run_cli("analyze", "--config", str(fifo), "--json")
    assert r.returncode == 2 and "not a regular file" in r.stderr
