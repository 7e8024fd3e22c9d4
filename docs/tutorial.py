# SPDX-License-Identifier: BSD-3-Clause
"""What the tutorial (docs/tutorial.rst) does that a user would not type,
called by docs/tutorial.sh between the commands a user types: it checks each
step's numbers against a source independent of the command that printed them,
draws the run's plot and writes the page's numbers as rst substitutions. The
filter choice is not made here: it is ``mwidth design``'s answer, which this
script only checks. Each step reads and extends ``state.json`` in the working
directory and exits 1 with a message when a check fails, so that a tutorial
that no longer works fails the docs build.

    tutorial.py identified ID.json CHIRP.csv     identify's m, b, c against the sim's true robot
    tutorial.py check-design D.json D.ini A.json  design's answer against its ini, the gate, the poles,
                                                  eq. 37 from the impulse response, eq. 40's band
    tutorial.py check-dry-run FILE.txt            the daemon's preflight against design's answer
    tutorial.py plot RUN.csv PRED.csv PRED0.csv OUT.png   the run against the prediction, and its plot
    tutorial.py numbers OUT.rst                   every number of the page as an rst substitution
    tutorial.py check-readme README.md            the README's tutorial section states this run's numbers

Run it with ``python -W error::DeprecationWarning``: it calls only the value
forms of the mwidth API (Device, Controller, Filter, Environment).
"""
from __future__ import annotations

import configparser
import csv
import json
import math
import re
import sys
from pathlib import Path
from typing import Any, Callable, NoReturn

import numpy as np
from numpy.typing import NDArray

import mwidth
from mwidth import Controller, Device, Filter

STATE = Path("state.json")
# The sim backend's robot: the Phantom Premium 1.5 of Table IV (l2 row), the
# default device.preset of mwidth-rtd. The tutorial never feeds these to the
# design; they are what the identification is checked against.
TRUE = {"m": 0.094, "b": 0.13, "c": 0.11}
DELTA_ARG = "52.5e-6"    # encoder resolution [m/count]: the robot's data sheet, as tutorial.sh passes it
DELTA = float(DELTA_ARG)
WORKSPACE = 0.19         # workspace half-width [m]: the data sheet, as tutorial.sh passes it
ID_TOL = 0.05            # Sec. VII-C: a 20 s chirp identifies the Phantom to about 1 %; 5 % fails
PEAK_TOL = 0.05          # the run's peak against the prediction from the identified model


def load() -> dict[str, Any]:
    """The state the steps so far wrote (empty before the first)."""
    return json.loads(STATE.read_text()) if STATE.exists() else {}


def save(s: dict[str, Any]) -> None:
    """Write the state for the next steps."""
    STATE.write_text(json.dumps(s, indent=1) + "\n")


def fail(msg: str) -> NoReturn:
    """Stop the tutorial (and the docs build) with a message."""
    print(f"tutorial: FAILED: {msg}", file=sys.stderr)
    sys.exit(1)


def close(a: float, b: float, rel: float) -> bool:
    """a and b agree to the relative tolerance rel."""
    return math.isclose(a, b, rel_tol=rel, abs_tol=0.0)


def read_csv(path: str) -> dict[str, NDArray[np.float64]]:
    """A CSV of mwidth-rtd --log or mwidth simulate --csv ('#' lines skipped), by column."""
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    if not rows:
        fail(f"{path} has no data rows")
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


# ---- step 1 ----------------------------------------------------------------------

def identified(path: str, log: str) -> None:
    """identify --json's m, b, c against the simulated robot's true values."""
    r = json.loads(Path(path).read_text())
    s = load()
    # the six digits identify prints: what a user carries to the next steps
    s["id"] = {k: float(f"{float(r[k]):.6g}") for k in ("m", "b", "c")}
    s["chirp_stroke"] = float(np.max(np.abs(read_csv(log)["x"])))
    if s["chirp_stroke"] > WORKSPACE / 2:
        fail(f"the chirp travelled {s['chirp_stroke']:g} m, more than half of the +-{WORKSPACE:g} m workspace")
    for k in ("m", "b", "c"):
        err = s["id"][k] / TRUE[k] - 1
        s["id"][f"{k}_err"] = err
        if abs(err) > ID_TOL:
            fail(f"identified {k} = {s['id'][k]:g} is {100 * err:+.1f} % from the sim's {TRUE[k]:g}")
    save(s)


