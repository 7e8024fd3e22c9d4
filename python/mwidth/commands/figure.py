"""``mwidth figure N``: regenerate one of the paper's figures as a PNG."""
from __future__ import annotations

import argparse

from .. import figures
from ._common import add_json, emit

ORDER = 90


def register(sub) -> None:
    p = sub.add_parser("figure", help="regenerate a figure of the paper as PNG",
                       description="Regenerate a figure of the M-Width paper from the library.")
    p.add_argument("number", help="figure id: " + ", ".join(sorted(figures.available(), key=figures._key)))
    p.add_argument("--out", metavar="FILE", help="PNG path (default fig<N>.png)")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    out = args.out or f"fig{args.number}.png"
    figures.render(args.number, out)
    emit(args, {"figure": args.number, "path": out}, f"wrote {out}")
    return 0
