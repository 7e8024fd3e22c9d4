# SPDX-License-Identifier: BSD-3-Clause
"""The mwidth command runs OpenBLAS on one thread (set before numpy loads);
importing mwidth as a library leaves the caller's environment alone."""
from __future__ import annotations

import os
import subprocess
import sys

PROBE = ("import sys; sys.argv[0] = {argv0!r}; import mwidth, os; "
         "print(os.environ.get('OPENBLAS_NUM_THREADS'), len(os.listdir('/proc/self/task')))")


def _probe(argv0: str, **env: str) -> tuple[str, int]:
    e = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    e.update(env)
    out = subprocess.run([sys.executable, "-c", PROBE.format(argv0=argv0)], capture_output=True, text=True,
                         env=e, check=True).stdout.split()
    return out[0], int(out[1])


def test_cli_sets_one_blas_thread() -> None:
    val, threads = _probe("/usr/local/bin/mwidth")
    assert val == "1" and threads == 1            # no OpenBLAS pool started


def test_library_import_leaves_environment_alone() -> None:
    val, threads = _probe("/usr/bin/some-app")
    assert val == "None"
    if (os.cpu_count() or 1) > 1:
        assert threads > 1                        # OpenBLAS started its pool: the env was not touched


def test_cli_keeps_a_users_value() -> None:
    assert _probe("/usr/local/bin/mwidth", OPENBLAS_NUM_THREADS="2")[0] == "2"


def test_python_dash_m_mwidth_is_the_cli(monkeypatch) -> None:
    import mwidth
    monkeypatch.setattr(sys, "argv", ["-m"])
    monkeypatch.setattr(sys, "orig_argv", ["python3", "-m", "mwidth", "bounds"])
    assert mwidth._is_cli()
    monkeypatch.setattr(sys, "orig_argv", ["python3", "-m", "pytest", "mwidth"])
    assert not mwidth._is_cli()
