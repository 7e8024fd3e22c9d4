# SPDX-License-Identifier: BSD-3-Clause
"""The documentation covers the public API: every name of ``mwidth.__all__`` is
documented (autodoc) under its own name, every function the shared library
exports (``nm -D``, independent of the headers the C pages are generated from)
is a C function of the C API pages, and every subcommand of the parser has
its section in the CLI reference. Reads ``objects.inv`` of the HTML build:
``make docs`` passes its own (MW_DOCS_HTML); otherwise the test builds the
reference pages without the tutorial (which needs the daemon runs of
docs/tutorial.sh) into a temporary directory. Skipped when Sphinx and the
docs extensions are not installed in the venv (``make docs`` installs them)."""
from __future__ import annotations

import argparse
import html as html_mod
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

for mod in ("sphinx", "numpydoc", "sphinxarg"):
    pytest.importorskip(mod, reason=f"{mod} is not installed in this venv (make docs installs docs/requirements.txt)")

from sphinx.util.inventory import InventoryFile  # noqa: E402

import mwidth  # noqa: E402
from mwidth.cli import build_parser  # noqa: E402

from conftest import make

ROOT = Path(__file__).resolve().parent.parent

# one worker builds the pages once for every test here (a module fixture
# is per worker: spread over two, the build ran twice); the build takes
# ~10 s, so the tests are slow ones (`make docs` runs them on its own build)
pytestmark = [pytest.mark.xdist_group("docs"), pytest.mark.slow]


@pytest.fixture(scope="module")
def html(tmp_path_factory) -> Path:
    given = os.environ.get("MW_DOCS_HTML")
    if given:
        return Path(given)
    out = tmp_path_factory.mktemp("docs-html")
    make("build/mwidth-rtd")   # the daemon page's key table
    # the reference pages alone: no -W, as the index's link to the excluded
    # tutorial is a warning
    r = subprocess.run([sys.executable, "-m", "sphinx", "-b", "html", "-q", "-D", "exclude_patterns=tutorial.rst",
                        str(ROOT / "docs"), str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return out


@pytest.fixture(scope="module")
def inventory(html: Path) -> dict:
    with open(html / "objects.inv", "rb") as f:
        inv = InventoryFile.load(f, "", lambda base, uri: uri)
    return inv.data if hasattr(inv, "data") else inv


def names(inventory, *roles: str) -> set[str]:
    out: set[str] = set()
    for role in roles:
        out.update(inventory.get(role, {}).keys())
    return out


def test_every_public_python_name_is_documented(inventory) -> None:
    public = [n for n in mwidth.__all__ if not n.startswith("__")]
    documented = names(inventory, "py:function", "py:class", "py:exception", "py:data")
    missing = [n for n in public if f"mwidth.{n}" not in documented]
    assert not missing, f"mwidth.__all__ names without documentation: {missing}"
    # and the reference documents them as what they are
    for n in public:
        obj = getattr(mwidth, n)
        role = "py:exception" if isinstance(obj, type) and issubclass(obj, BaseException) else \
            "py:class" if isinstance(obj, type) else "py:function" if callable(obj) else "py:data"
        assert f"mwidth.{n}" in names(inventory, role), (n, role)


def test_every_exported_c_function_is_documented(inventory, built_lib: Path) -> None:
    nm = subprocess.run(["nm", "-D", "--defined-only", str(built_lib / "libmwidth.so")],
                        capture_output=True, text=True, check=True).stdout
    exported = {ln.split()[2] for ln in nm.splitlines() if len(ln.split()) == 3 and ln.split()[1] == "T"}
    assert len(exported) > 50          # the whole API, not an empty library
    documented = names(inventory, "c:function")
    assert not exported - documented, f"exported but not in the C API pages: {sorted(exported - documented)}"
    assert not documented - exported, f"documented but not exported: {sorted(documented - exported)}"
    # the structs the functions take are documented with their fields
    for struct, field in (("mw_law_config", "f0"), ("mw_bounds", "M_max"), ("mw_param_error", "field")):
        assert struct in names(inventory, "c:struct")
        assert f"{struct}.{field}" in names(inventory, "c:member")


def test_every_cli_subcommand_has_its_section(html: Path) -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    page = (html / "cli.html").read_text()
    text = html_mod.unescape(re.sub(r"<[^>]+>", "", page))
    assert len(sub.choices) >= 10
    for name, p in sub.choices.items():
        # the usage line sphinx-argparse prints for it, and each option
        assert f"mwidth {name}" in text, name
        for a in p._actions:
            if isinstance(a, argparse._HelpAction):       # sphinx-argparse leaves -h out
                continue
            for opt in a.option_strings:
                assert opt in text, (name, opt)


def test_pages_render_offline(html: Path) -> None:
    """no page loads anything from the network: MathJax is one of the built files"""
    pages = sorted(html.rglob("*.html"))
    assert len(pages) > 10
    remote = re.compile(r"""<(?:script|link|img)\b[^>]*\b(?:src|href)=["'](?:https?:)?//""", re.I)
    for page in pages:
        text = page.read_text()
        assert not remote.search(text), (page.name, remote.search(text).group(0))
    index = (html / "index.html").read_text()      # it has math (eq. 4)
    m = re.search(r"""<script[^>]*src=["']([^"']*mathjax[^"']*)["']""", index, re.I)
    assert m, "no MathJax script on the index page"
    assert (html / m.group(1).split("?")[0]).is_file(), m.group(1)


def test_daemon_page_lists_every_key_and_exit_code(html: Path) -> None:
    text = html_mod.unescape(re.sub(r"<[^>]+>", "", (html / "daemon.html").read_text()))
    keys = subprocess.run([str(ROOT / "build/mwidth-rtd"), "--print-keys"], capture_output=True, text=True,
                          check=True).stdout.splitlines()
    assert len(keys) > 50
    for row in keys:
        assert row.split("\t")[0] in text, row
    for code in ("refused before the amplifier was ever enabled", "a fault during the run"):
        assert code in text
    assert "MW_FRAME_LEN" not in text and "CRC-16/CCITT-FALSE" in text   # the protocol's prose, not its code
    cli = html_mod.unescape(re.sub(r"<[^>]+>", "", (html / "cli.html").read_text()))
    assert "130" in cli and "bad input" in cli
