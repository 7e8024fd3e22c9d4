"""The mwidth CLI: JSON contract, exit status 2 with a one-line message."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

import mwidth


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mwidth", *args], capture_output=True, text=True)


def test_help() -> None:
    r = cli("--help")
    assert r.returncode == 0 and "noise" in r.stdout and "analyze" in r.stdout


def test_noise_json_contract() -> None:
    r = cli("noise", "--c", "0.11", "--delta", "52.5e-6", "--T", "1e-3", "--n", "2", "--f0", "30", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == {"schema", "l1_norm", "M_max"} and out["schema"] == "mwidth/1"
    assert out["l1_norm"] == pytest.approx(mwidth.l1_norm(1e-3, f0=30.0, n=2), rel=1e-15)
    assert out["M_max"] == pytest.approx(2 * 0.11 / (52.5e-6 * out["l1_norm"]), rel=1e-15)


@pytest.mark.parametrize("args,msg", [
    (["--c", "0.1", "--delta", "1e-5", "--T", "1e-3", "--n", "2", "--f0", "900"], "f0 must be in [0.0159155, 500) Hz"),
    (["--c", "-1", "--delta", "1e-5", "--T", "1e-3", "--n", "2", "--f0", "9"], "c must be in [0, 10000] N"),
    (["--delta", "1e-5", "--T", "1e-3", "--n", "2", "--f0", "9"], "--c is required"),
    (["--c", "0.1", "--delta", "1e-5", "--T", "1e-3", "--n", "2"], "--f0 HZ or --w0 RAD_S is required"),
])
def test_bad_values_exit_2_one_line(args: list, msg: str) -> None:
    r = cli("noise", *args, "--json")
    assert r.returncode == 2 and r.stdout == ""
    assert msg in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_analyze_default_device() -> None:
    r = cli("analyze", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["device"]["name"] == "phantom-l2" and out["device"]["m"] == 0.094
    assert out["noise_free_M_max"] == pytest.approx(
        mwidth.noise_free_mass(0.11, 52.5e-6, 1e-3, f0=25.0, n=2), rel=1e-15)


def test_figure_11(tmp_path) -> None:
    p = tmp_path / "f11.png"
    r = cli("figure", "11", "--out", str(p))
    assert r.returncode == 0, r.stderr
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
