# SPDX-License-Identifier: BSD-3-Clause
"""mwidth: the Python harness of libmwidth (direct virtual-mass rendering).

Every function runs the C library compiled into ``mwidth._mwidth``; numpy in,
numpy out; SI units (kg, N*s/m, N/m, N, m, s, rad/s; Hz where named f).
Equation numbers refer to Colonnese & Okamura, "M-Width".
"""
from __future__ import annotations

import os as _os
import sys as _sys


def _is_cli() -> bool:
    """This process is the ``mwidth`` command (console script or python -m mwidth)."""
    argv = getattr(_sys, "orig_argv", None) or []
    return _os.path.basename(_sys.argv[0] if _sys.argv else "") == "mwidth" or any(
        a == "-m" and b == "mwidth" for a, b in zip(argv, argv[1:]))


# The command line solves small problems on one thread: OpenBLAS's thread pool
# only costs start-up (about 30 % of the import) and cycles on a shared
# machine. OpenBLAS reads this once, when numpy loads it, so it must be set
# here, before the imports below; only for the CLI's own process (a library
# must not change its caller's environment), and never over a user's value.
if _is_cli():
    _os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from ._version import __version__  # noqa: E402  (the VERSION file, via the metadata)
from ._ffi import ffi, lib  # noqa: E402,F401  (checks the compiled version)
from .errors import MwError, MwValueError  # noqa: E402
from .presets import Device, Environment, device, device_names, environment, environment_names  # noqa: E402
from .filter import Filter  # noqa: E402
from .renderer import (Noise, Range, Renderer, RendererLimitCycle, effective_mass_damping,  # noqa: E402
                       renderer_bounds, renderer_impedance, renderer_limit_cycle, renderer_noise,
                       renderer_passivity, renderer_radius, renderer_response)
from .controller import Controller  # noqa: E402
from .law import ForceLaw, quantize  # noqa: E402
from .stability import (Bounds, closed_loop_radius, loop_polynomials, loop_response,  # noqa: E402
                        loop_tf, stability_bounds)
from .passivity import Passivity, passivity_bounds  # noqa: E402
from .norm import impulse_response, l1_norm, l1_norm_sum, noise, noise_free_mass  # noqa: E402
from .limitcycle import Intersection, LimitCycle, describing_function, limit_cycle, limit_cycles  # noqa: E402
from .accuracy import closed_loop_impedance, effective_impedance  # noqa: E402
from .sim import Chirp, Impulse, Plant, SimResult, simulate  # noqa: E402
from .identify import identify, identify_csv  # noqa: E402
from .experiments import apparent_impedance, m_sweep  # noqa: E402
from .gate import DEFAULTS, DaemonConfig, Gate, gate, read_daemon_config  # noqa: E402
from .design import Design, design  # noqa: E402
from .mdof import MdofDevice, MdofModel, WorkspaceMap, workspace_map  # noqa: E402
from .mdof_devices import mdof_device  # noqa: E402

__all__ = [
    "__version__", "MwError", "MwValueError",
    # the values an analysis is given: device, environment, controller (filter, renderer)
    "Device", "Environment", "device", "environment", "device_names", "environment_names",
    "Controller", "Filter", "Renderer",
    # the real-time force law and the quantizer (libmwidth-core)
    "ForceLaw", "quantize",
    # one analysis per question, for any renderer (vary= where a range is asked)
    "stability_bounds", "Bounds", "Range", "closed_loop_radius",
    "loop_response", "loop_polynomials", "loop_tf",
    "passivity_bounds", "Passivity",
    "noise", "Noise", "noise_free_mass", "l1_norm", "l1_norm_sum", "impulse_response",
    "closed_loop_impedance", "effective_impedance",
    "limit_cycle", "LimitCycle", "limit_cycles", "Intersection", "describing_function",
    # simulation, identification and experiments
    "simulate", "SimResult", "Plant", "Chirp", "Impulse", "identify", "identify_csv",
    "apparent_impedance", "m_sweep",
    # the daemon's preflight gate and configuration; design
    "DEFAULTS", "DaemonConfig", "Gate", "gate", "read_daemon_config", "Design", "design",
    # multi-DOF devices (mdof.h): the n-DOF device, its linearised model, the workspace map
    "MdofDevice", "MdofModel", "mdof_device", "WorkspaceMap", "workspace_map",
    # deprecated for one release: the renderer_* forms (Controller(..., renderer=...) instead)
    "RendererLimitCycle", "renderer_bounds", "renderer_passivity", "renderer_noise",
    "renderer_impedance", "effective_mass_damping", "renderer_response", "renderer_radius",
    "renderer_limit_cycle",
]

from . import monitor  # noqa: E402  (the daemon's instability detector: watch_config, replay)
__all__ += ["monitor"]
