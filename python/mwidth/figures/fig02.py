# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 2: M-Width, the passive range of virtual mass per unit damping M/b
(eq. 11, Colgate & Schenkel's sign) versus f0, n = 0..3, T = 1 ms."""
from __future__ import annotations

import numpy as np

from . import pyplot
from .. import Controller, Device, Filter
from ..passivity import passivity_bounds

FIGURE = 2
TITLE = "Passive virtual mass per unit damping M/b vs f0 (eq. 11), T = 1 ms"


def data(T: float = 1e-3, f0=None, orders=(1, 2, 3)):
    """(f0 [Hz], {n: (M_min/b, M_max/b) [s]}) with b = 1 N*s/m; n = 0 is f0-independent."""
    f0 = np.geomspace(1.0, 200.0, 80) if f0 is None else np.asarray(f0, dtype=float)
    out = {}
    for n in orders:
        r = [passivity_bounds(Device(m=1.0, b=1.0), Controller(T, Filter.cascade(n, float(f)))) for f in f0]
        out[n] = (np.array([x.M_min for x in r]), np.array([x.M_max for x in r]))
    r0 = passivity_bounds(Device(m=1.0, b=1.0), Controller(T, Filter.cascade(0)))
    out[0] = (np.full_like(f0, r0.M_min), np.full_like(f0, r0.M_max))
    return f0, out


def render(path: str) -> None:
    plt = pyplot()
    f0, curves = data()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    for n, (lo, hi) in sorted(curves.items()):
        a1.loglog(f0, hi * 1e3, label=f"n = {n}")
        a2.loglog(f0, -lo * 1e3, label=f"n = {n}")
    for a, t in ((a1, "positive M: M_max / b"), (a2, "negative M: |M_min| / b")):
        a.set_xlabel("cut-off frequency f0 [Hz]")
        a.set_ylabel("passive |M| / b  [g per N*s/m]")
        a.set_title(t)
        a.grid(True, which="both", alpha=0.3)
        a.legend()
    fig.suptitle("M-Width (passive under the curves), T = 1 ms")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