# ---- step 3: mwidth design's answer, checked ---------------------------------------

def _controller(kind: str, order: int, f0: float, T: float, delay: int, M: float) -> Controller:
    filt: Callable[[int, float], Filter] = getattr(Filter, kind)
    return Controller(T, filt(order, f0), delay, M=M)


def _radius(dev: Device, kind: str, order: int, f0: float, T: float, delay: int, M: float,
            envs: list[str]) -> float:
    """The largest closed-loop pole radius over the environments (discrete model, eq. 22)."""
    c = _controller(kind, order, f0, T, delay, M)
    return max(mwidth.closed_loop_radius(dev, c, mwidth.environment(e)) for e in envs)


def _l1_impulse(kind: str, order: int, f0: float, T: float) -> float:
    """||D H||_1 [1/s^2] summed from the impulse response of D(z) H(z), H as second-order
    sections run by scipy (not the library's norm code); summed until the tail is below 1e-13."""
    from scipy.signal import sosfilt
    sos = getattr(Filter, kind)(order, f0).sos_coefficients(T)
    r = max(abs(p) for row in sos for p in np.roots(row[3:]) if row[3:].any())
    n = int(min(2e6, max(1e3, math.log(1e-13) / math.log(r)))) if r > 0 else 1000
    x = np.zeros(n)
    x[:3] = np.array([1.0, -2.0, 1.0]) / T ** 2
    return float(np.sum(np.abs(sosfilt(sos, x))))


def _em_ok(dev: Device, ctl: Controller, M: float, tol: float, f: NDArray[np.float64]) -> NDArray[np.bool_]:
    """|Im Z/w - (m + M)| <= tol |m + M| at frequencies f [Hz] (eq. 40, continuous model)."""
    w = 2 * math.pi * f
    em = mwidth.closed_loop_impedance(w, dev, ctl).imag / w
    return np.abs(em - (dev.m + M)) <= tol * abs(dev.m + M)


