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


def options_table() -> list[tuple[str, list[str]]]:
    """(option, [commands that take it]) for every option of every subcommand
    but --help, in the parser's order: the matrix docs/cli.rst shows."""
    p = build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    rows: dict[str, list[str]] = {}
    for name, sp in sub.choices.items():
        for a in sp._actions:
            for s in a.option_strings:
                if s.startswith("--") and s != "--help":
                    rows.setdefault(s, []).append(name)
    return list(rows.items())


def options_table_rst() -> str:
    """The commands x options matrix as a reStructuredText list-table."""
    p = build_parser()
    sub = next(a for a in p._actions if isinstance(a, argparse._SubParsersAction))
    cmds = list(sub.choices)
    lines = [".. list-table:: Options each command takes (generated from the parser)",
             "   :header-rows: 1", "   :stub-columns: 1", "",
             "   * - option", *(f"     - ``{c}``" for c in cmds)]
    for opt, takes in options_table():
        lines.append(f"   * - ``{opt}``")
        lines += [f"     - {'x' if c in takes else ''}".rstrip() for c in cmds]
    return "\n".join(lines) + "\n"
