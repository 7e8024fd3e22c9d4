"""``mwidth`` command line. Each module in ``mwidth.commands`` adds one
subcommand through ``register(subparsers)``; every command takes ``--json``
and then prints exactly one JSON object (SI units; unbounded values null).
Bad or missing values exit 2 with one line naming the option and its range."""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from typing import Optional, Sequence

from . import __version__, commands
from .commands._common import UsageError


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="mwidth",
        description="libmwidth: passivity, stability, noise and accuracy of direct virtual-mass "
                    "rendering (Colonnese & Okamura, M-Width). SI units in and out.")
    p.add_argument("--version", action="version", version=f"mwidth {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    mods = [importlib.import_module(f"{commands.__name__}.{m.name}")
            for m in pkgutil.iter_modules(commands.__path__) if not m.name.startswith("_")]
    for mod in sorted(mods, key=lambda m: getattr(m, "ORDER", 50)):
        mod.register(sub)
    return p


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (UsageError, ValueError, TypeError) as e:
        print(f"mwidth {args.command}: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
