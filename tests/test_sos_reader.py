# SPDX-License-Identifier: BSD-3-Clause
"""The ``--filter sos:FILE`` reader under attack: random bytes and mutated
sections as text, JSON and .npy files. The property: the reader returns a
Filter or raises argparse.ArgumentTypeError (the CLI's exit 2 with one line),
never anything else; what it accepts is a stable section set whose DC gain,
computed here from the returned rows, is 1. Seeded, so a failure replays; the
default test runs a few hundred cases, the slow one 8000."""
from __future__ import annotations

import argparse
import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import signal as sps

from mwidth.commands._common import parse_filter

T = 1e-3
# scipy's butter(4) at 25 Hz, fs = 1 kHz: the seed every mutation starts from
SEED_SOS = sps.butter(4, 25, fs=1 / T, output="sos")

# values a JSON or text number may be replaced by
ODD = ["1" * 401, "-" + "9" * 400, "1e999", "-1e999", "NaN", "Infinity", "-Infinity", "true", "false",
       "null", '"0.5"', "[]", "{}", "[[]]", '{"a": 1}', "1e-400", "0", "-0", "1" * 5000, "0x10",
       "[" * 3000 + "]" * 3000, "[" * 64 + "1" + "]" * 64, "1.5e308", "5e-324"]


def check_one(path: Path) -> bool:
    """Reads path through the CLI's --filter type; True if accepted. Fails on
    any exception but argparse.ArgumentTypeError, and on an accepted filter
    that is not a stable unit-gain low-pass."""
    try:
        kind, f = parse_filter(f"sos:{path}")
    except argparse.ArgumentTypeError as e:
        msg = str(e)
        assert "\n" not in msg and len(msg) < 800, msg
        assert "Traceback" not in msg
        return False
    assert kind == "sos"
    rows = f.sos(T)
    assert rows.ndim == 2 and rows.shape[1] == 6 and 1 <= rows.shape[0] <= 4
    assert np.all(np.isfinite(rows))
    # unit DC gain and stable poles, from the rows (numpy, not the library)
    gain = np.prod(rows[:, :3].sum(axis=1) / rows[:, 3:].sum(axis=1))
    assert abs(gain - 1.0) <= 1e-6, gain
    for r in rows:
        assert np.all(np.abs(np.roots(r[3:])) < 1.0)
    return True


def random_case(rng: np.random.Generator, tmp: Path, k: int) -> Path:
    """One attack file: random bytes, a mutated JSON or text rendering of the
    seed sections, or a .npy of an odd dtype, shape or truncation."""
    mode = int(rng.integers(0, 6))
    if mode == 0:                                   # random bytes
        data = rng.integers(0, 256, int(rng.integers(0, 400)), dtype=np.uint8).tobytes()
        path = tmp / f"c{k}{rng.choice(['.txt', '.json', '.npy'])}"
        path.write_bytes(data)
        return path
    if mode in (1, 2):                              # JSON with tokens replaced
        toks = [repr(float(v)) for v in SEED_SOS.ravel()]
        for _ in range(int(rng.integers(1, 4))):
            toks[int(rng.integers(0, len(toks)))] = str(rng.choice(ODD))
        rows = [toks[i:i + 6] for i in range(0, len(toks), 6)]
        if rng.random() < 0.3:
            rows = rows[: int(rng.integers(0, 6))] + rows[: int(rng.integers(0, 3))]
        text = "[" + ", ".join("[" + ", ".join(r) + "]" for r in rows) + "]"
        if mode == 2:                               # and bytes flipped, inserted or dropped
            b = bytearray(text.encode())
            for _ in range(int(rng.integers(1, 6))):
                i = int(rng.integers(0, len(b) + 1))
                op = int(rng.integers(0, 3))
                if op == 0 and i < len(b):
                    b[i] = int(rng.integers(0, 256))
                elif op == 1:
                    b[i:i] = bytes([int(rng.integers(32, 127))])
                elif i < len(b):
                    del b[i]
            text = b.decode("utf-8", errors="replace")
        path = tmp / f"c{k}.json"
        path.write_text(text)
        return path
    if mode in (3, 4):                              # text rows, tokens replaced or rounded
        vals = [repr(float(v)) for v in SEED_SOS.ravel()]
        if mode == 3:
            for _ in range(int(rng.integers(1, 4))):
                vals[int(rng.integers(0, len(vals)))] = str(rng.choice(ODD))
        else:                                       # printed to d digits: rounding, maybe normalised
            d = int(rng.integers(2, 18))
            vals = [f"{float(v):.{d - 1}e}" for v in SEED_SOS.ravel()]
        lines = [" ".join(vals[i:i + 6]) for i in range(0, len(vals), 6)]
        if rng.random() < 0.3:
            lines.insert(int(rng.integers(0, len(lines) + 1)), "# a comment, 1 2 3")
        path = tmp / f"c{k}.txt"
        path.write_text("\n".join(lines) + "\n")
        return path
    # .npy: dtype, shape and truncation at random
    dtype = rng.choice(["f8", "f4", "i8", "c16", "b1", "U8", "u1"])
    shape = [(4, 6), (2, 6), (0, 6), (5, 6), (4, 5), (24,), (2, 2, 6), ()][int(rng.integers(0, 8))]
    a = np.resize(SEED_SOS.astype("c16" if dtype == "c16" else "f8"), shape) if shape else np.float64(0.5)
    try:
        a = np.asarray(a).astype(dtype)
    except (ValueError, TypeError):
        a = np.asarray(a)
    buf = io.BytesIO()
    np.save(buf, a, allow_pickle=False)
    data = buf.getvalue()
    if rng.random() < 0.3:
        data = data[: int(rng.integers(0, len(data) + 1))]
    path = tmp / f"c{k}.npy"
    path.write_bytes(data)
    return path


