# SPDX-License-Identifier: BSD-3-Clause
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
    assert out["l1_norm"] == pytest.approx(mwidth.l1_norm(mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0))), rel=1e-15)
    assert out["M_max"] == pytest.approx(2 * 0.11 / (52.5e-6 * out["l1_norm"]), rel=1e-15)


@pytest.mark.parametrize("args,msg", [
    (["--c", "0.1", "--delta", "1e-5", "--T", "1e-3", "--n", "2", "--f0", "900"], "f0 must be in [0.0159155, 500) Hz"),
    (["--c", "-1", "--delta", "1e-5", "--T", "1e-3", "--n", "2", "--f0", "9"], "c must be in [0, 10000] N"),
    (["--delta", "1e-5", "--T", "1e-3", "--n", "2", "--f0", "9"], "--c is required"),
    (["--c", "0.1", "--delta", "1e-5", "--T", "1e-3", "--n", "9"], "--n must be in [0, 8]"),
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
    # the daemon's default controller (lib/include/mwidth/gate.h): f0 = 30 Hz, n = 2
    assert out["noise_free_M_max"] == pytest.approx(
        mwidth.noise_free_mass(mwidth.Device(m=1.0, b=0.0, c=0.11, delta=52.5e-6),
                               mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0))), rel=1e-15)


def test_figure_11(tmp_path) -> None:
    p = tmp_path / "f11.png"
    r = cli("figure", "11", "--out", str(p))
    assert r.returncode == 0, r.stderr
    assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- the CLI's option ranges, parser and the fixes of issue 13 (in-process) ---

import math  # noqa: E402

from cli_inproc import run_cli  # noqa: E402
from mwidth.commands import _common  # noqa: E402


def _c_accepts(name: str, v: float) -> bool:
    """Does the C library accept parameter ``name`` = v? Asked through the API."""
    d, e = mwidth.device("medium"), mwidth.environment("none")
    try:
        if name in ("m", "b", "c", "delta"):
            mwidth.Device(**{**d.__dict__, name: v}).to_c()
        elif name in ("me", "be", "ke"):
            mwidth.Environment(**{**e.__dict__, name: v}).to_c()
        elif name == "T":
            mwidth.l1_norm(mwidth.Controller(v, mwidth.Filter.cascade(0)))
        elif name == "n":
            mwidth.l1_norm(mwidth.Controller(1e-3, mwidth.Filter.cascade(int(v), 20.0)))
        elif name == "delay":
            mwidth.stability_bounds(mwidth.Device(m=0.2, b=0.15),
                                    mwidth.Controller(1e-3, mwidth.Filter.cascade(1, 20.0), int(v)))
        elif name == "M":
            mwidth.closed_loop_impedance(1.0, mwidth.Device(m=0.2, b=0.15),
                                         mwidth.Controller(1e-3, mwidth.Filter.cascade(1, 20.0), M=v))
        return True
    except ValueError:
        return False


@pytest.mark.parametrize("name,rng", [("m", _common.MASS), ("b", _common.DAMP), ("c", _common.FRIC),
                                      ("delta", _common.DELTA), ("me", _common.ENV_MASS), ("be", _common.DAMP),
                                      ("ke", _common.STIFF), ("T", _common.PERIOD), ("n", _common.ORDER_N),
                                      ("delay", _common.DELAY), ("M", _common.VMASS)])
def test_option_ranges_are_the_librarys(name: str, rng: dict) -> None:
    """The CLI checks these ranges before calling C: they must be C's own."""
    lo, hi = rng["lo"], rng["hi"]
    step = 1 if rng.get("integer") else None
    below = lo - step if step else (-1e-300 if lo == 0 else lo - abs(lo) * 1e-9)
    above = hi + step if step else hi + abs(hi) * 1e-9
    assert _c_accepts(name, lo) and _c_accepts(name, hi)
    assert not _c_accepts(name, below) and not _c_accepts(name, above)


