# SPDX-License-Identifier: BSD-3-Clause
"""The preflight gate, the same C computation (``mw_gate_run``) that
``mwidth-rtd`` runs before it enables the amplifier: the stable range of eq. 21
(discrete model, with the loop delay) over a set of environments, less a
relative margin, and the noise-free bound of eq. 37; plus the defaults the
daemon and the analysis share, and a reader for the daemon's INI file so that
``mwidth analyze --config`` analyses exactly what the daemon would run.
SI units: kg, s, Hz."""
from __future__ import annotations

import configparser
import math
import os
import re
import stat
from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np

from ._ffi import ffi, lib
from .controller import Controller, legacy_keywords
from .errors import check, new_param_error
from .filter import KINDS, Filter
from .presets import Device, Environment, device, environment

#: defaults of the daemon's configuration and of ``mwidth analyze``, from the C library
DEFAULTS = {
    "T": lib.MW_DEFAULT_PERIOD_US * 1e-6,
    "n": int(lib.MW_DEFAULT_N),
    "f0": float(lib.MW_DEFAULT_F0_HZ),
    "F_max": float(lib.MW_DEFAULT_F_MAX_N),
    "delay": int(lib.MW_DEFAULT_DELAY),
    "margin": float(lib.MW_DEFAULT_MARGIN),
    "device": ffi.string(lib.MW_DEFAULT_DEVICE).decode(),
    "envs": tuple(ffi.string(lib.MW_DEFAULT_ENVS).decode().split(",")),
}


@dataclass(frozen=True)
class Gate:
    """The preflight gate's verdict for a virtual mass M.

    Parameters
    ----------
    M : float
        The virtual mass [kg] gated.
    M_min : float
        Lower end [kg] of the stable range over every environment.
    M_max : float
        Upper end [kg] of that range.
    M_lo : float
        Lower end [kg] of the allowed range, the margin applied.
    M_hi : float
        Upper end [kg] of the allowed range.
    env_min : int or None
        Index of the environment setting `M_min` (None if none).
    env_max : int or None
        Index of the environment setting `M_max` (None if none).
    M_noise_free : float
        The noise-free bound of |M| [kg] (eq. 37).
    stable_ok : bool
        M_lo < M < M_hi.
    noise_ok : bool
        |M| <= M_noise_free.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> g = mwidth.gate(mwidth.device("phantom-l2"), [mwidth.environment("soft")], ctl, margin=0.1)
    >>> g.stable_ok, g.noise_ok
    (True, True)
    """
    M: float
    M_min: float
    M_max: float
    M_lo: float
    M_hi: float
    env_min: Optional[int]
    env_max: Optional[int]
    M_noise_free: float
    stable_ok: bool
    noise_ok: bool


@legacy_keywords(takes=("controller",), lead=2)
def gate(dev: Device, envs: Sequence[Environment], controller: Controller, *, margin: float) -> Gate:
    """Run the daemon's preflight gate (C ``mw_gate_run``) for the device over the environments.

    With the controller (T, filter, delay) and its mass controller.M [kg].
    (Deprecated form: gate(dev, envs, T=, n=, f0=, delay=, M=, margin=).)

    Parameters
    ----------
    dev : Device
        The robot.
    envs : sequence of Environment
        The environments, 1..MW_GATE_ENVS_MAX.
    controller : Controller
        T [s], filter, delay [samples], M [kg]; the mass renderer.
    margin : float
        The relative margin taken off each end of the stable range,
        0..0.99.

    Returns
    -------
    Gate
        The verdict.

    Raises
    ------
    ValueError
        Too few or too many environments, a renderer other than the mass
        renderer, or a value out of range.

    Examples
    --------
    >>> ctl = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> envs = [mwidth.environment("none"), mwidth.environment("soft")]
    >>> g = mwidth.gate(mwidth.device("phantom-l2"), envs, ctl, margin=0.1)
    >>> round(g.M_lo, 4), round(g.M_hi, 4), round(g.M_noise_free, 4)
    (-0.0856, 0.6524, 0.061)
    """
    if not 1 <= len(envs) <= lib.MW_GATE_ENVS_MAX:
        raise ValueError(f"envs must hold 1..{lib.MW_GATE_ENVS_MAX} environments, got {len(envs)}")
    if not controller.mass_renderer:
        raise ValueError("gate: the preflight gate here is the mass renderer's (controller.renderer "
                         "with K = B = 0, or none); the daemon gates another renderer itself")
    e = ffi.new("mw_env[]", [{"me": x.me, "be": x.be, "ke": x.ke} for x in envs])
    loop = controller.to_c()
    out = ffi.new("mw_gate *")
    perr = new_param_error()
    check(lib.mw_gate_run(dev.to_c(), e, len(envs), loop, margin, controller.M, out, perr), "gate", perr)
    return Gate(M=out.M, M_min=out.M_min, M_max=out.M_max, M_lo=out.M_lo, M_hi=out.M_hi,
                env_min=out.env_min if out.env_min >= 0 else None,
                env_max=out.env_max if out.env_max >= 0 else None,
                M_noise_free=out.M_noise_free, stable_ok=bool(out.stable_ok), noise_ok=bool(out.noise_ok))


