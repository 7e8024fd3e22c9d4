"""Options shared by the subcommands: device, environment and controller, with
presets; JSON output. Ranges are checked by the C library and reported as
one-line errors naming the option."""
from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any, Optional

from ..presets import Device, Environment, device, device_names, environment, environment_names


class UsageError(Exception):
    """A bad or missing command-line value (exit status 2)."""


def add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print exactly one JSON object (SI units)")


def add_device(p: argparse.ArgumentParser, *, friction: bool = False, required: bool = False) -> None:
    g = p.add_argument_group("device (Sec. II; or --device NAME)")
    g.add_argument("--device", metavar="NAME", help=f"preset: {', '.join(device_names())}")
    g.add_argument("--m", type=float, metavar="KG", help="device mass [kg] > 0")
    g.add_argument("--b", type=float, metavar="NS_PER_M", help="device damping [N*s/m] >= 0")
    if friction:
        g.add_argument("--c", type=float, metavar="N", help="Coulomb friction [N] >= 0")
        g.add_argument("--delta", type=float, metavar="M", help="encoder resolution [m] > 0")
    p.set_defaults(_device_required=required)


def add_env(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("environment (eq. 1; default none, or --env NAME)")
    g.add_argument("--env", metavar="NAME", help=f"preset: {', '.join(environment_names())}")
    g.add_argument("--me", type=float, metavar="KG", help="environment mass [kg] >= 0")
    g.add_argument("--be", type=float, metavar="NS_PER_M", help="environment damping [N*s/m] >= 0")
    g.add_argument("--ke", type=float, metavar="N_PER_M", help="environment stiffness [N/m] >= 0")


def add_controller(p: argparse.ArgumentParser, *, delay: bool = True,
                   T: Optional[float] = None, n: Optional[int] = None) -> None:
    g = p.add_argument_group("controller (eqs. 2-4)")
    g.add_argument("--T", type=float, metavar="S", default=T, help="sample period [s]"
                   + (f" (default {T})" if T is not None else ""))
    g.add_argument("--n", type=int, metavar="N", default=n, help="low-pass filter order 0..8"
                   + (f" (default {n})" if n is not None else ""))
    c = g.add_mutually_exclusive_group()
    c.add_argument("--f0", type=float, metavar="HZ", help="filter cut-off [Hz]")
    c.add_argument("--w0", type=float, metavar="RAD_S", help="filter cut-off [rad/s]")
    if delay:
        g.add_argument("--delay", type=int, default=0, metavar="SAMPLES",
                       help="actuator delay k >= 0 in samples (default 0)")


def need(args: argparse.Namespace, *names: str) -> None:
    for n in names:
        if getattr(args, n, None) is None:
            raise UsageError(f"--{n} is required")


def cutoff_kw(args: argparse.Namespace, required: bool = True) -> dict[str, float]:
    if args.f0 is not None:
        return {"f0": args.f0}
    if args.w0 is not None:
        return {"w0": args.w0}
    if required and getattr(args, "n", 1) != 0:
        raise UsageError("one of --f0 HZ or --w0 RAD_S is required (0 < f0 < 1/(2T))")
    return {}


def get_device(args: argparse.Namespace, default: Optional[str] = None) -> Device:
    base = None
    name = args.device or default
    if name is not None:
        try:
            base = device(name)
        except ValueError as e:
            raise UsageError(f"--device: {e}") from None
    vals: dict[str, Any] = {}
    for k in ("m", "b", "c", "delta"):
        v = getattr(args, k, None)
        vals[k] = v if v is not None else (getattr(base, k) if base else None)
    for k in ("m", "b"):
        if vals[k] is None:
            raise UsageError(f"--{k} (or --device NAME) is required")
    d = Device(vals["m"], vals["b"], vals["c"] if vals["c"] is not None else 0.0,
               vals["delta"] if vals["delta"] is not None else 52.5e-6)
    d.to_c()   # range check in C
    return d


def get_env(args: argparse.Namespace) -> Environment:
    base = Environment()
    if getattr(args, "env", None):
        try:
            base = environment(args.env)
        except ValueError as e:
            raise UsageError(f"--env: {e}") from None
    e = Environment(*(getattr(args, k) if getattr(args, k, None) is not None else getattr(base, k)
                      for k in ("me", "be", "ke")))
    e.to_c()
    return e


def jsonable(v: Any) -> Any:
    """inf/nan -> None (JSON null: unbounded), numpy scalars -> float."""
    if isinstance(v, dict):
        return {k: jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (str, bytes)):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def emit(args: argparse.Namespace, obj: dict[str, Any], text: str) -> None:
    if args.json:
        json.dump(jsonable(obj), sys.stdout)
        sys.stdout.write("\n")
    else:
        sys.stdout.write(text.rstrip("\n") + "\n")
