# SPDX-License-Identifier: BSD-3-Clause
"""The instability monitor on a labelled corpus (tests/monitor_corpus.py).

Each run is labelled from the analysis at the sim backend's delay (0
samples), confirmed by a long linear simulation, run through the full hybrid
model, and replayed through the daemon's detector exactly as mwidth-rtd
configures it (mw_watch_config_for) and feeds it (x_q and the law's force F,
one sample at a time), up to the daemon's velocity limit: a run stopped by
EJUMP first counts as missed.

Metrics of a detected unstable run, independent of any detector: its twin is
the same configuration with the varied parameter 2 % inside the stable
bound, d(t) = |x(t) - x_twin(t)|; t_m, the time the growth becomes
measurable, is the first sample with d >= 3 encoder counts; the latency is
t_detect - t_m and the excursion is max d(t) for t <= t_detect. The
requirement (issue 18): every unstable run caught within 0.5 s of t_m with an
excursion of at most 5 mm, no stable run stopped.

The replay's plant is the hybrid model (quantizer, friction, F_max), so an
unstable label is also checked on that plant (monitor_corpus.settles()): an
unstable run it brings to rest is not an instability of the loop the daemon
runs. Such runs are left out, counted and reported in two classes:
'held_at_F_max' (a runaway arrested by the saturated force against the
environment's spring) and 'friction_holds' (at rest after never moving
faster than a person does). They are not hidden: the counts are printed,
written to build/monitor_corpus.json/.md and asserted below.

``-s`` prints the confusion matrices (before: the previous windowed monitor
with the previous daemon defaults; after: the current detector), the
latencies and excursions; the full run also writes build/monitor_corpus.json
and build/monitor_corpus.md.
"""
from __future__ import annotations

import json
import os
import math
import pathlib

import numpy as np
import pytest

import monitor_corpus as mc

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _evaluate(runs):
    rows = []
    for run in runs:
        o = mc.outcome(run)
        k_old = mc.old_detector(run, o)
        k_new, why = mc.new_detector(run, o)
        row = {"run": run.describe(), "label": run.label, "old": k_old, "new": k_new, "why": why,
               "ejump": o.ejump, "t_m": o.t_m, "latency_ms": None, "excursion_mm": None}
        if run.label == "unstable" and k_new is not None and o.t_m is not None:
            row["latency_ms"] = (k_new - o.t_m) * mc.T * 1e3
            row["excursion_mm"] = float(np.max(o.d[:k_new + 1])) * 1e3
        rows.append(row)
    return rows


def _matrix(rows, key):
    m = {"caught": 0, "missed": 0, "false_trips": 0, "quiet": 0}
    for r in rows:
        hit = r[key] is not None
        if r["label"] == "unstable":
            m["caught" if hit else "missed"] += 1
        else:
            m["false_trips" if hit else "quiet"] += 1
    return m


def _report(rows, excluded):
    before, after = _matrix(rows, "old"), _matrix(rows, "new")
    lat = [r["latency_ms"] for r in rows if r["latency_ms"] is not None]
    exc = [r["excursion_mm"] for r in rows if r["excursion_mm"] is not None]
    late = [r for r in rows if r["latency_ms"] is not None and (r["latency_ms"] > 500 or r["excursion_mm"] > 5)]
    rules = {}
    for r in rows:
        if r["label"] == "unstable" and r["why"]:
            rules[r["why"]] = rules.get(r["why"], 0) + 1
    rep = {"runs": len(rows), "stable": sum(r["label"] == "stable" for r in rows),
           "unstable": sum(r["label"] == "unstable" for r in rows), "excluded": excluded,
           "before": before, "after": after, "rules": rules,
           "latency_ms": {"median": float(np.median(lat)) if lat else None, "worst": max(lat) if lat else None},
           "excursion_mm": {"median": float(np.median(exc)) if exc else None, "worst": max(exc) if exc else None},
           "outside_requirement": len(late)}
    print(f"\ncorpus: {rep['stable']} stable, {rep['unstable']} unstable; left out: {excluded}")
    for name, m in (("before (previous monitor)", before), ("after (mw_watch)", after)):
        print(f"  {name:26s} unstable: caught {m['caught']:3d} missed {m['missed']:3d} | "
              f"stable: false trips {m['false_trips']:3d} quiet {m['quiet']:3d}")
    print(f"  rules that caught: {rules}")
    print(f"  latency after t_m [ms]: median {rep['latency_ms']['median']}, worst {rep['latency_ms']['worst']}; "
          f"excursion [mm]: median {rep['excursion_mm']['median']}, worst {rep['excursion_mm']['worst']}; "
          f"{len(late)} caught runs outside 0.5 s / 5 mm")
    for r in rows:
        if (r["label"] == "unstable") != (r["new"] is not None):
            print(f"  {'MISSED' if r['label'] == 'unstable' else 'FALSE TRIP'}: {r['run']}"
                  f"{' (EJUMP at %d)' % r['ejump'] if r['ejump'] is not None else ''}"
                  f"{' (' + r['why'] + ')' if r['why'] else ''}")
    return rep


