# SPDX-License-Identifier: BSD-3-Clause
"""Fig. 11: noise thresholds M*delta/c of inequality (37) versus f0, n = 1, 2, 3, T = 1 ms."""
from __future__ import annotations

import numpy as np

from . import pyplot
from .. import Controller, Filter
from ..norm import l1_norm

FIGURE = 11
TITLE = "Noise-free boundary M delta / c vs f0 (eq. 37), T = 1 ms"


def data(T: float = 1e-3, f0=None, orders=(1, 2, 3)):
    """(f0 [Hz], {n: M*delta/c [kg*m/N]}): the bound 2/||D H^n||_1 of eq. (37)."""
    f0 = np.linspace(1.0, 100.0, 100) if f0 is None else np.asarray(f0, dtype=float)
    return f0, {n: np.array([2.0 / l1_norm(Controller(T, Filter.cascade(n, f))) for f in f0]) for n in orders}


def render(path: str) -> None:
    plt = pyplot()
    f0, curves = data()
    fig, ax = plt.subplots(figsize=(6, 4))
    for n, y in curves.items():
        ax.semilogy(f0, y, label=f"n = {n}")
    ax.set_xlabel("cut-off frequency f0 [Hz]")
    ax.set_ylabel(r"$M\Delta/c$  [kg m/N]")
    ax.set_title("Noise-free region (under the curves), eq. (37), T = 1 ms")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
