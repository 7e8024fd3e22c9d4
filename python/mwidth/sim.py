# SPDX-License-Identifier: BSD-3-Clause
"""The nonlinear hybrid model of Fig. 1(b): the exact per-sample plant
(``Plant``, C ``mw_plant``) and the closed loop with the library's own force
law (``simulate``, C ``mw_simulate``). SI units; numpy arrays out.

Sign convention (plant.h): positive forces push in +x and the actuator applies
F_act = -F, F = M H^n D x_q the law's output, so M > 0 adds mass (eq. 40).
``simulate(device, controller, env=...)`` takes the values of controller.py.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._ffi import ffi, lib
from .controller import Controller, legacy_keywords
from .errors import as_array, as_finite, as_float, as_int, check, new_param_error
from .law import _renderer_fields
from .presets import Device, Environment


def _plant_config(dev: Device, env: Environment, T: float, F_act_max: float,
                  x_max: float = 0.0, v_max: float = 0.0) -> Any:
    cfg = ffi.new("mw_plant_config *")
    cfg.dev = {"m": as_float("m", dev.m), "b": as_float("b", dev.b),
               "c": as_float("c", dev.c), "delta": as_float("delta", dev.delta)}
    cfg.env = {"me": as_float("me", env.me), "be": as_float("be", env.be), "ke": as_float("ke", env.ke)}
    cfg.T = as_float("T", T)
    cfg.F_act_max = as_float("F_act_max", F_act_max)
    cfg.x_max = as_float("x_max", x_max)
    cfg.v_max = as_float("v_max", v_max)
    return cfg


class Plant:
    """The exact per-sample plant, eqs. (1), (8) with Karnopp friction (plant.h).

    Parameters
    ----------
    m : float
        Device mass [kg], 1e-4..1e4 (keyword-only, as all).
    b : float
        Device damping [N*s/m], 0..1e5.
    c : float, default 0.0
        Coulomb friction [N], 0..1e4.
    delta : float, default 52.5e-6
        Encoder resolution [m/count], 1e-12..1.
    me : float, default 0.0
        Rigidly coupled environment mass [kg], 0..1e4.
    be : float, default 0.0
        Environment damping [N*s/m], 0..1e5.
    ke : float, default 0.0
        Environment stiffness [N/m], 0..1e9.
    T : float, default 1e-3
        The period [s] one `advance` integrates, 1e-6..1.
    F_act_max : float, default 10.0
        Actuator limit [N], > 0.
    x_max : float, default 0.0
        Divergence bound of |x| [m], >= 0 (0: 1 m).
    v_max : float, default 0.0
        Divergence bound of |v| [m/s], >= 0 (0: 100 m/s).

    Raises
    ------
    ValueError
        A parameter is out of its range (named).
    TypeError
        A parameter is not a real number.

    Examples
    --------
    >>> p = mwidth.Plant(m=0.1, b=0.5)
    >>> p.advance(1.0)
    True
    >>> f"{p.x:.3e} m, {p.v:.4f} m/s"
    '4.992e-06 m, 0.0100 m/s'
    """

    def __init__(self, *, m: float, b: float, c: float = 0.0, delta: float = 52.5e-6,
                 me: float = 0.0, be: float = 0.0, ke: float = 0.0, T: float = 1e-3,
                 F_act_max: float = 10.0, x_max: float = 0.0, v_max: float = 0.0) -> None:
        self._cfg = _plant_config(Device(m, b, c, delta), Environment(me, be, ke), T, F_act_max, x_max, v_max)
        self._p = ffi.new("mw_plant *")
        perr = new_param_error()
        check(lib.mw_plant_init(self._p, self._cfg, perr), "Plant", perr)
        self.T = float(T)

    def reset(self, x0: float = 0.0, v0: float = 0.0) -> None:
        """Set the state to x0, v0.

        Parameters
        ----------
        x0 : float, default 0.0
            Position [m], finite.
        v0 : float, default 0.0
            Velocity [m/s], finite.

        Raises
        ------
        ValueError
            `x0` or `v0` is not finite (named).

        Examples
        --------
        >>> p = mwidth.Plant(m=0.1, b=0.5)
        >>> p.reset(1e-3, 0.0)
        >>> p.counts
        19
        """
        lib.mw_plant_reset(self._p, as_finite("x0", x0, "m"), as_finite("v0", v0, "m/s"))

    def advance(self, F_act: float, F_ext: float = 0.0) -> bool:
        """Integrate one period T with the forces held.

        Parameters
        ----------
        F_act : float
            Actuator force [N], finite (clipped to +-F_act_max).
        F_ext : float, default 0.0
            External force [N], finite.

        Returns
        -------
        bool
            False once |x| or |v| exceeded its bound (the state is kept).

        Raises
        ------
        ValueError
            A force is not finite.

        Examples
        --------
        >>> p = mwidth.Plant(m=0.1, b=0.5, F_act_max=1.0)
        >>> p.advance(5.0), p.clipped
        (True, True)
        """
        rc = lib.mw_plant_advance(self._p, as_float("F_act", F_act), as_float("F_ext", F_ext))
        if rc == lib.MW_EINVAL:
            raise ValueError(f"F_act and F_ext must be finite, got {F_act}, {F_ext}")
        return rc == 0

    def run(self, F_act: ArrayLike, F_ext: Optional[ArrayLike] = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Run open-loop: the state at the end of each sample for arrays of forces.

        Parameters
        ----------
        F_act : array_like
            Actuator forces [N], one per sample.
        F_ext : array_like, optional
            External forces [N], broadcast to `F_act`; default zero.

        Returns
        -------
        x : numpy.ndarray
            Positions [m], of the shape of `F_act`.
        v : numpy.ndarray
            Velocities [m/s].

        Raises
        ------
        ValueError
            A force is not finite.
        TypeError
            A force is not a real number.

        Examples
        --------
        >>> x, v = mwidth.Plant(m=0.1, b=0.5).run([1.0, 1.0, 0.0])
        >>> v.round(4)
        array([0.01  , 0.0199, 0.0198])
        """
        fa = np.ascontiguousarray(as_array("F_act", F_act))
        fe = np.zeros_like(fa) if F_ext is None else np.broadcast_to(as_array("F_ext", F_ext), fa.shape)
        x = np.empty_like(fa)
        v = np.empty_like(fa)
        for i in range(fa.size):
            self.advance(float(fa.flat[i]), float(fe.flat[i]))
            x.flat[i], v.flat[i] = self.x, self.v
        return x, v

    @property
    def x(self) -> float:
        """The true position.

        Returns
        -------
        float
            x [m].

        Examples
        --------
        >>> p = mwidth.Plant(m=0.1, b=0.5)
        >>> p.reset(2e-3)
        >>> p.x
        0.002
        """
        return float(lib.mw_plant_position(self._p))

    @property
    def v(self) -> float:
        """The velocity.

        Returns
        -------
        float
            v [m/s].

        Examples
        --------
        >>> p = mwidth.Plant(m=0.1, b=0.5)
        >>> p.reset(0.0, 0.1)
        >>> p.v
        0.1
        """
        return float(lib.mw_plant_velocity(self._p))

    @property
    def counts(self) -> int:
        """The encoder count floor(x/delta).

        Returns
        -------
        int
            The count.

        Examples
        --------
        >>> p = mwidth.Plant(m=0.1, b=0.5)
        >>> p.reset(-1e-5)
        >>> p.counts
        -1
        """
        return int(lib.mw_plant_counts(self._p))

    @property
    def stuck(self) -> bool:
        """Whether static friction holds the body.

        Returns
        -------
        bool
            True while stuck.

        Examples
        --------
        >>> p = mwidth.Plant(m=0.1, b=0.5, c=0.5)
        >>> p.advance(0.1), p.stuck
        (True, True)
        """
        return bool(lib.mw_plant_stuck(self._p))

    @property
    def clipped(self) -> bool:
        """Whether the last F_act was clipped to +-F_act_max.

        Returns
        -------
        bool
            True if clipped.

        Examples
        --------
        >>> p = mwidth.Plant(m=0.1, b=0.5, F_act_max=1.0)
        >>> p.advance(0.5), p.clipped
        (True, False)
        """
        return bool(lib.mw_plant_clipped(self._p))

    @property
    def events(self) -> int:
        """The number of friction events (stops, breakaways) since reset.

        Returns
        -------
        int
            The count.

        Examples
        --------
        >>> p = mwidth.Plant(m=0.1, b=0.5, c=0.05)
        >>> _ = p.run([1.0] * 10)
        >>> p.events
        1
        """
        return int(lib.mw_plant_events(self._p))


