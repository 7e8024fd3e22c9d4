# SPDX-License-Identifier: BSD-3-Clause
"""Run the mwidth CLI in-process (no interpreter start per call)."""
from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass

from mwidth.cli import main


@dataclass
class Result:
    returncode: int
    stdout: str
    stderr: str


def run_cli(*args: str) -> Result:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            rc = main(list(args))
        except SystemExit as e:     # argparse errors
            rc = int(e.code or 0)
    return Result(rc, out.getvalue(), err.getvalue())
