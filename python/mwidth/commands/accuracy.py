# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth accuracy``: effective mass and damping of the rendered impedance, eq. (40)."""
from __future__ import annotations

import argparse
import math

from ..accuracy import closed_loop_impedance, effective_impedance
from ..presets import Device
from ..stability import closed_loop_radius
from ._common import (VMASS, Num, add_controller, add_device, add_env, add_json, add_renderer, emit,
                      get_renderer, refuse_continuous, need, positive, renderer_given, with_filter)
from .bounds import loop_values

ORDER = 40


def register(sub) -> None:
    p = sub.add_parser("accuracy", help="effective mass and damping at a frequency, eq. (40)",
                       description="Closed-loop impedance Z(jw) the operator feels (eq. 40) and its "
                                   "effective mass Im Z / w and effective damping Re Z at --freq.")
    add_device(p)
    add_env(p)
    add_controller(p, daemon=True)
    p.add_argument("--model", choices=("discrete", "continuous"), default=None,
                   help="loop model: continuous (eq. 40, as Sec. VI; default) or discrete (sampled law + "
                        "ZOH; the only one with a renderer option)")
    p.add_argument("--M", type=Num(**VMASS), metavar="KG",
                   help="virtual mass [kg], -1e3..1e3 (the proxy mass with --renderer indirect)")
    add_renderer(p, vary=False, M=False)
    p.add_argument("--freq", type=positive("Hz", 1e6), metavar="HZ", help="operator frequency [Hz], (0, 1e6]")
    add_json(p, '"effective_mass" [kg], "effective_damping" [N*s/m], "model", "stable" (false: the loop '
                'is unstable and the numbers mean nothing), "filter" (with --filter): '
                '{"kind", "order", "f0" [Hz] | "w0" [rad/s] | "sections"}')
    p.set_defaults(func=run)


def _unstable(stable: bool, how: str) -> str:
    """The text's warning: eq. (40) of an unstable loop is a number without a
    meaning (no steady state to feel)."""
    return "" if stable else (f"; the loop is UNSTABLE ({how}): an unstable loop has no effective mass "
                              "or damping, these numbers mean nothing")


def run(args: argparse.Namespace) -> int:
    need(args, "M", "freq")
    w = 2 * math.pi * args.freq
    if renderer_given(args):
        refuse_continuous(args)
        dev, ctl, env = loop_values(args)
        r = get_renderer(args)
        eff = effective_impedance(w, Device(dev.m, dev.b), ctl.with_renderer(r), env)
        EM, ED = float(eff["EM"]), float(eff["ED"])
        rad = closed_loop_radius(Device(dev.m, dev.b), ctl.with_renderer(r), env)
        stable = rad < 1.0
        emit(args, with_filter(args, {"effective_mass": EM, "effective_damping": ED, "model": "discrete",
                                      "renderer": r.as_dict(), "stable": stable}, ctl),
             f"at {args.freq:g} Hz ({r.kind} renderer, discrete model): effective mass {EM:.6g} kg, "
             f"effective damping {ED:.6g} N*s/m" + (" (negative: energy generating)" if ED < 0 else "")
             + _unstable(stable, f"closed-loop pole radius {rad:.6g} >= 1"))
        return 0
    args.model = args.model or "continuous"
    dev, ctl, env = loop_values(args, M=args.M)
    Z = complex(closed_loop_impedance(w, Device(dev.m, dev.b), ctl, env, model=args.model))
    EM, ED = Z.imag / w, Z.real
    # the stability of the loop the model describes: the sampled loop's pole
    # radius (< 1), the continuous one's largest pole real part (< 0 1/s)
    rad = closed_loop_radius(Device(dev.m, dev.b), ctl, env, model=args.model)
    stable = rad < 1.0 if args.model == "discrete" else rad < 0.0
    how = f"closed-loop pole radius {rad:.6g} >= 1" if args.model == "discrete" else \
        f"a closed-loop pole with real part {rad:.6g} 1/s >= 0"
    emit(args, with_filter(args, {"effective_mass": EM, "effective_damping": ED, "model": args.model,
                                  "stable": stable}, ctl),
         f"at {args.freq:g} Hz ({args.model} model): effective mass {EM:.6g} kg, effective damping "
         f"{ED:.6g} N*s/m" + (" (negative: energy generating)" if ED < 0 else "") + _unstable(stable, how))
    return 0