@dataclass(frozen=True)
class Impulse:
    """A rectangular external force pulse, the excitation of `simulate`.

    Parameters
    ----------
    area : float
        Impulse [N*s], finite.
    width : float
        Duration [s], >= T of the run, finite.
    t_start : float, default 0.0
        Start [s], >= 0.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> r = mwidth.simulate(mwidth.device("phantom-l2"), ctl, samples=200,
    ...                     excitation=mwidth.Impulse(0.02, 2e-3))
    >>> round(float(r.F_e.sum()) * 1e-3, 4)
    0.02
    """
    area: float
    width: float
    t_start: float = 0.0


@dataclass(frozen=True)
class Chirp:
    """A linear chirp of external force, the excitation of `simulate`.

    amplitude sin(2 pi (f_start t + (f_end - f_start) t^2 / (2 duration)))
    [N] from t_start for duration.

    Parameters
    ----------
    f_start : float
        Start frequency [Hz], > 0, below Nyquist 1/(2 T).
    f_end : float
        End frequency [Hz], > 0, below Nyquist.
    duration : float
        Duration [s], > 0.
    amplitude : float
        Force amplitude [N], >= 0.
    t_start : float, default 0.0
        Start [s], >= 0.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> r = mwidth.simulate(mwidth.device("phantom-l2"), ctl, duration=1.0,
    ...                     excitation=mwidth.Chirp(1.0, 5.0, 1.0, 0.5))
    >>> round(float(np.abs(r.F_e).max()), 3)
    0.5
    """
    f_start: float
    f_end: float
    duration: float
    amplitude: float
    t_start: float = 0.0


