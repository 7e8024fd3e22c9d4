# SPDX-License-Identifier: BSD-3-Clause
"""rtd_keys: the daemon's configuration keys from the daemon itself.

``.. mwidth-rtd-keys::`` runs ``mwidth-rtd --print-keys`` (the key table of
rt/config.c: name, type and range, documentation and default, one key a line,
tab-separated) and renders one table per section, so the page cannot drift
from the program. The binary is ``$MWIDTH_RTD`` or ``build/mwidth-rtd``
(``make docs`` builds it first); a missing binary is a build error."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive

ROOT = Path(__file__).resolve().parent.parent


def _rtd() -> Path:
    return Path(os.environ.get("MWIDTH_RTD", ROOT / "build" / "mwidth-rtd"))


def keys() -> list[tuple[str, str, str]]:
    out = subprocess.run([str(_rtd()), "--print-keys"], capture_output=True, text=True, check=True).stdout
    rows = []
    for line in out.splitlines():
        k, typ, doc = (line.split("\t") + ["", ""])[:3]
        rows.append((k, typ, doc))
    return rows


def _table(rows: list[tuple[str, str, str]]) -> nodes.table:
    table = nodes.table()
    group = nodes.tgroup(cols=3)
    table += group
    for w in (22, 22, 56):
        group += nodes.colspec(colwidth=w)
    head = nodes.thead()
    group += head
    hrow = nodes.row()
    for title in ("key", "type and range", "meaning (default)"):
        hrow += nodes.entry("", nodes.paragraph(text=title))
    head += hrow
    body = nodes.tbody()
    group += body
    for k, typ, doc in rows:
        row = nodes.row()
        row += nodes.entry("", nodes.paragraph("", "", nodes.literal(text=k)))
        row += nodes.entry("", nodes.paragraph(text=typ))
        row += nodes.entry("", nodes.paragraph(text=doc))
        body += row
    return table


class RtdKeys(Directive):
    has_content = False

    def run(self) -> list[nodes.Node]:
        try:
            rows = keys()
        except (OSError, subprocess.CalledProcessError) as e:
            raise self.error(f"mwidth-rtd-keys: cannot run {_rtd()} --print-keys ({e}); make docs builds it")
        out: list[nodes.Node] = []
        sections: dict[str, list[tuple[str, str, str]]] = {}
        for r in rows:
            sections.setdefault(r[0].split(".")[0], []).append(r)
        for name, part in sections.items():
            sec = nodes.section(ids=[f"keys-{name}"])
            sec += nodes.title(text=f"[{name}]")
            sec += _table(part)
            out.append(sec)
        return out


def setup(app):
    app.add_directive("mwidth-rtd-keys", RtdKeys)
    return {"parallel_read_safe": True, "version": "1"}
