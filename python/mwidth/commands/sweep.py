"""``mwidth sweep``: the virtual M-sweep of Sec. VII-A/B on the hybrid model:
the first M that is unstable and the first with a sustained oscillation."""
from __future__ import annotations

import argparse

from ..experiments import m_sweep
from ..sim import Impulse
from ._common import (UsageError, add_controller, add_device, add_env, add_json, cutoff_kw, emit,
                      get_device, get_env)

ORDER = 42
DEFAULT_DEVICE = "phantom-l2"


def register(sub) -> None:
    p = sub.add_parser("sweep", help="virtual M-sweep: simulated stability and noise boundaries",
                       description="Increase M in steps from 0 (the sign of --step), one strong impulse "
                                   "each; report the first M whose response grows (unstable) and the "
                                   "first with a sustained oscillation (noise limit cycle), sweep.h.")
    add_device(p, friction=True)
    add_env(p)
    add_controller(p, T=1e-3, n=2)
    g = p.add_argument_group("sweep")
    g.add_argument("--step", type=float, metavar="KG", help="M step [kg], signed (default 0.005)", default=0.005)
    g.add_argument("--limit", type=float, metavar="KG", default=1.0, help="largest |M| [kg] (default 1)")
    g.add_argument("--duration", type=float, default=3.0, metavar="S", help="each run [s] (default 3)")
    g.add_argument("--impulse", type=float, default=0.02, metavar="N_S", help="impulse area [N*s] (default 0.02)")
    g.add_argument("--no-quantize", action="store_true", help="the law reads the true position")
    g.add_argument("--F-max", dest="F_max", type=float, default=10.0, metavar="N", help="force limit [N]")
    g.add_argument("--all", action="store_true", help="go on past the first unstable M")
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.step == 0:
        raise UsageError("--step must be non-zero")
    dev = get_device(args, default=DEFAULT_DEVICE)
    env = get_env(args)
    kw = cutoff_kw(args, required=False) or ({"f0": 25.0} if args.n else {})
    s = m_sweep(M_step=args.step, M_limit=args.limit, duration=args.duration,
                impulse=Impulse(args.impulse, 2 * args.T, 0.01), stop_at_unstable=not args.all,
                m=dev.m, b=dev.b, c=dev.c, delta=dev.delta, me=env.me, be=env.be, ke=env.ke,
                n=args.n, T=args.T, delay=args.delay, F_max=args.F_max,
                quantize=not args.no_quantize, **kw)
    out = {"M_unstable": s.M_unstable, "M_last_stable": s.last_stable, "M_noise": s.M_noise,
           "steps": [{"M": float(M), "class": r.cls} for M, r in zip(s.M, s.responses)]}
    fmt = lambda v: "none found" if v is None else f"{v:.6g} kg"
    emit(args, out, f"{len(s.M)} runs, step {args.step:g} kg\nfirst unstable M: {fmt(s.M_unstable)} "
                    f"(last stable {fmt(s.last_stable)})\nfirst sustained oscillation: {fmt(s.M_noise)}")
    return 0
