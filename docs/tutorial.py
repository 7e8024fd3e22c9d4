# SPDX-License-Identifier: BSD-3-Clause
"""The computing steps of the tutorial (docs/tutorial.rst), called by
docs/tutorial.sh between the commands a user types. Each step reads and
extends ``state.json`` in the working directory, checks what it can check
against an independent source (the sim's true device, the daemon's own
preflight, the simulator), and exits 1 with a message when a check fails, so
that a tutorial that no longer works fails the docs build.

    tutorial.py identified FILE.json          identify's answer -> state
    tutorial.py design                        step 3: n, f0 and M from the design region
    tutorial.py check-analyze FILE.json       analyze's ranges against step 3's
    tutorial.py write-ini                     device.ini and law.ini for the daemon
    tutorial.py check-dry-run FILE.txt        the daemon's preflight against step 3
    tutorial.py plot RUN.csv PRED.csv PRED0.csv OUT.png
    tutorial.py numbers OUT.rst               every number as an rst substitution
"""
from __future__ import annotations

import csv
import json
import math
import re
import sys
from pathlib import Path

import numpy as np

import mwidth

STATE = Path("state.json")
# The sim backend's robot: the Phantom Premium 1.5 of Table IV (l2 row), the
# default device.preset of mwidth-rtd. The tutorial never feeds these to the
# design; they are what the identification is checked against.
TRUE = {"m": 0.094, "b": 0.13, "c": 0.11}
DELTA = 52.5e-6          # encoder resolution [m/count]: from the robot's data sheet
T = 1e-3                 # daemon.period_us = 1000
DELAY = 1                # preflight.delay: a USB device applies each command a period later
MARGIN = 0.1             # preflight.margin
ACC_FREQ, ACC_TOL = 5.0, 0.1   # accurate: |E_M/(m+M) - 1| <= 10 % and E_D >= 0 at 5 Hz
SAFETY = 0.9             # M is 90 % of the design region's edge
N_GRID = (1, 2, 3, 4)
F0_GRID = (10.0, 15.0, 20.0, 25.0, 30.0, 40.0, 50.0, 60.0, 80.0)


def load() -> dict:
    return json.loads(STATE.read_text()) if STATE.exists() else {}


def save(s: dict) -> None:
    STATE.write_text(json.dumps(s, indent=1) + "\n")


def fail(msg: str) -> None:
    print(f"tutorial: FAILED: {msg}", file=sys.stderr)
    sys.exit(1)


def identified(path: str, log: str) -> None:
    r = json.loads(Path(path).read_text())
    s = load()
    # the six digits identify prints: what a user carries to the next steps
    s["id"] = {k: float(f"{float(r[k]):.6g}") for k in ("m", "b", "c")}
    s["chirp_stroke"] = float(np.max(np.abs(read_csv(log)["x"])))
    for k, v in list(s["id"].items()):
        err = v / TRUE[k] - 1
        s["id"][f"{k}_err"] = err
        # Sec. VII-C: a 20 s chirp identifies the Phantom to about 1 %
        if abs(err) > 0.05:
            fail(f"identified {k} = {v:g} is {100 * err:+.1f} % from the sim's {TRUE[k]:g}")
    save(s)


def accurate(M: float, dev: dict, n: int, f0: float) -> bool:
    w = 2 * math.pi * ACC_FREQ
    Z = complex(mwidth.closed_loop_impedance(w, mwidth.Device(m=dev["m"], b=dev["b"]),
                                             mwidth.Controller(T, mwidth.Filter.cascade(n, f0), DELAY, M=M)))
    EM, ED = Z.imag / w, Z.real
    return (dev["m"] + M) > 0 and abs(EM / (dev["m"] + M) - 1) <= ACC_TOL and ED >= 0


def accurate_edge(dev: dict, n: int, f0: float, hi: float) -> float:
    """Largest M in [0, hi] accurate at ACC_FREQ (the inaccuracy grows with M)."""
    if accurate(hi, dev, n, f0):
        return hi
    lo = 0.0
    if not accurate(lo, dev, n, f0):
        return 0.0
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if accurate(mid, dev, n, f0) else (lo, mid)
    return lo


def stable_range(dev: dict, n: int, f0: float) -> tuple[float, float, str, str]:
    """Stable M over every preset environment (eq. 21, discrete, DELAY) and
    the environments that set each end."""
    lo, hi, elo, ehi = -math.inf, math.inf, "", ""
    for name in mwidth.environment_names():
        e = mwidth.environment(name)
        r = mwidth.stability_bounds(mwidth.Device(m=dev["m"], b=dev["b"]),
                                    mwidth.Controller(T, mwidth.Filter.cascade(n, f0), DELAY),
                                    env=mwidth.Environment(me=e.me, be=e.be, ke=e.ke))
        if r.M_min > lo:
            lo, elo = r.M_min, name
        if r.M_max < hi:
            hi, ehi = r.M_max, name
    return lo, hi, elo, ehi


