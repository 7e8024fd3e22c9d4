# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth compare``: one added mass rendered directly (eq. 4) and through a
virtual coupling to a proxy mass, side by side (mwidth.compare)."""
from __future__ import annotations

import argparse
import math
from typing import Any, Optional

from .. import compare as cmp
from ..controller import Controller
from ..filter import Filter
from ..presets import environment_names
from ._common import (DELAY, PERIOD, ORDER_N, VMASS, Num, UsageError, add_device, add_json, emit,
                      env_value, get_device, nonneg, positive)

ORDER = 36
DEFAULT_ENVS = "none,soft,medium,rigid"


def env_list(s: str) -> list[tuple[str, Any]]:
    """--env: a comma-separated list of presets or ME:BE:KE."""
    items = [x.strip() for x in s.split(",")]
    if not items or any(not x for x in items):
        raise argparse.ArgumentTypeError(f"must be a comma-separated list of presets "
                                         f"({', '.join(environment_names())}) or ME:BE:KE, got {s!r}")
    return [(x, env_value(x)) for x in items]


env_list.__name__ = "environment list"

RULE = ("Coupling rule (without --Kc/--Bc): Bc = f b for the f in 0.05, 0.10, .., 0.95 whose passive Kc "
        "limit (eq. 11 with the coupling's C(z), the delay included) is largest, and Kc = (1 - margin) x "
        "that limit; --Bc alone fixes Bc, --Kc alone fixes Kc.")


def register(sub) -> None:
    p = sub.add_parser("compare", help="direct vs. indirect (virtual coupling) rendering of one added mass",
                       description="One added mass rendered by the direct law (M = added mass, eq. 4) and by "
                                   "a virtual coupling Kc, Bc to a proxy mass Mp = added mass (semi-implicit "
                                   "Euler, renderer.h): the stable range over the environments (eq. 21 with "
                                   "C(z), discrete model) and whether the added mass is inside it less the "
                                   "margin, the noise condition (delta/2)||C||_1 <= c, the effective mass and "
                                   "damping of the device alone at 1, 3, 10, 30 Hz (eq. 40), and an impulse "
                                   f"run of the hybrid plant (friction, encoder; {cmp.IMPULSE.area:g} N*s over "
                                   f"{cmp.IMPULSE.width * 1e3:g} ms, {cmp.DURATION:g} s) per environment, "
                                   "classified by the library's detector and watched by the daemon's monitor. " + RULE + " The indirect renderer "
                                   "cannot render an added mass <= 0 (mass compensation): it is reported "
                                   "as not applicable.",
                       epilog=RULE)
    add_device(p, friction=True)
    p.add_argument("--env", type=env_list, default=None, metavar="LIST",
                   help=f"environments, comma-separated presets ({', '.join(environment_names())}) or "
                        f"ME:BE:KE [kg:N*s/m:N/m] (default {DEFAULT_ENVS})")
    p.add_argument("--added-mass", dest="added_mass", type=Num(**VMASS), metavar="KG",
                   help="the mass to add [kg], -1e3..1e3 (required)")
    g = p.add_argument_group("controller (default the daemon's: T = 1 ms, n = 2, f0 = 30 Hz, delay 1)")
    g.add_argument("--T", type=Num(**PERIOD), metavar="S", default=1e-3, help="sample period [s], 1e-6..1")
    g.add_argument("--n", type=Num(**ORDER_N), metavar="N", default=2, help="low-pass order 0..8 (default 2)")
    c = g.add_mutually_exclusive_group()
    c.add_argument("--f0", type=positive("Hz"), metavar="HZ", help="cut-off [Hz] below 1/(2T) (default 30)")
    c.add_argument("--w0", type=positive("rad/s"), metavar="RAD_S", help="cut-off [rad/s] below pi/T")
    g.add_argument("--delay", type=Num(**DELAY), default=1, metavar="SAMPLES",
                   help="actuator delay k in samples, 0..16 (default 1)")
    g.add_argument("--F-max", dest="F_max", type=positive("N"), default=10.0, metavar="N",
                   help="force limit of the simulated runs [N] > 0 (default 10)")
    v = p.add_argument_group("virtual coupling (indirect renderer)")
    v.add_argument("--Kc", type=Num(0.0, 1e9, "N/m", lo_open=True), metavar="N_PER_M",
                   help="coupling stiffness [N/m], (0, 1e9] (default: the rule)")
    v.add_argument("--Bc", type=Num(0.0, 1e9, "N*s/m"), metavar="NS_PER_M",
                   help="coupling damping [N*s/m], 0..1e9 (default: the rule)")
    p.add_argument("--margin", type=Num(0.0, 0.99), default=cmp.MARGIN, metavar="MU",
                   help=f"relative margin on the stable range (as the preflight gate) and on the coupling's "
                        f"passive Kc limit, 0..0.99 (default {cmp.MARGIN:g})")
    p.add_argument("--no-simulate", dest="simulate", action="store_false",
                   help="skip the simulated confirmation")
    add_json(p, '"model", "device", "controller", "envs", "added_mass" [kg], "margin", "direct" and '
                '"indirect": {"applicable", "reason" (if not), "renderer", "stable_range": {"vary", "min", '
                '"max", "allowed_min", "allowed_max" [kg], "stable", "inside", "per_env"}, "noise": {"l1" '
                '[N/m], "quantization_force", "c", "margin" [N], "noise_free"}, "accuracy": {"ideal_mass" '
                '[kg], "accurate_up_to_hz", "at": [{"freq_hz", "effective_mass" [kg], "effective_damping" '
                '[N*s/m], "mass_error"}]}, "simulation": [{"env", "class", "daemon_stop", "bounded", "stable", '
                '"linear_stable", "agrees", "x_peak" [m], "F_peak" [N], "saturated_samples"}]}; direct also '
                '"passive_range"; indirect also "coupling": {"Kc", "Bc", "Kc_passive_limit", "passive", ...}')
    p.set_defaults(func=run, _aliases={"Mp": "--added-mass", "added_mass": "--added-mass", "M": "--added-mass"})


def _controller(args: argparse.Namespace) -> Controller:
    if args.n == 0:
        filt = Filter.cascade(0)
    elif args.w0 is not None:
        filt = Filter.cascade(args.n, w0=args.w0)
    else:
        filt = Filter.cascade(args.n, args.f0 if args.f0 is not None else 30.0)
    return Controller(args.T, filt, args.delay)


def _fmt(x: Optional[float], unit: str = "") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "unbounded" if x is not None and not math.isnan(x) else "-"
    return f"{x:.4g}{unit}"


def _text(r: dict[str, Any]) -> str:
    lines = [f"added mass {r['added_mass']:g} kg on m = {r['device']['m']:g} kg, b = {r['device']['b']:g} N*s/m "
             f"(c = {r['device']['c']:g} N, delta = {r['device']['delta']:g} m); envs {', '.join(r['envs'])}; "
             f"margin {r['margin']:g}; discrete model"]
    for kind in ("direct", "indirect"):
        s = r[kind]
        if not s["applicable"]:
            lines.append(f"{kind}: not applicable: {s['reason']}")
            continue
        st, no, ac = s["stable_range"], s["noise"], s["accuracy"]
        head = f"{kind}:"
        if kind == "indirect":
            c = s["coupling"]
            head += (f" Kc = {c['Kc']:.4g} N/m ({c['Kc_source']}), Bc = {c['Bc']:.4g} N*s/m ({c['Bc_source']}), "
                     f"{'passive' if c['passive'] else 'NOT passive'}")
        lines.append(head)
        lines.append(f"  stable {st['vary']}: {_fmt(st['min'])} .. {_fmt(st['max'])} kg; allowed "
                     f"{_fmt(st['allowed_min'])} .. {_fmt(st['allowed_max'])} kg: "
                     f"{'inside' if st['inside'] else 'OUTSIDE'}")
        if no["margin"] is None:
            lines.append(f"  noise: {no.get('reason', 'not computed')}")
        else:
            lines.append(f"  noise: (delta/2)||C||_1 = {no['quantization_force']:.4g} N vs c = {no['c']:g} N: "
                         f"{'noise-free' if no['noise_free'] else 'NOT noise-free'} (margin {no['margin']:.4g} N)")
        lines.append("  effective mass / damping: " + ", ".join(
            f"{a['freq_hz']:g} Hz {a['effective_mass']:.4g} kg / {a['effective_damping']:.4g} N*s/m"
            for a in ac["at"]) + f" (ideal {ac['ideal_mass']:.4g} kg; within {100 * ac['tolerance']:g} % up to "
            f"{_fmt(ac['accurate_up_to_hz'], ' Hz') if ac['accurate_up_to_hz'] else 'none'})")
        if "simulation" in s:
            lines.append("  simulated: " + ", ".join(
                f"{x['env']} {x['class']}"
                + (f" (the daemon stops it: {x['daemon_stop']})" if x["daemon_stop"] else "")
                + ("" if x["agrees"] else f" (linear: {'stable' if x['linear_stable'] else 'unstable'})")
                for x in s["simulation"]))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    if args.added_mass is None:
        raise UsageError("--added-mass KG is required")
    dev = get_device(args)
    envs = args.env if args.env is not None else env_list(DEFAULT_ENVS)
    r = cmp.compare(dev, envs, args.added_mass, _controller(args), Kc=args.Kc, Bc=args.Bc,
                    margin=args.margin, F_max=args.F_max, simulate_runs=args.simulate)
    emit(args, r, _text(r))
    return 0
