# SPDX-License-Identifier: BSD-3-Clause
"""Benchmark: the hybrid closed-loop simulation (simulate.h) with friction and
quantization at T = 1 ms, against real time and against three straightforward
implementations of the same simulation (tests/bench/baselines.py): plain C
(tests/bench/sim_baseline.c through ctypes: float_simulate's algorithm, the
strongest, the baseline of the goal; it stores x only, ours every output),
plain Python floats (closed-form 2x2 flow) and numpy/scipy per sample
(informative rows); all four are timed interleaved (tests/bench/timing.py),
the median of ROUNDS rounds with its spread, ours and C on 20 s of simulated
time per call, the Python baselines on 2 s, per simulated second. Every
baseline's trajectory is compared with ours before timing (1e-6 m).

At rest: the C simulator (mw_simulate, outputs not stored, so that only the
loop is timed) on a device that got one small push and then rests, for 1000 s
of simulated time against 100 runs of 10 s, interleaved; the cost per
simulated second must stay flat (a state decaying into subnormal numbers would
make every later sample slow)."""
from __future__ import annotations

import os
from pathlib import Path

import numpy as np

import baselines
from timing import Stats, interleaved, row

from mwidth import Controller, Device, Environment, Filter, ffi, lib
from mwidth.errors import new_param_error
from mwidth.sim import Chirp, Impulse, sim_config, simulate

P = dict(m=0.094, b=0.13, c=0.11, delta=52.5e-6, me=0.2, be=5.0, ke=500.0,
         M=0.05, n=2, f0=30.0, T=1e-3, F_max=10.0)
# the same case as the values the library takes (the baselines take P's numbers)
CASE = (Device(P["m"], P["b"], c=P["c"], delta=P["delta"]),
        Controller(P["T"], Filter.cascade(P["n"], P["f0"]), M=P["M"], F_max=P["F_max"]),
        Environment(P["me"], P["be"], P["ke"]))
EXC = Chirp(0.1, 5.0, 20.0, 1.0)
ROUNDS = 15


def _per_s(st: Stats, seconds: float) -> Stats:
    """Wall seconds per simulated second, from wall seconds per run."""
    return Stats(tuple(t / seconds for t in st.times))


