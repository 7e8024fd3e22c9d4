# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 17: noise boundaries. (a) The eq. (37) noise-free bound versus f0 for
n = 1, 2, 3 (Phantom: c = 0.11 N, delta = 52.5 um) and the first M with a
sustained oscillation in the virtual M-sweep, with c = 0.11 N and with a ten
times smaller friction; (b), (c) actuator force after an impulse, n = 2,
f0 = 30 Hz, at M = 50 g and 150 g."""
from __future__ import annotations

import numpy as np

from . import pyplot
from .. import Controller, Device, Filter
from ..experiments import m_sweep
from ..norm import noise_free_mass
from ..presets import device
from ..sim import Impulse, simulate
from ..stability import stability_bounds

FIGURE = 17
TITLE = "Noise boundaries: eq. (37) and the virtual M-sweep; force responses at 50 g and 150 g"
C_LOW = 0.011   # N: a tenth of Table IV's Coulomb friction


def boundary(n: int, f0: float, c: float, step: float = 0.01) -> float:
    """First M [kg] > 0 with sustained oscillation (or instability), nan if none
    up to the linear stability bound (capped at 1 kg)."""
    d = device("phantom-l2")
    lim = min(1.0, stability_bounds(Device(m=d.m, b=d.b), Controller(1e-3, Filter.cascade(n, f0))).M_max)
    s = m_sweep(M_step=step, M_limit=lim, device=Device(m=d.m, b=d.b, c=c, delta=d.delta),
                controller=Controller(1e-3, Filter.cascade(n, f0)), duration=4.0)
    return s.M_noise if s.M_noise is not None else np.nan


def data(f0=(10.0, 20.0, 30.0, 40.0, 50.0), orders=(1, 2, 3)):
    d = device("phantom-l2")
    curves = {}
    for n in orders:
        th = np.array([noise_free_mass(Device(m=1.0, b=0.0, c=d.c, delta=d.delta),
                                       Controller(1e-3, Filter.cascade(n, f))) for f in f0])
        sim = np.array([boundary(n, f, d.c) for f in f0])
        low = np.array([boundary(n, f, C_LOW) for f in f0])
        curves[n] = (th, sim, low)
    resp = {}
    for M in (0.05, 0.15):
        for c in (d.c, C_LOW):
            r = simulate(Device(m=d.m, b=d.b, c=c, delta=d.delta),
                         Controller(1e-3, Filter.cascade(2, 30.0), M=M), excitation=Impulse(0.02, 2e-3, 0.01),
                         duration=1.5)
            resp[(M, c)] = (r.t, r.F_a)
    return np.array(f0), curves, resp


def render(path: str) -> None:
    plt = pyplot()
    d = device("phantom-l2")
    f0, curves, resp = data()
    from matplotlib.lines import Line2D
    fig = plt.figure(figsize=(10, 6.5))
    ax = fig.add_subplot(1, 2, 1)
    for i, (n, (th, sim, low)) in enumerate(curves.items()):
        col = f"C{i}"
        ax.semilogy(f0, th, "-", color=col)
        ax.semilogy(f0, low, "s", color=col, mfc="none")
        ax.semilogy(f0, np.where(np.isnan(sim), np.nan, sim), "o", color=col)
    ax.set_xlabel("f0 [Hz]")
    ax.set_ylabel("noise boundary M [kg]")
    ax.set_title("(a) eq. (37) vs the first sustained oscillation\n(or instability) of the sweep, up to 1 kg", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    # colour = filter order, marker = method: two short legends under the axes, off the curves
    orders = [Line2D([], [], color=f"C{i}", lw=2, label=f"n = {n}") for i, n in enumerate(curves)]
    kinds = [Line2D([], [], color="k", ls="-", label=f"eq. (37), c = {d.c:g} N"),
             Line2D([], [], color="k", ls="", marker="o", label=f"sweep, c = {d.c:g} N"),
             Line2D([], [], color="k", ls="", marker="s", mfc="none", label=f"sweep, c = {C_LOW:g} N")]
    first = ax.legend(handles=orders, fontsize=8, loc="upper left", bbox_to_anchor=(0.0, -0.13), frameon=False)
    ax.add_artist(first)
    ax.legend(handles=kinds, fontsize=8, loc="upper left", bbox_to_anchor=(0.3, -0.13), frameon=False)
    for j, M in enumerate((0.05, 0.15)):
        ax2 = fig.add_subplot(2, 2, 2 + 2 * j)
        for c, ls in ((d.c, "-"), (C_LOW, "--")):
            t, F = resp[(M, c)]
            ax2.plot(t, F, ls, lw=0.8, label=f"c = {c:g} N")
        ax2.set_ylim(-0.5, 0.5)
        ax2.set_title(f"({'bc'[j]}) n = 2, f0 = 30 Hz, M = {M * 1e3:g} g", fontsize=9)
        ax2.set_xlabel("t [s]")
        ax2.set_ylabel("F_a [N]")
        ax2.grid(True, alpha=0.3)
        ax2.legend(fontsize=8, loc="lower right")
    fig.suptitle("Fig. 17: quantization noise, Phantom (ℓ2 fit), delta = 52.5 um, T = 1 ms", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
