# SPDX-License-Identifier: BSD-3-Clause
"""Virtual experiments of Sec. VII on the hybrid model: the M-sweep with its
growing / sustained oscillation detectors (sweep.h; Figs. 15-17) and the
chirp identification of the closed-loop apparent mass and damping versus the
commanded M (Sec. VII-C, Fig. 18). SI units."""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Optional, Sequence

import numpy as np
from numpy.typing import NDArray

from ._ffi import ffi, lib
from .errors import as_float, as_int, check, new_param_error
from .identify import identify
from .sim import Chirp, Impulse, sim_config, simulate

CLASSES = {0: "quiet", 1: "limit_cycle", 2: "unstable"}


@dataclass
class Response:
    """Detector result for one run (sweep.h): cls 'quiet' | 'limit_cycle' |
    'unstable', F_a peak-to-peak in the first / last window [N], saturation in
    the last window, encoder reversals there, their frequency [Hz], half
    the x_q peak-to-peak [m], and the x_q oscillation envelopes about the local
    mean in the first / last window [m] (the growth criterion)."""
    cls: str
    diverged: bool
    ptp_first: float
    ptp_last: float
    saturated_last: bool
    reversals: int
    freq_hz: float
    amp_m: float
    env_first: float = 0.0
    env_last: float = 0.0


def _resp(r: Any) -> Response:
    return Response(CLASSES[int(r.cls)], bool(r.diverged), float(r.ptp_first), float(r.ptp_last),
                    bool(r.saturated_last), int(r.reversals), float(r.freq_hz), float(r.amp_m),
                    float(r.env_first), float(r.env_last))


def _detector(window_s: float, growth: float, min_reversals: int, quantum: float = 0.0) -> Any:
    d = ffi.new("mw_detector *")
    d.quantum = as_float("quantum", quantum)
    d.window_s = as_float("window_s", window_s)
    d.growth = as_float("growth", growth)
    d.min_reversals = as_int("min_reversals", min_reversals)
    return d


def classify(result: Any, *, impulse_end: float, window_s: float = 0.5, growth: float = 1.0,
             min_reversals: int = 4, quantum: float = 0.0) -> Response:
    """Classify a ``SimResult`` whose impulse ended at impulse_end [s] (sweep.h detectors);
    quantum [m] is the resolution of its x_q (the encoder delta of a quantized run, 0 if not)."""
    T = float(result.t[1] - result.t[0]) if result.t.size > 1 else 1e-3
    xq = np.ascontiguousarray(result.xq)
    fa = np.ascontiguousarray(result.F_a)
    fl = np.ascontiguousarray(result.flags)
    out = ffi.new("mw_response *")
    perr = new_param_error()
    check(lib.mw_classify(_detector(window_s, growth, min_reversals, quantum), T, ffi.from_buffer("double[]", xq),
                          ffi.from_buffer("double[]", fa), ffi.from_buffer("unsigned char[]", fl), xq.size,
                          int(np.ceil(impulse_end / T - 1e-9)), 1 if result.diverged_at is not None else 0,
                          out, perr), "classify", perr)
    return _resp(out)


@dataclass
class Sweep:
    """M-sweep result: the M tried [kg] and each response; the first M found
    unstable and the first with sustained oscillation (None if none)."""
    M: NDArray[np.float64]
    responses: list[Response]
    M_unstable: Optional[float]
    M_noise: Optional[float]

    @property
    def last_stable(self) -> Optional[float]:
        """The last M before the first unstable one (0 if the first step was)."""
        if self.M_unstable is None:
            return None
        i = int(np.argmin(np.abs(self.M - self.M_unstable)))
        return float(self.M[i - 1]) if i > 0 else 0.0


