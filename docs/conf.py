# SPDX-License-Identifier: BSD-3-Clause
"""Sphinx configuration of the libmwidth documentation (`make docs`).

The Python API is autodoc + numpydoc over the installed ``mwidth`` package, the
CLI reference is sphinx-argparse over ``mwidth.cli.build_parser``, the C API is
generated from the headers' comments by the local extension ``c_api``, and the
tutorial includes what ``docs/tutorial.sh`` measured (build/docs/gen/tutorial).
The daemon page's key tables come from ``mwidth-rtd --print-keys`` (the local
extension ``rtd_keys``). MathJax is served from the built pages
(sphinx-mathjax-offline), never from a CDN."""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import mwidth  # noqa: E402
from plaintext import plain_rst  # noqa: E402  (the installed package: the compiled extension is needed)

project = "libmwidth"
author = "the libmwidth authors"
copyright = "the libmwidth authors, BSD-3-Clause"
release = version = mwidth.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx-mathjax-offline",   # MathJax shipped with the pages: a lab PC offline renders the math
    "numpydoc",
    "sphinxarg.ext",
    "c_api",
    "rtd_keys",
]

c_api_headers_root = str(ROOT / "lib" / "include")

root_doc = "index"
exclude_patterns = ["_build", "_generated"]

# the commands x options table of cli.rst, from the parser at each build
from cli_parser import options_table_rst  # noqa: E402
(HERE / "_generated").mkdir(exist_ok=True)
(HERE / "_generated" / "cli_options.rst").write_text(options_table_rst(), encoding="utf-8")
templates_path: list[str] = []
html_theme = "alabaster"
html_static_path: list[str] = []
html_theme_options = {"description": "direct virtual-mass rendering: design, simulation, real time",
                      "page_width": "1100px", "sidebar_width": "230px"}

autodoc_member_order = "bysource"
autodoc_typehints = "signature"
# numpy's aliases by name, not expanded into their unions
autodoc_type_aliases = {"ArrayLike": "numpy.typing.ArrayLike", "NDArray": "numpy.typing.NDArray"}
autodoc_default_options = {"members": True, "undoc-members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# "--json" in help texts and transcripts stays two hyphens, not an en dash
smartquotes = False
primary_domain = "py"
default_role = None
nitpicky = False


def _escape_plain_docstring(app, what, name, obj, options, lines: list[str]) -> None:
    for i, line in enumerate(lines):
        lines[i] = plain_rst(line)


def setup(app) -> None:
    # before numpydoc's own handler (priority 500)
    app.connect("autodoc-process-docstring", _escape_plain_docstring, priority=400)
