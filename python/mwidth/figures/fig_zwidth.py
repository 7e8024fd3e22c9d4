# SPDX-License-Identifier: BSD-3-Clause
"""Z-Width of a virtual wall: the passive and the stable (K, B) region of the
direct renderer F = K x_q + B (1 - z^-1)/T x_q (renderer.h) on the Phantom
Premium 1.5 (phantom-l2, Table IV) alone, T = 1 ms, delay 1 sample (the
project's default), discrete model; K on the x axis, B on the y axis as in
Colgate and Brown's Z-Width plot, with Colgate and Schenkel's passivity line
b = K T/2 + |B| (no delay) for reference.

With one sample of delay the passivity condition has a closed form
(renderer.h's R terms with cos th = c: K T (1 + 2c)/2 + B (1 - 2c^2) <= b
for every c in [-1, 1]): K_max T = 2 (b + B)/3 for B <= b/5, and
K_max T = sqrt(8 B b - 4 B^2) - 2 B above (the vertex c = K T/(4 B) inside)."""
from __future__ import annotations

import math
from typing import Any, Optional

import numpy as np

from . import pyplot
from ..controller import Controller
from ..filter import Filter
from ..presets import device
from ..passivity import passivity_bounds
from ..renderer import Renderer
from ..stability import stability_bounds

FIGURE = "zwidth"
TITLE = "Z-Width of a virtual wall on the Phantom (K, B plane)"
DEVICE = "phantom-l2"
T = 1e-3
DELAY = 1


def passive_k_max_closed(b: float, B: float, T: float, delay: int) -> float:
    """The passive K limit [N/m] at damping B [N*s/m] in closed form, for delay
    0 (Colgate and Schenkel: 2 (b - |B|)/T) and 1 (module docstring); nan if
    no K >= 0 is passive (|B| > b)."""
    if abs(B) > b:
        return math.nan
    if delay == 0:
        return 2.0 * (b - abs(B)) / T
    if delay != 1:
        raise ValueError(f"delay must be 0 or 1 for the closed form, got {delay}")
    u = 2.0 * (b + B) / 3.0
    if B > 0.0:
        v = math.sqrt(8.0 * B * b - 4.0 * B * B) - 2.0 * B
        if v <= 4.0 * B:
            u = v
    return u / T


def data(B: Optional[np.ndarray] = None, n_stable: int = 60, delay: int = DELAY) -> dict[str, Any]:
    """{"b", "T", "delay", "B_pass", "K_pass" [N/m] (passive K_max at each B in
    (-b, b)), "B_stable", "K_stable" (stable K_max, device alone, at n_stable
    values of B inside the stable B range at K = 0, half of them below 3 b), "B_range" (that range)}."""
    d = device(DEVICE)
    ctl = Controller(T, Filter.cascade(2, 30.0), delay)     # the filter acts on M only: M = 0 here
    Bp = np.linspace(-d.b, d.b, 41)[1:-1] if B is None else np.asarray(B, dtype=float)
    Kp = np.array([passivity_bounds(d, ctl.with_renderer(Renderer.direct(B=float(x))), vary="K").max
                   for x in Bp])
    rB = stability_bounds(d, ctl.with_renderer(Renderer.direct()), vary="B")
    near = min(3.0 * d.b, 0.5 * rB.max)           # fine near the origin, where the passive region is
    Bs = np.concatenate([np.linspace(rB.min, near, n_stable // 2 + 1)[1:],
                         np.linspace(near, rB.max, n_stable // 2 + 1)[1:-1]])
    Ks = np.array([stability_bounds(d, ctl.with_renderer(Renderer.direct(B=float(x))), vary="K").max
                   for x in Bs])
    return {"b": d.b, "T": T, "delay": delay, "B_pass": Bp, "K_pass": Kp, "B_stable": Bs, "K_stable": Ks,
            "B_range": (rB.min, rB.max), "device": d, "controller": ctl}


def render(path: str) -> None:
    plt = pyplot()
    z = data()
    b = z["b"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6))
    for ax, zoom in zip(axes, (False, True)):
        ax.fill_betweenx(z["B_stable"], 0, z["K_stable"], color="tab:blue", alpha=0.25,
                         label="stable (delay 1)")
        ax.plot(z["K_stable"], z["B_stable"], color="tab:blue", lw=1.5)
        ax.fill_betweenx(z["B_pass"], 0, z["K_pass"], color="tab:green", alpha=0.5, label="passive (delay 1)")
        k = np.linspace(0, 2 * b / T, 50)
        ax.plot(k, b - k * T / 2, "k--", lw=1, label="Colgate-Schenkel b = KT/2 + |B|")
        ax.plot(k, -(b - k * T / 2), "k--", lw=1)
        ax.set_xlabel("K [N/m]")
        ax.set_ylabel("B [N*s/m]")
        ax.grid(True, alpha=0.3)
        if zoom:
            ax.set_xlim(0, 1.2 * max(2 * b / T, float(np.nanmax(z["K_pass"]))))
            ax.set_ylim(-1.3 * b, 1.6 * b)
            ax.set_title("near the origin: the passive region")
        else:
            ax.set_xlim(0, 1.05 * float(np.nanmax(z["K_stable"])))
            ax.set_title("the stable region (device alone)")
        ax.legend(fontsize=8, loc="upper left" if zoom else "lower right")
    fig.suptitle(f"Z-Width of a virtual wall, Phantom Premium 1.5 (m = {z['device'].m:g} kg, b = {b:g} N*s/m), "
                 f"T = 1 ms, delay {z['delay']}, discrete model", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