def design() -> None:
    s = load()
    dev = dict(s["id"], delta=DELTA)
    rows = []
    for n in N_GRID:
        for f0 in F0_GRID:
            lo, hi, _, ehi = stable_range(dev, n, f0)
            Mq = mwidth.noise_free_mass(mwidth.Device(m=1.0, b=0.0, c=dev["c"], delta=DELTA),
                                        mwidth.Controller(T, mwidth.Filter.cascade(n, f0)))
            up = min((1 - MARGIN) * hi, Mq)
            edge = accurate_edge(dev, n, f0, up)
            bind = "accuracy" if edge < up else ("noise" if Mq < (1 - MARGIN) * hi else "stability")
            rows.append({"n": n, "f0": f0, "M_min": lo, "M_max": hi, "env_max": ehi, "M_noise": Mq,
                         "M_edge": edge, "limit": bind})
    best = max(rows, key=lambda r: r["M_edge"])
    n, f0 = best["n"], best["f0"]
    M = math.floor(SAFETY * best["M_edge"] * 1000) / 1000       # whole grams
    lo, hi, elo, ehi = stable_range(dev, n, f0)
    s["design"] = {"rows": rows, "n": n, "f0": f0, "M": M, "M_edge": best["M_edge"], "limit": best["limit"],
                   "stable": [lo, hi], "stable_env": [elo, ehi],
                   "allowed": [(1 - MARGIN) * lo, (1 - MARGIN) * hi], "M_noise": best["M_noise"],
                   "accurate_at_M": accurate(M, dev, n, f0)}
    # the daemon's default law (n = 2, f0 = 30 Hz), for comparison
    d = next(r for r in rows if r["n"] == 2 and r["f0"] == 30.0)
    s["design"]["default_law_edge"] = d["M_edge"]
    save(s)
    # the table of the tutorial: the largest accurate, noise-free, stable M per (n, f0)
    out = ["   * - n", *[f"     - {f:g} Hz" for f in F0_GRID]]
    for nn in N_GRID:
        out.append(f"   * - {nn}")
        for f in F0_GRID:
            r = next(x for x in rows if x["n"] == nn and x["f0"] == f)
            cell = f"{r['M_edge'] * 1e3:.0f} g ({r['limit'][0]})"
            out.append(f"     - **{cell}**" if r is best else f"     - {cell}")
    Path("design-table.rst").write_text(
        ".. list-table::\n   :header-rows: 1\n   :stub-columns: 1\n\n" + "\n".join(out) + "\n")
    print(f"chosen: n = {n}, f0 = {f0:g} Hz, edge {best['M_edge'] * 1e3:.1f} g (set by {best['limit']}), "
          f"M = {M * 1e3:.0f} g; stable with margin {1e3 * (1 - MARGIN) * lo:.1f} .. {1e3 * (1 - MARGIN) * hi:.1f} g")


def check_analyze(path: str) -> None:
    """analyze --json (the CLI, same C library) against the design's range."""
    s = load()
    r = json.loads(Path(path).read_text())
    got = r["stable_all_environments"]
    lo, hi = s["design"]["stable"]
    if not (math.isclose(got["M_min"], lo, rel_tol=1e-9) and math.isclose(got["M_max"], hi, rel_tol=1e-9)):
        fail(f"analyze's stable range [{got['M_min']}, {got['M_max']}] is not step 3's [{lo}, {hi}]")
    s["analyze"] = {"stable": [got["M_min"], got["M_max"]], "noise_free": r["noise_free_M_max"]}
    save(s)


def write_ini() -> None:
    s = load()
    d, i = s["design"], s["id"]
    Path("device.ini").write_text(
        "; the robot as identified in step 1 (delta and the workspace half-width from its data sheet)\n"
        f"[device]\npreset = custom\nm = {i['m']:.6g}\nb = {i['b']:.6g}\nc = {i['c']:.6g}\ndelta = {DELTA:g}\n"
        "workspace_m = 0.19\n")
    Path("law.ini").write_text(
        "; the law chosen in step 3\n"
        f"[law]\nM = {d['M']:g}\nn = {d['n']}\nf0 = {d['f0']:g}\n")


_RANGE = re.compile(r"stable range M in \[(\S+), (\S+)\] kg.*allowed with margin \[(\S+), (\S+)\] kg")


def check_dry_run(path: str) -> None:
    """The daemon's preflight (C, rt/preflight.c) against step 3 (Python)."""
    s = load()
    text = Path(path).read_text()
    m = _RANGE.search(text)
    if not m:
        fail(f"no preflight range in {path}")
    stable = [float(m.group(1)), float(m.group(2))]
    allowed = [float(m.group(3)), float(m.group(4))]
    for a, b in zip(stable + allowed, s["design"]["stable"] + s["design"]["allowed"]):
        if not math.isclose(a, b, rel_tol=1e-5):        # the daemon prints 6 digits
            fail(f"--dry-run range {stable} / {allowed} differs from step 3's "
                 f"{s['design']['stable']} / {s['design']['allowed']}")
    s["dry_run"] = {"stable": stable, "allowed": allowed}
    save(s)


