# SPDX-License-Identifier: BSD-3-Clause
"""Options shared by the subcommands: device, environment and controller, with
presets; typed, range-checked option values; JSON output.

Every number an option takes is parsed by ``Num`` (finite, inside a stated
range, with its unit), every path by ``OutPath``/``InPath``: a bad value is a
one-line error naming the option at parse time, before any computation. The
static ranges are the library's own (lib/model/device.c, lib/core/internal.h; a test
holds them equal); ranges that depend on another value (f0 < 1/(2T)) are
checked by the C library, whose message ``field must be in ...`` is turned
into one naming the option (``option_message``)."""
from __future__ import annotations

import argparse
import json
import math
import os
import re
import stat
import sys
from typing import Any, Optional

from ..controller import Controller
from ..filter import KINDS, Filter
from ..presets import Device, Environment, device, device_names, environment, environment_names
from ..renderer import Renderer

SCHEMA = "mwidth/1"
MAX_SAMPLES = 5_000_000     # one simulated run: ~50 bytes per sample in memory


class UsageError(Exception):
    """A bad or missing command-line value (exit status 2)."""


def _fmt(v: float) -> str:
    return "inf" if v == math.inf else "-inf" if v == -math.inf else f"{v:.6g}"


class Num:
    """argparse ``type``: a finite number (``integer``: an integer) in the range
    lo..hi (``lo_open``/``hi_open``: exclusive), with its unit for messages and
    --help. The bad-input tests read lo/hi/integer to know what must fail."""

    def __init__(self, lo: float = -math.inf, hi: float = math.inf, unit: str = "", *,
                 lo_open: bool = False, hi_open: bool = False, integer: bool = False,
                 nonzero: bool = False) -> None:
        self.lo, self.hi, self.unit = lo, hi, unit
        self.lo_open = lo_open or lo == -math.inf
        self.hi_open = hi_open or hi == math.inf
        self.integer, self.nonzero = integer, nonzero
        self.__name__ = "integer" if integer else "number"

    def range_text(self, kind: bool = True) -> str:
        r = (f"{'(' if self.lo_open else '['}{_fmt(self.lo)}, {_fmt(self.hi)}{')' if self.hi_open else ']'}"
             + (f" {self.unit}" if self.unit else ""))
        return ("an integer in " if self.integer and kind else "") + r + (", non-zero" if self.nonzero else "")

    def accepts(self, v: float) -> bool:
        if not math.isfinite(v) or (self.integer and v != int(v)) or (self.nonzero and v == 0):
            return False
        return ((v > self.lo) if self.lo_open else (v >= self.lo)) and \
               ((v < self.hi) if self.hi_open else (v <= self.hi))

    def __call__(self, s: str):
        try:
            v = int(s, 10) if self.integer else float(s)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {self.range_text()}, got {s!r}") from None
        if not self.accepts(v):
            raise argparse.ArgumentTypeError(f"must be in {self.range_text(kind=False)}, got {s}")
        return v


# the library's static ranges (lib/model/device.c, lib/core/internal.h, lowpass.h, stability.h)
MASS = dict(lo=1e-4, hi=1e4, unit="kg")
DAMP = dict(lo=0.0, hi=1e5, unit="N*s/m")
ENV_MASS = dict(lo=0.0, hi=1e4, unit="kg")
STIFF = dict(lo=0.0, hi=1e9, unit="N/m")
FRIC = dict(lo=0.0, hi=1e4, unit="N")
DELTA = dict(lo=1e-12, hi=1.0, unit="m")
PERIOD = dict(lo=1e-6, hi=1.0, unit="s")
ORDER_N = dict(lo=0, hi=8, integer=True)
DELAY = dict(lo=0, hi=16, unit="samples", integer=True)
VMASS = dict(lo=-1e3, hi=1e3, unit="kg")
IMPULSE = dict(lo=-1e6, hi=1e6, unit="N*s")    # area / width stays finite for every width >= T


def positive(unit: str, hi: float = math.inf) -> Num:
    return Num(0.0, hi, unit, lo_open=True)


def nonneg(unit: str, hi: float = math.inf) -> Num:
    return Num(0.0, hi, unit)