@dataclass
class SimResult:
    """The per-sample outputs of `simulate` (length: the samples computed).

    Parameters
    ----------
    t : numpy.ndarray
        Time [s].
    x : numpy.ndarray
        True position [m].
    xq : numpy.ndarray
        What the law read [m].
    v : numpy.ndarray
        Velocity [m/s].
    F_a : numpy.ndarray
        The actuator force held over the sample [N].
    F_e : numpy.ndarray
        The external force [N].
    flags : numpy.ndarray of uint8
        Bit 1 saturated, bit 2 stuck, bit 4 the law's fault latched (the law
        gives 0 N from there, and the daemon stops on it).
    diverged_at : int or None
        The first sample index whose state broke the |x|/|v| bound, or None.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> r = mwidth.simulate(mwidth.device("phantom-l2"), ctl, samples=100)
    >>> r.t.size, r.diverged_at
    (100, None)
    """
    t: NDArray[np.float64]
    x: NDArray[np.float64]
    xq: NDArray[np.float64]
    v: NDArray[np.float64]
    F_a: NDArray[np.float64]
    F_e: NDArray[np.float64]
    flags: NDArray[np.uint8]
    diverged_at: Optional[int]

    @property
    def saturated(self) -> NDArray[np.bool_]:
        """Whether the law's output was saturated, per sample (flags bit 1).

        Returns
        -------
        numpy.ndarray of bool
            One per sample.

        Examples
        --------
        >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
        >>> bool(mwidth.simulate(mwidth.device("phantom-l2"), ctl, samples=100).saturated.any())
        False
        """
        return (self.flags & int(lib.MW_SIM_SATURATED)) != 0

    @property
    def stuck(self) -> NDArray[np.bool_]:
        """Whether static friction held the body, per sample (flags bit 2).

        Returns
        -------
        numpy.ndarray of bool
            One per sample.

        Examples
        --------
        >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
        >>> bool(mwidth.simulate(mwidth.device("phantom-l2"), ctl, samples=100).stuck.any())
        True
        """
        return (self.flags & int(lib.MW_SIM_STUCK)) != 0

    @property
    def law_fault(self) -> NDArray[np.bool_]:
        """Whether the law's fault was latched, per sample (flags bit 4).

        Returns
        -------
        numpy.ndarray of bool
            One per sample.

        Examples
        --------
        >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
        >>> bool(mwidth.simulate(mwidth.device("phantom-l2"), ctl, samples=100).law_fault.any())
        False
        """
        return (self.flags & int(lib.MW_SIM_LAW_FAULT)) != 0