@dataclass(frozen=True)
class DaemonConfig:
    """What the daemon's gate analyses, as `read_daemon_config` reads it.

    Parameters
    ----------
    device_name : str or None
        The device preset, None for a custom one.
    device : Device
        The device's values.
    env_names : tuple of str
        The environments by preset name.
    T : float
        Sample period [s].
    n : int
        The cascade's order, 0..8.
    f0 : float
        Cut-off [Hz].
    delay : int
        The loop delay [samples], 0..16.
    margin : float
        The gate's relative margin.
    M : float
        The mass [kg] the daemon would start with (law.M, or the sweep's
        first M).
    path : str, default ""
        The file read.
    filter : Filter, optional
        The [law] filter / sos; None: the cascade of n at f0.

    Examples
    --------
    >>> cfg = mwidth.DaemonConfig(None, mwidth.device("phantom-l2"), ("soft",), 1e-3, 2, 30.0, 1, 0.1, 0.05)
    >>> cfg.controller.filter
    Filter(kind='cascade', order=2, f0=30.0, w0=None, sections=None)
    """
    device_name: Optional[str]
    device: Device
    env_names: tuple[str, ...]
    T: float
    n: int
    f0: float
    delay: int
    margin: float
    M: float
    path: str = field(default="")
    filter: Optional[Filter] = None     # [law] filter / sos; None: the cascade of n at f0

    @property
    def controller(self) -> Controller:
        """The loop the gate analyses, as a Controller ([law] filter, n, f0).

        Returns
        -------
        Controller
            T, the filter, delay and M.

        Examples
        --------
        >>> cfg = mwidth.DaemonConfig(None, mwidth.device("phantom-l2"), ("soft",), 1e-3, 2, 30.0, 1, 0.1, 0.05)
        >>> cfg.controller.M
        0.05
        """
        filt = self.filter if self.filter is not None else Filter.cascade(self.n, self.f0)
        return Controller(self.T, filt, self.delay, M=self.M)


_INT = re.compile(r"[+-]?(0|[1-9][0-9]*)\Z")
_NUM = re.compile(r"[+-]?(0|[1-9][0-9]*)(\.[0-9]*)?([eE][+-]?[0-9]+)?\Z|[+-]?\.[0-9]+([eE][+-]?[0-9]+)?\Z")
CONFIG_MAX_BYTES = 1 << 20


def _value(cp: configparser.ConfigParser, sec: str, key: str, kind: str, default):
    if not cp.has_option(sec, key):
        return default
    text = cp.get(sec, key).strip().strip('"')
    where = f"{sec}.{key}"
    if kind == "str":
        return text
    if text == "" and kind == "num?":
        return None
    if not (_INT if kind == "int" else _NUM).match(text):
        raise ValueError(f"{where} must be a decimal {'integer' if kind == 'int' else 'number'} "
                         f"without leading zeros, got {text!r}")
    v = int(text) if kind == "int" else float(text)
    if not math.isfinite(v):
        raise ValueError(f"{where} must be finite, got {text!r}")
    return v


