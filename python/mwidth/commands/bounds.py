# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth bounds``: the stable virtual-mass range (M_min, M_max), eq. (21)."""
from __future__ import annotations

import argparse
from typing import Any

from ..stability import stability_bounds
from ._common import add_controller, add_device, add_env, add_json, cutoff_kw, emit, get_device, get_env, need

ORDER = 20


def add_model(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", choices=("discrete", "continuous"), default="discrete",
                   help="loop model: discrete (eq. 22, exact ZOH; default) or continuous (eq. 15)")


def loop_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """Device, environment and controller keyword arguments from the options."""
    need(args, "T", "n")
    dev, env = get_device(args), get_env(args)
    return dict(m=dev.m, b=dev.b, me=env.me, be=env.be, ke=env.ke, T=args.T, n=args.n,
                delay=args.delay, **cutoff_kw(args))


def register(sub) -> None:
    p = sub.add_parser("bounds", help="stable virtual mass range, eq. (21)",
                       description="The range (M_min, M_max) of virtual mass for which the loop of "
                                   "eq. (22) (or eq. 15, --model continuous) is stable, and the "
                                   "phase-crossover frequencies omega* that limit it.")
    add_device(p)
    add_env(p)
    add_controller(p)
    add_model(p)
    add_json(p, '"M_min", "M_max" [kg], "omega_star_pos", "omega_star_neg" [rad/s], "model"')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    kw = loop_kwargs(args)
    r = stability_bounds(model=args.model, **kw)
    emit(args, r.as_dict(),
         f"stable virtual mass ({r.model} model): {r.M_min:.6g} kg < M < {r.M_max:.6g} kg\n"
         f"omega* = {r.omega_star_neg:.6g} rad/s (M_min), {r.omega_star_pos:.6g} rad/s (M_max)")
    return 0