def check_design(design_json: str, ini: str, analyze_json: str) -> None:
    """mwidth design --json's answer against: its own --ini file (the law, the
    identified device, the gate's settings), mwidth analyze --config on that
    file (the daemon's gate, mw_gate_run), the closed-loop poles at the edges
    of the stable range, eq. 37 from an impulse response summed here, and the
    accurate band from eq. 40 on a dense grid."""
    s = load()
    d = json.loads(Path(design_json).read_text())
    if not d.get("feasible") or not d.get("best"):
        fail(f"mwidth design found no feasible design for M = {d.get('M')} kg "
             f"(blocked by {d.get('blocking_constraint')})")
    b, p = d["best"], d["problem"]
    kind, order, f0 = b["filter"]["kind"], int(b["filter"]["order"]), float(b["filter"]["f0"])
    M, T, delay, margin, tol = float(d["M"]), float(p["T"]), int(p["delay"]), float(p["margin"]), float(p["tolerance"])
    lo, hi = (float(v) for v in b["M_allowed"])
    nf = float(b["noise_free_M"])

    # the problem is the one the tutorial asked: the identified device, the data sheet's delta
    for k in ("m", "b", "c"):
        if float(p["device"][k]) != s["id"][k]:
            fail(f"design's device {k} = {p['device'][k]} is not the identified {s['id'][k]}")
    if float(p["device"]["delta"]) != DELTA:
        fail(f"design's delta = {p['device']['delta']} is not the data sheet's {DELTA}")

    # its --ini file says the same
    cfg = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cfg.optionxform = str           # type: ignore[assignment,method-assign]   # law.M, law.K: case matters
    cfg.read(ini)
    law, dev_ini, pre = cfg["law"], cfg["device"], cfg["preflight"]
    want = {("law", "renderer"): "direct", ("law", "filter"): kind, ("law", "n"): str(order),
            ("device", "preset"): "custom", ("preflight", "delay"): str(delay)}
    for (sec, key), v in want.items():
        if cfg[sec].get(key) != v:
            fail(f"{ini}: {sec}.{key} = {cfg[sec].get(key)!r}, design says {v!r}")
    nums = {("law", "f0"): f0, ("law", "M"): M, ("law", "K"): 0.0, ("law", "B"): 0.0,
            ("device", "m"): s["id"]["m"], ("device", "b"): s["id"]["b"], ("device", "c"): s["id"]["c"],
            ("device", "delta"): DELTA, ("device", "workspace_m"): WORKSPACE,
            ("preflight", "margin"): margin, ("daemon", "period_us"): T * 1e6}
    for (sec, key), v in nums.items():
        got = cfg[sec].get(key)
        if got is None or not math.isclose(float(got), v, rel_tol=1e-12, abs_tol=0.0):
            fail(f"{ini}: {sec}.{key} = {got!r}, design says {v!r}")
    envs = [e.strip() for e in pre["envs"].split(",")]
    if sorted(envs) != sorted(mwidth.environment_names()):
        fail(f"{ini}: preflight.envs = {pre['envs']}, the tutorial asked for every preset environment")

    # the daemon's gate on that file (mwidth analyze --config: mw_gate_run, the daemon's code)
    a = json.loads(Path(analyze_json).read_text())["preflight"]
    stable = [float(v) for v in a["M_stable"]]
    for got, exp, what in ((a["M_allowed"][0], lo, "M_allowed low"), (a["M_allowed"][1], hi, "M_allowed high"),
                           (a["noise_free_M_max"], nf, "noise-free bound")):
        if not close(float(got), exp, 1e-9):
            fail(f"the gate's {what} {got} (mwidth analyze --config {ini}) is not design's {exp}")
    if not (a["stable_ok"] and a["noise_ok"]):
        fail(f"the gate does not pass M = {M} kg: stable {a['stable_ok']}, noise-free {a['noise_ok']}")
    if not (lo < M < hi and abs(M) <= nf):
        fail(f"M = {M} kg is not inside design's own answer [{lo}, {hi}] kg, |M| <= {nf} kg")

    # the stable range by the closed-loop poles (the gate finds it by eq. 21's crossings)
    dev = Device(m=s["id"]["m"], b=s["id"]["b"])
    for edge in stable:
        inside = _radius(dev, kind, order, f0, T, delay, edge * (1 - 1e-3), envs)
        outside = _radius(dev, kind, order, f0, T, delay, edge * (1 + 1e-3), envs)
        if not (inside < 1 < outside):
            fail(f"the stable edge M = {edge} kg is not where a pole leaves the unit circle "
                 f"(radius {inside} just inside, {outside} just outside)")
    if not math.isclose(lo, (1 - margin) * stable[0], rel_tol=1e-9) or \
            not math.isclose(hi, (1 - margin) * stable[1], rel_tol=1e-9):
        fail(f"design's M_allowed [{lo}, {hi}] is not the stable range {stable} less the margin {margin}")
    r_M = _radius(dev, kind, order, f0, T, delay, M, envs)      # reported: how far inside M is

    # eq. 37 from the impulse response of D H summed here
    nf_here = 2 * s["id"]["c"] / (DELTA * _l1_impulse(kind, order, f0, T))
    if not close(nf_here, nf, 1e-6):
        fail(f"eq. 37 from the impulse response gives {nf_here} kg, design says {nf} kg")

    # the accurate band: eq. 40 within tol up to the band on a dense grid, and not just above it
    ctl = _controller(kind, order, f0, T, delay, M)
    band = float(b["band_hz"])
    f = np.geomspace(float(d["resolution"]["band_from_hz"]), band, 4000)
    if not _em_ok(dev, ctl, M, tol, f).all():
        bad = f[~_em_ok(dev, ctl, M, tol, f)][0]
        fail(f"the effective mass leaves {tol:g} of m + M at {bad:g} Hz, inside design's band {band:g} Hz")
    above = np.geomspace(band, band * 1.005, 50)
    if _em_ok(dev, ctl, M, tol, above).all():
        fail(f"the effective mass is still within {tol:g} of m + M 0.5 % above design's band {band:g} Hz")

    s["design"] = {"kind": kind, "order": order, "f0": f0, "M": M, "band": band, "allowed": [lo, hi],
                   "stable": stable, "noise_free": nf, "noise_free_here": nf_here, "active": b["active_constraint"],
                   "slack": b["slack"], "pareto": len(d["pareto"]), "radius_M": r_M, "tolerance": tol,
                   "envs": envs}
    save(s)


_RANGE = re.compile(r"stable range M in \[(\S+), (\S+)\] kg.*allowed with margin \[(\S+), (\S+)\] kg")
_NOISE = re.compile(r"noise-free \|M\| <= (\S+) kg")