class OutPath:
    """argparse ``type``: a file to write. Its directory must exist and it must
    not be a directory; ``suffixes``: the file types accepted. A write that fails
    later (a full disk) is reported by ``write_error``."""
    __name__ = "path"

    def __init__(self, suffixes: Optional[tuple[str, ...]] = None) -> None:
        self.suffixes = suffixes

    def __call__(self, s: str) -> str:
        if s == "":
            raise argparse.ArgumentTypeError("needs a file name, got ''")
        if self.suffixes and not s.lower().endswith(self.suffixes):
            raise argparse.ArgumentTypeError(f"must end in {', '.join(self.suffixes)}, got {s}")
        d = os.path.dirname(s) or "."
        if not os.path.isdir(d):
            raise argparse.ArgumentTypeError(f"cannot write {s}: no such directory {d}")
        if os.path.isdir(s):
            raise argparse.ArgumentTypeError(f"cannot write {s}: it is a directory")
        if not os.access(s if os.path.exists(s) else d, os.W_OK):
            raise argparse.ArgumentTypeError(f"cannot write {s}: permission denied")
        return s


class InPath:
    """argparse ``type``: a regular file to read, at most ``max_bytes`` long
    (not a device, FIFO or directory: /dev/zero never ends, a FIFO may block)."""
    __name__ = "path"

    def __init__(self, max_bytes: int) -> None:
        self.max_bytes = max_bytes

    def __call__(self, s: str) -> str:
        try:
            st = os.stat(s)
        except OSError as e:
            raise argparse.ArgumentTypeError(f"cannot read {s}: {e.strerror}") from None
        if not stat.S_ISREG(st.st_mode):
            raise argparse.ArgumentTypeError(f"cannot read {s}: not a regular file "
                                             "(a directory, device or FIFO)")
        if st.st_size > self.max_bytes:
            raise argparse.ArgumentTypeError(f"cannot read {s}: {st.st_size} bytes, more than the "
                                             f"{self.max_bytes} bytes accepted")
        return s