def run_cases(n: int, seed: int, tmp: Path) -> tuple[int, int]:
    rng = np.random.default_rng(seed)
    accepted = 0
    for k in range(n):
        path = random_case(rng, tmp, k)
        try:
            accepted += check_one(path)
        except AssertionError:
            print("failing input:", path, path.read_bytes()[:300])
            raise
        path.unlink()
    return accepted, n


def test_sos_reader_property_short(tmp_path: Path) -> None:
    accepted, n = run_cases(300, 18, tmp_path)
    # the generator reaches both sides: the rounded seeds with >= 7 digits pass
    assert 0 < accepted < n


@pytest.mark.slow
def test_sos_reader_property_long(tmp_path: Path) -> None:
    accepted, n = run_cases(8000, 1818, tmp_path)
    assert 0 < accepted < n


@pytest.mark.parametrize("name, text", [
    ("huge.json", "[[" + "1" * 401 + ", 0, 0, 1, -0.5, 0]]"),
    ("deep.json", "[" * 100000 + "]" * 100000),
    ("deep.txt", "1" * 401 + " 0 0 1 -0.5 0\n"),
])
def test_sos_attacks_exit_2_with_one_line(tmp_path: Path, name: str, text: str) -> None:
    """The CLI itself (a subprocess, as a user runs it): exit 2, one stderr
    line naming the file, no traceback."""
    p = tmp_path / name
    p.write_text(text)
    r = subprocess.run([sys.executable, "-m", "mwidth", "bounds", "--device", "phantom-l2", "--T", "1e-3",
                        "--filter", f"sos:{p}"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and f"sos:{p}" in lines[0] and "Traceback" not in r.stderr, r.stderr
    if name == "huge.json":
        assert "sections[0][0]" in lines[0] and "401 digits" in lines[0]
    elif name == "deep.json":
        assert "nested too deeply" in lines[0]
    else:   # 1.1e400 reads as inf: the coefficient named
        assert "b0 must be finite" in lines[0]


def test_sos_json_of_numpy_print_accepted(tmp_path: Path) -> None:
    """Rows as numpy prints them (9 significant digits): the DC gain they have,
    computed here, is off 1 by more than 1e-9 but within their rounding, and
    the filter read is normalised to 1 on row 0's numerator."""
    rows = [[float(np.format_float_scientific(v, precision=8, unique=False)) for v in r] for r in SEED_SOS]
    gain = np.prod([sum(r[:3]) / sum(r[3:]) for r in rows])
    assert abs(gain - 1.0) > 1e-9
    p = tmp_path / "np.json"
    p.write_text(json.dumps(rows))
    _, f = parse_filter(f"sos:{p}")
    got = f.sos(T)
    np.testing.assert_allclose(got[0, :3], np.array(rows[0][:3]) / gain, rtol=1e-14)
    np.testing.assert_array_equal(got[1:], np.array(rows[1:]))