def m_sweep(*, M_step: float, M_limit: float, duration: float = 3.0,
            impulse: Impulse = Impulse(0.02, 2e-3, 0.01), window_s: float = 0.5,
            growth: float = 1.0, min_reversals: int = 4, stop_at_unstable: bool = True,
            **sim_kw: Any) -> Sweep:
    """The M-sweep virtual experiment of Sec. VII-A/B on the hybrid model.

    M = M_step, 2 M_step, ... (signed) up to |M| <= M_limit, one impulse
    each; the growing / sustained oscillation detectors of sweep.h classify
    each run.

    Parameters
    ----------
    M_step : float
        The step of M [kg], nonzero, |M_step| <= 1000 (its sign is the
        sweep's).
    M_limit : float
        The largest |M| [kg], |M_step|..1000.
    duration : float, default 3.0
        Length of each run [s], up to 1e5, holding the impulse and two
        detector windows.
    impulse : Impulse, default Impulse(0.02, 2e-3, 0.01)
        The excitation of each run.
    window_s : float, default 0.5
        The detectors' window [s], > 0.
    growth : float, default 1.0
        Growth ratio of the oscillation envelope, last window over first,
        above which a run is unstable (> 0).
    min_reversals : int, default 4
        Encoder reversals in the last window that make a sustained
        oscillation, 1..1e9.
    stop_at_unstable : bool, default True
        Stop at the first unstable M.
    **sim_kw
        `simulate`'s keywords: device=, controller=, env= (controller.M is
        replaced by each step) and quantize, ...; or, deprecated, m, b, c,
        delta, me, be, ke, n, f0/w0, T, F_max, delay.

    Returns
    -------
    Sweep
        The M tried [kg], each response, the first unstable M and the first
        with sustained oscillation (None if none).

    Raises
    ------
    ValueError
        A value is out of range (named).
    TypeError
        A value has the wrong type.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> s = mwidth.m_sweep(M_step=0.1, M_limit=1.0, device=mwidth.device("phantom-l2"), controller=ctl)
    >>> round(s.M_unstable, 2), round(s.last_stable, 2)
    (0.8, 0.7)
    """
    cfg = ffi.new("mw_sweep_config *")
    lib.mw_sweep_config_default(cfg)
    sc, keep = sim_config(excitation=impulse, **sim_kw)
    cfg.sim = sc[0]
    cfg.M_step = as_float("M_step", M_step)
    cfg.M_limit = as_float("M_limit", M_limit)
    cfg.duration = as_float("duration", duration)
    cfg.det = _detector(window_s, growth, min_reversals)[0]
    cfg.stop_at_unstable = 1 if stop_at_unstable else 0
    n = int(lib.mw_sweep_samples(cfg))
    if n < 1:
        raise ValueError(f"duration must give at least one sample, got {duration}")
    steps_max = int(abs(M_limit / M_step) * (1 + 1e-12)) + 1 if np.isfinite(M_limit / M_step) else 1
    xq, fa = np.empty(n), np.empty(n)
    fl = np.empty(n, dtype=np.uint8)
    M_out = np.empty(steps_max)
    resp = ffi.new("mw_response[]", steps_max)
    res = ffi.new("mw_sweep_result *")
    perr = new_param_error()
    check(lib.mw_sweep(cfg, ffi.from_buffer("double[]", xq, require_writable=True),
                       ffi.from_buffer("double[]", fa, require_writable=True),
                       ffi.from_buffer("unsigned char[]", fl, require_writable=True),
                       ffi.from_buffer("double[]", M_out, require_writable=True), resp, steps_max,
                       res, perr), "m_sweep", perr)
    del keep
    k = min(int(res.steps), steps_max)
    return Sweep(M_out[:k].copy(), [_resp(resp[i]) for i in range(k)],
                 float(res.M_unstable) if res.M_unstable != 0.0 else None,
                 float(res.M_noise) if res.M_noise != 0.0 else None)


@dataclass
class Apparent:
    """Closed-loop identification at one commanded M: fitted mass m_hat [kg]
    and damping b_hat [N*s/m] of eq. (41) (and c_hat [N] when fitted)."""
    M: float
    m_hat: float
    b_hat: float
    c_hat: float


def apparent_impedance(M_values: Sequence[float], *, chirp: Chirp = Chirp(0.1, 5.0, 20.0, 0.5),
                       objective: str = "l2", friction: bool = False, c_known: Optional[float] = None,
                       f_smooth: Optional[float] = 20.0, **sim_kw: Any) -> list[Apparent]:
    """The closed loop's apparent mass and damping for each commanded M (Sec. VII-C, Fig. 18).

    For each M, excite the closed loop with the chirp and fit eq. (41) to
    the external force and position, as the paper does: m_hat, b_hat, with
    the device's Coulomb friction c (the open-loop value; `c_known` to
    override) taken as known and subtracted; ``friction=True`` fits c_hat as
    a third unknown.

    Parameters
    ----------
    M_values : sequence of float
        The commanded virtual masses [kg].
    chirp : Chirp, default Chirp(0.1, 5.0, 20.0, 0.5)
        The excitation (0.1-5 Hz over 20 s, 0.5 N).
    objective : {"l2", "l1"}, default "l2"
        The fit's objective, as `identify`'s.
    friction : bool, default False
        Fit c_hat too.
    c_known : float, optional
        The friction [N] subtracted; default the device's c.
    f_smooth : float or None, default 20.0
        The fit's smoothing cut-off [Hz], as `identify`'s.
    **sim_kw
        `simulate`'s keywords: device=, controller=, env= and the rest.

    Returns
    -------
    list of Apparent
        Per M: M, m_hat [kg], b_hat [N*s/m], c_hat [N].

    Raises
    ------
    ValueError
        The closed loop diverged at an M, or a value is out of range.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1)
    >>> a = mwidth.apparent_impedance([0.0, 0.05], chirp=mwidth.Chirp(0.5, 5.0, 5.0, 0.5),
    ...                               device=mwidth.device("phantom-l2"), controller=ctl)
    >>> [round(x.m_hat, 3) for x in a]
    [0.095, 0.142]
    """
    out = []
    kw = {"x_max": 1e3, "v_max": 1e3} | sim_kw
    ctl = kw.pop("controller", None)      # the values' form: device=, controller=, env=
    c_dev = kw["device"].c if "device" in kw else float(kw.get("c", 0.0))
    T = ctl.T if ctl is not None else kw.get("T", 1e-3)
    for M in M_values:
        run = {"controller": replace(ctl, M=as_float("M", M))} if ctl is not None else {"M": as_float("M", M)}
        r = simulate(excitation=chirp, duration=chirp.t_start + chirp.duration, **run, **kw)
        if r.diverged_at is not None:
            raise ValueError(f"the closed loop diverged at M = {M} kg (sample {r.diverged_at})")
        ck = c_dev if c_known is None else as_float("c_known", c_known)
        fit = identify(r.F_e, r.x, T=T, objective=objective, friction=friction,
                       f_smooth=f_smooth, c_known=0.0 if friction else ck)
        out.append(Apparent(float(M), fit.m, fit.b, fit.c))
    return out
