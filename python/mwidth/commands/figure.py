# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth figure N``: regenerate one of the paper's figures as a PNG."""
from __future__ import annotations

import argparse

from .. import figures
from ._common import IMAGE_SUFFIXES, OutPath, add_json, emit, write_error

ORDER = 90


def register(sub) -> None:
    ids = sorted(figures.available(), key=figures._key)
    p = sub.add_parser("figure", help="regenerate a figure of the paper as PNG (needs mwidth[plot])",
                       description="Regenerate a figure of the M-Width paper from the library "
                                   "(matplotlib: install mwidth[plot]).")
    p.add_argument("number", choices=ids, metavar="N", help="figure id: " + ", ".join(ids))
    p.add_argument("--out", metavar="FILE", type=OutPath(IMAGE_SUFFIXES),
                   help="image path, .png (default fig<N>.png) or another type matplotlib writes; "
                        "a figure with data (filters) writes them beside it as JSON (FILE with .json)")
    add_json(p, '"figure", "path", "data" (the JSON data file, for a figure with data)')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    figures.require_matplotlib()
    out = args.out or f"fig{args.number}.png"
    try:
        data = figures.render(args.number, out)
    except OSError as e:
        raise write_error("--out", out, e) from None
    emit(args, {"figure": args.number, "path": out, **({"data": data} if data else {})},
         f"wrote {out}" + (f" and {data}" if data else ""))
    return 0