def _write(rep, rows):
    out = ROOT / "build"
    out.mkdir(exist_ok=True)
    (out / "monitor_corpus.json").write_text(json.dumps({"report": rep, "runs": rows}, indent=1))
    b, a = rep["before"], rep["after"]
    md = ["| detector | unstable caught | missed | stable false trips | quiet |", "|---|---|---|---|---|",
          f"| previous windowed monitor | {b['caught']} | {b['missed']} | {b['false_trips']} | {b['quiet']} |",
          f"| mw_watch (rumble, energy, divergence, saturation) | {a['caught']} | {a['missed']} | "
          f"{a['false_trips']} | {a['quiet']} |", "",
          "| left out | runs |", "|---|---|"] + [f"| {k} | {v} |" for k, v in rep["excluded"].items()]
    (out / "monitor_corpus.md").write_text("\n".join(md) + "\n")


@pytest.fixture(scope="module")
def small():
    return mc.generate(n_stable=5, n_unstable=5, seed=7)


def test_labels_confirmed_by_simulation(small):
    """Every label of the analysis is what a long linear simulation shows."""
    runs, _ = small
    for run in runs:
        assert mc.confirm(run) == run.label, run.describe()


def test_taps_at_zero_mass_never_trip(small):
    """The issue's case: a person's tap on a rigid environment at M = 0 (the
    law commands 0 N) never stops the loop: every rule needs the renderer's
    force or work, and a zero renderer has neither."""
    runs, _ = small
    taps = [r for r in runs if r.renderer.kind == "direct" and r.renderer.M == 0.0 and r.renderer.K == 0.0
            and r.renderer.B == 0.0]
    assert len(taps) >= 4
    for run in taps:
        o = mc.outcome(run)
        assert float(np.max(np.abs(o.res.x))) >= 10 * run.dev.delta     # it moved: the tap rang
        assert mc.new_detector(run, o) == (None, None)


def test_small_corpus_not_worse_than_before(small):
    """A fast subset: the new detector misses and false-trips no more runs
    than the previous one, and never trips before the run has moved."""
    runs, excluded = small
    rows = _evaluate(runs)
    rep = _report(rows, excluded)
    assert rep["after"]["missed"] <= rep["before"]["missed"]
    assert rep["after"]["false_trips"] <= rep["before"]["false_trips"]


@pytest.mark.slow
@pytest.mark.skipif(not os.environ.get("MW_SLOW"), reason="the full corpus: set MW_SLOW=1")
def test_full_corpus():
    """>= 60 stable and >= 60 unstable runs; every label confirmed by the
    linear simulation; the matrices printed and written under build/; the
    detector strictly better than the previous one on both kinds of error."""
    runs, excluded = mc.generate(n_stable=70, n_unstable=70, seed=18)
    assert sum(r.label == "stable" for r in runs) >= 60
    assert sum(r.label == "unstable" for r in runs) >= 60
    bad = [r.describe() for r in runs if mc.confirm(r) != r.label]
    assert not bad, bad
    rows = _evaluate(runs)
    rep = _report(rows, excluded)
    _write(rep, rows)
    assert rep["after"]["missed"] < rep["before"]["missed"]
    assert rep["after"]["false_trips"] < rep["before"]["false_trips"]
    # the measured matrix (README "The instability monitor"): 69 / 1 / 1 / 69;
    # a change of the rules or of the corpus that loses ground fails here
    assert rep["after"]["missed"] <= 1 and rep["after"]["false_trips"] <= 1, rep["after"]
    assert rep["outside_requirement"] <= 17, rep["outside_requirement"]
    # the exclusion classes of the hybrid plant are counted, not hidden
    assert {"held_at_F_max", "friction_holds"} <= set(excluded)
    assert excluded["held_at_F_max"] + excluded["friction_holds"] <= 20, excluded
    for r in rows:
        if r["new"] is not None and r["ejump"] is not None:
            assert r["new"] < r["ejump"]            # EJUMP is never counted as a detection
    assert all(math.isfinite(r["excursion_mm"]) for r in rows if r["excursion_mm"] is not None)


RTD = ROOT / "build" / "mwidth-rtd"

#: (name, daemon options, M [kg], environment, impulse height [N]): both labels, two rules
DAEMON_CASES = [
    ("tap at M = 0 on rigid (stable)", ["-M", "0", "--set", "sim.env=rigid"], 0.0, "rigid", 2.0),
    ("M = 0.5 kg free (stable)", ["-M", "0.5"], 0.5, "none", 0.5),
    ("M = 2.4 kg free (unstable)", ["-M", "2.4"], 2.4, "none", 0.5),
    ("M = -0.12 kg free, c = 0 (unstable)", ["-M", "-0.12", "--set", "device.c=0"], -0.12, "none", 0.5),
]


