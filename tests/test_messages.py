# SPDX-License-Identifier: BSD-3-Clause
"""Messages and API robustness: every refusal names the parameter that is
wrong (a NaN in b0 is "b0", not "a0"; a --T the design search cannot use is not
"f0_lo"), every public constructor and function refuses integers beyond the
double range, complex, bool and non-finite values with ValueError/TypeError
naming the parameter, ``accuracy`` says when the loop it describes is
unstable (checked here by simulating that loop), and a ForceLaw refuses
overlapping use from two threads."""
from __future__ import annotations

import json
import math
import threading
import time

import numpy as np
import pytest

import mwidth as mw
from cli_inproc import run_cli
from mwidth import Controller, Device, Environment, ForceLaw, device, environment
from mwidth.design import design
from mwidth.filter import Filter

PHANTOM = device("phantom-l2")
CTL = Controller(1e-3, Filter.cascade(2, 25.0))
COEF = ("b0", "b1", "b2", "a0", "a1", "a2")


# ---- names -----------------------------------------------------------------

@pytest.mark.parametrize("j", range(6))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_nonfinite_coefficient_is_named(j: int, bad: float) -> None:
    rows = [[0.25, 0.0, 0.0, 1.0, -0.75, 0.0], [0.5, 0.0, 0.0, 1.0, -0.5, 0.0]]
    rows[1][j] = bad
    with pytest.raises(ValueError) as e:
        Filter.sos(rows)
    assert f"sos[1]: {COEF[j]} must be finite" in str(e.value)


def test_design_small_T_is_not_reported_as_f0_lo() -> None:
    """T = 1e-6 s: the law's lowest cut-off is 1e-4/(2 pi T) = 15.9 Hz, above
    the 0.5 Hz search floor; the floor follows T (the user gave no f0_lo)."""
    r = run_cli("design", "--device", "phantom-l2", "--T", "1e-6", "--env", "soft", "--M", "0.1",
                "--points", "4", "--json")
    assert r.returncode == 0, r.stderr
    assert "f0_lo" not in r.stderr
    lo, hi = json.loads(r.stdout)["resolution"]["f0_range_hz"]
    assert lo == pytest.approx(1.01e-4 / (2 * math.pi * 1e-6)) and hi == pytest.approx(0.45e6)


