# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 16: negative-M stability boundary versus the coupling stiffness K for
damping B, n = 3, f0 = 30 Hz, T = 1 ms: analysis and virtual M-sweep."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import pyplot
from .. import Controller, Device, Environment, Filter
from ..experiments import m_sweep
from ..presets import device
from ..stability import stability_bounds

FIGURE = 16
TITLE = "Negative M stability boundary vs coupling stiffness, n = 3, f0 = 30 Hz"


def data(K=(0.0, 100.0, 250.0, 500.0, 1000.0, 2000.0), B=(1.0, 5.0), steps: int = 50):
    """{B: (K [N/m], theory M_min [kg], simulated first unstable M [kg] on the
    full hybrid model, on the linear hybrid model)}."""
    d = device("phantom-l2")
    out = {}
    for b_e in B:
        th, hy, li = [], [], []
        for k in K:
            M = stability_bounds(Device(m=d.m, b=d.b), Controller(1e-3, Filter.cascade(3, 30.0)),
                                 env=Environment(be=b_e, ke=k)).M_min
            kw = dict(env=Environment(be=b_e, ke=k), M_step=M / steps, M_limit=2 * abs(M))
            ctl = Controller(1e-3, Filter.cascade(3, 30.0))
            th.append(M)
            hy.append(m_sweep(device=Device(m=d.m, b=d.b, c=d.c, delta=d.delta), controller=ctl,
                              **kw).M_unstable or np.nan)
            li.append(m_sweep(device=Device(m=d.m, b=d.b, c=0.0), controller=replace(ctl, F_max=1e3), quantize=False,
                              **kw).M_unstable or np.nan)
        out[b_e] = (np.array(K), np.array(th), np.array(hy), np.array(li))
    return out


def render(path: str) -> None:
    plt = pyplot()
    m = device("phantom-l2").m
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for i, (b_e, (K, th, hy, li)) in enumerate(data().items()):
        col = f"C{i}"
        ax.plot(K, th / m, "-", color=col, label=f"B = {b_e:g} N s/m: analysis")
        ax.plot(K, li / m, "x", color=col, ms=7, label="  sweep, linear hybrid")
        ax.plot(K, hy / m, "o", color=col, mfc="none", label="  sweep, friction + encoder")
    ax.set_xlabel("coupling stiffness K [N/m]")
    ax.set_ylabel("most negative stable M / m")
    ax.set_title("Fig. 16: negative M stability, n = 3, f0 = 30 Hz, Phantom (ℓ2 fit)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
