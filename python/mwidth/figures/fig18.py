# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 18: closed-loop identification (Sec. VII-C): fitted mass ratio m_hat/m
and damping b_hat of eq. (41) versus the commanded M/m, f0 = 5 and 15 Hz,
n = 2, chirp 0.1-5 Hz over 20 s, on the full hybrid model (Phantom l2)."""
from __future__ import annotations

import numpy as np

from . import pyplot
from .. import Controller, Device, Filter
from ..experiments import apparent_impedance
from ..presets import device

FIGURE = 18
TITLE = "Closed-loop apparent mass and damping vs commanded M (virtual chirp identification)"

LABEL = {"l2": "ℓ2 fit (eq. 42)", "l1": "ℓ1 fit (eq. 43)"}

def data(ratios=(-0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0), f0=(5.0, 15.0)):
    """{(f0, objective): (M/m, m_hat/m, b_hat [N*s/m])}."""
    d = device("phantom-l2")
    Ms = [r * d.m for r in ratios]
    out = {}
    for f in f0:
        for obj in ("l2", "l1"):
            res = apparent_impedance(Ms, device=Device(m=d.m, b=d.b, c=d.c, delta=d.delta),
                                     controller=Controller(1e-3, Filter.cascade(2, f)), objective=obj)
            out[(f, obj)] = (np.array(ratios), np.array([r.m_hat for r in res]) / d.m,
                             np.array([r.b_hat for r in res]))
    return out


def render(path: str) -> None:
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 4))
    for i, ((f, obj), (r, mh, bh)) in enumerate(data().items()):
        col = f"C{int(f == 15.0)}"
        mk = "o" if obj == "l2" else "x"
        a1.plot(r, mh, mk + "-", color=col, mfc="none", label=f"f0 = {f:g} Hz, {LABEL[obj]}")
        a2.plot(r, bh, mk + "-", color=col, mfc="none", label=f"f0 = {f:g} Hz, {LABEL[obj]}")
    rr = np.linspace(-0.5, 5.0, 2)
    a1.plot(rr, 1 + rr, "k:", label="ideal 1 + M/m")
    a1.set_xlabel("commanded M / m")
    a1.set_ylabel("fitted mass ratio m_hat / m")
    a2.axhline(device("phantom-l2").b, color="k", ls=":", label="device b")
    a2.set_xlabel("commanded M / m")
    a2.set_ylabel("fitted damping b_hat [N s/m]")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
        a.legend(fontsize=7)
    fig.suptitle("Fig. 18: chirp identification of the closed loop (eq. 41), n = 2, Phantom (ℓ2 fit)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