_SIM_DEFAULTS = {"T": 1e-3, "n": 2}
# the longest run simulate() allocates: 1e8 samples, 4.9 GB of output arrays
MAX_SAMPLES = 10**8


@legacy_keywords(defaults=_SIM_DEFAULTS)
def sim_config(device: Device, controller: Controller, env: Optional[Environment] = None, *,
               F_act_max: Optional[float] = None, quantize: bool = True, x0: float = 0.0,
               v0: float = 0.0, excitation: Any = None, x_max: float = 0.0,
               v_max: float = 0.0, renderer: str = "direct", K: float = 0.0, B: float = 0.0,
               Mp: float = 0.0, Kc: float = 0.0, Bc: float = 0.0) -> tuple[Any, Any]:
    """The C mw_sim_config (and the array it references, to keep alive);
    renderer, K, B, Mp, Kc, Bc as ForceLaw's (the controller's M is the
    direct renderer's mass term)."""
    env = Environment() if env is None else env
    cfg = ffi.new("mw_sim_config *")
    lib.mw_sim_config_default(cfg)
    cfg.plant = _plant_config(device, env, controller.T,
                              controller.F_max if F_act_max is None else F_act_max, x_max, v_max)[0]
    controller.fill_law(cfg.law)
    r = controller.renderer
    if r is not None:      # the controller's renderer (Controller(..., renderer=...)), given once
        if renderer != "direct" or any((K, B, Mp, Kc, Bc)):
            raise ValueError("give the renderer once: in the Controller (renderer=) or as the "
                             "keywords renderer, K, B, Mp, Kc, Bc")
        renderer, K, B, Mp, Kc, Bc = r.kind, r.K, r.B, r.Mp, r.Kc, r.Bc
    _renderer_fields(cfg.law, renderer, K, B, Mp, Kc, Bc)
    cfg.delay = controller.delay
    cfg.quantize = 1 if quantize else 0
    cfg.x0 = as_float("x0", x0)
    cfg.v0 = as_float("v0", v0)
    keep = None
    e = excitation
    if e is None:
        cfg.exc.kind = lib.MW_EXC_NONE
    elif isinstance(e, Impulse):
        cfg.exc.kind = lib.MW_EXC_IMPULSE
        cfg.exc.area, cfg.exc.width = as_float("area", e.area), as_float("width", e.width)
        cfg.exc.t_start = as_float("t_start", e.t_start)
    elif isinstance(e, Chirp):
        cfg.exc.kind = lib.MW_EXC_CHIRP
        cfg.exc.f_start, cfg.exc.f_end = as_float("f_start", e.f_start), as_float("f_end", e.f_end)
        cfg.exc.duration, cfg.exc.amplitude = as_float("duration", e.duration), as_float("amplitude", e.amplitude)
        cfg.exc.t_start = as_float("t_start", e.t_start)
    else:
        keep = np.ascontiguousarray(as_array("e", e)).ravel()
        cfg.exc.kind = lib.MW_EXC_ARRAY
        cfg.exc.samples = ffi.from_buffer("double[]", keep)
        cfg.exc.n_samples = keep.size
    return cfg, keep


