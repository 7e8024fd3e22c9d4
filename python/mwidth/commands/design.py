# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth design``: the filter family, order and cut-off with the widest
accurate band for a virtual mass M, stable in every environment, free of
quantization noise, robust to parameter uncertainty (python/mwidth/design.py)."""
from __future__ import annotations

import argparse
import math

from ..design import FAMILIES, Design, convergence, design
from ._common import (DELAY, IMAGE_SUFFIXES, PERIOD, VMASS, Num, OutPath, UsageError, add_device,
                      add_json, device_name, emit, env_value, get_device, need, write_error)

ORDER = 45

PROBLEM = (
    "Over filter family, order and cut-off f0, maximise the accurate band: the highest frequency f "
    "such that at every frequency up to f the effective mass Im Z/w of the rendered impedance "
    "(eq. 40, continuous model, device alone) is within --tolerance of m + M; subject to M inside "
    "the stable range of every --env with the relative --margin, (1-margin) M_min < M < "
    "(1-margin) M_max (discrete model, eq. 22, with --delay); |M| <= (1-noise_margin) times the "
    "noise-free bound 2c/(delta ||D H||_1) (eq. 37 for the filter; --noise-margin defaults to "
    "--margin); and, for M < 0 with --passive-below HZ, "
    "passivity (eq. 11) below that frequency. With --uncertainty u every m, b, c of the device and "
    "me, be, ke of each environment ranges over +-u (delta exact): the constraints hold at the "
    "worst case over the box's vertices plus sampled interior points (reported), and the band is "
    "the worst case too. Search: eq. 37's cut-off edge by a secant, the stable edges bisected "
    "(1e-4 in f0) after one threaded grid call per family over --points log-spaced cut-offs in "
    "[0.5 Hz, 0.45/T] (0.5 Hz raised to the law's lowest cut-off 1.01e-4/(2 pi T), or lowered to "
    "0.45/T / 100, where T asks for it), the band sampled and refined by golden section. Nothing feasible: "
    "\"feasible\": false with the nearest feasible M and the blocking constraint (exit 0).")


def _list(s: str) -> list[str]:
    return [x.strip() for x in s.split(",") if x.strip()]


def parse_orders(s: str) -> tuple[int, ...]:
    """'1-4', '2', '1,3,5': filter orders in 1..8."""
    out: list[int] = []
    try:
        for part in _list(s):
            if "-" in part:
                a, b = part.split("-", 1)
                lo, hi = int(a), int(b)
                if lo > hi:
                    raise ValueError
                out += range(lo, hi + 1)
            else:
                out.append(int(part))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be orders in 1..8 as a range or list (1-4, 1,2,3), "
                                         f"got {s!r}") from None
    if not out or any(not 1 <= o <= 8 for o in out):
        raise argparse.ArgumentTypeError(f"must be orders in 1..8 as a range or list (1-4, 1,2,3), got {s!r}")
    return tuple(sorted(set(out)))


parse_orders.__name__ = "orders"


def parse_families(s: str) -> tuple[str, ...]:
    fams = _list(s)
    if not fams or any(f not in FAMILIES for f in fams):
        raise argparse.ArgumentTypeError(f"must be a comma-separated list out of {', '.join(FAMILIES)}, "
                                         f"got {s!r}")
    return tuple(dict.fromkeys(fams))


parse_families.__name__ = "families"


def parse_envs(s: str) -> list[str]:
    names = _list(s)
    if not names:
        raise argparse.ArgumentTypeError("must list at least one environment (preset names and/or "
                                         "ME:BE:KE), got ''")
    for n in names:
        env_value(n)
    return names


parse_envs.__name__ = "environment list"


def register(sub) -> None:
    p = sub.add_parser("design", help="the filter with the widest accurate band for a virtual mass",
                       description="The three-way trade-off (stability, noise, accuracy) solved. "
                                   + PROBLEM)
    add_device(p, friction=True, delta=True)
    p.add_argument("--env", type=parse_envs, metavar="LIST",
                   help="comma-separated environments the design must be stable in: presets "
                        "(none, soft, medium, rigid) and/or ME:BE:KE [kg:N*s/m:N/m]")
    p.add_argument("--M", type=Num(**VMASS), metavar="KG", help="virtual mass to render [kg], -1e3..1e3")
    p.add_argument("--tolerance", type=Num(0.0, 1.0, lo_open=True, hi_open=True), default=0.1,
                   metavar="FRAC", help="relative effective-mass error allowed, (0, 1) (default 0.1)")
    p.add_argument("--families", type=parse_families, default=FAMILIES, metavar="LIST",
                   help="filter families to search, out of cascade,butter,bessel (default all three)")
    p.add_argument("--orders", type=parse_orders, default=(1, 2, 3, 4), metavar="RANGE",
                   help="filter orders to search, in 1..8: 1-4 (default) or a list 1,2,3")
    p.add_argument("--T", type=Num(**PERIOD), default=1e-3, metavar="S",
                   help="sample period [s], 1e-6..1 (default 1e-3)")
    p.add_argument("--delay", type=Num(**DELAY), default=1, metavar="N",
                   help="loop delay k of eq. 22 [samples], 0..16 (default 1, as the daemon's gate)")
    p.add_argument("--margin", type=Num(0.0, 0.99), default=0.1, metavar="FRAC",
                   help="relative stability margin on M, 0..0.99 (default 0.1, as the daemon's gate)")
    p.add_argument("--noise-margin", type=Num(0.0, 0.99), default=None, metavar="FRAC",
                   help="relative margin on the noise-free bound: |M| <= (1 - FRAC) * eq. 37, 0..0.99 "
                        "(default: --margin), for an error in the identified friction c")
    p.add_argument("--uncertainty", type=Num(0.0, 0.9), default=0.0, metavar="FRAC",
                   help="relative uncertainty of m, b, c, me, be, ke, 0..0.9 (default 0)")
    p.add_argument("--passive-below", type=Num(0.0, math.inf, "Hz", lo_open=True), metavar="HZ",
                   dest="passive_below",
                   help="for M < 0: require passivity (eq. 11) below this frequency [Hz]")
    p.add_argument("--points", type=Num(4, 10000, integer=True), default=256, metavar="N",
                   help="f0 grid points per family and order (default 256); the edges are bisected")
    p.add_argument("--convergence", action="store_true",
                   help="also solve with the grid step halved and report how far the answer moved")
    p.add_argument("--png", metavar="FILE", type=OutPath(IMAGE_SUFFIXES),
                   help="draw the Pareto front (band against noise-free and stability margin) "
                        "with the chosen design (needs matplotlib: mwidth[plot])")
    p.add_argument("--ini", metavar="FILE", type=OutPath((".ini", ".conf")),
                   help="write the daemon configuration of the best design (mwidth-rtd -c FILE)")
    p.add_argument("--workspace", type=Num(1e-4, 100), metavar="M",
                   help="the device's workspace half-width [m], 1e-4..100, written as device.workspace_m "
                        "with --ini (needed for a custom device; a preset has its own)")
    add_json(p, '"feasible", "best": {"filter": {"kind", "order", "f0" [Hz]}, "band_hz", '
                '"M_allowed" [kg, kg], "noise_free_M" [kg], "active_constraint", "slack"}, '
                '"pareto": [...], "nearest_feasible_M" [kg], "blocking_constraint", "worst_point", '
                '"resolution", "convergence"')
    p.set_defaults(func=run)


def _solve(args: argparse.Namespace, points: int) -> Design:
    dev = get_device(args)
    envs = [env_value(n) for n in args.env]
    names = [n if ":" not in n else None for n in args.env]
    if args.passive_below is not None and args.passive_below > 0.5 / args.T:
        raise UsageError(f"--passive-below must be in (0, {0.5 / args.T:g}] Hz (below 1/(2T)), "
                         f"got {args.passive_below:g}")
    return design(dev, envs, args.M, tolerance=args.tolerance, families=args.families,
                  orders=args.orders, T=args.T, delay=int(args.delay), margin=args.margin,
                  noise_margin=args.noise_margin,
                  uncertainty=args.uncertainty, passive_below=args.passive_below, points=int(points),
                  env_names=names)


def run(args: argparse.Namespace) -> int:
    need(args, "env", "M")
    if args.png:
        from ..figures import require_matplotlib
        require_matplotlib()          # refuse before computing
    d = _solve(args, args.points)
    out = d.as_dict()
    if args.convergence:
        out["convergence"] = convergence(d, _solve(args, 2 * args.points - 1))
    if args.png:
        from ..figures import write_through
        from ..figures.design_front import draw
        try:
            write_through(args.png, lambda path: draw(d, path))
        except OSError as e:
            raise write_error("--png", args.png, e) from None
        out["png"] = args.png
    if args.ini:
        if d.best is None:
            raise UsageError(f"--ini: no feasible design for M = {d.M:g} kg to configure "
                             f"(nearest feasible M = {d.nearest_M:.6g} kg)")
        name = device_name(args)
        if name == "custom" and args.workspace is None:
            raise UsageError("--workspace must be given with --ini for a custom device: mwidth-rtd needs its "
                             "workspace half-width (device.workspace_m), in [0.0001, 100] m")
        try:
            with open(args.ini, "w") as fh:
                fh.write(d.to_ini(None if name == "custom" else name, workspace_m=args.workspace))
        except OSError as e:
            raise write_error("--ini", args.ini, e) from None
        out["ini"] = args.ini
    if d.best is not None:
        b = d.best
        f = b.filter
        others = ", ".join(f"{k} {v:.3g}" for k, v in b.slack.items() if k != b.active_constraint)
        text = (f"best: {f.kind} order {f.order}, f0 = {f.f0:.6g} Hz: accurate band {b.band_hz:.6g} Hz "
                f"(effective mass within {d.tolerance:g} of m + M = {d.device.m + d.M:.6g} kg)\n"
                f"M allowed (every environment, margin {d.margin:g}): [{b.M_allowed[0]:.6g}, "
                f"{b.M_allowed[1]:.6g}] kg; noise-free |M| <= {b.noise_free_M:.6g} kg (eq. 37; with the "
                f"noise margin {d.noise_margin:g}: |M| <= {(1 - d.noise_margin) * b.noise_free_M:.6g} kg)\n"
                f"active constraint: {b.active_constraint}; slack of the others: {others}\n"
                f"Pareto front: {len(d.pareto)} designs")
        if d.uncertainty > 0:
            w = d.worst_point
            st = w["stability"]
            text += (f"\nworst case (+-{d.uncertainty:g}): stability at environment {st['env'] + 1} with "
                     f"m {st['m']:.4g} kg, b {st['b']:.4g} N*s/m, me {st['me']:.4g} kg, be {st['be']:.4g} "
                     f"N*s/m, ke {st['ke']:.4g} N/m; band at m {w['band']['m']:.4g} kg, b "
                     f"{w['band']['b']:.4g} N*s/m; noise at c {w['noise']['c']:.4g} N")
        if "convergence" in out and "band_rel_change" in out["convergence"]:
            c = out["convergence"]
            text += (f"\nhalved grid step ({c['points']} points): band {c['band_hz_half_step']:.6g} Hz, "
                     f"moved {100 * c['band_rel_change']:.3g} %")
    else:
        text = (f"no feasible design for M = {d.M:g} kg: nearest feasible M = {d.nearest_M:.6g} kg, "
                f"blocked by {d.blocking_constraint}")
    emit(args, out, text)
    return 0