def read_daemon_config(path: str | os.PathLike) -> DaemonConfig:
    """Read the part of an ``mwidth-rtd`` INI file the preflight gate analyses.

    [daemon] period_us, [law] M n f0 filter sos, [device], [preflight] envs
    margin delay, [experiment] mode and sweep_M_start, with the daemon's
    defaults for keys not given. Like the daemon: a regular file of at most
    1 MiB, decimal numbers, a key given twice is an error.

    Parameters
    ----------
    path : str or os.PathLike
        The INI file.

    Returns
    -------
    DaemonConfig
        The device, environments, loop and mass.

    Raises
    ------
    ValueError
        The file cannot be read, is not a regular file or larger than
        1 MiB, or a key is malformed, unknown in value or given twice
        (named).

    Examples
    --------
    >>> import os, tempfile
    >>> with tempfile.NamedTemporaryFile("w", suffix=".ini", delete=False) as f:
    ...     _ = f.write("[law]\\nM = 0.05\\nn = 2\\nf0 = 30\\n")
    >>> cfg = mwidth.read_daemon_config(f.name)
    >>> cfg.M, cfg.n, cfg.f0, cfg.env_names
    (0.05, 2, 30.0, ('none', 'soft', 'medium', 'rigid'))
    >>> os.remove(f.name)
    """
    p = os.fspath(path)
    try:
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK)
    except OSError as e:
        raise ValueError(f"config {p}: {e.strerror}") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ValueError(f"config {p}: not a regular file")
        if st.st_size > CONFIG_MAX_BYTES:
            raise ValueError(f"config {p}: larger than 1 MiB")
        text = os.read(fd, CONFIG_MAX_BYTES + 1).decode("utf-8", errors="replace")
    finally:
        os.close(fd)
    cp = configparser.ConfigParser(strict=True, interpolation=None, inline_comment_prefixes=(";", "#"),
                                   comment_prefixes=(";", "#"))
    cp.optionxform = str  # keys are case-sensitive (law.M)
    try:
        cp.read_string(text, source=p)
    except configparser.Error as e:
        raise ValueError(f"config {p}: {str(e).splitlines()[0]}") from None
    T = _value(cp, "daemon", "period_us", "int", lib.MW_DEFAULT_PERIOD_US) * 1e-6
    n = _value(cp, "law", "n", "int", DEFAULTS["n"])
    f0 = _value(cp, "law", "f0", "num", DEFAULTS["f0"])
    M = _value(cp, "law", "M", "num", 0.0)
    if _value(cp, "experiment", "mode", "str", "none") == "sweep":
        M = _value(cp, "experiment", "sweep_M_start", "num", 0.0)
    name = _value(cp, "device", "preset", "str", DEFAULTS["device"])
    over = {k: _value(cp, "device", k, "num?", None) for k in ("m", "b", "c", "delta")}
    if name == "custom":
        missing = [k for k, v in over.items() if v is None]
        if missing:
            raise ValueError(f"config {p}: device.preset = custom needs {', '.join('device.' + k for k in missing)}")
        dev = Device(**over)
        dev_name = None
    else:
        try:
            base = device(name)
        except ValueError as e:
            raise ValueError(f"device.preset: {e}") from None
        vals = {k: getattr(base, k) if v is None else v for k, v in over.items()}
        dev = Device(**vals)
        dev_name = name if all(v is None for v in over.values()) else None
    envs = tuple(x.strip() for x in _value(cp, "preflight", "envs", "str", ",".join(DEFAULTS["envs"])).split(","))
    for e in envs:
        try:
            environment(e)
        except ValueError as err:
            raise ValueError(f"preflight.envs: {err}") from None
    return DaemonConfig(device_name=dev_name, device=dev, env_names=envs, T=T, n=n, f0=f0,
                        delay=_value(cp, "preflight", "delay", "int", DEFAULTS["delay"]),
                        margin=_value(cp, "preflight", "margin", "num", DEFAULTS["margin"]),
                        M=M, path=p, filter=_law_filter(cp, n, f0))


_SOS_SEP = re.compile(r" +| *, *")


def _law_filter(cp: configparser.ConfigParser, n: int, f0: float) -> Optional[Filter]:
    """[law] filter = cascade|butter|bessel|sos and law.sos, as the daemon reads
    them: None for the cascade; ValueError naming the key."""
    kind = _value(cp, "law", "filter", "str", "cascade")
    sos = _value(cp, "law", "sos", "str", "")
    if kind not in KINDS:
        raise ValueError(f"law.filter must be one of {', '.join(KINDS)}, got {kind!r}")
    if kind != "sos" and sos:
        raise ValueError(f"law.sos is given, but law.filter = {kind}: set law.filter = sos to use "
                         f"the sections, or remove law.sos")
    if kind == "cascade":
        return None
    try:
        if kind != "sos":
            return getattr(Filter, kind)(n, f0)
        nums = _SOS_SEP.split(sos) if sos else []
        if not nums or len(nums) % 6 or len(nums) > 6 * lib.MW_FILTER_MAX_SECTIONS \
                or not all(_NUM.match(x) for x in nums):
            raise ValueError("must give the sections (6, 12, 18 or 24 decimal numbers) with law.filter = sos")
        return Filter.sos(np.array([float(x) for x in nums]).reshape(-1, 6))
    except ValueError as e:
        raise ValueError(f"law.{'sos' if kind == 'sos' else 'filter'} = {kind}: {e}") from None
