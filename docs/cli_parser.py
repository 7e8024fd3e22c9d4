# SPDX-License-Identifier: BSD-3-Clause
"""The ``mwidth`` parser as the CLI reference shows it: ``mwidth.cli.build_parser()``
itself, with its help texts (plain text with formulas such as |E_M/(m+M) - 1|)
escaped for reStructuredText, which sphinx-argparse renders them as."""
from __future__ import annotations

import argparse

from mwidth.cli import build_parser

from plaintext import plain_rst


def _escape(p: argparse.ArgumentParser) -> None:
    for attr in ("description", "epilog"):
        if getattr(p, attr):
            setattr(p, attr, "\n".join(plain_rst(x) for x in getattr(p, attr).split("\n")))
    for a in p._actions:
        if a.help and a.help is not argparse.SUPPRESS:
            a.help = plain_rst(a.help)
        if isinstance(a, argparse._SubParsersAction):
            for ch in a._choices_actions:
                if ch.help:
                    ch.help = plain_rst(ch.help)
            for sub in a.choices.values():
                _escape(sub)
    for g in p._action_groups:
        if g.description:
            g.description = plain_rst(g.description)


def parser() -> argparse.ArgumentParser:
    p = build_parser()
    _escape(p)
    return p
