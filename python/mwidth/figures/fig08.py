# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 8: negative-M stability boundaries |M_min|/(m + me) versus w_n for
several zeta (eqs. 17-18), medium device with me = 0.2 kg, n = 2, f0 = 25 Hz,
T = 1 ms, discrete model; the uncoupled bound as a reference line."""
from __future__ import annotations

import numpy as np

from . import pyplot
from .. import Controller, Device, Environment, Filter, device
from ..stability import stability_bounds

FIGURE = 8
TITLE = "Negative M stability boundaries vs w_n and zeta (Fig. 8)"
ZETAS = (0.05, 0.1, 0.2, 0.4, 0.7, 1.0)


def data(wn=None, zetas=ZETAS, me: float = 0.2):
    """(w_n [rad/s], {zeta: |M_min|/(m+me)}, uncoupled |M_min|/m)."""
    wn = np.geomspace(2.0, 300.0, 60) if wn is None else np.asarray(wn, dtype=float)
    d = device("medium")
    Mt = d.m + me
    out = {}
    for z in zetas:
        vals = []
        for w in wn:
            be = max(2 * z * w * Mt - d.b, 0.0)
            r = stability_bounds(Device(m=d.m, b=d.b), Controller(1e-3, Filter.cascade(2, 25.0)),
                                 env=Environment(me=me, be=be, ke=float(w) ** 2 * Mt))
            vals.append(-r.M_min / Mt)
        out[z] = np.array(vals)
    un = -stability_bounds(Device(m=d.m, b=d.b), Controller(1e-3, Filter.cascade(2, 25.0))).M_min / d.m
    return wn, out, un


def render(path: str) -> None:
    plt = pyplot()
    wn, cur, un = data()
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for z, y in cur.items():
        ax.semilogx(wn, y, label=f"zeta = {z:g}")
    ax.axhline(un, color="k", ls="--", lw=1, label=f"uncoupled |M_min|/m = {un:.3f}")
    ax.axhline(1.0, color="gray", ls=":", lw=1)
    ax.set_xlabel("w_n [rad/s]")
    ax.set_ylabel("stable |M| / (m + me)")
    ax.set_ylim(0, 1.6)
    ax.set_title("Negative M (stable under the curves), n = 2, f0 = 25 Hz, 1 kHz")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