# the image types matplotlib writes (--png, --out)
IMAGE_SUFFIXES = (".png", ".pdf", ".svg", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp")


def write_error(option: str, path: str, e: OSError) -> UsageError:
    return UsageError(f"{option}: cannot write {path}: {e.strerror or e}")


def json_help(fields: str) -> str:
    """--json help: the object's fields and their units."""
    return f'print exactly one JSON object {{"schema": "{SCHEMA}", {fields}}}; null: unbounded or none'


def add_json(p: argparse.ArgumentParser, fields: str = "") -> None:
    p.add_argument("--json", action="store_true", help=json_help(fields))


def add_device(p: argparse.ArgumentParser, *, friction: bool = False, delta: bool = False,
               required: bool = False) -> None:
    g = p.add_argument_group("device (Sec. II): --device NAME, or every one of its parameters")
    g.add_argument("--device", metavar="NAME", help=f"preset: {', '.join(device_names())}; "
                                                    "a parameter given as well replaces the preset's")
    g.add_argument("--m", type=Num(**MASS), metavar="KG", help="device mass [kg], 1e-4..1e4")
    g.add_argument("--b", type=Num(**DAMP), metavar="NS_PER_M", help="device damping [N*s/m], 0..1e5")
    if friction:
        g.add_argument("--c", type=Num(**FRIC), metavar="N", help="Coulomb friction [N], 0..1e4")
    if friction or delta:
        g.add_argument("--delta", type=Num(**DELTA), metavar="M", help="encoder resolution [m], 1e-12..1")
    p.set_defaults(_device_required=required)


def env_value(s: str) -> Environment:
    """An environment preset name, or ME:BE:KE in kg, N*s/m, N/m."""
    if ":" in s:
        parts = s.split(":")
        if len(parts) != 3:
            raise argparse.ArgumentTypeError(f"must be a preset ({', '.join(environment_names())}) or "
                                             f"ME:BE:KE [kg:N*s/m:N/m], got {s!r}")
        vals = []
        for name, txt, rng in zip(("ME", "BE", "KE"), parts, (ENV_MASS, DAMP, STIFF)):
            try:
                vals.append(Num(**rng)(txt))
            except argparse.ArgumentTypeError as e:
                raise argparse.ArgumentTypeError(f"{name} (of ME:BE:KE) {e}") from None
        return Environment(*vals)
    try:
        return environment(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a preset ({', '.join(environment_names())}) or "
                                         f"ME:BE:KE [kg:N*s/m:N/m], got {s!r}") from None


def parse_env(s: str) -> str:
    """argparse ``type`` of --env: checked here, kept as written (it names the environment)."""
    env_value(s)
    return s


parse_env.__name__ = "environment"


def env_label(s: str) -> str:
    return s if ":" not in s else "custom " + s


def add_env(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("environment (eq. 1; default none)")
    g.add_argument("--env", metavar="NAME|ME:BE:KE", type=parse_env,
                   help=f"preset ({', '.join(environment_names())}) or ME:BE:KE [kg:N*s/m:N/m]; "
                        "--me/--be/--ke given as well replace its values")
    g.add_argument("--me", type=Num(**ENV_MASS), metavar="KG", help="environment mass [kg], 0..1e4")
    g.add_argument("--be", type=Num(**DAMP), metavar="NS_PER_M", help="environment damping [N*s/m], 0..1e5")
    g.add_argument("--ke", type=Num(**STIFF), metavar="N_PER_M", help="environment stiffness [N/m], 0..1e9")


def add_controller(p: argparse.ArgumentParser, *, delay: bool = True,
                   T: Optional[float] = None, n: Optional[int] = None, daemon: bool = False) -> None:
    """The controller options; ``daemon``: --T, --n, --f0 not given take the
    daemon's defaults (get_controller(defaults=True)), as the help says."""
    g = p.add_argument_group("controller (eqs. 2-4)" + (
        "; not given: the daemon's T = 1 ms, cascade n = 2, f0 = 30 Hz (gate.h)" if daemon else ""))
    g.add_argument("--T", type=Num(**PERIOD), metavar="S", default=T, help="sample period [s], 1e-6..1"
                   + (f" (default {T})" if T is not None else " (default 0.001)" if daemon else ""))
    # --n's default is applied by get_controller: with --filter sos:FILE the
    # sections give the order, and an --n the user typed must agree with them
    g.add_argument("--n", type=Num(**ORDER_N), metavar="N", help="low-pass filter order 0..8 "
                   "(butter, bessel: 1..8)" + (f" (default {n})" if n is not None else
                                               " (default 2)" if daemon else ""))
    add_filter(p, g, n)
    c = g.add_mutually_exclusive_group()
    c.add_argument("--f0", type=positive("Hz"), metavar="HZ",
                   help="filter cut-off [Hz], below 1/(2T)" + (" (default 30)" if daemon else ""))
    c.add_argument("--w0", type=positive("rad/s"), metavar="RAD_S",
                   help="filter cut-off [rad/s], below pi/T")
    if delay:
        g.add_argument("--delay", type=Num(**DELAY), default=None if daemon else 0, metavar="SAMPLES",
                       help="actuator delay k in samples, 0..16 (default 0" + (
                           "; the daemon's 1 when it takes the daemon's T, n or f0" if daemon else "") + ")")


# the designed families (order, cut-off) from mwidth.filter's registry: a new
# family there is a new --filter choice here
FILTER_KINDS = tuple(k for k in KINDS if k != "sos")
FAMILY = {k: getattr(Filter, k) for k in FILTER_KINDS}
MAX_SOS_BYTES = 1 << 20


def read_sections(path: str) -> Filter:
    """The sos filter of FILE: .npy (numpy array), .json (nested list), or text
    rows b0 b1 b2 a0 a1 a2 (whitespace or commas, # comments, blank lines)."""
    InPath(MAX_SOS_BYTES)(path)
    try:
        if path.lower().endswith(".npy"):
            import numpy as np
            rows = np.load(path, allow_pickle=False)
        elif path.lower().endswith(".json"):
            with open(path, encoding="utf-8") as fh:
                rows = json.load(fh)
        else:
            rows = []
            with open(path, encoding="utf-8") as fh:
                for k, line in enumerate(fh, 1):
                    text = line.split("#", 1)[0].replace(",", " ").split()
                    if not text:
                        continue
                    try:
                        vals = [float(v) for v in text]
                    except ValueError:
                        shown = line.strip()
                        shown = shown if len(shown) <= 80 else shown[:77] + "..."
                        raise argparse.ArgumentTypeError(
                            f"sos:{path} line {k}: not a number in {shown!r}") from None
                    if len(vals) != 6:
                        raise argparse.ArgumentTypeError(
                            f"sos:{path} line {k}: needs 6 numbers b0 b1 b2 a0 a1 a2, got {len(vals)}")
                    rows.append(vals)
    except RecursionError:
        raise argparse.ArgumentTypeError(f"cannot read sos:{path}: nested too deeply (rows of 6 "
                                         "numbers are 2 levels)") from None
    except (OSError, UnicodeDecodeError, ValueError, EOFError, OverflowError) as e:
        if isinstance(e, argparse.ArgumentTypeError):
            raise
        why = " ".join(str(getattr(e, "strerror", None) or e).split())
        raise argparse.ArgumentTypeError(f"cannot read sos:{path}: {why[:200]}") from None
    try:
        return Filter.sos(rows)
    except (ValueError, TypeError, RecursionError) as e:
        raise argparse.ArgumentTypeError(f"sos:{path}: {' '.join(str(e).split())[:300]}") from None


def parse_filter(s: str) -> tuple[str, Optional[Filter]]:
    """argparse ``type`` of --filter: (kind, None) for a family, ("sos", Filter)
    for sos:FILE (read and checked here: stable, unit DC gain)."""
    if s in FILTER_KINDS:
        return s, None
    if s.startswith("sos:"):
        if not s[4:]:
            raise argparse.ArgumentTypeError("sos:FILE needs a file name, got 'sos:'")
        return "sos", read_sections(s[4:])
    raise argparse.ArgumentTypeError(f"must be one of {', '.join(FILTER_KINDS)} or sos:FILE, got {s!r}")


parse_filter.__name__ = "filter"


def filter_of(args: argparse.Namespace, default_f0: Optional[float] = None) -> Filter:
    """The Filter of --filter, --n and --f0/--w0 (``default_f0`` [Hz] when no
    cut-off is given). Writes the order back to args.n. The cascade is built
    exactly as the keyword form of earlier releases built it (bit-identical)."""
    kind, sos = getattr(args, "filter", None) or ("cascade", None)
    if kind == "sos":
        given = [o for o in ("f0", "w0") if getattr(args, o, None) is not None]
        if given:
            raise UsageError(f"--{given[0]} does not apply with --filter sos:FILE (the sections fix the cut-off)")
        if args.n is not None and args.n != sos.order:  # type: ignore[union-attr]
            raise UsageError(f"--n must be the sections' order {sos.order} with --filter sos:FILE, "  # type: ignore[union-attr]
                             f"got {args.n}")
        args.n = sos.order  # type: ignore[union-attr]
        return sos  # type: ignore[return-value]
    if args.n is None:
        args.n = getattr(args, "_n_default", None)
    need(args, "n")
    if kind != "cascade" and args.n == 0:
        raise UsageError(f"--n must be in [1, 8] with --filter {kind} (the filter's order), got 0")
    cut = cutoff_kw(args, required=default_f0 is None)
    if not cut and args.n and default_f0 is not None:
        cut = {"f0": default_f0}
    if kind == "cascade" and args.n == 0 and not cut:
        return Filter.cascade(0)
    return FAMILY[kind](args.n, cut.get("f0"), w0=cut.get("w0"))


def filter_given(args: argparse.Namespace) -> bool:
    """--filter was typed: JSON answers then name the filter (without it they
    are those of earlier releases, byte for byte)."""
    return getattr(args, "filter", None) is not None


def daemon_defaults(args: argparse.Namespace, default_f0: Optional[float]) -> Optional[float]:
    """--T, --n and the cut-off not given take the daemon's defaults (gate.h:
    T = 1 ms, the cascade n = 2 at f0 = 30 Hz), as ``analyze`` does, and then
    --delay not given the daemon's one sample too (with T, n and f0 all given
    it stays 0, as before); each one taken is listed in args._defaults_used
    for the text output (defaults_note). Returns the default cut-off [Hz]."""
    from ..gate import DEFAULTS
    used = list(getattr(args, "_defaults_used", []))
    if getattr(args, "T", None) is None:
        args.T = DEFAULTS["T"]
        used.append(f"T = {args.T:g} s")
    kind = (getattr(args, "filter", None) or ("cascade", None))[0]
    if kind != "sos":
        if args.n is None and getattr(args, "_n_default", None) is None:
            args.n = DEFAULTS["n"]
            used.append(f"n = {args.n}")
        n = args.n if args.n is not None else args._n_default
        if default_f0 is None and args.f0 is None and args.w0 is None and n:
            default_f0 = DEFAULTS["f0"]
            used.append(f"f0 = {default_f0:g} Hz")
    if hasattr(args, "delay") and args.delay is None:
        # the daemon's controller when any of it is the daemon's; else none, as always
        args.delay = DEFAULTS["delay"] if used else 0
        if used:
            used.append(f"delay = {args.delay} samples")
    args._defaults_used = used
    return default_f0


def defaults_note(args: argparse.Namespace) -> str:
    """The text line naming the daemon's defaults a command took ("" if none)."""
    used = getattr(args, "_defaults_used", [])
    return f"\n(controller defaults of mwidth-rtd, gate.h: {', '.join(used)})" if used else ""


def get_controller(args: argparse.Namespace, *, M: float = 0.0, F_max: float = 10.0,
                   default_f0: Optional[float] = None, defaults: bool = False) -> Controller:
    """The one place the options become a Controller: --T, --filter, --n,
    --f0/--w0, --delay (0 where the command has none), M [kg], F_max [N].
    ``defaults``: the options not given take the daemon's (daemon_defaults)."""
    if defaults:
        default_f0 = daemon_defaults(args, default_f0)
    need(args, "T")
    filt = filter_of(args, default_f0)
    return Controller(args.T, filt, getattr(args, "delay", 0), M=M, F_max=F_max)


def with_filter(args: argparse.Namespace, obj: dict[str, Any], ctl: Controller) -> dict[str, Any]:
    """obj with "filter": {"kind", "order", "f0" | "w0" | "sections"} when --filter was given."""
    return {**obj, "filter": ctl.filter.as_dict()} if filter_given(args) else obj


def add_filter(p: argparse.ArgumentParser, g: Any, n: Optional[int]) -> None:
    """--filter in the controller group g; n: the default of --n (applied by
    get_controller; give --n itself no argparse default)."""
    g.add_argument("--filter", type=parse_filter, metavar="KIND", default=None,
                   help=f"low-pass family: {', '.join(FILTER_KINDS)} or sos:FILE (default cascade, the "
                        "paper's n first-order sections, eq. 3; butter, bessel: scipy's digital designs "
                        "of order --n at cut-off --f0/--w0; sos:FILE: rows b0 b1 b2 a0 a1 a2, one "
                        "section a line, whitespace or comma separated, # comments, or a .npy/.json "
                        "array of shape (sections, 6); --n, --f0, --w0 then do not apply)")
    p.set_defaults(_n_default=n)


# ---- the renderer (Z-Width, renderer.h) -----------------------------------

RENDERER_OPTIONS = ("renderer", "K", "B", "Kc", "Bc", "vary")


def add_renderer(p: argparse.ArgumentParser, *, vary: bool, M: bool) -> None:
    """--renderer direct|indirect, --K, --B (direct), --Kc, --Bc (indirect),
    --M where the command has none yet (the proxy mass with indirect), and
    --vary K|B|M where the command computes a range."""
    g = p.add_argument_group("renderer (Z-Width; without these options: the mass renderer of eq. 4)")
    g.add_argument("--renderer", choices=("direct", "indirect"), default=None,
                   help="direct: F = K x_q + B (1 - z^-1)/T x_q + M H D x_q (default); indirect: a "
                        "virtual coupling --Kc, --Bc to a proxy of mass --M, semi-implicit Euler")
    g.add_argument("--K", type=Num(-1e9, 1e9, "N/m"), metavar="N_PER_M",
                   help="direct: virtual spring on x_q [N/m], -1e9..1e9 (default 0)")
    g.add_argument("--B", type=Num(-1e9, 1e9, "N*s/m"), metavar="NS_PER_M",
                   help="direct: virtual damper on the backward difference [N*s/m], -1e9..1e9 (default 0)")
    if M:
        g.add_argument("--M", type=Num(**VMASS), metavar="KG",
                       help="direct: virtual mass [kg], -1e3..1e3 (default 0); indirect: the proxy mass [kg] > 0")
    g.add_argument("--Kc", type=positive("N/m", 1e9), metavar="N_PER_M",
                   help="indirect: coupling stiffness [N/m], (0, 1e9]")
    g.add_argument("--Bc", type=nonneg("N*s/m", 1e9), metavar="NS_PER_M",
                   help="indirect: coupling damping [N*s/m], 0..1e9 (default 0)")
    if vary:
        g.add_argument("--vary", choices=("K", "B", "M"),
                       help="the parameter whose range is computed, the others fixed: K, B or M "
                            "(indirect: Kc, Bc or the proxy mass); default M")


def renderer_given(args: argparse.Namespace) -> bool:
    """Any renderer option given: the command answers for the renderer."""
    return any(getattr(args, k, None) is not None for k in RENDERER_OPTIONS)


def get_renderer(args: argparse.Namespace) -> Renderer:
    """The one place the renderer options become a Renderer."""
    M = getattr(args, "M", None)
    if args.renderer == "indirect":
        if args.K is not None or args.B is not None:
            raise UsageError("--K and --B are the direct renderer's; --renderer indirect takes --Kc, --Bc")
        need(args, "M", "Kc")
        if not M > 0.0:
            raise UsageError(f"--M is the proxy mass with --renderer indirect: must be > 0 kg, got {M:g}")
        return Renderer.indirect(M, args.Kc, args.Bc if args.Bc is not None else 0.0)
    if args.Kc is not None or args.Bc is not None:
        raise UsageError("--Kc and --Bc are the indirect renderer's: give --renderer indirect")
    return Renderer.direct(args.K or 0.0, args.B or 0.0, M or 0.0)


def refuse_continuous(args: argparse.Namespace) -> None:
    """The renderer options analyse the discrete loop (eq. 22) only."""
    if getattr(args, "model", None) == "continuous":
        raise UsageError("--model continuous is the mass renderer's; the renderer options use the "
                         "discrete loop (eq. 22: sampled law + ZOH)")


def range_text(r: Any, unit: str) -> str:
    lo = "-inf" if r.min == -math.inf else f"{r.min:.6g}"
    hi = "inf" if r.max == math.inf else f"{r.max:.6g}"
    return f"{lo} {unit} < {r.vary} < {hi} {unit}"


VARY_UNIT = {"K": "N/m", "Kc": "N/m", "B": "N*s/m", "Bc": "N*s/m", "M": "kg", "Mp": "kg"}


def need(args: argparse.Namespace, *names: str) -> None:
    missing = [f"--{n}" for n in names if getattr(args, n, None) is None]
    if missing:
        raise UsageError(f"{', '.join(missing)} {'is' if len(missing) == 1 else 'are'} required")


def cutoff_kw(args: argparse.Namespace, required: bool = True) -> dict[str, float]:
    if args.f0 is not None:
        return {"f0": args.f0}
    if args.w0 is not None:
        return {"w0": args.w0}
    if required and getattr(args, "n", 1) != 0:
        raise UsageError("one of --f0 HZ or --w0 RAD_S is required (0 < f0 < 1/(2T))")
    return {}


def device_params(args: argparse.Namespace) -> tuple[str, ...]:
    """The device parameters this subcommand defines (m, b and maybe c, delta)."""
    return tuple(k for k in ("m", "b", "c", "delta") if hasattr(args, k))


def device_name(args: argparse.Namespace, default: Optional[str] = None) -> str:
    """The preset's name, or "custom" when any parameter is given by value."""
    given = [k for k in device_params(args) if getattr(args, k) is not None]
    if given:
        return "custom"
    return args.device if args.device is not None else (default or "custom")


def get_device(args: argparse.Namespace, default: Optional[str] = None,
               uses: Optional[tuple[str, ...]] = None) -> Device:
    """The device of --device NAME (explicit parameters replace the preset's), or of
    every parameter given by value; ``default`` is used only when none is given.
    A parameter is never taken from a preset the user did not name. ``uses``:
    the parameters the command's answer depends on (the others need not be
    given without --device: m = 1 kg, b = 0, c = 0 then, which do not enter)."""
    keys = device_params(args) if uses is None else uses
    given = {k: getattr(args, k) for k in keys if getattr(args, k) is not None}
    name = args.device if args.device is not None else (default if not given else None)
    base = None
    if name is not None:
        try:
            base = device(name)
        except ValueError as e:
            raise UsageError(f"--device: {e}") from None
    else:
        missing = [f"--{k}" for k in keys if k not in given]
        if missing:
            raise UsageError(f"{', '.join(missing)} {'is' if len(missing) == 1 else 'are'} required "
                             f"with {', '.join('--' + k for k in given) or 'no --device'} "
                             f"(or give --device NAME: {', '.join(device_names())})")
    given = {k: getattr(args, k) for k in device_params(args) if getattr(args, k) is not None}
    vals = {k: given.get(k, getattr(base, k) if base else None) for k in ("m", "b", "c", "delta")}
    if vals["m"] is None or vals["b"] is None:      # not used by this command (``uses``)
        vals["m"] = 1.0 if vals["m"] is None else vals["m"]
        vals["b"] = 0.0 if vals["b"] is None else vals["b"]
    d = Device(vals["m"], vals["b"], vals["c"] if vals["c"] is not None else 0.0,
               vals["delta"] if vals["delta"] is not None else 52.5e-6)
    d.to_c()   # range check in C
    return d


def get_env(args: argparse.Namespace) -> Environment:
    base = Environment()
    if getattr(args, "env", None):
        base = env_value(args.env)
    e = Environment(*(getattr(args, k) if getattr(args, k, None) is not None else getattr(base, k)
                      for k in ("me", "be", "ke")))
    e.to_c()
    return e


# library parameter names that differ from the option that sets them
OPTION_OF = {"F_act_max": "--F-max", "F_max": "--F-max", "M_limit": "--limit", "M_step": "--step",
             "area": "--impulse", "f_smooth": "--smooth", "v_min": "--v-min", "t_start": "--t-start",
             "x_max": "--x-max", "f_start": "--chirp F_START", "f_end": "--chirp F_END",
             "amplitude": "--chirp AMPLITUDE"}
_FIELD_MSG = re.compile(r"^(?:[\w .-]+: )*(\w+)( must .*|: .*)$")


def option_message(msg: str, parser_options: set[str], aliases: Optional[dict[str, str]] = None) -> str:
    """'device: m must be in [..] kg, got 0' -> '--m must be in [..] kg, got 0' when
    the field is set by an option of this subcommand; otherwise unchanged."""
    m = _FIELD_MSG.match(msg)
    if not m:
        return msg
    field, rest = m.groups()
    opt = (aliases or {}).get(field) or OPTION_OF.get(field) or f"--{field}"
    if opt.split()[0] not in parser_options:
        return msg
    return opt + rest


def jsonable(v: Any) -> Any:
    """JSON-ready: inf/nan -> None (JSON null: unbounded), numpy scalars -> Python,
    -0.0 -> 0.0."""
    if isinstance(v, dict):
        return {k: jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        v = v.item()
    if isinstance(v, float):
        if not math.isfinite(v):
            return None
        if v == 0.0:
            return 0.0
    return v



def emit(args: argparse.Namespace, obj: dict[str, Any], text: str) -> None:
    if args.json:
        json.dump({"schema": SCHEMA, **jsonable(obj)}, sys.stdout)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(text.rstrip("\n") + defaults_note(args) + "\n")
