# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 15: positive-M stability boundary versus f0 for a fourth-order filter,
T = 1 ms: the discrete analysis (eq. 21, mw_stability_bounds) and the virtual
M-sweep on the full hybrid model (Phantom-l2 friction and encoder)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import pyplot
from .. import Controller, Device, Environment, Filter
from ..experiments import m_sweep
from ..presets import device
from ..stability import stability_bounds

FIGURE = 15
TITLE = "Positive M stability boundary vs f0, n = 4 (analysis and virtual M-sweep)"

# coupling environments (me [kg], be [N*s/m], ke [N/m]): an added mass with a
# virtual spring and damper, as in Sec. VII-A
ENVS = {"me 50 g, K 100, B 1": (0.05, 1.0, 100.0), "me 50 g, K 500, B 5": (0.05, 5.0, 500.0),
        "no coupling": (0.0, 0.0, 0.0)}


def data(f0=(10.0, 20.0, 30.0, 40.0, 50.0), n: int = 4, steps: int = 50):
    """{env: (f0 [Hz], theory M_max [kg], simulated first unstable M [kg],
    simulated on the linear hybrid model (c = 0, no quantization) [kg])}."""
    d = device("phantom-l2")
    out = {}
    for name, (me, be, ke) in ENVS.items():
        th, hy, li = [], [], []
        for f in f0:
            M = stability_bounds(Device(m=d.m, b=d.b), Controller(1e-3, Filter.cascade(n, f)),
                                 env=Environment(me=me, be=be, ke=ke)).M_max
            kw = dict(controller=Controller(1e-3, Filter.cascade(n, f)), env=Environment(me=me, be=be, ke=ke),
                      M_step=M / steps, M_limit=2 * M)
            th.append(M)
            hy.append(m_sweep(device=Device(m=d.m, b=d.b, c=d.c, delta=d.delta), **kw).M_unstable or np.nan)
            li.append(m_sweep(device=Device(m=d.m, b=d.b, c=0.0), quantize=False,
                              **{**kw, "controller": replace(kw["controller"], F_max=1e3)}).M_unstable or np.nan)
        out[name] = (np.array(f0), np.array(th), np.array(hy), np.array(li))
    return out


def render(path: str) -> None:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.4, 5.2))
    for i, (name, (f, th, hy, li)) in enumerate(data().items()):
        col = f"C{i}"
        ax.plot(f, th, "-", color=col, label=f"{name}: analysis")
        ax.plot(f, li, "x", color=col, ms=7, label="  sweep, linear hybrid")
        ax.plot(f, hy, "o", color=col, mfc="none", label="  sweep, friction + encoder")
    ax.set_xlabel("cut-off frequency f0 [Hz]")
    ax.set_ylabel("largest stable M [kg]")
    ax.set_title("Fig. 15: positive M stability, n = 4, T = 1 ms, Phantom (ℓ2 fit)")
    ax.grid(True, alpha=0.3)
    # one column per coupling, under the axes: the points at 50 Hz stay visible
    ax.legend(fontsize=7.5, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.14), frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
