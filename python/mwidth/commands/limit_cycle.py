# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth limit-cycle``: quantization limit cycle by describing function, eqs. (26)-(28)."""
from __future__ import annotations

import argparse
import math

from ..limitcycle import limit_cycle
from ._common import (VMASS, Num, add_controller, add_device, add_env, add_json, add_renderer, emit,
                      get_renderer, refuse_continuous, need, renderer_given, with_filter)
from .bounds import loop_values

ORDER = 35


def register(sub) -> None:
    p = sub.add_parser("limit-cycle", help="quantization limit cycle, eqs. (26)-(28)",
                       description="Whether the quantizer's describing function (eq. 26) predicts a "
                                   "limit cycle Lbar(jw) M N(A) = -1 (eq. 27) for virtual mass M, and "
                                   "its frequency and amplitude (no Coulomb friction, as in eq. 27); every "
                                   "intersection (also on A > 1, where N(A) exceeds 1) with Loeb's verdict. "
                                   "The encoder resolution --delta is the device's.")
    add_device(p, delta=True)
    add_env(p)
    add_controller(p, daemon=True)
    p.add_argument("--model", choices=("discrete", "continuous"), default=None,
                   help="loop model: continuous (eq. 23, as Sec. V-A; default) or discrete (the sampled "
                        "loop, eq. 22: quantizer before the law; closest to the simulated cycles; the only "
                        "one with a renderer option)")
    p.add_argument("--M", type=Num(**VMASS), metavar="KG",
                   help="virtual mass [kg], -1e3..1e3 (the proxy mass with --renderer indirect)")
    add_renderer(p, vary=False, M=False)
    add_json(p, '"limit_cycle" (bool), "frequency_hz" [Hz], "amplitude_m" [m], "model", "intersections": '
                '[{"A" [quantization intervals], "amplitude_m" [m], "frequency_hz" [Hz], "M_i" [kg], '
                '"stable" (bool)}], "filter" (with --filter): {"kind", "order", "f0" [Hz] | "w0" [rad/s] | '
                '"sections"}')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    need(args, "M")
    if renderer_given(args):
        refuse_continuous(args)
        dev, ctl, env = loop_values(args)
        r = get_renderer(args)
        lc = limit_cycle(dev, ctl.with_renderer(r), env)
        text = (f"limit cycle predicted ({r.kind} renderer, discrete model): {lc.frequency_hz:.6g} Hz, "
                f"amplitude {lc.amplitude_m:.6g} m ({lc.A:.4g} quantization intervals)" if lc.limit_cycle else
                f"no limit cycle predicted ({r.kind} renderer, discrete model)"
                + ("" if lc.loop_stable else ": the loop is unstable"))
        omega = 2.0 * math.pi * lc.frequency_hz
        emit(args, with_filter(args, {"exists": lc.limit_cycle, "loop_stable": lc.loop_stable, "A": lc.A,
                                      "amplitude_m": lc.amplitude_m, "omega": omega,
                                      "frequency_hz": lc.frequency_hz, "limit_cycle": lc.limit_cycle,
                                      "model": "discrete", "renderer": r.as_dict()}, ctl), text)
        return 0
    args.model = args.model or "continuous"
    dev, ctl, env = loop_values(args, M=args.M)
    r = limit_cycle(dev, ctl, env, model=args.model)
    if r.limit_cycle:
        text = (f"limit cycle predicted ({r.model} model): {r.frequency_hz:.6g} Hz, amplitude "
                f"{r.amplitude_m:.6g} m ({r.A:.4g} quantization intervals)")
    else:
        text = f"no stable limit cycle predicted ({r.model} model)" + (
            "" if r.loop_stable or args.M == 0 else ": M is outside the stable range (the loop diverges)")
    if r.intersections:
        text += "\nevery solution of eq. 27 (A <= 20 intervals; Loeb's criterion):"
        for x in r.intersections:
            text += (f"\n  {x.frequency_hz:10.4g} Hz  A = {x.A:8.4g} ({x.amplitude_m:.4g} m)  "
                     f"M_i = {x.M_i:.4g} kg  {'stable' if x.stable else 'unstable'}")
    emit(args, with_filter(args, r.as_dict(), ctl), text)
    return 0