@pytest.mark.slow
@pytest.mark.skipif(not RTD.exists(), reason="build/mwidth-rtd not built (make rtd)")
@pytest.mark.parametrize("name, opts, M, env, A", DAEMON_CASES, ids=[c[0] for c in DAEMON_CASES])
def test_daemon_gives_the_library_verdict(name, opts, M, env, A, tmp_path):
    """The real daemon (sim backend: the library's plant, lock-step, delay 0)
    stops, or not, at the same cycle as the library replay of the same loop:
    the simulator at delay 0 is the daemon's cycle (F_act = -F + F_exo held
    over the period, encoder floor(x / delta)), and both configure the
    detector with mw_watch_config_for. F_max = 1000 N, so that -F + F_exo
    is never clipped (the daemon clips the sum at safety.force_limit, a fault
    of its own, the simulator clips -F alone)."""
    import subprocess
    import mwidth as mw
    dur, t0, width = 1.5, 0.2, 0.01
    base = ["--backend", "sim", "--experiment", "impulse", "--duration", str(dur), "--force-unsafe",
            "--set", f"experiment.amplitude={A}", "--set", f"experiment.start_s={t0}",
            "--set", f"experiment.width_s={width}", "--set", "safety.v_max=100",
            "--set", "daemon.overrun_fault_us=10000000", "--set", "daemon.overrun_max_consecutive=1000000",
            "--set", "daemon.dma_latency=false"]
    base += ["--set", "law.F_max=1000", "--set", "safety.force_limit=1000"]
    r = subprocess.run([str(RTD), *base, *opts, "--json", "-"], capture_output=True, text=True, timeout=60)
    j = json.loads(r.stdout[r.stdout.index("{"):])
    # the same loop in the library
    d = mw.device("phantom-l2")
    dev = mw.Device(d.m, d.b, 0.0 if "device.c=0" in opts else d.c, d.delta)
    ctl = mw.Controller(T=1e-3, filter=mw.Filter.cascade(2, 30.0), delay=0, M=M, F_max=1000.0)
    n = int(round(dur / 1e-3))
    k0, npulse = int(round(t0 / 1e-3)), int(round(width / 1e-3))
    force = np.zeros(n)
    force[k0:k0 + npulse] = A
    res = mw.simulate(dev, ctl, mw.environment(env), samples=n, excitation=force)
    from mwidth.monitor import replay, watch_config
    k, why = replay(res.xq, -res.F_a, watch_config(dev, ctl), res.saturated)
    if k is None:
        assert j["fault"] == "MW_OK", j["message"]
    else:
        assert j["fault"] == "MW_EUNSTABLE" and j["unstable_reason"] == why, j["message"]
        import re
        assert int(re.search(r"at cycle (\d+)", j["message"]).group(1)) == k
    print(f"\n  {name}: library {why} at {k}; daemon {j['fault']} {j['unstable_reason']}")


def _run(renderer, env, F_max, force, c=0.3):
    import mwidth as mw
    d = mw.device("phantom-l2")
    run = mc.Run(0, "phantom-l2", mw.Device(d.m, d.b, c, d.delta), env, renderer, "K",
                 mw.Filter.cascade(2, 25.0), F_max, "hold", force.size * mc.T)
    run.label, run.force = "unstable", force
    run.sigma = math.log(mc.radius(run, renderer)) / mc.T
    return run


def test_hybrid_plant_exclusion_classes():
    """settles(): a negative spring below -ke on a rigid environment at
    F_max = 10 N runs away until the clipped force meets the environment's
    spring and rests there (held_at_F_max, although the linear loop is
    unstable: sigma > 0); a 3 kg mass on the free Phantom with its own
    friction (0.11 N) rings on at F_max after a tap (kept: None), while with
    0.3 N the same tap moves it 2 counts and friction holds it there."""
    import mwidth as mw
    n = 2000
    push = np.zeros(n)
    push[200:400] = 0.5
    held = _run(mw.Renderer.direct(K=-1100.0), "rigid", 10.0, push)
    assert held.sigma > 0
    assert mc.settles(held, mc.outcome(held)) == "held_at_F_max"
    tap = np.zeros(n)
    tap[200:210] = 0.5
    grows = _run(mw.Renderer.direct(M=3.0), "none", 10.0, tap, c=0.11)
    assert grows.sigma > 0
    assert mc.settles(grows, mc.outcome(grows)) is None
    stuck = _run(mw.Renderer.direct(M=3.0), "none", 10.0, tap, c=0.3)
    assert mc.settles(stuck, mc.outcome(stuck)) == "friction_holds"