def test_negative_numbers_in_exponent_form() -> None:
    r = run_cli("accuracy", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25",
                "--M", "-1e-2", "--freq", "5", "--json")
    assert r.returncode == 0, r.stderr
    Z = mwidth.closed_loop_impedance(2 * math.pi * 5, mwidth.Device(m=0.094, b=0.13),
                                     mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 25.0), M=-1e-2))
    assert json.loads(r.stdout)["effective_mass"] == pytest.approx(Z.imag / (2 * math.pi * 5), rel=1e-12)
    r = run_cli("bounds", "--m", "0.2", "--b", "0.15", "--T", "1e-3", "--n", "2", "--f0", "-2.5E+1")
    assert r.returncode == 2 and r.stderr == "mwidth bounds: --f0 must be in (0, inf) Hz, got -2.5E+1 " \
                                             "(see mwidth bounds --help)\n"


@pytest.mark.parametrize("argv,want", [
    (["bounds", "--bogus"], "mwidth bounds: unrecognized arguments: --bogus (see mwidth bounds --help)"),
    (["simulate", "--T", "0", "--M", "0"], "mwidth simulate: --T must be in [1e-06, 1] s, got 0 "
                                           "(see mwidth simulate --help)"),
    (["simulate", "--M"], "mwidth simulate: --M: expected one argument (see mwidth simulate --help)"),
    (["nosuch"], "mwidth: COMMAND: invalid choice:"),
    ([], "mwidth: a COMMAND is required (see mwidth --help)"),
])
def test_parser_errors_are_one_line(argv: list, want: str) -> None:
    r = run_cli(*argv)
    assert r.returncode == 2 and r.stdout == "" and r.stderr.startswith(want)
    assert len(r.stderr.splitlines()) == 1


def test_limit_cycle_takes_delta_from_the_device() -> None:
    r = run_cli("limit-cycle", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25", "--M", "0.2",
                "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    ref = mwidth.limit_cycle(mwidth.Device(m=0.094, b=0.13, delta=52.5e-6),
                             mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 25.0), M=0.2))
    assert out["amplitude_m"] == pytest.approx(ref.amplitude_m, rel=1e-12)
    # half the encoder step: half the amplitude (A is in quantization intervals, eq. 27)
    r = run_cli("limit-cycle", "--device", "phantom-l2", "--delta", "26.25e-6", "--T", "1e-3", "--n", "2",
                "--f0", "25", "--M", "0.2", "--json")
    assert json.loads(r.stdout)["amplitude_m"] == pytest.approx(ref.amplitude_m / 2, rel=1e-9)
    r = run_cli("limit-cycle", "--m", "0.094", "--b", "0.13", "--T", "1e-3", "--n", "2", "--f0", "25", "--M", "0.2")
    assert r.returncode == 2 and "--delta is required" in r.stderr