def read_csv(path: str) -> dict[str, np.ndarray]:
    with open(path) as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}


def plot(run: str, pred: str, pred0: str, png: str) -> None:
    s = load()
    d = read_csv(run)
    p, p0 = read_csv(pred), read_csv(pred0)
    t, x = d["t"], d["x"]
    k = min(len(t), len(p["t"]))
    err = x[:k] - p["x"][:k]
    peak, peak_p, peak_0 = float(np.max(np.abs(x))), float(np.max(np.abs(p["x"]))), float(np.max(np.abs(p0["x"])))
    s["run"] = {"peak": peak, "peak_pred": peak_p, "peak_M0": peak_0,
                "rms_err": float(np.sqrt(np.mean(err ** 2))), "max_err": float(np.max(np.abs(err))),
                "samples": int(len(t)),
                # MW_REC_FAULT and MW_REC_OVERRUN of rt/ring.h
                "faults": int(np.count_nonzero(d["flags"].astype(int) & 0x08)),
                "overruns": int(np.count_nonzero(d["flags"].astype(int) & 0x04))}
    save(s)
    if s["run"]["faults"]:
        fail(f"the run logged {s['run']['faults']} fault rows")
    # the prediction from the identified model: within 5 % of the peak
    if abs(peak / peak_p - 1) > 0.05:
        fail(f"logged peak {peak * 1e3:.3f} mm is not the predicted {peak_p * 1e3:.3f} mm within 5 %")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    dsn = s["design"]
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    ax.plot(p0["t"], p0["x"] * 1e3, color="0.6", ls="--", lw=1, label="predicted, no virtual mass (M = 0)")
    ax.plot(p["t"], p["x"] * 1e3, color="#c33", lw=2.2, alpha=0.6,
            label=f"predicted: mwidth simulate, identified model, M = {dsn['M'] * 1e3:g} g")
    ax.step(t, x * 1e3, where="post", color="k", lw=0.9, label="logged by mwidth-rtd (sim robot), x [quantized]")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [mm]")
    ax.set_title(f"Impulse on the robot: n = {dsn['n']}, f0 = {dsn['f0']:g} Hz, M = {dsn['M'] * 1e3:g} g", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)


def numbers(out: str) -> None:
    s = load()
    i, d, r = s["id"], s["design"], s["run"]

    def g(x: float) -> str:
        return f"{x * 1e3:.1f} g"

    sub = {
        "m_id": f"{i['m']:.4f} kg", "b_id": f"{i['b']:.4f} N·s/m", "c_id": f"{i['c']:.4f} N",
        "m_err": f"{100 * i['m_err']:+.1f} %", "b_err": f"{100 * i['b_err']:+.1f} %",
        "c_err": f"{100 * i['c_err']:+.1f} %",
        "n": f"{d['n']}", "f0": f"{d['f0']:g} Hz",
        "choice": f"**n = {d['n']}, f0 = {d['f0']:g} Hz**", "M_bold": f"**M = {d['M'] * 1e3:g} g**", "M": f"{d['M'] * 1e3:g} g", "M_kg": f"{d['M']:g} kg",
        "M_over_m": f"{d['M'] / i['m']:.2f}", "heavier": f"{(i['m'] + d['M']) / i['m']:.2f}",
        "stroke": f"{s['chirp_stroke']:.2f} m",
        "M_edge": g(d["M_edge"]), "limit": d["limit"], "M_noise": g(d["M_noise"]),
        "stable_lo": g(d["stable"][0]), "stable_hi": g(d["stable"][1]),
        "env_lo": d["stable_env"][0], "env_hi": d["stable_env"][1],
        "allowed_lo": g(d["allowed"][0]), "allowed_hi": g(d["allowed"][1]),
        "default_edge": g(d["default_law_edge"]),
        "dry_lo": f"{s['dry_run']['allowed'][0]:g} kg", "dry_hi": f"{s['dry_run']['allowed'][1]:g} kg",
        "peak": f"{r['peak'] * 1e3:.3f} mm", "peak_pred": f"{r['peak_pred'] * 1e3:.3f} mm",
        "peak_M0": f"{r['peak_M0'] * 1e3:.3f} mm",
        "rms_err": f"{r['rms_err'] * 1e6:.1f} µm", "max_err": f"{r['max_err'] * 1e6:.1f} µm",
        "counts_err": f"{r['max_err'] / DELTA:.1f}",
    }
    lines = ["..  generated by docs/tutorial.sh: do not edit", ""]
    lines += [f".. |{k}| replace:: {v}" for k, v in sub.items()]
    Path(out).write_text("\n".join(lines) + "\n")


def main(argv: list[str]) -> None:
    cmd, *args = argv
    {"identified": identified, "design": design, "check-analyze": check_analyze, "write-ini": write_ini,
     "check-dry-run": check_dry_run, "plot": plot, "numbers": numbers}[cmd](*args)


if __name__ == "__main__":
    main(sys.argv[1:])
