# SPDX-License-Identifier: BSD-3-Clause
"""Figs. 3-4: Bode plots of the continuous loop L(s) (eq. 15) for |M/m| = 1,
medium device, w0 = 180 rad/s: Fig. 3 over sample time and filter order
(medium environment), Fig. 4 over the environments (n = 3, T = 1 ms). The
phase for -M is the +M phase minus 180 degrees."""
from __future__ import annotations

import numpy as np

from . import pyplot
from .. import Controller, Device, Environment, Filter, device, environment
from ..stability import loop_response

FIGURE = "3-4"
TITLE = "Bode of L(s), eq. 15 (Figs. 3 and 4)"


def data(w=None):
    """(w [rad/s], {label: L(jw)} for Fig. 3, {label: L(jw)} for Fig. 4), M = m."""
    w = np.geomspace(1.0, 1e4, 800) if w is None else np.asarray(w, dtype=float)
    d, e = device("medium"), environment("medium")
    f3 = {}
    for T in (1e-3, 1e-4):
        for n in (1, 2, 3):
            f3[f"T = {T:g} s, n = {n}"] = d.m * loop_response(w, Device(m=d.m, b=d.b),
                                                              Controller(T, Filter.cascade(n, w0=180.0)),
                                                              env=Environment(me=e.me, be=e.be, ke=e.ke),
                                                              model="continuous")
    f4 = {}
    for en in ("soft", "medium", "rigid"):
        e = environment(en)
        f4[en] = d.m * loop_response(w, Device(m=d.m, b=d.b), Controller(1e-3, Filter.cascade(3, w0=180.0)),
                                     env=Environment(me=e.me, be=e.be, ke=e.ke), model="continuous")
    return w, f3, f4


def render(path: str) -> None:
    plt = pyplot()
    w, f3, f4 = data()
    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True)
    for col, curves, title in ((0, f3, "Fig. 3: T and n (medium env.)"), (1, f4, "Fig. 4: environments (n = 3)")):
        for lab, L in curves.items():
            ax[0, col].semilogx(w, 20 * np.log10(np.abs(L)), label=lab)
            ax[1, col].semilogx(w, np.degrees(np.unwrap(np.angle(L))), label=lab)
        ax[1, col].axhline(-180, color="k", lw=0.8, ls="--")
        ax[1, col].axhline(0, color="k", lw=0.8, ls=":")
        ax[0, col].set_title(title)
        ax[0, col].set_ylabel("|L| [dB]")
        ax[1, col].set_ylabel("phase of L, +M [deg] (-M: minus 180)")
        ax[1, col].set_xlabel("w [rad/s]")
        ax[0, col].legend(fontsize=7)
        # phase ticks at multiples of 90 degrees (labelled every 180 on a long range)
        lo, hi = ax[1, col].get_ylim()
        step = 90 if hi - lo <= 540 else 180
        ax[1, col].set_yticks(np.arange(np.ceil(lo / step) * step, hi + 1e-9, step))
        ax[1, col].set_yticks(np.arange(np.ceil(lo / 90) * 90, hi + 1e-9, 90), minor=True)
        for a in ax[:, col]:
            a.grid(True, which="both", alpha=0.3)
    fig.suptitle("Continuous loop L(s), |M/m| = 1, w0 = 180 rad/s")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
