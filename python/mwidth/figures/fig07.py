# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 7: positive-M uncoupled stability boundaries with actuator delay of
0-3 samples, n = 2, 3, 1 kHz (discrete model, eq. 22, medium device)."""
from __future__ import annotations

import numpy as np

from . import pyplot
from .. import Controller, Device, Filter, device
from ..stability import stability_bounds

FIGURE = 7
TITLE = "Positive M uncoupled stability boundaries with delay (Fig. 7)"


def data(f0=None, delays=(0, 1, 2, 3)):
    """(f0 [Hz], {(n, k): M_max/m})."""
    f0 = np.geomspace(1.0, 200.0, 80) if f0 is None else np.asarray(f0, dtype=float)
    d = device("medium")
    dev = Device(m=d.m, b=d.b)
    return f0, {(n, k): np.array([stability_bounds(dev, Controller(1e-3, Filter.cascade(n, float(f)), k)).M_max
                                  for f in f0]) / d.m
                for n in (2, 3) for k in delays}


def render(path: str) -> None:
    plt = pyplot()
    f0, cur = data()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for i, n in enumerate((2, 3)):
        for (nn, k), y in cur.items():
            if nn == n:
                ax[i].loglog(f0, y, label=f"delay {k} ms")
        ax[i].set_title(f"n = {n}, 1 kHz")
        ax[i].set_xlabel("cut-off frequency f0 [Hz]")
        ax[i].grid(True, which="both", alpha=0.3)
        ax[i].legend(fontsize=8)
    ax[0].set_ylabel("stable M / m")
    fig.suptitle("Positive M, uncoupled, with delay (stable under the curves), discrete model")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
