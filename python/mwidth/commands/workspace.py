# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth workspace``: the multi-DOF workspace map (mdof.h, mw_mdof_map):
over a grid of configurations of a built-in n-DOF device, the stable,
passive (eq. 11) and noise-free (eq. 37) ranges of the Cartesian virtual mass
M_v = mu I, their intersection (the guaranteed range), the unstable mode's
direction, and the weakest configuration."""
from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from ..figures import require_matplotlib, write_through
from ..mdof import workspace_map
from ..mdof_devices import MDOF_DEVICES, mdof_device
from ._common import (IMAGE_SUFFIXES, Num, OutPath, add_controller, add_env, add_json, emit, get_controller,
                      get_env, with_filter, write_error)

ORDER = 90
DEFAULT_F0 = 25.0


def register(sub) -> None:
    p = sub.add_parser("workspace", help="multi-DOF workspace map of the virtual-mass range",
                       description="Over a grid x grid lattice of configurations of an n-DOF device "
                                   "(the pantograph's two motor angles; the Phantom's q2, q3 at q1 = 0, "
                                   "the y-z slice), the range of mu for M_v = mu I that is stable "
                                   "(characteristic loci), passive (eq. 11, MIMO) and noise-free "
                                   "(eq. 37 per joint), their intersection, and the weakest configuration.")
    p.add_argument("--device", choices=sorted(MDOF_DEVICES), default="pantograph",
                   help="built-in n-DOF device (default pantograph)")
    p.add_argument("--grid", type=Num(2, 400, "points per side", integer=True), default=50, metavar="N",
                   help="configurations per side of the lattice, 2..400 (default 50)")
    p.add_argument("--points", type=Num(0, 65536, "frequencies", integer=True), default=2048, metavar="K",
                   help="frequencies of the loci scan: 0 (4096, the single analysis bit for bit) or "
                        "64..65536 (default 2048; fewer is faster and may miss crossings: 512 missed 8 %% "
                        "of M_max on the pantograph under butter n = 3, 2 samples of delay)")
    p.add_argument("--threads", type=Num(0, 256, "", integer=True), default=0, metavar="K",
                   help="threads, 0: one per core (default 0)")
    p.add_argument("--png", metavar="FILE", type=OutPath(IMAGE_SUFFIXES), default=None,
                   help="write the map figure (needs mwidth[plot])")
    add_env(p)
    add_controller(p, T=1e-3, n=2)
    add_json(p, '"device", "grid", "points", "threads", "seconds", "configurations", "valid", '
                '"joints" (the two gridded joints), "weakest": {"index", "q" [rad], "x" [m], "G_min", '
                '"G_max", "M_min", "M_max", "P_min", "P_max", "noise_free" [kg], "noise_joint", "u" (the '
                'unstable mode), "u_least" (the rank-one direction of least margin), "M_least" [kg] (its M_max)}, '
                '"range": {"M_max", "G_max": [min, max] over the valid configurations [kg]}, '
                '"map": {"q" [rad], "x" [m], "M_min", "M_max", "P_min", "P_max", "noise_free", "G_min", '
                '"G_max" [kg], "noise_joint", "u"} (row-major lists, null where invalid), '
                '"env", "controller", "png" (path or null)')
    p.set_defaults(func=run)


def _lst(a: np.ndarray) -> Any:
    return a.tolist()


def run(args: argparse.Namespace) -> int:
    if args.points != 0 and args.points < 64:
        from ._common import UsageError
        raise UsageError(f"--points must be 0 or in [64, 65536] frequencies, got {args.points}")
    if args.png:
        require_matplotlib()
    ctl = get_controller(args, default_f0=DEFAULT_F0)
    env = get_env(args)
    dev = mdof_device(args.device)
    w = workspace_map(dev, ctl, env, grid=args.grid, points=args.points, threads=args.threads)
    ok = w.valid
    wk = w.weakest
    out: dict[str, Any] = {
        "device": dev.name, "grid": args.grid, "points": args.points, "threads": w.threads,
        "seconds": w.seconds, "configurations": int(ok.size), "valid": int(ok.sum()),
        "joints": list(w.joints), "weakest": wk,
        "range": {"M_max": [float(np.nanmin(w.M_max[ok])), float(np.nanmax(w.M_max[ok]))],
                  "G_max": [float(np.nanmin(w.G_max[ok])), float(np.nanmax(w.G_max[ok]))]},
        "map": {"q": _lst(w.q), "x": _lst(w.x), "M_min": _lst(w.M_min), "M_max": _lst(w.M_max),
                "P_min": _lst(w.P_min), "P_max": _lst(w.P_max), "noise_free": _lst(w.noise_free),
                "G_min": _lst(w.G_min), "G_max": _lst(w.G_max), "noise_joint": _lst(w.noise_joint),
                "u": _lst(w.u)},
        "env": {"me": env.me, "be": env.be, "ke": env.ke},
        "controller": {"T": ctl.T, "filter": ctl.filter.as_dict(), "delay": ctl.delay},
        "png": None}
    text = (f"{dev.name}: {int(ok.sum())} of {ok.size} configurations ({args.grid} x {args.grid}), "
            f"{w.seconds:.3g} s on {w.threads} threads\n"
            f"stable M_max over the workspace: {out['range']['M_max'][0]:.4g} .. {out['range']['M_max'][1]:.4g} kg\n"
            f"guaranteed (stable, passive, noise-free) M_max: {out['range']['G_max'][0]:.4g} .. "
            f"{out['range']['G_max'][1]:.4g} kg\n"
            f"weakest: q = {np.round(wk['q'], 4).tolist()} rad, x = {np.round(wk['x'], 4).tolist()} m: "
            f"guaranteed {wk['G_min']:.4g} < mu < {wk['G_max']:.4g} kg (stable {wk['M_min']:.4g} .. "
            f"{wk['M_max']:.4g}, passive {wk['P_min']:.4g} .. {wk['P_max']:.4g}, noise-free |mu| <= "
            f"{wk['noise_free']:.4g}, joint {wk['noise_joint']}), unstable mode along "
            f"{np.round(wk['u'], 3).tolist()}; least margin along {np.round(wk['u_least'], 3).tolist()} "
            f"(rank-one M_max {wk['M_least']:.4g} kg)")
    if args.png:
        from ..figures.workspace_map import render_map
        fd = ctl.filter.as_dict()
        cut = f", f0 = {fd['f0']:g} Hz" if "f0" in fd else (f", w0 = {fd['w0']:g} rad/s" if "w0" in fd else "")
        title = (f"{dev.name}: workspace map, T = {ctl.T * 1e3:g} ms, {fd['kind']} n = {fd['order']}{cut}, "
                 f"delay {ctl.delay}" + (f", env {args.env}" if args.env else ""))
        try:
            write_through(args.png, lambda p: render_map(w, p, title, tuple(dev.axes or ("x", "y", "z"))))
        except OSError as e:
            raise write_error("--png", args.png, e) from None
        out["png"] = args.png
        text += f"\nmap: {args.png}"
    emit(args, with_filter(args, out, ctl), text)
    return 0
