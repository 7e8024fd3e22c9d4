# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth identify FILE.csv``: mass, damping and Coulomb friction from a
record of external force and position, Sec. VII-C, eqs. (41)-(43)."""
from __future__ import annotations

import argparse

from ..identify import identify_csv
from ._common import InPath, UsageError, add_json, emit, nonneg

ORDER = 45
MAX_CSV_BYTES = 256 << 20   # 256 MiB: about 40 min of a 1 kHz log; the whole file is held in memory


def register(sub) -> None:
    p = sub.add_parser("identify", help="identify m, b, c from a force/position CSV (Sec. VII-C)",
                       description="Time-domain identification f = m x'' + b x' + c sgn(x') by least "
                                   "squares (l2, eq. 42) or least absolute values (l1, eq. 43). The CSV "
                                   "has a header naming t, x and F_e (as `mwidth simulate --csv` writes) "
                                   "or the columns t, F_e, x.")
    p.add_argument("file", metavar="FILE.csv", type=InPath(MAX_CSV_BYTES),
                   help=f"a regular file of at most {MAX_CSV_BYTES >> 20} MiB")
    p.add_argument("--objective", choices=("l2", "l1"), default="l2", help="l2 (default) or l1")
    p.add_argument("--no-friction", action="store_true", help="fit eq. (41) only: m and b")
    p.add_argument("--smooth", type=nonneg("Hz"), default=20.0, metavar="HZ",
                   help="zero-phase low-pass cut-off before differentiating [Hz] (0: none; default 20)")
    p.add_argument("--v-min", dest="v_min", type=nonneg("m/s"), metavar="M_S",
                   help="ignore samples slower than this [m/s] (default 5 %% of the rms velocity)")
    p.add_argument("--force-sampling", dest="force_sampling", choices=("zoh", "instant"), default="zoh",
                   help="zoh (default): each F_e is held over its sample (a commanded force, as "
                        "`mwidth simulate` writes); instant: F_e is a force sensor read at t "
                        "(fitting that as zoh gives c 1-20 %% high)")
    add_json(p, '"m" [kg], "b" [N*s/m], "c" [N]')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        r = identify_csv(args.file, objective=args.objective, friction=not args.no_friction,
                         f_smooth=args.smooth, v_min=args.v_min, force_sampling=args.force_sampling)
    except OSError as e:
        raise UsageError(f"cannot read {args.file}: {e.strerror}") from None
    except ValueError as e:     # the record itself: name the file and the options that shape it
        if " must be in " in str(e):
            raise           # a range of an option (f_smooth: --smooth), named by the CLI
        v_min = "auto" if args.v_min is None else f"{args.v_min:g}"
        raise UsageError(f"FILE.csv {args.file}: {' '.join(str(e).split())} "
                         f"(with --smooth {args.smooth:g} Hz, --v-min {v_min} m/s)") from None
    emit(args, r.as_dict(),
         f"m = {r.m:.6g} kg, b = {r.b:.6g} N*s/m, c = {r.c:.6g} N  ({args.objective}, {r.rows} samples, "
         f"rms residual {r.residual_rms:.3g} N)")
    return 0
