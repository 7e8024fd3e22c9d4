# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth passivity``: the passive virtual-mass range and M-Width (Sec. III)."""
from __future__ import annotations

import argparse

from ..passivity import passivity_bounds
from ..presets import Device
from ._common import (VARY_UNIT, add_controller, add_device, add_json, add_renderer, emit, get_controller,
                      get_device, get_renderer, range_text, renderer_given, with_filter)

ORDER = 25


def register(sub) -> None:
    p = sub.add_parser("passivity", help="passive virtual mass range and M-Width, eq. (11)",
                       description="Passive range of virtual mass of the uncoupled robot with damping b "
                                   "(Colgate & Schenkel's condition, eq. 11; n = 0: eqs. 12-13) and the "
                                   "M-Width M_max - M_min, at the actuator delay --delay. Only the "
                                   "device's damping b enters (--device NAME or --b).")
    add_device(p)
    add_controller(p, daemon=True)
    add_renderer(p, vary=True, M=True)
    add_json(p, '"M_min", "M_max", "m_width" [kg], "filter" (with --filter): {"kind", "order", '
                '"f0" [Hz] | "w0" [rad/s] | "sections"}; with a renderer option: "vary", "min", "max" '
                '(the passive range of the varied parameter in its unit; null: unbounded), "omega_min", '
                '"omega_max" [rad/s], "given_ok", "renderer"')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    dev = get_device(args, uses=("b",))
    b = Device(1.0, dev.b)                               # the device's mass does not enter eq. 11
    ctl = get_controller(args, defaults=True)
    if renderer_given(args):
        r = get_renderer(args)
        res = passivity_bounds(b, ctl.with_renderer(r), vary=args.vary or "M")
        emit(args, with_filter(args, {**res.as_dict(), "renderer": r.as_dict()}, ctl),
             f"passive ({r.kind} renderer, eq. 11 with C(z)): {range_text(res, VARY_UNIT[res.vary])}")
        return 0
    r = passivity_bounds(b, ctl)
    emit(args, with_filter(args, r.as_dict(), ctl),
         f"passive virtual mass: {r.M_min:.6g} kg < M < {r.M_max:.6g} kg\nM-Width = {r.m_width:.6g} kg")
    return 0
