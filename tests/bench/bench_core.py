# SPDX-License-Identifier: BSD-3-Clause
"""Core benchmark: the force law F = M H(z)^n D(z) x_q of eq. 4.

1. ns per mw_law_step for n = 0..4 (median, spread and max over 101 rounds of
   2*10^5 samples, the law and the baseline alternating within each round, so
   that load from other processes falls on both alike), next to a bare
   hand-written recurrence of the same arithmetic compiled in the same build
   (tests/bench/law_timing.c, built by tests/bench/bench.mk; it checks that
   both give the same forces bit for bit). Goal: <= 2x the bare recurrence,
   and <= 20 ns at n = 3.
   With any filter (law.h, issue 10): mw_law_step and mw_law_run with a
   Butterworth order 2 (25 Hz) next to a bare biquad recurrence (D(z), one
   direct-form-II-transposed section in locals, times M, clipped), same rounds,
   bit-identical forces. Goal: <= 1.3x the bare biquad.
2. The law at rest (one count step, then constant: without the flush of
   law.h the state would sink into subnormals), mw_law_step and mw_law_run,
   next to the same call on the moving input in the same rounds.
   Goal: <= 1.2x moving. After the rest the law's filter state and its last
   force must be exactly 0.0 (law_timing.c checks; a row whose check fails is
   FAILED). What the flush saves is this CPU's subnormal penalty, measured as
   the unflushed bare recurrence on the same rest input against the bare
   recurrence moving (informative rows): it depends on the processor and on
   n (a few x on some CPUs, next to none on others), so no fixed factor is
   claimed.
3. ForceLaw.run on 10^6 samples (one C call) next to scipy.signal.lfilter of
   the same transfer function M (1-a)^n (1 - z^-1)^2 / (T^2 (1 - a z^-1)^n),
   built here from eqs. 2-3; the outputs are compared before timing, and the
   two are timed interleaved (tests/bench/timing.py). Goal: at least the
   throughput of lfilter. And ForceLaw.run at rest next to moving, same
   rounds. Goal: <= 1.2x moving; after it the law's state and the last force
   are exactly 0.0 (checked, FAILED otherwise).
"""
from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import numpy as np

from timing import Stats, interleaved, row

SAMPLES = 1_000_000     # ForceLaw.run vs lfilter
SAMPLES_C = 200_000     # per repetition of the C timing
REPS_C = 101
REPS_PY = 15


def _law_timing() -> dict:
    exe = Path(os.environ.get("MW_BUILD_DIR", "build")) / "bench" / "law_timing"
    if not exe.exists():
        raise FileNotFoundError(f"{exe} not built: run `make bench` (tests/bench/bench.mk builds it)")
    out = subprocess.run([str(exe), str(SAMPLES_C), str(REPS_C)], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)


def _step_rows(data: dict) -> list[dict]:
    rows = []
    reps = f"{data['reps']} rounds x {data['samples']:.0e} samples"
    for n in range(5):
        d = data["n"][str(n)]
        goal = "<= 2x baseline" + (" and <= 20 ns" if n == 3 else "")
        rows.append(row(f"mw_law_step, n = {n}, median of {reps}", Stats(tuple(d["law"])), Stats(tuple(d["bare"])),
                        "bare recurrence, n fixed, state in registers", "ns/sample", goal=goal))
    for n in range(5):
        d = data["n"][str(n)]
        rows.append({"what": f"mw_law_step, n = {n}, max of {data['reps']}",
                     "ours": max(d["law"]), "baseline": max(d["bare"]),
                     "baseline_name": "bare recurrence, max", "unit": "ns/sample", "goal": ""})
    d = data["n"]["3"]
    rows.append(row(f"mw_law_run (batch), n = 3, median of {data['reps']}", Stats(tuple(d["run"])),
                    Stats(tuple(d["bare"])), "bare recurrence, same build", "ns/sample"))
    # any filter (issue 10): the law with a Butterworth order 2 next to the bare biquad, same rounds
    d = data["butter2"]
    rows.append(row(f"law step, butter order 2 (mw_law_step), median of {reps}", Stats(tuple(d["law"])),
                    Stats(tuple(d["bare"])), "bare biquad recurrence, state in registers", "ns/sample",
                    goal="<= 1.3x baseline"))
    rows.append(row(f"law run, butter order 2 (mw_law_run), median of {reps}", Stats(tuple(d["run"])),
                    Stats(tuple(d["bare"])), "bare biquad recurrence, same rounds", "ns/sample",
                    goal="<= 1.3x baseline"))
    # the renderers (issue 11): the wall K + B + M H^2 D and the indirect coupling, next to
    # their bare recurrences and to the pure mass law n = 2, same rounds
    for key, name in (("wall2", "K + B + M (n = 2)"), ("indirect", "indirect coupling")):
        d = data[key]
        rows.append(row(f"law step, {name} (mw_law_step), median of {reps}", Stats(tuple(d["law"])),
                        Stats(tuple(d["bare"])), "bare recurrence, state in registers", "ns/sample"))
        rows.append(row(f"law run, {name} (mw_law_run), median of {reps}", Stats(tuple(d["run"])),
                        Stats(tuple(d["bare"])), "bare recurrence, same rounds", "ns/sample"))
        rows.append(row(f"law run, {name} against the mass law n = 2", Stats(tuple(d["run"])),
                        Stats(tuple(d["mass_run"])), "mw_law_run, M alone, same rounds", "ns/sample"))
    pens = {n: float(np.median(data["n"][str(n)]["bare_rest"]) / np.median(data["n"][str(n)]["bare"]))
            for n in range(1, 5)}
    span = f"{min(pens.values()):.2f}-{max(pens.values()):.2f}x"

    def rest_note(d: dict, n: int) -> str:
        return (f"state and last force exactly 0 after the rest: {'yes' if d['rest_state_zero'] else 'NO'}; "
                f"what the flush avoids, the unflushed bare recurrence at rest against moving, measured "
                f"here: {pens[n]:.2f}x at this n, {span} over n = 1..4; it depends on the processor and "
                "the filter (next to none on some CPUs), so no fixed factor is claimed")

    def rest_check(r: dict, d: dict, n: int) -> dict:
        if not d["rest_state_zero"]:
            r["failed"] = f"n = {n}: the law's filter state or last force is not exactly 0 after the rest"
        return r
    for n in range(1, 5):
        d = data["n"][str(n)]
        rows.append(rest_check(row(f"mw_law_step at rest (one count, then constant), n = {n}",
                                   Stats(tuple(d["law_rest"])), Stats(tuple(d["law"])),
                                   "mw_law_step moving, same rounds", "ns/sample", goal="<= 1.2x baseline",
                                   note=rest_note(d, n)), d, n))
    for n in (1, 3, 4):
        d = data["n"][str(n)]
        rows.append(rest_check(row(f"mw_law_run at rest (one count, then constant), n = {n}",
                                   Stats(tuple(d["run_rest"])), Stats(tuple(d["run"])),
                                   "mw_law_run moving, same rounds", "ns/sample", goal="<= 1.2x baseline",
                                   note=rest_note(d, n)), d, n))
    for n in range(1, 5):
        d = data["n"][str(n)]
        rows.append(row(f"bare recurrence at rest without a flush (state subnormal: "
                        f"{'yes' if d['bare_rest_subnormal'] else 'no'}), n = {n}: this CPU's subnormal penalty",
                        Stats(tuple(d["bare_rest"])), Stats(tuple(d["bare"])), "bare recurrence moving, same rounds",
                        "ns/sample", note="informative; the penalty depends on the processor and on n"))
    return rows