def test_chirp_sets_the_duration_or_is_refused(tmp_path) -> None:
    r = run_cli("simulate", "--M", "0", "--chirp", "1", "5", "3", "0.1", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["samples"] == round((0.01 + 3) / 1e-3)      # t_start + chirp, not 2 s
    r = run_cli("simulate", "--M", "0", "--chirp", "1", "5", "3", "0.1", "--duration", "2")
    assert r.returncode == 2 and r.stderr.startswith("mwidth simulate: --duration 2 s ends before")


def test_sample_limit() -> None:
    r = run_cli("simulate", "--M", "0", "--duration", "1e6")
    assert r.returncode == 2
    assert r.stderr == (f"mwidth simulate: --duration / --T must be 1 to {_common.MAX_SAMPLES} samples, "
                        "got 1e+09 (the run: 1e+06 s at T = 0.001 s)\n")


def test_sweep_says_all_stable() -> None:
    r = run_cli("sweep", "--limit", "0.02", "--step", "0.01", "--duration", "1.5")
    assert r.returncode == 0, r.stderr
    assert "every run stable: no unstable M up to 0.02 kg" in r.stdout and "none found)" not in r.stdout
    r = run_cli("sweep", "--limit", "0.02", "--step", "0.01", "--duration", "1.5", "--json")
    out = json.loads(r.stdout)
    assert out["all_stable"] is True and out["M_unstable"] is None and out["M_last_stable"] == 0.02


def test_identify_refuses_fifo_and_big_files(tmp_path) -> None:
    import os
    fifo = tmp_path / "f.csv"
    os.mkfifo(fifo)
    r = run_cli("identify", str(fifo))          # would block in open() if it were read
    assert r.returncode == 2 and "not a regular file" in r.stderr
    big = tmp_path / "big.csv"
    with open(big, "wb") as fh:
        fh.truncate((256 << 20) + 1)
    r = run_cli("identify", str(big))
    assert r.returncode == 2 and f"{(256 << 20) + 1} bytes, more than the {256 << 20} bytes" in r.stderr


def test_write_errors_name_the_option() -> None:
    r = run_cli("simulate", "--M", "0", "--duration", "0.01", "--csv", "/dev/full")
    assert r.returncode == 2 and r.stderr == "mwidth simulate: --csv: cannot write /dev/full: No space left on device\n"


def test_json_help_states_units() -> None:
    for cmd, unit in (("bounds", '"M_min", "M_max" [kg]'), ("noise", '"l1_norm" [1/s^2]'),
                      ("analyze", '"noise_free_table": [{"n", "f0" [Hz], "M_max" [kg]}]')):
        r = run_cli(cmd, "--help")
        assert r.returncode == 0 and unit in " ".join(r.stdout.split())


@pytest.fixture
def no_matplotlib(monkeypatch):
    """matplotlib hidden: `import matplotlib` raises ImportError."""
    for name in [k for k in sys.modules if k == "matplotlib" or k.startswith("matplotlib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "matplotlib", None)


def test_without_matplotlib(no_matplotlib, tmp_path) -> None:
    want = "install mwidth[plot]"
    r = run_cli("figure", "12", "--out", str(tmp_path / "f.png"))
    assert r.returncode == 2 and want in r.stderr and len(r.stderr.splitlines()) == 1
    r = run_cli("analyze", "--png", str(tmp_path / "d.png"))
    assert r.returncode == 2 and want in r.stderr and r.stdout == ""
    r = run_cli("analyze", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["design_png"] is None
    r = run_cli("analyze")          # the default PNG is skipped, and a note on stderr says so
    assert r.returncode == 0 and r.stderr.rstrip().endswith(f"Design region not drawn: plotting needs "
                                                            f"matplotlib: {want} (pip install 'mwidth[plot]')")
    assert "not drawn" not in r.stdout and r.stdout.startswith("Device phantom-l2")
    assert not (tmp_path / "f.png").exists()


def test_analyze_json_never_imports_matplotlib() -> None:
    code = ("import sys, io, contextlib\n"
            "class Block:\n"
            "    def find_spec(self, name, path=None, target=None):\n"
            "        if name.split('.')[0] == 'matplotlib': raise ImportError('blocked')\n"
            "sys.meta_path.insert(0, Block())\n"
            "from mwidth.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    rc = main(['analyze', '--json'])\n"
            "print(rc, 'matplotlib' in sys.modules)\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0 and r.stdout.split() == ["0", "False"], r.stderr


def test_env_me_be_ke_is_the_preset_by_value() -> None:
    base = ["bounds", "--device", "medium", "--T", "1e-3", "--n", "3", "--w0", "180", "--json"]
    a = json.loads(run_cli(*base, "--env", "medium").stdout)
    b = json.loads(run_cli(*base, "--env", "0.2:5:500").stdout)      # Table III's medium, by value
    c = json.loads(run_cli(*base, "--env", "0.2:5:100").stdout)
    assert a == b and c["M_max"] != a["M_max"]
    e = mwidth.environment("medium")
    ref = mwidth.stability_bounds(mwidth.Device(m=0.2, b=0.15),
                                  mwidth.Controller(1e-3, mwidth.Filter.cascade(3, w0=180.0)),
                                  env=mwidth.Environment(me=e.me, be=e.be, ke=e.ke), method="poles")
    assert a["M_max"] == pytest.approx(ref.M_max, rel=1e-6)
