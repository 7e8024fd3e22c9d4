# SPDX-License-Identifier: BSD-3-Clause
"""Direct or indirect: stability, quantization noise and accuracy of an added
mass rendered directly (eq. 4) and through the virtual coupling of
mwidth.compare's rule, against the added mass, for the Phantom (phantom-l2)
and the Table III devices; the daemon's controller (T = 1 ms, n = 2, f0 =
30 Hz, delay 1), discrete model. Stability: how far the added mass uses
the stable range over the preset environments (compare's stable_range),
M / M_max for the direct renderer, Mp_min / Mp for the indirect one (its
range is [Mp_min, max)): below 1 stable; noise: (delta/2) ||C||_1
against the device's Coulomb friction c (eqs. 34-37 generalised; the Table
III presets have c = 0); accuracy: the effective mass E_M (eq. 40, device
alone) over the ideal m + M at 3 and 10 Hz."""
from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np

from . import pyplot
from ..compare import compare, default_controller
from ..presets import device, environment, environment_names
from ..progress import Progress

FIGURE = "direct-vs-indirect"
TITLE = "Direct vs. indirect mass rendering against the added mass"
DEVICES = ("phantom-l2", "small", "medium", "large")


def data(devices: Sequence[str] = DEVICES, ratios: Optional[np.ndarray] = None) -> dict[str, Any]:
    """{device: {"ratio": added mass / m, "M" [kg], and per renderer "direct" /
    "indirect": "use" (M / M_max, Mp_min / Mp: < 1 stable), "noise_force" [N],
    "E3", "E10" (E_M / (m + M) at 3, 10 Hz), "inside" (compare's verdict)},
    "c" [N]}."""
    ratios = np.geomspace(0.1, 30.0, 12) if ratios is None else np.asarray(ratios, dtype=float)
    envs = [(n, environment(n)) for n in environment_names()]
    ctl = default_controller()
    out: dict[str, Any] = {}
    prog = Progress(len(devices) * len(ratios), "direct vs indirect, comparisons")
    for name in devices:
        d = device(name)
        rows: dict[str, dict[str, list]] = {k: {"use": [], "noise_force": [], "E3": [], "E10": [], "inside": []}
                                            for k in ("direct", "indirect")}
        for q in ratios:
            M = float(q * d.m)
            r = compare(d, envs, M, ctl, simulate_runs=False)
            prog.step()
            for kind in ("direct", "indirect"):
                s = r[kind]
                st = s["stable_range"]
                rows[kind]["use"].append(M / st["max"] if kind == "direct" else st["min"] / M)
                nf = s["noise"]["quantization_force"]
                rows[kind]["noise_force"].append(np.nan if nf is None else nf)
                at = {a["freq_hz"]: a["effective_mass"] for a in s["accuracy"]["at"]}
                ideal = s["accuracy"]["ideal_mass"]
                rows[kind]["E3"].append(at[3.0] / ideal)
                rows[kind]["E10"].append(at[10.0] / ideal)
                rows[kind]["inside"].append(s["stable_range"]["inside"])
        out[name] = {"ratio": ratios, "M": ratios * d.m, "c": d.c,
                     **{k: {f: np.asarray(v) for f, v in rows[k].items()} for k in rows}}
    prog.done()
    return out


def render(path: str, z: Optional[dict[str, Any]] = None) -> None:
    """The figure of ``z``, a ``data()`` result (default: every device, every ratio), as a PNG at path."""
    plt = pyplot()
    z = data() if z is None else z
    fig, axes = plt.subplots(3, len(z), figsize=(3.2 * len(z), 8.2), sharex=True)
    style = {"direct": ("tab:red", "-"), "indirect": ("tab:blue", "-")}
    for j, (name, dz) in enumerate(z.items()):
        x = dz["ratio"]
        for kind, (col, ls) in style.items():
            s = dz[kind]
            axes[0, j].loglog(x, s["use"], color=col, ls=ls, marker=".", label=kind)
            axes[1, j].loglog(x, s["noise_force"], color=col, ls=ls, marker=".", label=kind)
            axes[2, j].semilogx(x, s["E3"], color=col, ls="-", marker=".", label=f"{kind}, 3 Hz")
            axes[2, j].semilogx(x, s["E10"], color=col, ls="--", marker=".", label=f"{kind}, 10 Hz")
        axes[0, j].axhline(1.0, color="k", lw=0.8)
        if dz["c"] > 0:
            axes[1, j].axhline(dz["c"], color="k", lw=0.8, label=f"c = {dz['c']:g} N")
        axes[2, j].axhline(1.0, color="k", lw=0.8)
        axes[2, j].set_ylim(-1.0, 2.0)
        axes[0, j].set_title(name + ("" if dz["c"] > 0 else " (preset c = 0)"), fontsize=10)
        axes[2, j].set_xlabel("added mass / m")
        for a in axes[:, j]:
            a.grid(True, which="both", alpha=0.3)
    axes[0, 0].set_ylabel("M / M_max, Mp_min / Mp (< 1 stable)")
    axes[1, 0].set_ylabel("(delta/2) ||C||_1 [N]")
    axes[2, 0].set_ylabel("E_M / (m + M)")
    for i in range(3):
        axes[i, 0].legend(fontsize=7)
    fig.suptitle("Direct (M H D) vs. indirect (proxy Mp = M, passive coupling less 10 %): T = 1 ms, n = 2, "
                 "f0 = 30 Hz, delay 1, discrete model", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
