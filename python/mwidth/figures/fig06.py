# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 6: positive-M uncoupled stability boundaries M_max/m versus f0, n = 1,
2, 3, four sample rates, no delay (discrete model, eq. 22, medium device)."""
from __future__ import annotations

import itertools

import numpy as np

from . import pyplot
from .. import Controller, Device, Filter, device
from ..stability import stability_bounds

FIGURE = 6
TITLE = "Positive M uncoupled stability boundaries vs f0 (Fig. 6)"
RATES = (500.0, 1000.0, 2000.0, 4000.0)


def data(f0=None, orders=(1, 2, 3), rates=RATES, delay: int = 0):
    """(f0 [Hz], {(n, rate [Hz]): M_max/m}) on the 3 x 4 x 100 grid of the bench."""
    f0 = np.geomspace(1.0, 200.0, 100) if f0 is None else np.asarray(f0, dtype=float)
    d = device("medium")
    # one Controller per (order, rate, f0): the grid is still one C call
    ctl = np.empty((len(orders), len(rates), f0.size), dtype=object)
    for (i, n), (j, r), (k, f) in itertools.product(enumerate(orders), enumerate(rates), enumerate(f0)):
        ctl[i, j, k] = Controller(1.0 / float(r), Filter.cascade(int(n), float(f)), delay)
    M = stability_bounds(Device(m=d.m, b=d.b), ctl).M_max
    return f0, {(n, r): M[i, j] / d.m for i, n in enumerate(orders) for j, r in enumerate(rates)}


def render(path: str) -> None:
    plt = pyplot()
    f0, cur = data()
    fig, ax = plt.subplots(1, 3, figsize=(13, 4), sharey=True)
    for i, n in enumerate((1, 2, 3)):
        for r in RATES:
            ax[i].loglog(f0, cur[(n, r)], label=f"{r:g} Hz")
        ax[i].set_title(f"n = {n}")
        ax[i].set_xlabel("cut-off frequency f0 [Hz]")
        ax[i].grid(True, which="both", alpha=0.3)
        ax[i].legend(fontsize=8, title="sample rate", title_fontsize=8)
    ax[0].set_ylabel("stable M / m")
    fig.suptitle("Positive M, uncoupled, no delay (stable under the curves), discrete model")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
