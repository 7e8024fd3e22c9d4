# SPDX-License-Identifier: BSD-3-Clause
"""The Pareto front of `mwidth design --png`: accurate band against the
noise-free margin and against the stability margin of every feasible design
evaluated, one colour per family and one marker per order, the front joined
and the chosen design starred (in the manner of Figs. 6 and 12: the trade-off
read off one plot)."""
from __future__ import annotations

from typing import Any

from . import pyplot

_COLOURS = {"cascade": "tab:blue", "butter": "tab:orange", "bessel": "tab:green"}
_MARKERS = "o^sDvP*X"


def draw(d: Any, path: str) -> None:
    """Two panels into ``path``: band [Hz] against 1 + noise slack (eq. 37 bound / |M|) and
    against 1 + stability slack (stable limit with margin / |M|)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    feas = [c for c in d.candidates if c.feasible]
    front = feas
    for ax, key, label in ((axes[0], "noise", "noise-free bound / |M| (eq. 37)"),
                           (axes[1], "stability", "stable limit with margin / |M| (eq. 22)")):
        seen = set()
        for c in feas:
            k = (c.filter.kind, c.filter.order)
            ax.scatter(1 + c.slack[key], c.band_hz, s=14, alpha=0.45, color=_COLOURS[c.filter.kind],
                       marker=_MARKERS[(c.filter.order - 1) % len(_MARKERS)],
                       label=None if k in seen else f"{k[0]} {k[1]}")
            seen.add(k)
        # this panel's front: no other design has both more band and more margin
        pts = sorted(((1 + c.slack[key], c.band_hz) for c in front), key=lambda p: (-p[0], -p[1]))
        fr, top = [], -1.0
        for x, y in pts:
            if y > top:
                fr.append((x, y))
                top = y
        ax.step([x for x, _ in fr], [y for _, y in fr], "k-", where="post", lw=1.0,
                label="Pareto front")
        if d.best is not None:
            ax.scatter(1 + d.best.slack[key], d.best.band_hz, s=160, marker="*", color="red",
                       zorder=5, label=f"chosen: {d.best.filter.kind} {d.best.filter.order}, "
                                       f"f0 = {d.best.filter.f0:.3g} Hz")
        ax.axvline(1.0, color="grey", ls="--", lw=0.8)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(label)
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel(f"accurate band [Hz] (effective mass within {d.tolerance:g})")
    axes[1].legend(fontsize=7, loc="best")
    fig.suptitle(f"mwidth design: M = {d.M:g} kg, m = {d.device.m:g} kg, "
                 f"{len(d.envs)} environments, uncertainty {d.uncertainty:g}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
