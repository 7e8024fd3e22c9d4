# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth noise``: the quantization noise-free mass bound of eq. (37)."""
from __future__ import annotations

import argparse

from ..norm import l1_norm, noise, noise_free_mass
from ..presets import Device
from ._common import (add_controller, add_device, add_json, add_renderer, emit, get_controller, get_device,
                      get_renderer, renderer_given, with_filter)

ORDER = 30


def register(sub) -> None:
    p = sub.add_parser("noise", help="noise-free virtual mass bound, eq. (37)",
                       description="|M| <= 2c / (delta ||D H^n||_1): the largest virtual mass whose "
                                   "quantization noise energy Coulomb friction c dissipates (eq. 37). "
                                   "Only the device's c and delta enter (--device NAME or --c, --delta).")
    add_device(p, friction=True)
    add_controller(p, delay=False, daemon=True)
    add_renderer(p, vary=False, M=True)
    add_json(p, '"l1_norm" [1/s^2], "M_max" [kg], "filter" (with --filter): {"kind", "order", '
                '"f0" [Hz] | "w0" [rad/s] | "sections"}; with a renderer option: "l1" (||C||_1 [N/m]), '
                '"tail" [N/m], "quantization_force" ((delta/2)(l1 + tail) [N]), "c" [N], "noise_free", '
                '"margin" [N], "renderer"')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    dev = get_device(args, uses=("c", "delta"))
    cd = Device(1.0, 0.0, dev.c, dev.delta)              # only c and delta enter eq. 37
    ctl = get_controller(args, defaults=True)
    if renderer_given(args):
        r = get_renderer(args)
        res = noise(cd, ctl.with_renderer(r))
        emit(args, with_filter(args, {**res.as_dict(), "renderer": r.as_dict()}, ctl),
             f"||C||_1 = {res.l1:.6g} N/m; quantization force (delta/2) ||C||_1 = {res.force:.6g} N "
             f"{'<=' if res.noise_free else '>'} c = {cd.c:g} N: "
             f"{'noise-free' if res.noise_free else 'NOT noise-free'} (eqs. 34-37 with C(z))")
        return 0
    l1 = l1_norm(ctl)
    M = noise_free_mass(cd, ctl)
    emit(args, with_filter(args, {"l1_norm": l1, "M_max": M}, ctl),
         f"||D H^{args.n}||_1 = {l1:.6g} 1/s^2\nnoise-free |M| <= {M:.6g} kg (eq. 37)")
    return 0
