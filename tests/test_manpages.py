# SPDX-License-Identifier: BSD-3-Clause
"""The man pages mwidth(1) and mwidth-rtd(8) are generated from the parsers
(scripts/manpages.py) and kept in docs/man/: they are current (regenerated
here byte for byte), render without a groff warning, and name the exit codes."""
from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import make


@pytest.fixture(scope="module")
def generated(root: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    make("build/mwidth-rtd")
    out = tmp_path_factory.mktemp("man")
    subprocess.run([sys.executable, str(root / "scripts/manpages.py"), "--rtd", str(root / "build/mwidth-rtd"),
                    "--out", str(out)], check=True, capture_output=True)
    return out


@pytest.mark.parametrize("page", ["mwidth.1", "mwidth-rtd.8"])
def test_page_is_current(root: Path, generated: Path, page: str) -> None:
    assert (root / "docs/man" / page).read_text() == (generated / page).read_text(), \
        "run `make man` after changing a command, an option or a daemon key"


@pytest.mark.skipif(shutil.which("groff") is None, reason="groff not installed")
@pytest.mark.parametrize("page", ["mwidth.1", "mwidth-rtd.8"])
def test_page_renders_without_warnings(root: Path, page: str) -> None:
    r = subprocess.run(["groff", "-k", "-man", "-ww", "-z", str(root / "docs/man" / page)],
                       capture_output=True, text=True, env={"LC_ALL": "C.UTF-8", "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0 and r.stderr == "", r.stderr


def test_pages_carry_the_exit_codes_and_every_key(root: Path) -> None:
    rtd = (root / "docs/man/mwidth-rtd.8").read_text()
    assert ".SH EXIT STATUS" in rtd and "2 refused before start" in rtd
    keys = subprocess.run([str(root / "build/mwidth-rtd"), "--print-keys"], capture_output=True, text=True,
                          check=True).stdout.splitlines()
    assert len(keys) > 50
    for row in keys:
        assert "\\fB" + row.split("\t")[0].replace("-", "\\-") + "\\fR" in rtd, row
    cli = (root / "docs/man/mwidth.1").read_text()
    assert ".SH EXIT STATUS" in cli and "\n130\n" in cli
