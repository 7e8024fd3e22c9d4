# SPDX-License-Identifier: BSD-3-Clause
"""Shared pytest fixtures and settings: repository paths, the built C library,
the lock every `make` in the shared build/ takes, the `slow` marker, and the
CPU-time report (--cpu-durations).

`make test` runs `-m "not slow"` on every core (pytest-xdist); `make test-all`
runs everything, as CI does. A test is marked slow when it is a random-set or
statistical test, or when it takes more than a few seconds of CPU time."""
from __future__ import annotations

import contextlib
import fcntl
import os
import resource
import subprocess
from pathlib import Path
from typing import Iterator

import pytest

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "build"

# ---- one `make` at a time in build/ ------------------------------------------
# pytest-xdist runs tests in several processes; two makes writing the same
# objects (or one relinking libmwidth.so while another reads mwidth.pc) race.
# Every make in the shared build/ holds an exclusive flock on this file; the
# depth counter makes the lock re-entrant within one process (a second flock
# on a new descriptor of the same file would wait for the first forever).
_LOCK_FILE = BUILD / ".pytest-make.lock"
_lock_depth = 0


@contextlib.contextmanager
def build_lock() -> Iterator[None]:
    """Exclusive use of build/ across the pytest-xdist workers."""
    global _lock_depth
    if _lock_depth:
        _lock_depth += 1
        try:
            yield
        finally:
            _lock_depth -= 1
        return
    BUILD.mkdir(exist_ok=True)
    with open(_LOCK_FILE, "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        _lock_depth = 1
        try:
            yield
        finally:
            _lock_depth = 0
            fcntl.flock(f, fcntl.LOCK_UN)


def make(*args: str, **kw) -> subprocess.CompletedProcess:
    """`make -s ARGS` in the repository, under build_lock(); check=True."""
    kw.setdefault("check", True)
    with build_lock():
        return subprocess.run(["make", "-s", *args], cwd=ROOT, **kw)


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def built_lib(root: Path) -> Path:
    """`make lib` once per session (per worker); returns the build directory."""
    make("lib")
    return root / "build"


# ---- markers and warnings ------------------------------------------------------

def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", "slow: a random-set, statistical or long (> ~5 s CPU) test; "
        "`make test` leaves it out (-m 'not slow'), `make test-all` and CI run it")


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--cpu-durations", type=int, default=None, metavar="N",
                     help="list the N tests of most CPU time (this process and its children; 0: all)")


# ---- CPU time per test ----------------------------------------------------------
# wall time (--durations) hides where the cores go: a test waiting on a
# subprocess or a lock shows long, one that runs threads shows short. The CPU
# time of the test's process and of the children it waited for, per test
# (setup + call + teardown), travels in user_properties so that it reaches
# the xdist controller too.

def _cpu_seconds() -> float:
    s, c = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime


_CPU0 = pytest.StashKey[float]()


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem) -> Iterator[None]:
    item.stash[_CPU0] = _cpu_seconds()
    yield


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call) -> Iterator[None]:
    outcome = yield
    rep = outcome.get_result()
    if rep.when == "teardown" and _CPU0 in item.stash:
        rep.user_properties.append(("cpu_s", _cpu_seconds() - item.stash[_CPU0]))


_cpu_rows: list[tuple[float, str]] = []


def pytest_runtest_logreport(report: pytest.TestReport) -> None:
    if report.when == "teardown":
        for k, v in report.user_properties:
            if k == "cpu_s":
                _cpu_rows.append((v, report.nodeid))


def pytest_terminal_summary(terminalreporter, exitstatus: int, config: pytest.Config) -> None:
    n = config.getoption("--cpu-durations")
    if n is None or not _cpu_rows:
        return
    rows = sorted(_cpu_rows, reverse=True)
    total = sum(v for v, _ in rows)
    tr = terminalreporter
    tr.write_sep("=", f"{'all' if n == 0 else n} most CPU time (s, this process and children); "
                 f"{total:.1f} s in {len(rows)} tests")
    for v, nodeid in rows[: n or None]:
        tr.write_line(f"{v:8.2f}  {nodeid}")
    over = [v for v, _ in rows if v >= 5.0]
    tr.write_line(f"{len(over)} tests >= 5 s CPU hold {sum(over):.1f} s ({100 * sum(over) / max(total, 1e-9):.0f} %)")
    out = os.environ.get("MW_CPU_REPORT")
    if out:
        Path(out).write_text("".join(f"{v:.3f}\t{nodeid}\n" for v, nodeid in rows))
