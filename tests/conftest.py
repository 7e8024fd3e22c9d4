# SPDX-License-Identifier: BSD-3-Clause
"""Shared pytest fixtures: repository paths and the built C library."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def built_lib(root: Path) -> Path:
    """`make lib` once per session; returns the build directory."""
    subprocess.run(["make", "-s", "lib"], cwd=root, check=True)
    return root / "build"


def pytest_configure(config) -> None:
    # long or random-set tests; they run in `make test` too (-m "not slow" leaves them out)
    config.addinivalue_line("markers", "slow: a long or random-set test")
