# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 5: stable ranges of |M|/m versus f0 for n = 2, 3, positive and negative
M, for four environments: any passive one (the passive range, eq. 11),
uncoupled, a spring (ke = 1000 N/m) and a spring-damper (ke = 1000 N/m,
be = 5 N*s/m); medium device, T = 1 ms, discrete model (eq. 22)."""
from __future__ import annotations

import numpy as np

from . import pyplot
from .. import Controller, Device, Environment, Filter, device
from ..passivity import passivity_bounds
from ..stability import stability_bounds

FIGURE = 5
TITLE = "Stable |M|/m per environment vs f0 (Fig. 5)"
ENVS = {"uncoupled": (0.0, 0.0, 0.0), "spring": (0.0, 0.0, 1000.0), "spring-damper": (0.0, 5.0, 1000.0)}


def data(f0=None):
    """(f0 [Hz], {(n, env): (|M_min|/m, M_max/m)}), env 'passive' from eq. 11."""
    f0 = np.geomspace(2.0, 200.0, 60) if f0 is None else np.asarray(f0, dtype=float)
    d = device("medium")
    out = {}
    for n in (2, 3):
        p = [passivity_bounds(Device(m=1.0, b=d.b), Controller(1e-3, Filter.cascade(n, float(f)))) for f in f0]
        out[(n, "passive")] = (np.array([-x.M_min for x in p]) / d.m, np.array([x.M_max for x in p]) / d.m)
        for name, (me, be, ke) in ENVS.items():
            r = [stability_bounds(Device(m=d.m, b=d.b), Controller(1e-3, Filter.cascade(n, float(f))),
                                  env=Environment(me=me, be=be, ke=ke)) for f in f0]
            out[(n, name)] = (np.array([-x.M_min for x in r]) / d.m, np.array([x.M_max for x in r]) / d.m)
    return f0, out


def render(path: str) -> None:
    plt = pyplot()
    f0, cur = data()
    fig, ax = plt.subplots(2, 2, figsize=(10, 7), sharex=True)
    for i, n in enumerate((2, 3)):
        for name in ("passive", *ENVS):
            neg, pos = cur[(n, name)]
            ax[i, 0].loglog(f0, pos, label=name)
            ax[i, 1].loglog(f0, neg, label=name)
        ax[i, 0].set_title(f"({'ac'[i]}) positive M, n = {n}")
        ax[i, 1].set_title(f"({'bd'[i]}) negative M, n = {n}")
        for a in ax[i]:
            a.set_ylabel("stable |M| / m")
            a.grid(True, which="both", alpha=0.3)
            a.legend(fontsize=7)
    for a in ax[1]:
        a.set_xlabel("cut-off frequency f0 [Hz]")
    fig.suptitle("Stable ranges (under the curves), medium device, T = 1 ms, discrete model")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