@legacy_keywords(defaults=_SIM_DEFAULTS)
def simulate(device: Device, controller: Controller, env: Optional[Environment] = None, *,
             duration: Optional[float] = None, samples: Optional[int] = None, **kw: Any) -> SimResult:
    """Run the closed loop of the hybrid model (simulate.h) with the library's own force law.

    The device (m, b, c, delta), the controller (T, filter, delay,
    M, F_max), the environment, and ``sim_config``'s keywords: renderer, K, B,
    Mp, Kc, Bc (ForceLaw's), F_act_max
    (default F_max), quantize (False: the law reads the true x, the linear
    hybrid model), x0 [m], v0 [m/s], excitation: ``Impulse``, ``Chirp`` or an
    array of F_ext [N] per sample; for ``samples`` samples or ``duration`` [s].
    A diverging run stops and returns what it computed.

    Parameters
    ----------
    device : Device
        The robot (m [kg], b [N*s/m], c [N], delta [m]).
    controller : Controller
        T [s], filter, delay [samples], M [kg], F_max [N], and the renderer
        if any.
    env : Environment, optional
        The coupled environment; default none.
    duration : float, optional
        Length [s], in [T, 1e8 T]; exactly one of `duration` and `samples`.
    samples : int, optional
        Number of samples, 1..1e8.
    **kw
        The keywords of the C configuration: renderer, K [N/m], B [N*s/m],
        Mp [kg], Kc [N/m], Bc [N*s/m] (as ForceLaw's; not beside a
        controller's renderer), F_act_max [N], quantize (bool), x0 [m],
        v0 [m/s], excitation (Impulse, Chirp or an array of F_ext [N] per
        sample), x_max [m], v_max [m/s].

    Returns
    -------
    SimResult
        The per-sample outputs (up to the divergence, if any).

    Raises
    ------
    ValueError
        Not exactly one of `duration` and `samples`, or a value is out of
        range (named).
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> r = mwidth.simulate(mwidth.device("phantom-l2"), ctl, duration=0.5,
    ...                     excitation=mwidth.Impulse(0.02, 2e-3, 0.01))
    >>> r.diverged_at, f"{float(np.abs(r.x).max()):.2e}"
    (None, '1.13e-02')
    """
    T = controller.T
    if (duration is None) == (samples is None):
        raise ValueError("give exactly one of duration [s] or samples")
    if samples is not None:
        N = as_int("samples", samples, 1, MAX_SAMPLES)
    else:
        d = as_finite("duration", duration, "s")
        if not T <= d <= MAX_SAMPLES * T:   # the run's arrays: 49 bytes a sample, allocated here
            raise ValueError(f"duration must be in [T, {MAX_SAMPLES:.0e} T] = [{T:g}, {MAX_SAMPLES * T:g}] s "
                             f"(at most {MAX_SAMPLES:.0e} samples), got {d:g}")
        N = max(1, int(round(d / T)))
    cfg, keep = sim_config(device, controller, env, **kw)
    arrs = {k: np.empty(N) for k in ("t", "x", "xq", "v", "F_a", "F_e")}
    flags = np.empty(N, dtype=np.uint8)
    out = ffi.new("mw_sim_out *")
    for k, a in arrs.items():
        setattr(out, k, ffi.from_buffer("double[]", a, require_writable=True))
    out.flags = ffi.from_buffer("unsigned char[]", flags, require_writable=True)
    done = ffi.new("size_t *")
    perr = new_param_error()
    rc = lib.mw_simulate(cfg, N, out, done, perr)
    del keep
    if rc == lib.MW_EDIVERGED:
        k = int(done[0])
        return SimResult(**{n_: a[:k] for n_, a in arrs.items()}, flags=flags[:k], diverged_at=k)
    check(rc, "simulate", perr)
    return SimResult(**arrs, flags=flags, diverged_at=None)
