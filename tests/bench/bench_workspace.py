# SPDX-License-Identifier: BSD-3-Clause
"""The multi-DOF workspace map (mdof.h: mw_mdof_map; mwidth.mdof.workspace_map).

1. A 100 x 100 map of the 3-DOF Phantom Premium 1.5 (Cavusoglu et al. 2002;
   q2, q3 over the map's ranges at q1 = 0; T = 1 ms, cascade n = 2 at 25 Hz,
   one sample of delay, no environment; the loci on 512 frequencies, and on
   the CLI's default 2048): per
   configuration the stable, passive and noise-free ranges, the guaranteed
   range and the unstable mode's direction, on all cores, from the Python call
   (the device's M(q), J(q) for the lattice included), against 10 000 1-DOF
   boundaries (mw_stability_bounds, eq. 21) of the same controller in one
   threaded grid call on the same cores (m = the Phantom's Cartesian mass
   along y at each configuration). The ratio is the cost of one n-DOF map
   point in 1-DOF boundaries. Goal: the map <= 10 s on 2 cores."""
from __future__ import annotations

import os
from typing import Any

import numpy as np

from timing import interleaved, row


def run() -> list[dict[str, Any]]:
    import mwidth as mw
    from mwidth.mdof import workspace_map, joint_grid
    from mwidth.mdof_devices import phantom_3dof
    dev = phantom_3dof()
    ctl = mw.Controller(1e-3, mw.Filter.cascade(2, 25.0), 1)
    Q, _, _ = joint_grid(dev, 100)
    _, J, M = dev.evaluate(Q)
    lam = np.linalg.inv(J @ np.linalg.inv(M) @ np.swapaxes(J, 1, 2))     # Cartesian mass matrix
    m_y = lam[:, 1, 1]
    b = np.full(m_y.shape, 0.01)

    def ours() -> None:
        workspace_map(dev, ctl, grid=100, points=2048)

    def fast() -> None:
        workspace_map(dev, ctl, grid=100, points=512)

    def base() -> None:
        mw.stability_bounds(mw.Device(m_y, b), ctl)

    t = interleaved({"ours": ours, "fast": fast, "base": base}, reps=5)
    cores = os.cpu_count() or 1
    ratio = t["ours"].median / t["base"].median
    rf = t["fast"].median / t["base"].median
    return [row(f"workspace map, Phantom 3-DOF, 100 x 100 configurations (stable, passive, noise-free, "
                f"guaranteed, mode direction; loci on 512 frequencies, --points 512), {cores} cores",
                t["fast"], t["base"],
                "10 000 1-DOF boundaries (mw_stability_bounds) in one grid call, same cores", "s",
                goal="<= 10 s", note=f"one map point costs {rf:.0f} 1-DOF boundaries"),
            row(f"workspace map, Phantom 3-DOF, 100 x 100 configurations (stable, passive, noise-free, "
                f"guaranteed, mode direction; loci on 2048 frequencies, the CLI's default), {cores} cores",
                t["ours"], t["base"],
                "10 000 1-DOF boundaries (mw_stability_bounds) in one grid call, same cores", "s",
                goal="<= 10 s",
                note=f"one map point costs {ratio / 1.0:.0f} 1-DOF boundaries "
                     f"({t['ours'].median / 1e4 * 1e3:.3f} ms against {t['base'].median / 1e4 * 1e6:.2f} us "
                     f"per configuration, wall time on {cores} cores)")]