def check_dry_run(path: str) -> None:
    """The daemon's preflight (C, rt/preflight.c) on design.ini against design's answer."""
    s = load()
    text = Path(path).read_text()
    m, n = _RANGE.search(text), _NOISE.search(text)
    if not m or not n:
        fail(f"no preflight range or noise bound in {path}")
    stable = [float(m.group(1)), float(m.group(2))]
    allowed = [float(m.group(3)), float(m.group(4))]
    d = s["design"]
    for a, b in zip(stable + allowed + [float(n.group(1))], d["stable"] + d["allowed"] + [d["noise_free"]]):
        if not close(a, b, 1e-5):        # the daemon prints 6 digits
            fail(f"--dry-run's range {stable} / {allowed} / {n.group(1)} differs from design's "
                 f"{d['stable']} / {d['allowed']} / {d['noise_free']}")
    if f"M = {d['M']:g} kg: stable, noise-free" not in text:
        fail(f"--dry-run does not pass M = {d['M']:g} kg as stable and noise-free")
    s["dry_run"] = {"stable": stable, "allowed": allowed}
    save(s)


# ---- step 5 ----------------------------------------------------------------------

def plot(run: str, pred: str, pred0: str, png: str) -> None:
    """The logged run against mwidth simulate's prediction (peak within PEAK_TOL, no fault), and the plot."""
    s = load()
    d = read_csv(run)
    p, p0 = read_csv(pred), read_csv(pred0)
    t, x = d["t"], d["x"]
    k = min(len(t), len(p["t"]))
    err = x[:k] - p["x"][:k]
    peak, peak_p, peak_0 = float(np.max(np.abs(x))), float(np.max(np.abs(p["x"]))), float(np.max(np.abs(p0["x"])))
    flags = d["flags"].astype(int)
    s["run"] = {"peak": peak, "peak_pred": peak_p, "peak_M0": peak_0,
                "rms_err": float(np.sqrt(np.mean(err ** 2))), "max_err": float(np.max(np.abs(err))),
                "samples": int(len(t)),
                # MW_REC_FAULT and MW_REC_OVERRUN of rt/ring.h
                "faults": int(np.count_nonzero(flags & 0x08)),
                "overruns": int(np.count_nonzero(flags & 0x04))}
    save(s)
    if s["run"]["faults"]:
        fail(f"the run logged {s['run']['faults']} fault rows")
    if abs(peak / peak_p - 1) > PEAK_TOL:
        fail(f"logged peak {peak * 1e3:.3f} mm is not the predicted {peak_p * 1e3:.3f} mm within "
             f"{100 * PEAK_TOL:g} %")
    if not peak < peak_0:
        fail(f"the run with M moved {peak * 1e3:.3f} mm, not less than the {peak_0 * 1e3:.3f} mm without it")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    dsn = s["design"]
    law = f"{dsn['kind']} order {dsn['order']}, f0 = {dsn['f0']:.4g} Hz, M = {dsn['M'] * 1e3:g} g"
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    ax.plot(p0["t"], p0["x"] * 1e3, color="0.6", ls="--", lw=1, label="predicted, no virtual mass (M = 0)")
    ax.plot(p["t"], p["x"] * 1e3, color="#c33", lw=2.2, alpha=0.6,
            label=f"predicted: mwidth simulate, identified model, M = {dsn['M'] * 1e3:g} g")
    ax.step(t, x * 1e3, where="post", color="k", lw=0.9, label="logged by mwidth-rtd (sim robot), x [quantized]")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [mm]")
    ax.set_title(f"Impulse on the robot: {law}", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def numbers(out: str) -> None:
    """Every number the page quotes, as rst substitutions."""
    s = load()
    i, d, r = s["id"], s["design"], s["run"]

    def g(x: float) -> str:
        return f"{x * 1e3:.1f} g"

    others = ", ".join(f"{k} {v:.3g}" for k, v in d["slack"].items() if k != d["active"])
    sub = {
        "m_id": f"{i['m']:.4f} kg", "b_id": f"{i['b']:.4f} N·s/m", "c_id": f"{i['c']:.4f} N",
        "m_err": f"{100 * i['m_err']:+.1f} %", "b_err": f"{100 * i['b_err']:+.1f} %",
        "c_err": f"{100 * i['c_err']:+.1f} %",
        "stroke": f"{s['chirp_stroke']:.2f} m",
        "choice": f"**{d['kind']} order {d['order']}, f0 = {d['f0']:.4g} Hz**",
        "M": f"{d['M'] * 1e3:g} g",
        "M_over_m": f"{d['M'] / i['m']:.2f}", "heavier": f"{(i['m'] + d['M']) / i['m']:.2f}",
        "band": f"{d['band']:.3g} Hz", "tolerance": f"{100 * d['tolerance']:g} %",
        "active": d["active"], "slack": others, "pareto": f"{d['pareto']}",
        "allowed_lo": g(d["allowed"][0]), "allowed_hi": g(d["allowed"][1]),
        "stable_lo": g(d["stable"][0]), "stable_hi": g(d["stable"][1]),
        "noise_free": f"{d['noise_free'] * 1e3:.3f} g", "radius_M": f"{d['radius_M']:.5f}",
        "dry_lo": f"{s['dry_run']['allowed'][0]:g} kg", "dry_hi": f"{s['dry_run']['allowed'][1]:g} kg",
        "peak": f"{r['peak'] * 1e3:.3f} mm", "peak_pred": f"{r['peak_pred'] * 1e3:.3f} mm",
        "peak_M0": f"{r['peak_M0'] * 1e3:.3f} mm",
        "rms_err": f"{r['rms_err'] * 1e6:.1f} µm", "max_err": f"{r['max_err'] * 1e6:.1f} µm",
        "counts_err": f"{r['max_err'] / DELTA:.1f}",
    }
    lines = ["..  generated by docs/tutorial.sh: do not edit", ""]
    lines += [f".. |{k}| replace:: {v}" for k, v in sub.items()]
    Path(out).write_text("\n".join(lines) + "\n")


def readme_claims(s: dict[str, Any]) -> list[str]:
    """What the README's tutorial section states about this run, as it states it."""
    i, d, r = s["id"], s["design"], s["run"]

    def num(x: float, digits: int = 3) -> str:
        return f"{x:.{digits}g}".replace("-", "\u2212")

    lo, hi = d["allowed"]
    return [f"m = {i['m']:.6g} kg, b = {i['b']:.6g} N*s/m, c = {i['c']:.6g} N",
            f"--m {i['m']:.6g} --b {i['b']:.6g} --c {i['c']:.6g} --delta {DELTA_ARG}",
            f"--M {d['M']:g} --ini design.ini",
            f"`mwidth design` answers {d['kind']} order {d['order']} at f0 = {d['f0']:.3g} Hz",
            f"--filter {d['kind']} --n {d['order']}", f"--f0 {d['f0']:.6g} --M {d['M']:g}",
            f"within {100 * d['tolerance']:g} % of m + M up to {d['band']:.3g} Hz",
            f"M allowed in [{num(lo)}, {num(hi)}] kg",
            f"noise-free up to {d['noise_free']:.3f} kg (the active constraint)" if d["active"] == "noise"
            else f"noise-free up to {d['noise_free']:.3f} kg",
            f"the predicted {r['peak_pred'] * 1e3:.1f} mm within {100 * abs(r['peak'] / r['peak_pred'] - 1):.1f} %",
            f"({r['peak_M0'] * 1e3:.1f} mm without the virtual mass)"]


def check_readme(path: str) -> None:
    """The README's tutorial section states this run's numbers (the section
    that starts with '## Tutorial'); a claim it no longer makes fails."""
    s = load()
    text = Path(path).read_text()
    m = re.search(r"^## Tutorial.*?(?=^## )", text, re.S | re.M)
    if not m:
        fail(f"{path} has no '## Tutorial' section")
    section = " ".join(m.group(0).split())         # lines wrapped anywhere
    missing = [c for c in readme_claims(s) if " ".join(c.split()) not in section]
    if missing:
        fail(f"{path}'s tutorial section does not state this run's " + "; ".join(repr(c) for c in missing))


STEPS: dict[str, Callable[..., None]] = {
    "identified": identified, "check-design": check_design, "check-dry-run": check_dry_run,
    "plot": plot, "numbers": numbers, "check-readme": check_readme}


def main(argv: list[str]) -> None:
    """tutorial.py STEP ARGS...: one step (see the module's docstring)."""
    if not argv or argv[0] not in STEPS:
        fail(f"usage: tutorial.py {{{'|'.join(STEPS)}}} ARGS...")
    STEPS[argv[0]](*argv[1:])


if __name__ == "__main__":
    main(sys.argv[1:])
