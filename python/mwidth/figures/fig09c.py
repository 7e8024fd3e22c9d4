# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 9(c): Nyquist contour of L(jw) = M Lbar(jw) (eq. 23, continuous, Fig. 3's
loop with n = 3, M = +-m) and the describing-function loci -1/N(A) and 1/N(A)
(eq. 26): intersections are predicted limit cycles (eq. 27)."""
from __future__ import annotations

import numpy as np

from . import pyplot
from .. import Controller, Device, Environment, Filter, device, environment
from ..limitcycle import describing_function
from ..stability import loop_response

FIGURE = "9c"
TITLE = "Nyquist of L(jw) with -1/N(A) (Fig. 9c)"


def data(w=None, A=None):
    """(L(jw) for M = m, -1/N(A), A)."""
    w = np.geomspace(1.0, 3e3, 3000) if w is None else np.asarray(w, dtype=float)
    A = np.linspace(0.05, 6.0, 600) if A is None else np.asarray(A, dtype=float)
    d, e = device("medium"), environment("medium")
    L = d.m * loop_response(w, Device(m=d.m, b=d.b), Controller(1e-3, Filter.cascade(3, w0=180.0)),
                            env=Environment(me=e.me, be=e.be, ke=e.ke), model="continuous")
    return L, -1.0 / describing_function(A), A


def render(path: str) -> None:
    plt = pyplot()
    L, mN, A = data()
    fig, ax = plt.subplots(figsize=(6.5, 5))
    ax.plot(L.real, L.imag, label="L(jw), M = m")
    ax.plot(-L.real, -L.imag, label="L(jw), M = -m")
    ax.plot(mN, 0 * mN + 0.02, "r.", ms=2, label="-1/N(A) (M > 0)")
    ax.plot(-mN, 0 * mN - 0.02, "m.", ms=2, label="1/N(A) (M < 0)")
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlim(-2.5, 2.5)
    ax.set_ylim(-2, 2)
    ax.set_xlabel("Re")
    ax.set_ylabel("Im")
    ax.set_title("Limit cycles where L meets -1/N(A) (eq. 27)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
