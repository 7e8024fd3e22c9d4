# SPDX-License-Identifier: BSD-3-Clause
"""Which low-pass family? The Phantom (phantom-l2, Table IV) at T = 1 ms with
one sample of delay, for the paper's cascade and the Butterworth and Bessel
designs (mwidth.Filter) at orders 1-4, against the cut-off f0:

(a) the noise-free |M| of eq. (37), 2c / (delta ||D H||_1);
(b) the stable M range over the preset environments none, soft, medium and
    rigid (eq. 21, discrete model): max M_min .. min M_max;
(c) the accurate band for M = +0.1 kg and for M = -0.3 m: the highest operator
    frequency f such that at every frequency up to f the effective mass
    Im Z / w of eq. (40) (continuous model, the device alone) is within 10 %
    of m + M. Null (nan) where that M is outside (b)'s uncoupled stable range
    (no rendering to be accurate) or inaccurate already at the lowest
    frequency of the scan (0.1 Hz).

The numbers are also written as JSON beside the image (``data_json``)."""
from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

from . import pyplot
from ..accuracy import closed_loop_impedance
from ..controller import Controller
from ..filter import Filter
from ..norm import noise_free_mass
from ..presets import Device, Environment, device, environment
from ..stability import stability_bounds

FIGURE = "filters"
TITLE = "Filter families: noise-free mass, stable range and accurate band vs f0 (Phantom, T = 1 ms)"

DEVICE = "phantom-l2"
T = 1e-3
DELAY = 1
FAMILIES = ("cascade", "butter", "bessel")
ORDERS = (1, 2, 3, 4)
ENVS = ("none", "soft", "medium", "rigid")
TOL = 0.1
F_SCAN = (0.1, 450.0)        # operator frequencies of the accuracy scan [Hz] (Nyquist: 500 Hz)
# a log grid 5..200 Hz, with the round cut-offs the README quotes
F0_DEFAULT = np.unique(np.r_[np.geomspace(5.0, 200.0, 40), 10.0, 25.0, 50.0, 100.0])
_MAKE = {k: getattr(Filter, k) for k in FAMILIES}


def masses(m: float) -> dict[str, float]:
    """The two rendered masses of panel (c): +0.1 kg and -0.3 m [kg]."""
    return {"M=+0.1kg": 0.1, "M=-0.3m": -0.3 * m}


def accurate_band(dev: Device, ctl: Controller, f_scan: np.ndarray, tol: float = TOL) -> float:
    """Highest f [Hz] with |EM(f')/(m + M) - 1| <= tol for every f' <= f
    (eq. 40, continuous model, no environment); the crossing between the last
    accurate and the first inaccurate scan frequency by bisection. nan if the
    first scan frequency is not accurate; the scan's end if all are."""
    ideal = dev.m + ctl.M

    def err(f: np.ndarray) -> np.ndarray:
        w = 2 * math.pi * np.asarray(f, dtype=float)
        Z = closed_loop_impedance(w, dev, ctl)
        return np.abs(Z.imag / w / ideal - 1.0) - tol

    e = err(f_scan)
    bad = np.nonzero(e > 0)[0]
    if bad.size == 0:
        return float(f_scan[-1])
    k = int(bad[0])
    if k == 0:
        return math.nan
    lo, hi = float(f_scan[k - 1]), float(f_scan[k])
    for _ in range(40):
        mid = math.sqrt(lo * hi)
        if err(np.array([mid]))[0] > 0:
            hi = mid
        else:
            lo = mid
    return lo


