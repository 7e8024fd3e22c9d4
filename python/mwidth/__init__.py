"""mwidth: the Python harness of libmwidth (direct virtual-mass rendering).

Every function runs the C library compiled into ``mwidth._mwidth``; numpy in,
numpy out; SI units (kg, N*s/m, N/m, N, m, s, rad/s; Hz where named f).
Equation numbers refer to Colonnese & Okamura, "M-Width".
"""
from __future__ import annotations

__version__ = "0.1.0"

from ._ffi import ffi, lib  # noqa: F401  (checks the compiled version)
from .errors import MwError, MwValueError
from .law import ForceLaw, quantize
from .norm import impulse_response, l1_norm, l1_norm_sum, noise_free_mass
from .presets import Device, Environment, device, environment, device_names, environment_names
from .stability import Bounds, closed_loop_radius, loop_polynomials, loop_response, loop_tf, stability_bounds
from .passivity import Passivity, passivity_bounds
from .limitcycle import Intersection, LimitCycle, describing_function, limit_cycle, limit_cycles
from .accuracy import closed_loop_impedance, effective_impedance

__all__ = [
    "__version__", "MwError", "MwValueError", "ForceLaw", "quantize",
    "impulse_response", "l1_norm", "l1_norm_sum", "noise_free_mass",
    "Device", "Environment", "device", "environment", "device_names", "environment_names",
    "Bounds", "stability_bounds", "loop_response", "loop_polynomials", "loop_tf", "closed_loop_radius",
    "Passivity", "passivity_bounds",
    "LimitCycle", "Intersection", "limit_cycles", "describing_function", "limit_cycle", "closed_loop_impedance", "effective_impedance",
]

from .sim import Chirp, Impulse, Plant, SimResult, simulate  # noqa: E402
from .identify import identify, identify_csv  # noqa: E402
from .experiments import apparent_impedance, m_sweep  # noqa: E402

__all__ += ["Chirp", "Impulse", "Plant", "SimResult", "simulate", "identify", "identify_csv",
            "apparent_impedance", "m_sweep"]
from .filter import Filter  # noqa: E402
__all__ += ["Filter"]
