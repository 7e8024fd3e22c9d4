# SPDX-License-Identifier: BSD-3-Clause
"""The workspace map figure (``mwidth workspace --png``): the guaranteed upper
virtual mass G_max (stable, passive and noise-free at once) and the stable
M_max over the workspace plane of the map (the y-z slice at q1 = const for
the 3-DOF Phantom), each configuration drawn at its handle position, with the
unstable mode's direction as glyphs and the weakest point marked."""
from __future__ import annotations

from typing import Any

import numpy as np

from . import pyplot


def plane_axes(wmap: Any) -> tuple[int, int]:
    """The two Cartesian axes the map's plane spans: the pair with the largest
    spread of the handle positions."""
    x = wmap.x.reshape(-1, wmap.x.shape[-1])
    if x.shape[1] <= 2:
        return 0, min(1, x.shape[1] - 1)
    spread = np.nanmax(x, axis=0) - np.nanmin(x, axis=0)
    a, b = sorted(np.argsort(spread)[-2:])
    # the Phantom's y is up (Cavusoglu et al.'s frame): z across, y up
    return (2, 1) if (a, b) == (1, 2) else (int(a), int(b))


def render_map(wmap: Any, path: str, title: str, axes_names: tuple[str, ...] = ("x", "y", "z"),
               glyphs: int = 15) -> None:
    """Two panels (stable M_max, guaranteed G_max) [kg] over the plane; glyphs
    on a glyphs x glyphs subgrid: the mode direction projected on the plane."""
    plt = pyplot()
    from matplotlib.colors import LogNorm
    ia, ib = plane_axes(wmap)
    X = wmap.x[..., ia].ravel()
    Y = wmap.x[..., ib].ravel()
    ok = wmap.valid.ravel()
    fig, axs = plt.subplots(1, 2, figsize=(11, 4.8), constrained_layout=True)
    XX, YY = wmap.x[..., ia], wmap.x[..., ib]
    lattice = bool(np.all(np.isfinite(XX)) and np.all(np.isfinite(YY)))
    step = max(1, wmap.valid.shape[0] // glyphs)
    sub = (slice(None, None, step), slice(None, None, step))
    U = wmap.u[..., ia][sub].ravel()
    V = wmap.u[..., ib][sub].ravel()
    gx, gy = wmap.x[..., ia][sub].ravel(), wmap.x[..., ib][sub].ravel()
    w = wmap.weakest
    for ax, val, label in ((axs[0], wmap.M_max, "stable $M_{max}$ [kg] ($M_v = \\mu I$)"),
                           (axs[1], wmap.G_max, "guaranteed $M_{max}$ [kg] (stable, passive, noise-free)")):
        v = np.where(wmap.valid & np.isfinite(val) & (val > 0), val, np.nan)
        pos = v[np.isfinite(v)]
        norm = LogNorm(vmin=pos.min(), vmax=pos.max()) if pos.size and pos.max() > 1.5 * pos.min() else None
        if lattice:       # the lattice's own cells: a non-convex workspace stays so
            tc = ax.pcolormesh(XX, YY, np.ma.masked_invalid(v), shading="gouraud", cmap="viridis", norm=norm)
        else:
            tc = ax.scatter(X[ok], Y[ok], c=v.ravel()[ok], s=6, cmap="viridis", norm=norm)
        fig.colorbar(tc, ax=ax, label=label)
        # the mode's direction: a line segment (the sign of a mode is arbitrary)
        scale = 0.03 * max(np.ptp(X[ok]), np.ptp(Y[ok]))
        ax.quiver(gx, gy, U, V, angles="xy", scale_units="xy", scale=1.0 / scale, pivot="mid",
                  headwidth=0, headlength=0, headaxislength=0, width=0.004, color="w")
        ax.plot(w["x"][ia], w["x"][ib], marker="*", ms=16, color="#d22", mec="k",
                label=f"weakest: guaranteed {w['G_max']:.3g} kg, stable {w['M_max']:.3g} kg")
        if w.get("u_least") is not None:     # the rank-one direction of least margin there
            ul = np.asarray(w["u_least"])
            ax.quiver([w["x"][ia]], [w["x"][ib]], [ul[ia]], [ul[ib]], angles="xy", scale_units="xy",
                      scale=1.0 / (4 * scale), pivot="mid", headwidth=0, headlength=0, headaxislength=0,
                      width=0.008, color="#d22", label=f"least margin there: rank-one {w['M_least']:.3g} kg")
        ax.set_xlabel(f"{axes_names[ia]} [m]")
        ax.set_ylabel(f"{axes_names[ib]} [m]")
        ax.set_aspect("equal")
        ax.legend(loc="lower left", fontsize=8)
    fig.suptitle(title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