def test_design_large_T_searches_below_its_nyquist() -> None:
    # T = 1 s: 0.45/T = 0.45 Hz is below 0.5 Hz; the floor is 0.45/T / 100
    r = run_cli("design", "--device", "phantom-l2", "--T", "1", "--env", "soft", "--M", "0.1",
                "--points", "8", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["resolution"]["f0_range_hz"][0] == pytest.approx(0.0045)


def test_design_f0_lo_out_of_range_is_named() -> None:
    # an f0_lo given and out of range is named, with the T that sets the range
    with pytest.raises(ValueError, match=r"f0_lo must be in \[16\.07.*\) Hz at T = 1e-06 s, got 1"):
        design(PHANTOM, [environment("soft")], 0.1, T=1e-6, f0_lo=1.0, points=8)


# ---- accuracy of an unstable loop --------------------------------------------

def grows(M: float, delay: int = 0) -> bool:
    """The linear loop (no quantization, no friction) after a small impulse,
    simulated: does |x| grow over the last half of 4 s against the first?"""
    ctl = Controller(1e-3, Filter.cascade(2, 25.0), delay, M=M, F_max=1e6)
    r = mw.simulate(Device(PHANTOM.m, PHANTOM.b, 0.0, PHANTOM.delta), ctl, duration=4.0, quantize=False,
                    excitation=mw.Impulse(1e-4, 1e-3, 0.1), x_max=1e3, v_max=1e5)
    if r.diverged_at is not None:
        return True
    x = np.abs(r.x)
    n = len(x)
    return x[n // 2:].max() > 2.0 * x[n // 8: n // 2].max()


@pytest.mark.parametrize("M, stable", [(0.5, True), (3.0, False), (-0.3, False)])
def test_accuracy_says_when_the_loop_is_unstable(M: float, stable: bool) -> None:
    assert grows(M) == (not stable)         # the truth, by simulation
    args = ["accuracy", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25", "--M", str(M),
            "--freq", "2", "--model", "discrete"]
    r = run_cli(*args, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["stable"] is stable
    assert math.isfinite(d["effective_mass"])          # still printed
    text = run_cli(*args).stdout
    assert ("UNSTABLE" in text) == (not stable), text
    # the renderer form (the direct renderer's M) answers the same
    d = json.loads(run_cli("accuracy", "--device", "phantom-l2", "--T", "1e-3", "--n", "2", "--f0", "25",
                           "--renderer", "direct", "--M", str(M), "--freq", "2", "--json").stdout)
    assert d["stable"] is stable


# ---- the public API's input checks ---------------------------------------------

BIG = 10 ** 400
# (call, parameter name the message must hold) for one bad value each
CASES = {
    "Device.m": (lambda v: Device(v, 0.1), "m"),
    "Device.delta": (lambda v: Device(0.1, 0.1, 0.0, v), "delta"),
    "Environment.ke": (lambda v: Environment(ke=v), "ke"),
    "Controller.T": (lambda v: Controller(v), "T"),
    "Controller.M": (lambda v: Controller(1e-3, M=v), "M"),
    "Controller.F_max": (lambda v: Controller(1e-3, F_max=v), "F_max"),
    "Controller.delay": (lambda v: Controller(1e-3, delay=v), "delay"),
    "Filter.butter.order": (lambda v: Filter.butter(v, 25.0), "order"),
    "Filter.cascade.f0": (lambda v: Filter.cascade(2, v), "f0"),
    "Filter.sos": (lambda v: Filter.sos([[v, 0, 0, 1, -0.5, 0]]), "sections[0][0]"),
    "ForceLaw.M": (lambda v: ForceLaw(M=v, n=2, f0=25.0), "M"),
    "ForceLaw.reset": (lambda v: ForceLaw(M=0.1, n=2, f0=25.0).reset(v), "x0"),
    "ForceLaw.set_M": (lambda v: ForceLaw(M=0.1, n=2, f0=25.0).set_M(v), "M"),
    "ForceLaw.K": (lambda v: ForceLaw(M=0.1, n=2, f0=25.0, K=v), "K"),
    "quantize.delta": (lambda v: mw.quantize([0.1], v), "delta"),
    "simulate.duration": (lambda v: mw.simulate(PHANTOM, CTL, duration=v), "duration"),
    "simulate.samples": (lambda v: mw.simulate(PHANTOM, CTL, samples=v), "samples"),
    "simulate.x0": (lambda v: mw.simulate(PHANTOM, CTL, samples=10, x0=v), "x0"),
    "Impulse.area": (lambda v: mw.simulate(PHANTOM, CTL, samples=10, excitation=mw.Impulse(v, 0.01)), "area"),
    "Plant.m": (lambda v: mw.Plant(m=v, b=0.1), "m"),
    "Plant.reset": (lambda v: mw.Plant(m=0.1, b=0.1).reset(v), "x0"),
    "Renderer.K": (lambda v: mw.Renderer.direct(K=v), "K"),
    "Renderer.Mp": (lambda v: mw.Renderer.indirect(Mp=v, Kc=1000.0, Bc=5.0), "Mp"),
    "closed_loop_impedance.w(renderer)": (lambda v: mw.closed_loop_impedance(
        [v], PHANTOM, CTL.with_renderer(mw.Renderer.direct(M=0.1))), "w"),
    "closed_loop_impedance.w": (lambda v: mw.closed_loop_impedance([v], PHANTOM, CTL), "w"),
    "describing_function.A": (lambda v: mw.describing_function([v]), "A"),
    "Filter.freqresp.w": (lambda v: Filter.butter(2, 25.0).freqresp([v], 1e-3), "w"),
    "Filter.impulse.n": (lambda v: Filter.butter(2, 25.0).impulse(v, 1e-3), "n"),
    "impulse_response.length": (lambda v: mw.impulse_response(CTL, v), "length"),
}
INTEGER_PARAMS = {"Controller.delay", "Filter.butter.order", "simulate.samples", "Filter.impulse.n",
                  "impulse_response.length"}


@pytest.mark.parametrize("name", sorted(CASES))
def test_huge_int_complex_bool_refused_by_name(name: str) -> None:
    call, param = CASES[name]
    for v, exc in ((BIG, ValueError), (-BIG, ValueError), (1 + 2j, TypeError), (np.complex128(1.0), TypeError),
                   (True, TypeError), ("1", TypeError)):
        with pytest.raises(exc) as e:
            call(v)
        assert param in str(e.value), (name, v, str(e.value))


@pytest.mark.parametrize("name", sorted(set(CASES) - INTEGER_PARAMS - {"Filter.sos", "closed_loop_impedance.w",
                                                                      "describing_function.A",
                                                                      "Filter.freqresp.w",
                                                                      "closed_loop_impedance.w(renderer)"}))
def test_nonfinite_refused_by_name(name: str) -> None:
    call, param = CASES[name]
    for v in (math.nan, math.inf, -math.inf):
        with pytest.raises(ValueError) as e:
            call(v)
        assert param in str(e.value), (name, v, str(e.value))


def test_simulate_length_is_bounded() -> None:
    """1e9 s at T = 1 ms is 1e12 samples (49 TB of output): refused, naming
    duration and the bound, before anything is allocated."""
    with pytest.raises(ValueError, match=r"duration must be in \[T, 1e\+08 T\] = \[0\.001, 100000\] s"):
        mw.simulate(PHANTOM, CTL, duration=1e9)
    with pytest.raises(ValueError, match=r"samples must be an integer in \[1, 100000000\]"):
        mw.simulate(PHANTOM, CTL, samples=10 ** 12)
    assert len(mw.simulate(PHANTOM, CTL, duration=0.0015).t) == 2     # round(1.5) = 2 samples


def test_array_elements_named() -> None:
    with pytest.raises(ValueError, match=r"w\[1\] must be a real number within the double range"):
        mw.closed_loop_impedance([1.0, BIG], PHANTOM, CTL)
    with pytest.raises(TypeError, match=r"w must be a real number or an array of them, got complex128"):
        mw.closed_loop_impedance(np.array([1.0 + 0.5j]), PHANTOM, CTL)
    with pytest.raises(ValueError, match=r"w must be a number or a rectangular array"):
        mw.closed_loop_impedance([[1.0], [1.0, 2.0]], PHANTOM, CTL)


# ---- ForceLaw and threads ------------------------------------------------------

def test_forcelaw_refuses_overlapping_threads() -> None:
    law = ForceLaw(M=0.1, n=2, f0=25.0)
    xq = np.zeros(3_000_000)
    done = []
    t = threading.Thread(target=lambda: done.append(law.run(xq)))
    t.start()
    deadline = time.monotonic() + 10.0
    while not law._busy.locked() and t.is_alive() and time.monotonic() < deadline:
        pass
    overlapped = law._busy.locked()
    if overlapped:       # the other thread is inside run(): a second caller is refused
        with pytest.raises(RuntimeError, match="ForceLaw.step: this law is in use by another thread"):
            law.step(0.0)
    t.join()
    assert done and done[0].shape == xq.shape
    # handed over between calls: fine, and the law computes on
    law.reset(0.0)
    assert law.step(0.0) == 0.0
    if not overlapped:
        pytest.skip("the run finished before the second call could overlap it")