def _moving_rows() -> list[dict]:
    dur_c, dur_py = 20.0, 2.0                          # inside the chirp: moving, reversing
    r = simulate(*CASE, excitation=EXC, duration=dur_c, x_max=10.0)
    assert r.diverged_at is None
    # the implementations agree on the trajectory they share
    xs_np = baselines.numpy_simulate(dur_py, EXC, **P)
    xs_fl = np.array(baselines.float_simulate(dur_py, EXC, **P))
    assert np.abs(xs_np - r.x[: xs_np.size]).max() < 1e-6
    assert np.abs(xs_fl - r.x[: xs_fl.size]).max() < 1e-6
    csim = baselines.c_simulate_fn(str(Path(os.environ.get("MW_BUILD_DIR", "build")) / "bench" /
                                       "libsim_baseline.so"))
    assert np.abs(csim(dur_c, EXC, **P) - r.x).max() < 1e-6
    # ours core for core: mw_simulate itself, x stored only, as the C baseline does
    cfg, keep = sim_config(*CASE, excitation=EXC, x_max=10.0)
    n_c = int(round(dur_c / P["T"]))
    x_c = np.empty(n_c)
    out = ffi.new("mw_sim_out *")
    out.x = ffi.cast("double *", ffi.from_buffer("double[]", x_c, require_writable=True))
    done = ffi.new("size_t *")
    perr = new_param_error()

    def c_only() -> None:
        rc = lib.mw_simulate(cfg, n_c, out, done, perr)
        assert rc == lib.MW_OK, rc
    c_only()
    assert np.abs(x_c - r.x).max() < 1e-12
    st = interleaved({
        "ours": lambda: simulate(*CASE, excitation=EXC, duration=dur_c, x_max=10.0),
        "core": c_only,
        "c": lambda: csim(dur_c, EXC, **P),
        "numpy": lambda: baselines.numpy_simulate(dur_py, EXC, **P),
        "float": lambda: baselines.float_simulate(dur_py, EXC, **P),
    }, reps=ROUNDS)
    ours, npy, flt = _per_s(st["ours"], dur_c), _per_s(st["numpy"], dur_py), _per_s(st["float"], dur_py)
    cc = _per_s(st["c"], dur_c)
    core = _per_s(st["core"], dur_c)
    del keep
    what = "hybrid closed loop, friction + encoder, T = 1 ms: wall ms per simulated s"
    rt = row("hybrid closed loop, friction + encoder, T = 1 ms: simulated s per wall s",
             ours, ours, "real time", "x real time", invert=True, goal=">= 2000x baseline")
    rt["baseline"], rt["spread"]["baseline"], rt["samples"]["baseline"] = 1.0, 0.0, [1.0] * ROUNDS
    return [rt,
            row(what, ours, cc, "plain-C loop of the same model (sim_baseline.c, x only, same trajectory)",
                "ms", scale=1e3, goal="<= 0.01x baseline",
                note=f"the goal was set against the numpy/scipy loop, {npy.median / cc.median:.0f}x slower than "
                     "this one; ours is the Python simulate() (one C call, every output stored)"),
            row(what + ", mw_simulate core for core (x stored only, no Python)", core, cc,
                "plain-C loop of the same model, same rounds", "ms", scale=1e3, goal="",
                note="informative: the library's loop (exact stick-slip events, fault and divergence "
                     "checks) against the bare C loop"),
            row(what, ours, flt, "plain-Python-float loop (same model)", "ms", scale=1e3, goal="",
                note="informative"),
            row(what, ours, npy, "numpy/scipy loop (same model)", "ms", scale=1e3, goal="",
                note="informative: the weakest baseline, the one the goal was set against")]


def _c_sim(cfg, n: int):
    out = ffi.new("mw_sim_out *")                      # every output NULL: the loop only
    done = ffi.new("size_t *")
    perr = new_param_error()

    def go() -> None:
        rc = lib.mw_simulate(cfg, n, out, done, perr)
        assert rc == lib.MW_OK, rc
    return go


def _rest_rows() -> list[dict]:
    cfg, keep = sim_config(*CASE, excitation=Impulse(0.01, 1e-3))
    long_run = _c_sim(cfg, 1_000_000)                  # 1000 s
    short = _c_sim(cfg, 10_000)                        # 10 s

    # the device is at rest (stuck) after the push: force and velocity exactly 0 there, and
    # the law's filter state (F_a = M y_n, y_n = a y_n + (1 - a) y_(n-1)) exactly 0 with them
    r = simulate(*CASE, excitation=Impulse(0.01, 1e-3), duration=20.0)
    tail = 5000
    nz = int(np.count_nonzero(r.F_a[-tail:])) + int(np.count_nonzero(r.v[-tail:]))
    st = interleaved({"long": long_run, "short": (short, 100)}, reps=ROUNDS)
    del keep
    out = row("simulator at rest (one push, then stuck), 1000 s run: wall us per simulated s",
              _per_s(st["long"], 1000.0), _per_s(st["short"], 10.0), "runs of 10 s, same rounds", "us",
              scale=1e6, goal="<= 1.2x baseline",
              note=f"force and velocity exactly 0 over the last {tail} samples of a 20 s run: "
                   f"{'yes' if nz == 0 else 'NO'}; flat cost means no subnormal slow path, but the "
                   "penalty of one depends on the CPU (some show next to none)")
    if nz:
        out["failed"] = f"{nz} of the last {tail} forces/velocities at rest are not exactly 0"
    return [out]


def run() -> list[dict]:
    simulate(*CASE, excitation=EXC, duration=1.0)       # warm-up
    return _moving_rows() + _rest_rows()


if __name__ == "__main__":
    for r_ in run():
        print(r_["what"], r_["ours"], r_["baseline"], r_["unit"], r_["baseline_name"], r_.get("note", ""))