def _run_vs_lfilter(layout: dict, n: int = 3) -> list[dict]:
    import scipy.signal
    import mwidth
    from mwidth import ffi

    M, f0, T, delta = 0.3, 25.0, 1e-3, 52.5e-6
    t = np.arange(SAMPLES) * T
    x = delta * np.floor(0.02 * np.sin(2 * np.pi * 2.0 * t) / delta)   # x[0] = 0: both start at rest
    a = np.exp(-2 * np.pi * f0 * T)
    b_coef = M * (1 - a) ** n / T**2 * np.array([1.0, -2.0, 1.0])
    a_coef = np.poly(np.full(n, a)) if n else np.array([1.0])

    def ours() -> np.ndarray:
        return mwidth.ForceLaw(M=M, n=n, f0=f0, T=T, F_max=1e6).run(x)

    def ref() -> np.ndarray:
        return scipy.signal.lfilter(b_coef, a_coef, x)

    F, G = ours(), ref()
    scale = float(np.max(np.abs(G)))
    if not np.allclose(F, G, rtol=1e-9, atol=1e-9 * scale):
        raise AssertionError(f"ForceLaw.run and lfilter differ by {np.max(np.abs(F - G)):.3g} N")
    rest = np.full(SAMPLES, delta)
    rest[0] = 0.0                                     # one count step, then at rest

    def ours_rest() -> np.ndarray:
        return mwidth.ForceLaw(M=M, n=n, f0=f0, T=T, F_max=1e6).run(rest)

    # after the rest the law's filter state and the last force are exactly 0.0
    law = mwidth.ForceLaw(M=M, n=n, f0=f0, T=T, F_max=1e6)
    Fr = law.run(rest)
    # the state, read where law_timing.c (same headers, same build) says mw_law keeps it
    if ffi.sizeof("mw_law") != layout["sizeof_law"]:
        raise AssertionError(f"mw_law is {ffi.sizeof('mw_law')} B here, {layout['sizeof_law']} B in law_timing")
    state = np.frombuffer(ffi.buffer(law._law), dtype=np.float64, count=layout["state_len"],
                          offset=layout["state_offset"]).tolist()
    rest_zero = Fr[-1] == 0.0 and all(v == 0.0 for v in state)
    st = interleaved({"ours": ours, "ref": ref, "rest": ours_rest}, reps=REPS_PY)
    rest_row = row(f"ForceLaw.run at rest (one count, then constant), n = {n}, 10^6 samples", st["rest"],
                   st["ours"], "ForceLaw.run moving, same rounds", "ns/sample", scale=1e9 / SAMPLES,
                   goal="<= 1.2x baseline",
                   note=f"state and last force exactly 0 after the rest: {'yes' if rest_zero else 'NO'}")
    if not rest_zero:
        rest_row["failed"] = (f"ForceLaw state {state[:n]} / last force {Fr[-1]!r} not exactly 0 after the rest")
    return [row(f"ForceLaw.run, n = {n}, 10^6 samples, median of {REPS_PY}", st["ours"], st["ref"],
                "scipy.signal.lfilter, same H", "Msample/s", scale=SAMPLES / 1e6, invert=True,
                goal=">= 1x baseline"),
            rest_row]


def run() -> list[dict]:
    data = _law_timing()
    return _step_rows(data) + _run_vs_lfilter(data)
