# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth sweep``: the virtual M-sweep of Sec. VII-A/B on the hybrid model:
the first M that is unstable and the first with a sustained oscillation."""
from __future__ import annotations

import argparse

from ..experiments import m_sweep
from ..sim import Impulse
from ._common import (IMPULSE, MAX_SAMPLES, Num, UsageError, add_controller, add_device, add_env, add_json,
                      emit, get_controller, get_device, get_env, positive, with_filter)
from .simulate import check_samples

ORDER = 42
DEFAULT_DEVICE = "phantom-l2"
MAX_RUNS = 10_000
MAX_TOTAL_SAMPLES = 20 * MAX_SAMPLES    # every run together: tens of seconds of simulation


def register(sub) -> None:
    p = sub.add_parser("sweep", help="virtual M-sweep: simulated stability and noise boundaries",
                       description="Increase M in steps from 0 (the sign of --step), one strong impulse "
                                   "each; report the first M whose response grows (unstable) and the "
                                   "first with a sustained oscillation (noise limit cycle), sweep.h. "
                                   f"Device: --device NAME or all of --m --b --c --delta (default "
                                   f"{DEFAULT_DEVICE}). At most {MAX_RUNS} runs (--limit / --step).")
    add_device(p, friction=True)
    add_env(p)
    add_controller(p, T=1e-3, n=2)
    g = p.add_argument_group("sweep")
    g.add_argument("--step", type=Num(-1e3, 1e3, "kg", nonzero=True), metavar="KG", default=0.005,
                   help="M step [kg], signed, non-zero (default 0.005)")
    g.add_argument("--limit", type=Num(0.0, 1e3, "kg", lo_open=True), metavar="KG", default=1.0,
                   help="largest |M| [kg], (0, 1e3] (default 1)")
    g.add_argument("--duration", type=positive("s"), default=3.0, metavar="S", help="each run [s] (default 3)")
    g.add_argument("--impulse", type=Num(**IMPULSE), default=0.02, metavar="N_S",
                   help="impulse area [N*s], -1e6..1e6 (default 0.02)")
    g.add_argument("--no-quantize", action="store_true", help="the law reads the true position")
    g.add_argument("--F-max", dest="F_max", type=positive("N"), default=10.0, metavar="N",
                   help="force limit [N] > 0 (default 10)")
    g.add_argument("--all", action="store_true", help="go on past the first unstable M")
    add_json(p, '"M_unstable", "M_last_stable", "M_noise" [kg] or null, "all_stable" (bool), '
                '"steps": [{"M" [kg], "class"}], "filter" (with --filter): {"kind", "order", "f0" [Hz] | '
                '"w0" [rad/s] | "sections"}')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if abs(args.step) > args.limit:
        raise UsageError(f"--step must be at most --limit ({args.limit:g} kg) in size, got {args.step:g} kg")
    runs = args.limit / abs(args.step)
    if not runs <= MAX_RUNS:
        raise UsageError(f"--step must give at most {MAX_RUNS} runs up to --limit {args.limit:g} kg, "
                         f"got {runs:.4g} (|step| >= {args.limit / MAX_RUNS:.3g} kg)")
    n = check_samples(args.duration, args.T, "each run")
    if runs * n > MAX_TOTAL_SAMPLES:
        raise UsageError(f"--duration / --T times the runs (--limit / --step) must be at most "
                         f"{MAX_TOTAL_SAMPLES} samples, got {runs * n:.4g}")
    dev = get_device(args, default=DEFAULT_DEVICE)
    env = get_env(args)
    ctl = get_controller(args, F_max=args.F_max, default_f0=25.0)
    s = m_sweep(M_step=args.step, M_limit=args.limit, duration=args.duration,
                impulse=Impulse(args.impulse, 2 * args.T, 0.01), stop_at_unstable=not args.all,
                device=dev, controller=ctl, env=env, quantize=not args.no_quantize)
    all_stable = s.M_unstable is None
    last = float(s.M[-1]) if all_stable and len(s.M) else s.last_stable
    out = {"M_unstable": s.M_unstable, "M_last_stable": last, "M_noise": s.M_noise,
           "all_stable": all_stable,
           "steps": [{"M": float(M), "class": r.cls} for M, r in zip(s.M, s.responses)]}
    fmt = lambda v: "none found" if v is None else f"{v:.6g} kg"
    if all_stable:
        head = (f"every run stable: no unstable M up to {fmt(last)}" if last is not None
                else "no run")
    else:
        head = f"first unstable M: {fmt(s.M_unstable)} (last stable {fmt(last)})"
    emit(args, with_filter(args, out, ctl), f"{len(s.M)} runs, step {args.step:g} kg\n{head}\n"
                    f"first sustained oscillation: {fmt(s.M_noise)}")
    return 0
