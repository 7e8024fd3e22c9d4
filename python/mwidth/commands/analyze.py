"""``mwidth analyze``: the design report for one device and controller; with no
options, the Phantom Premium 1.5 of Table IV (l2 row) at 1 kHz."""
from __future__ import annotations

import argparse

from ..norm import l1_norm, noise_free_mass
from ._common import add_controller, add_device, add_json, cutoff_kw, emit, get_device

ORDER = 10
DEFAULT_DEVICE = "phantom-l2"


def register(sub) -> None:
    p = sub.add_parser("analyze", help="design report on a device (default: Phantom Premium 1.5)",
                       description="What virtual masses are safe to render: the noise-free limit of "
                                   "eq. (37) and the force-law figures, for a device and controller.")
    add_device(p, friction=True)
    add_controller(p, T=1e-3, n=2)
    add_json(p)
    p.set_defaults(func=run)


def report(args: argparse.Namespace) -> tuple[dict, str]:
    dev = get_device(args, default=DEFAULT_DEVICE)
    kw = cutoff_kw(args, required=False) or {"f0": 25.0}
    f0 = kw.get("f0", (kw.get("w0") or 0.0) / (2 * 3.141592653589793))
    l1 = l1_norm(args.T, n=args.n, **kw)
    Mq = noise_free_mass(dev.c, dev.delta, args.T, n=args.n, **kw)
    table = {n: {f: noise_free_mass(dev.c, dev.delta, args.T, f0=f, n=n) for f in (5.0, 15.0, 30.0, 50.0)}
             for n in (1, 2, 3, 4)}
    out = {"device": {"name": args.device or DEFAULT_DEVICE, "m": dev.m, "b": dev.b, "c": dev.c,
                      "delta": dev.delta},
           "controller": {"T": args.T, "n": args.n, "f0": f0},
           "l1_norm": l1, "noise_free_M_max": Mq,
           "noise_free_table": {str(n): {str(f): v for f, v in row.items()} for n, row in table.items()}}
    lines = [f"Device {out['device']['name']}: m = {dev.m:g} kg, b = {dev.b:g} N*s/m, "
             f"c = {dev.c:g} N, delta = {dev.delta * 1e6:g} um",
             f"Controller: T = {args.T * 1e3:g} ms, n = {args.n}, f0 = {f0:g} Hz",
             "",
             f"Quantization noise (eq. 37): ||D H^n||_1 = {l1:.4g} 1/s^2 -> noise-free |M| <= "
             f"{Mq * 1e3:.1f} g ({Mq / dev.m:.2f} m)",
             "  noise-free |M| [g] by filter order and cut-off:",
             "     n " + "".join(f"{f:>9g} Hz" for f in (5.0, 15.0, 30.0, 50.0))]
    for n, row in table.items():
        lines.append(f"     {n} " + "".join(f"{v * 1e3:12.1f}" for v in row.values()))
    return out, "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    out, text = report(args)
    emit(args, out, text)
    return 0