def data(f0: Optional[np.ndarray] = None, orders=ORDERS, families=FAMILIES, n_scan: int = 800) -> dict[str, Any]:
    """Every number of the figure: {"f0" [Hz], "families": {kind: {order:
    {"noise_free" [kg], "stable_min", "stable_max" [kg], "uncoupled_min",
    "uncoupled_max" [kg], "band": {mass label: [Hz]}}}}, and the setting}."""
    f0 = F0_DEFAULT if f0 is None else np.asarray(f0, dtype=float)
    dev = device(DEVICE)
    dmb = Device(dev.m, dev.b)
    envs = [environment(e) for e in ENVS]
    col = lambda k: np.array([getattr(e, k) for e in envs])[:, None, None, None]  # noqa: E731
    ctls = np.array([[[Controller(T, _MAKE[k](n, float(f)), DELAY) for f in f0] for n in orders]
                     for k in families], dtype=object)
    r = stability_bounds(dmb, ctls[None], Environment(col("me"), col("be"), col("ke")))
    f_scan = np.geomspace(*F_SCAN, n_scan)
    Ms = masses(dev.m)
    out: dict[str, Any] = {}
    for i, kind in enumerate(families):
        out[kind] = {}
        for j, n in enumerate(orders):
            row: dict[str, Any] = {
                "noise_free": [noise_free_mass(dev, c) for c in ctls[i, j]],
                "stable_min": np.max(r.M_min[:, i, j], axis=0).tolist(),
                "stable_max": np.min(r.M_max[:, i, j], axis=0).tolist(),
                "uncoupled_min": r.M_min[0, i, j].tolist(),
                "uncoupled_max": r.M_max[0, i, j].tolist(),
                "band": {}}
            for label, M in Ms.items():
                band = []
                for k, c in enumerate(ctls[i, j]):
                    if not row["uncoupled_min"][k] < M < row["uncoupled_max"][k]:
                        band.append(math.nan)
                        continue
                    band.append(accurate_band(dmb, Controller(T, c.filter, DELAY, M=M), f_scan))
                row["band"][label] = band
            out[kind][str(n)] = row
    return {"device": DEVICE, "m": dev.m, "b": dev.b, "c": dev.c, "delta": dev.delta,
            "T": T, "delay": DELAY, "environments": list(ENVS), "tolerance": TOL,
            "masses": Ms, "accuracy_model": "continuous (eq. 40), device alone",
            "stability_model": "discrete (eq. 22), with the delay", "f_scan": list(F_SCAN),
            "f0": f0.tolist(), "families": out}


def data_json() -> dict[str, Any]:
    """The figure's data for the JSON file beside the image (nan -> null by the writer)."""
    return data()


def render(path: str, d: Optional[dict[str, Any]] = None) -> None:
    plt = pyplot()
    d = data() if d is None else d
    f0 = np.array(d["f0"])
    fams = list(d["families"])
    labels = list(d["masses"])
    rows = 3 + len(labels) - 1
    fig, axes = plt.subplots(rows, len(fams), figsize=(4.2 * len(fams), 2.9 * rows), sharex=True, sharey="row")
    colors = plt.get_cmap("viridis")(np.linspace(0.0, 0.85, len(d["families"][fams[0]])))
    m = d["m"]
    for c, kind in enumerate(fams):
        for (n, row), col in zip(d["families"][kind].items(), colors):
            lab = f"order {n}"
            axes[0, c].semilogy(f0, np.array(row["noise_free"]) * 1e3, color=col, label=lab)
            axes[1, c].plot(f0, np.array(row["stable_max"]) / m, color=col, label=lab)
            axes[1, c].plot(f0, np.array(row["stable_min"]) / m, color=col, ls="--")
            for k, lbl in enumerate(labels):
                band = np.array([np.nan if v is None else v for v in row["band"][lbl]], dtype=float)
                axes[2 + k, c].loglog(f0, band, color=col, label=lab)
        axes[0, c].set_title(kind, fontsize=10)
        axes[1, c].set_yscale("symlog", linthresh=1.0)
        axes[1, c].axhline(0.0, color="k", lw=0.5)
        axes[-1, c].set_xlabel("cut-off f0 [Hz]")
        for a in axes[:, c]:
            a.set_xscale("log")
            a.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_ylabel("(a) noise-free |M| [g], eq. 37")
    axes[1, 0].set_ylabel("(b) stable M / m, 4 envs\n(solid max, dashed min)")
    for k, lbl in enumerate(labels):
        axes[2 + k, 0].set_ylabel(f"(c) accurate band [Hz]\n{lbl.replace('M=', 'M = ')}, ±{100 * d['tolerance']:g} %")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(f"{d['device']}, T = {d['T'] * 1e3:g} ms, delay {d['delay']}: eq. 37, eq. 21 over "
                 f"{', '.join(d['environments'])}, eq. 40 (continuous, device alone)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
