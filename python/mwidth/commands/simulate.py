# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth simulate``: one closed-loop run of the nonlinear hybrid model of
Fig. 1(b) with the library's force law (simulate.h)."""
from __future__ import annotations

import argparse
import math

import numpy as np

from ..experiments import classify
from ..sim import Chirp, Impulse, simulate
from ._common import (IMPULSE, MAX_SAMPLES, VMASS, Num, OutPath, UsageError, add_controller, add_device, add_env,
                      add_json, add_renderer, emit, get_controller, get_device, get_env, get_renderer, nonneg,
                      positive, renderer_given, with_filter, write_error)

ORDER = 40
DEFAULT_DEVICE = "phantom-l2"
DEFAULT_DURATION = 2.0      # s, without --chirp
CHIRP_FIELDS = (("F_START", positive("Hz")), ("F_END", positive("Hz")),
                ("DURATION", positive("s")), ("AMPLITUDE", nonneg("N")))


class ChirpAction(argparse.Action):
    """--chirp F_START F_END DURATION AMPLITUDE, each checked against its own range."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        out = []
        for (name, typ), v in zip(CHIRP_FIELDS, values):
            try:
                out.append(typ(v))
            except argparse.ArgumentTypeError as e:
                parser.error(f"argument {option_string} {name}: {e}")
        setattr(namespace, self.dest, out)


def check_samples(duration: float, T: float, what: str = "the run") -> int:
    """Samples of a run of ``duration`` [s] at period T [s], at most MAX_SAMPLES."""
    N = duration / T
    if not 0.5 <= N <= MAX_SAMPLES:        # round(N) samples, at least one
        raise UsageError(f"--duration / --T must be 1 to {MAX_SAMPLES} samples, got {N:.4g} "
                         f"({what}: {duration:g} s at T = {T:g} s)")
    return int(round(N))


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate the closed loop (plant, quantizer, law, delay)",
                       description="Closed-loop run of the hybrid model: exact plant with Coulomb "
                                   "friction, encoder quantization, the force law of eq. (4), delay "
                                   "and actuator limit, driven by an impulse, a chirp or nothing. "
                                   f"Device: --device NAME or all of --m --b --c --delta "
                                   f"(default {DEFAULT_DEVICE}). A run holds at most {MAX_SAMPLES} samples.")
    add_device(p, friction=True)
    add_env(p)
    add_controller(p, T=1e-3, n=2)
    g = p.add_argument_group("rendering and run")
    g.add_argument("--M", type=Num(**VMASS), metavar="KG",
                   help="virtual mass [kg], -1e3..1e3 (the proxy mass with --renderer indirect)")
    g.add_argument("--F-max", dest="F_max", type=positive("N"), default=10.0, metavar="N",
                   help="law and actuator force limit [N] > 0 (default 10)")
    g.add_argument("--no-quantize", action="store_true",
                   help="the law reads the true position (the linear hybrid model)")
    g.add_argument("--duration", type=positive("s"), metavar="S",
                   help=f"simulated time [s] (default {DEFAULT_DURATION:g}, with --chirp: to the chirp's end)")
    g.add_argument("--x-max", dest="x_max", type=nonneg("m"), default=0.0, metavar="M",
                   help="divergence bound on |x| [m] (0: 1 m, the default)")
    add_renderer(p, vary=False, M=False)
    e = p.add_argument_group("excitation (external force)")
    e.add_argument("--impulse", type=Num(**IMPULSE), metavar="N_S", help="impulse area [N*s], -1e6..1e6")
    e.add_argument("--width", type=positive("s"), metavar="S", help="impulse width [s] >= T (default 2 T)")
    e.add_argument("--t-start", dest="t_start", type=nonneg("s"), default=0.01, metavar="S",
                   help="excitation start [s] (default 0.01)")
    e.add_argument("--chirp", nargs=4, action=ChirpAction,
                   metavar=("F_START", "F_END", "DURATION", "AMPLITUDE"),
                   help="linear chirp: Hz, Hz (both below 1/(2T)), s, N")
    p.add_argument("--csv", metavar="FILE", type=OutPath(),
                   help="write every sample: t [s], x, x_q [m], v [m/s], F_a, F_e [N], flags")
    add_json(p, '"samples", "diverged_at" (sample or null), "x_abs_max" [m], "F_a_abs_max" [N], '
                '"saturated_samples", "stuck_fraction", "x_final" [m], "csv", "response": {"class", '
                '"reversals", "freq_hz" [Hz], "amp_m" [m]} or null, "filter" (with --filter): {"kind", '
                '"order", "f0" [Hz] | "w0" [rad/s] | "sections"}')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.M is None:
        raise UsageError("--M KG is required")
    if args.impulse is not None and args.chirp is not None:
        raise UsageError("give at most one of --impulse and --chirp")
    dev = get_device(args, default=DEFAULT_DEVICE)
    env = get_env(args)
    ctl = get_controller(args, M=args.M, F_max=args.F_max, default_f0=25.0)
    exc, end = None, None
    if args.impulse is not None:
        exc = Impulse(args.impulse, args.width if args.width is not None else 2 * args.T, args.t_start)
        end, what = exc.t_start + exc.width, "--t-start + --width"
    elif args.chirp is not None:
        exc = Chirp(*args.chirp, t_start=args.t_start)
        end, what = exc.t_start + exc.duration, "--t-start + --chirp DURATION"
    duration = args.duration
    if duration is None:
        duration = max(DEFAULT_DURATION, end) if args.chirp is not None else DEFAULT_DURATION
    if end is not None and not math.isfinite(end):
        raise UsageError(f"{what} must be finite, got {end:g} s")
    if end is not None and end > duration * (1 + 1e-12):
        raise UsageError(f"--duration {duration:g} s ends before the excitation does ({what} = {end:g} s)")
    check_samples(duration, args.T)
    rkw = {}
    if renderer_given(args):
        rd = get_renderer(args)
        rkw = dict(renderer=rd.kind, K=rd.K, B=rd.B) if rd.kind == "direct" else \
            dict(renderer="indirect", Mp=rd.Mp, Kc=rd.Kc, Bc=rd.Bc)
        if rd.kind == "indirect":        # the proxy mass is not the mass term of eq. 4
            ctl = get_controller(args, M=0.0, F_max=args.F_max, default_f0=25.0)
    r = simulate(dev, ctl, env, quantize=not args.no_quantize, excitation=exc, x_max=args.x_max,
                 duration=duration, **rkw)
    if args.csv:
        cols = np.column_stack([r.t, r.x, r.xq, r.v, r.F_a, r.F_e, r.flags.astype(float)])
        try:
            np.savetxt(args.csv, cols, delimiter=",", header="t,x,x_q,v,F_a,F_e,flags", comments="",
                       fmt=["%.9g", "%.17g", "%.17g", "%.17g", "%.17g", "%.17g", "%d"])
        except OSError as e:
            raise write_error("--csv", args.csv, e) from None
    n = int(r.t.size)
    out = {"samples": n, "diverged_at": r.diverged_at,
           "x_abs_max": float(np.abs(r.x).max()), "F_a_abs_max": float(np.abs(r.F_a).max()),
           "saturated_samples": int(r.saturated.sum()), "stuck_fraction": float(r.stuck.mean()),
           "x_final": float(r.x[-1]), "csv": args.csv, "response": None}
    if isinstance(exc, Impulse) and duration >= exc.t_start + exc.width + 1.0:
        resp = classify(r, impulse_end=exc.t_start + exc.width,     # sweep.h detectors, 0.5 s windows
                        quantum=0.0 if args.no_quantize else dev.delta)
        out["response"] = {"class": resp.cls, "reversals": resp.reversals, "freq_hz": resp.freq_hz,
                           "amp_m": resp.amp_m}
    text = (f"{n} samples ({n * args.T:g} s)" + (f", DIVERGED at sample {r.diverged_at}" if r.diverged_at else "")
            + f"\nmax |x| = {out['x_abs_max']:.6g} m, max |F_a| = {out['F_a_abs_max']:.6g} N, "
              f"{out['saturated_samples']} saturated samples, stuck {100 * out['stuck_fraction']:.1f} % of the time"
            + (f"\nresponse: {out['response']['class']}" if out["response"] else "")
            + (f"\nwrote {args.csv}" if args.csv else ""))
    if rkw:
        out["renderer"] = rd.as_dict()
    emit(args, with_filter(args, out, ctl), text)
    return 1 if r.diverged_at is not None else 0
