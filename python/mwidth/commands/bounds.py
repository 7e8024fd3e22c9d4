# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth bounds``: the stable virtual-mass range (M_min, M_max), eq. (21)."""
from __future__ import annotations

import argparse

from ..controller import Controller
from ..presets import Device, Environment
from ..stability import stability_bounds
from ._common import (VARY_UNIT, add_controller, add_device, add_env, add_json, add_renderer, emit,
                      get_controller, get_device, get_env, get_renderer, range_text, refuse_continuous,
                      renderer_given, with_filter)

ORDER = 20


def add_model(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", choices=("discrete", "continuous"), default="discrete",
                   help="loop model: discrete (eq. 22, exact ZOH; default) or continuous (eq. 15)")


def loop_values(args: argparse.Namespace, M: float = 0.0) -> tuple[Device, Controller, Environment]:
    """(device, controller, environment) from the options; M [kg] the controller's mass."""
    ctl = get_controller(args, M=M, defaults=True)
    return get_device(args), ctl, get_env(args)


def register(sub) -> None:
    p = sub.add_parser("bounds", help="stable virtual mass range, eq. (21)",
                       description="The range (M_min, M_max) of virtual mass for which the loop of "
                                   "eq. (22) (or eq. 15, --model continuous) is stable, and the "
                                   "phase-crossover frequencies omega* that limit it.")
    add_device(p)
    add_env(p)
    add_controller(p, daemon=True)
    add_model(p)
    add_renderer(p, vary=True, M=True)
    add_json(p, '"M_min", "M_max" [kg], "omega_star_pos", "omega_star_neg" [rad/s], "model", '
                '"filter" (with --filter): {"kind", "order", "f0" [Hz] | "w0" [rad/s] | "sections"}; '
                'with a renderer option: "vary", "min", "max" (the stable range of the varied parameter '
                'around its given value, in its unit; null: unbounded), "omega_min", "omega_max" [rad/s], '
                '"given_ok", "renderer", "model" (discrete), and for --vary M of the direct renderer with '
                'K = B = 0 also "M_min", "M_max" as without the options')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if renderer_given(args):
        return run_renderer(args)
    dev, ctl, env = loop_values(args)
    r = stability_bounds(dev, ctl, env, model=args.model)
    emit(args, with_filter(args, r.as_dict(), ctl),
         f"stable virtual mass ({r.model} model): {r.M_min:.6g} kg < M < {r.M_max:.6g} kg\n"
         f"omega* = {r.omega_star_neg:.6g} rad/s (M_min), {r.omega_star_pos:.6g} rad/s (M_max)")
    return 0


def run_renderer(args: argparse.Namespace) -> int:
    refuse_continuous(args)
    dev, ctl, env = loop_values(args)
    r = get_renderer(args)
    vary = args.vary or "M"
    res = stability_bounds(dev, ctl.with_renderer(r), env, vary=vary)
    out = {**res.as_dict(), "renderer": r.as_dict(), "model": "discrete"}
    if r.kind == "direct" and r.K == 0.0 and r.B == 0.0 and vary == "M":
        out.update(M_min=res.min, M_max=res.max, omega_star_neg=res.omega_min, omega_star_pos=res.omega_max)
    text = (f"stable ({r.kind} renderer, discrete model): {range_text(res, VARY_UNIT[res.vary])}"
            + ("" if res.given_ok else f"\nthe given {res.vary} = {r.value(vary):g} is not inside"))
    emit(args, with_filter(args, out, ctl), text)
    return 0
