# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth`` command line. Each module in ``mwidth.commands`` adds one
subcommand through ``register(subparsers)``; every command takes ``--json``
and then prints exactly one JSON object (SI units; unbounded values null).
Bad or missing values exit 2 with one line naming the option and its range;
nothing a user types ends in a traceback."""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import re
import sys
from typing import NoReturn, Optional, Sequence

from . import __version__, commands
from .commands._common import UsageError, option_message
from .errors import MwError
from .figures import PlottingUnavailable

# a negative number is a value, not an option, in every form float() reads:
# -1, -.5, -1e-2, -2.5E+3, -inf, -nan (argparse's own pattern misses exponents)
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)
_ARG_MSG = re.compile(r"^argument ([^:]+): (.*)$", re.DOTALL)


class Parser(argparse.ArgumentParser):
    """ArgumentParser whose errors are one line naming the option, pointing to
    --help, and which reads -1e-2 as a number."""

    def __init__(self, *a, **kw) -> None:
        super().__init__(*a, **kw)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        m = _ARG_MSG.match(message)
        if m:
            opt, rest = m.group(1).split("/")[0], m.group(2)
            message = f"{opt} {rest}" if rest.startswith("must") else f"{opt}: {rest}"
        message = " ".join(message.split())
        self.exit(2, f"{self.prog}: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    p = Parser(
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


def _subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    for a in parser._actions:
        if isinstance(a, argparse._SubParsersAction) and command in a.choices:
            return a.choices[command]
    raise KeyError(command)


def _options(parser: argparse.ArgumentParser, command: str) -> set[str]:
    return {s for x in _subparser(parser, command)._actions for s in x.option_strings}


def main(argv: Optional[Sequence[str]] = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    if not getattr(args, "func", None):
        parser.error(f"unrecognized arguments: {' '.join(extra)}" if extra else "a COMMAND is required")
    if extra:       # reported by the subcommand, which names its own --help
        _subparser(parser, args.command).error(f"unrecognized arguments: {' '.join(extra)}")
    prog = f"mwidth {args.command}"
    try:
        return int(args.func(args) or 0)
    except (UsageError, ValueError, TypeError, PlottingUnavailable) as e:
        msg = option_message(" ".join(str(e).split()), _options(parser, args.command),
                             getattr(args, "_aliases", None))
        print(f"{prog}: {msg}", file=sys.stderr)
        return 2
    except MwError as e:          # a valid question the library could not answer
        print(f"{prog}: {' '.join(str(e).split())}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print(f"{prog}: out of memory (a smaller --duration or larger --T?)", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"{prog}: {e.strerror or e}" + (f": {e.filename}" if e.filename else ""), file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
