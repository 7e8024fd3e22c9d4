# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth passivity``: the passive virtual-mass range and M-Width (Sec. III)."""
from __future__ import annotations

import argparse

from ..passivity import passivity_bounds
from ..presets import Device
from ._common import (VARY_UNIT, add_controller, add_json, add_renderer, emit, get_controller, get_renderer,
                      need, nonneg, range_text, renderer_given, with_filter)

ORDER = 25


def register(sub) -> None:
    p = sub.add_parser("passivity", help="passive virtual mass range and M-Width, eq. (11)",
                       description="Passive range of virtual mass of the uncoupled robot with damping b "
                                   "(Colgate & Schenkel's condition, eq. 11; n = 0: eqs. 12-13) and the "
                                   "M-Width M_max - M_min.")
    p.add_argument("--b", type=nonneg("N*s/m"), metavar="NS_PER_M", help="device damping [N*s/m] >= 0")
    add_controller(p, delay=False)
    add_renderer(p, vary=True, M=True)
    add_json(p, '"M_min", "M_max", "m_width" [kg], "filter" (with --filter): {"kind", "order", '
                '"f0" [Hz] | "w0" [rad/s] | "sections"}; with a renderer option: "vary", "min", "max" '
                '(the passive range of the varied parameter in its unit; null: unbounded), "omega_min", '
                '"omega_max" [rad/s], "given_ok", "renderer"')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    need(args, "b")
    ctl = get_controller(args)
    if renderer_given(args):
        r = get_renderer(args)
        res = passivity_bounds(Device(1.0, args.b), ctl.with_renderer(r), vary=args.vary or "M")
        emit(args, with_filter(args, {**res.as_dict(), "renderer": r.as_dict()}, ctl),
             f"passive ({r.kind} renderer, eq. 11 with C(z)): {range_text(res, VARY_UNIT[res.vary])}")
        return 0
    r = passivity_bounds(Device(1.0, args.b), ctl)       # the device's mass does not enter eq. 11
    emit(args, with_filter(args, r.as_dict(), ctl),
         f"passive virtual mass: {r.M_min:.6g} kg < M < {r.M_max:.6g} kg\nM-Width = {r.m_width:.6g} kg")
    return 0
