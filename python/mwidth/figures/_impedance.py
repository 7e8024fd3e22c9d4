# SPDX-License-Identifier: BSD-3-Clause
"""Shared body of Figs. 12 and 13: Bode of Z(jw) (eq. 40) and the effective
impedances, Phantom Premium 1.5 (Table IV, l2), f0 = 25 Hz, 1 kHz, n = 1, 2, 3."""
from __future__ import annotations

import numpy as np

from . import pyplot
from .. import Controller, Device, Filter, device
from ..accuracy import closed_loop_impedance, effective_impedance


def data(ratio: float, f=None):
    """(f [Hz], {label: (Z, effective-impedance dict)}) for M = ratio * m."""
    f = np.geomspace(0.1, 100.0, 300) if f is None else np.asarray(f, dtype=float)
    d = device("phantom-l2")
    w = 2 * np.pi * f
    M = ratio * d.m
    out = {}
    for n in (1, 2, 3):
        dev, ctl = Device(m=d.m, b=d.b), Controller(1e-3, Filter.cascade(n, 25.0), M=M)
        out[f"n = {n}"] = (closed_loop_impedance(w, dev, ctl), effective_impedance(w, dev, ctl))
    out["ideal"] = (1j * w * (d.m + M), None)
    out["open loop"] = (1j * w * d.m + d.b, None)
    return f, out, d


def render(path: str, ratio: float, title: str) -> None:
    plt = pyplot()
    f, cur, d = data(ratio)
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for lab, (Z, e) in cur.items():
        ls = "--" if e is None else "-"
        ax[0, 0].loglog(f, np.abs(Z), ls, label=lab)
        ax[1, 0].semilogx(f, np.degrees(np.angle(Z)), ls, label=lab)
        if e is not None:
            ax[0, 1].semilogx(f, e["EM"] / d.m, label=f"EM/m, {lab}")
            ax[1, 1].semilogx(f, e["ED"], label=f"ED, {lab}")
    ax[0, 1].axhline(1 + ratio, color="k", ls="--", lw=1, label="ideal (m + M) / m")
    ax[1, 1].axhline(d.b, color="k", ls=":", lw=1, label="open-loop b")
    ax[1, 1].axhline(0, color="r", lw=0.6)
    ax[1, 0].axhline(90, color="r", lw=0.6)
    ax[0, 0].set_ylabel("|Z| [N*s/m]")
    ax[1, 0].set_ylabel("phase Z [deg]")
    ax[0, 1].set_ylabel("effective mass / m")
    ax[1, 1].set_ylabel("effective damping [N*s/m] (< 0: generating)")
    for a in ax[1]:
        a.set_xlabel("frequency [Hz]")
    for a in ax.ravel():
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
