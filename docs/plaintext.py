# SPDX-License-Identifier: BSD-3-Clause
"""Plain text (docstrings and argparse help with formulas: |M| <= 1000, N*s/m,
x_q, MW_* codes) as reStructuredText that shows it unchanged: the characters
reStructuredText would take as substitutions, emphasis or references are
escaped; ``literal`` spans are left alone. conf.py applies it to every
docstring before numpydoc reads its sections, cli_parser.py to the help texts."""
from __future__ import annotations

import re

_LITERAL = re.compile(r"(``.+?``)")


def _plain(text: str) -> str:
    text = text.replace("\\", "\\\\")
    text = re.sub(r"(?<!\*)\*(?!\*)", r"\\*", text)
    text = text.replace("|", "\\|")
    return re.sub(r"(\w)_(?!\w)", r"\1\\_", text)


def plain_rst(line: str) -> str:
    """One line of plain text as reStructuredText that shows it unchanged."""
    return "".join(p if p.startswith("``") else _plain(p) for p in _LITERAL.split(line))
