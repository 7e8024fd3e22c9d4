"""``mwidth simulate``: one closed-loop run of the nonlinear hybrid model of
Fig. 1(b) with the library's force law (simulate.h)."""
from __future__ import annotations

import argparse

import numpy as np

from ..experiments import classify
from ..sim import Chirp, Impulse, simulate
from ._common import (UsageError, add_controller, add_device, add_env, add_json, cutoff_kw, emit,
                      get_device, get_env)

ORDER = 40
DEFAULT_DEVICE = "phantom-l2"


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate the closed loop (plant, quantizer, law, delay)",
                       description="Closed-loop run of the hybrid model: exact plant with Coulomb "
                                   "friction, encoder quantization, the force law of eq. (4), delay "
                                   "and actuator limit, driven by an impulse, a chirp or nothing.")
    add_device(p, friction=True)
    add_env(p)
    add_controller(p, T=1e-3, n=2)
    g = p.add_argument_group("rendering and run")
    g.add_argument("--M", type=float, metavar="KG", help="virtual mass [kg] (either sign)")
    g.add_argument("--F-max", dest="F_max", type=float, default=10.0, metavar="N",
                   help="law and actuator force limit [N] (default 10)")
    g.add_argument("--no-quantize", action="store_true",
                   help="the law reads the true position (the linear hybrid model)")
    g.add_argument("--duration", type=float, default=2.0, metavar="S", help="simulated time [s] (default 2)")
    g.add_argument("--x-max", dest="x_max", type=float, default=0.0, metavar="M",
                   help="divergence bound on |x| [m] (default 1)")
    e = p.add_argument_group("excitation (external force)")
    e.add_argument("--impulse", type=float, metavar="N_S", help="impulse area [N*s]")
    e.add_argument("--width", type=float, metavar="S", help="impulse width [s] >= T (default 2 T)")
    e.add_argument("--t-start", dest="t_start", type=float, default=0.01, metavar="S",
                   help="excitation start [s] (default 0.01)")
    e.add_argument("--chirp", nargs=4, type=float, metavar=("F_START", "F_END", "DURATION", "AMPLITUDE"),
                   help="linear chirp: Hz, Hz, s, N")
    p.add_argument("--csv", metavar="FILE", help="write every sample: t,x,x_q,v,F_a,F_e,flags")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.M is None:
        raise UsageError("--M KG is required")
    if args.impulse is not None and args.chirp is not None:
        raise UsageError("give at most one of --impulse and --chirp")
    dev = get_device(args, default=DEFAULT_DEVICE)
    env = get_env(args)
    kw = cutoff_kw(args, required=False) or ({"f0": 25.0} if args.n else {})
    exc = None
    if args.impulse is not None:
        exc = Impulse(args.impulse, args.width if args.width is not None else 2 * args.T, args.t_start)
    elif args.chirp is not None:
        exc = Chirp(*args.chirp, t_start=args.t_start)
    r = simulate(m=dev.m, b=dev.b, c=dev.c, delta=dev.delta, me=env.me, be=env.be, ke=env.ke,
                 M=args.M, n=args.n, T=args.T, F_max=args.F_max, delay=args.delay,
                 quantize=not args.no_quantize, excitation=exc, x_max=args.x_max,
                 duration=args.duration, **kw)
    if args.csv:
        cols = np.column_stack([r.t, r.x, r.xq, r.v, r.F_a, r.F_e, r.flags.astype(float)])
        np.savetxt(args.csv, cols, delimiter=",", header="t,x,x_q,v,F_a,F_e,flags", comments="",
                   fmt=["%.9g", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g", "%d"])
    n = int(r.t.size)
    out = {"samples": n, "diverged_at": r.diverged_at,
           "x_abs_max": float(np.abs(r.x).max()), "F_a_abs_max": float(np.abs(r.F_a).max()),
           "saturated_samples": int(r.saturated.sum()), "stuck_fraction": float(r.stuck.mean()),
           "x_final": float(r.x[-1]), "csv": args.csv, "response": None}
    if isinstance(exc, Impulse) and args.duration >= exc.t_start + exc.width + 1.0:
        resp = classify(r, impulse_end=exc.t_start + exc.width,     # sweep.h detectors, 0.5 s windows
                        quantum=0.0 if args.no_quantize else dev.delta)
        out["response"] = {"class": resp.cls, "reversals": resp.reversals, "freq_hz": resp.freq_hz,
                           "amp_m": resp.amp_m}
    text = (f"{n} samples ({n * args.T:g} s)" + (f", DIVERGED at sample {r.diverged_at}" if r.diverged_at else "")
            + f"\nmax |x| = {out['x_abs_max']:.6g} m, max |F_a| = {out['F_a_abs_max']:.6g} N, "
              f"{out['saturated_samples']} saturated samples, stuck {100 * out['stuck_fraction']:.1f} % of the time"
            + (f"\nresponse: {out['response']['class']}" if out["response"] else "")
            + (f"\nwrote {args.csv}" if args.csv else ""))
    emit(args, out, text)
    return 1 if r.diverged_at is not None else 0
