# SPDX-License-Identifier: BSD-3-Clause
"""The controller as one value: sample period, low-pass filter, delay and the
renderer's parameters, and the C structs every analysis is given.

``Controller(T, filter, delay, M=..., F_max=...)`` is what the analyses take
with a ``Device`` and an ``Environment`` (presets.py):
``stability_bounds(device, controller, env=environment("soft"))``. SI units:
T [s], delay [samples], M [kg], F_max [N].

The keyword lists of earlier releases (m=, b=, me=, be=, ke=, T=, n=, f0=,
w0=, delay=, ...) still work for one release: ``legacy_keywords`` maps them to
these values once, for every function, with a DeprecationWarning.
"""
from __future__ import annotations

import dataclasses
import functools
import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, TypeVar

import numpy as np

from ._ffi import ffi, lib
from .errors import as_array, as_float, as_int, check, new_param_error
from .filter import Filter
from .presets import Device, Environment

_TWO_PI = 2.0 * math.pi
_FILTER_C_SIZE = ffi.sizeof("mw_filter")


def _default_filter() -> Filter:
    return Filter.cascade(2, 25.0)


def _real_or_array(name: str, v: Any, kind: str = "f") -> Any:
    """v as float (int) or, for an array-like, a numpy array of them."""
    if type(v) is float and kind == "f":
        return v
    if np.ndim(v) == 0 and not isinstance(v, np.ndarray):
        return as_int(name, v) if kind == "i" else as_float(name, v)
    return as_array(name, v, kind)


_DEFAULT: Any = object()     # "not given" for Controller's filter (None is a wrong value, refused)


@dataclass(frozen=True, init=False)
class Controller:
    """The control path of Fig. 1: sample period, low-pass, delay and renderer.

    The renderer's parameters are keyword-only, so that later renderers add
    theirs beside them. T and delay may be numpy arrays for the array form
    of `stability_bounds` (of the mass renderer only).

    Parameters
    ----------
    T : float or array_like, default 1e-3
        Sample period [s], 1e-6..1.
    filter : Filter, default Filter.cascade(2, 25.0)
        The low-pass (the paper's cascade n = 2, f0 = 25 Hz by default); its
        cut-off is checked against `T`.
    delay : int or array_like, default 0
        Actuator delay [samples], 0..16.
    M : float, default 0.0
        Virtual mass [kg] of the mass renderer, finite (|M| <= 1000 for
        the force law).
    F_max : float, default 10.0
        Force limit [N], > 0.
    renderer : Renderer, optional
        The map from x_q to force. None, the default, is the mass renderer
        of eq. 4 with mass `M`, answered as always (Bounds, Passivity, ...);
        ``Renderer.direct(K=..., B=..., M=...)`` or
        ``Renderer.indirect(Mp=..., Kc=..., Bc=...)`` the renderer every
        analysis then answers for (`Range` for a range, the discrete loop of
        eq. 22 with C(z)). A direct renderer carries its own M (then give no
        other `M`); an indirect one has none (M = 0).

    Raises
    ------
    ValueError
        A value is outside its range (the message names it and the range).
    TypeError
        A value has the wrong type (`filter` not a Filter, `renderer` not a
        Renderer, a renderer with array `T` or `delay`).

    Examples
    --------
    >>> c = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1, M=0.05)
    >>> c.T, c.delay, c.M
    (0.001, 1, 0.05)
    """

    T: Any = 1e-3
    filter: Filter = field(default_factory=_default_filter)
    delay: Any = 0
    M: float = 0.0
    F_max: float = 10.0
    renderer: Any = None
    # the designed C filter / the cascade's w0 [rad/s], computed once
    _w0: float = field(default=0.0, init=False, repr=False, compare=False)
    _cfilter: Any = field(default=None, init=False, repr=False, compare=False)
    _loop: Any = field(default=None, init=False, repr=False, compare=False)

    # M, F_max and renderer are keyword-only, written out (dataclass's
    # kw_only needs Python 3.10; the package supports 3.9)
    def __init__(self, T: Any = 1e-3, filter: Filter = _DEFAULT, delay: Any = 0, *, M: float = 0.0,
                 F_max: float = 10.0, renderer: Any = None) -> None:
        set_ = functools.partial(object.__setattr__, self)
        set_("T", T)
        set_("filter", _default_filter() if filter is _DEFAULT else filter)
        set_("delay", delay)
        set_("M", M)
        set_("F_max", F_max)
        set_("renderer", renderer)
        set_("_w0", 0.0)
        set_("_cfilter", None)
        set_("_loop", None)
        self.__post_init__()

    def __post_init__(self) -> None:
        if not isinstance(self.filter, Filter):
            raise TypeError(f"filter must be an mwidth.Filter, got {type(self.filter).__name__}")
        set_ = functools.partial(object.__setattr__, self)
        set_("T", _real_or_array("T", self.T))
        set_("delay", _real_or_array("delay", self.delay, "i"))
        M = self.M if type(self.M) is float else as_float("M", self.M)
        F_max = self.F_max if type(self.F_max) is float else as_float("F_max", self.F_max)
        if not math.isfinite(M):
            raise ValueError(f"M must be a finite virtual mass [kg], got {M}")
        if not (math.isfinite(F_max) and F_max > 0.0):
            raise ValueError(f"F_max must be a finite force limit > 0 N, got {F_max}")
        r = self.renderer
        if r is not None:
            from .renderer import Renderer
            if not isinstance(r, Renderer):
                raise TypeError(f"renderer must be an mwidth.Renderer or None, got {type(r).__name__}")
            want = r.M if r.kind == "direct" else 0.0
            if M not in (0.0, want):
                raise ValueError(f"M must not be given beside renderer= (the {r.kind} renderer's mass is "
                                 f"{want:g} kg), got M = {M:g}")
            M = want
            if self.is_array:
                raise TypeError("a controller with array T or delay takes no renderer= "
                                "(the array form of stability_bounds is the mass renderer's)")
        set_("M", M)
        set_("F_max", F_max)
        if self.is_array:
            return
        loop = self._c_loop()      # designs the filter for T: names T, f0 / w0 and their range
        perr = new_param_error()
        check(lib.mw_loop_check(loop, perr), "controller", perr)

    def __getstate__(self) -> dict[str, Any]:
        # the C caches are rebuilt on use: a Controller pickles (multiprocessing)
        return {**self.__dict__, "_w0": 0.0, "_cfilter": None, "_loop": None}

    @property
    def is_array(self) -> bool:
        """Whether T or delay is an array (only stability_bounds takes such a controller).

        Returns
        -------
        bool
            True for array `T` or `delay`.

        Examples
        --------
        >>> mwidth.Controller([1e-3, 2e-3], mwidth.Filter.cascade(2, 30.0)).is_array
        True
        """
        return isinstance(self.T, np.ndarray) or isinstance(self.delay, np.ndarray)

    @property
    def mass_renderer(self) -> bool:
        """Whether the renderer is eq. 4's mass renderer (None, or direct with K = B = 0).

        Its questions are those noise_free_mass and limit_cycles answer.
        Without renderer= the analyses answer as they always have, bit for
        bit; with one (this one too) they answer for the renderer
        (renderer.h).

        Returns
        -------
        bool
            True for the mass renderer.

        Examples
        --------
        >>> wall = mwidth.Renderer.direct(K=100.0)
        >>> mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), renderer=wall).mass_renderer
        False
        """
        r = self.renderer
        return r is None or (r.kind == "direct" and r.K == 0.0 and r.B == 0.0)

    def rendering(self) -> Any:
        """The Renderer this controller renders.

        Returns
        -------
        Renderer
            The given one, or the mass renderer ``Renderer.direct(M=M)``.

        Examples
        --------
        >>> mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), M=0.05).rendering()
        Renderer(kind='direct', K=0.0, B=0.0, M=0.05, Mp=1.0, Kc=1000.0, Bc=0.0)
        """
        if self.renderer is not None:
            return self.renderer
        from .renderer import Renderer
        return Renderer.direct(M=self.M)

    def with_renderer(self, renderer: Any) -> "Controller":
        """This controller with another renderer.

        Parameters
        ----------
        renderer : Renderer or None
            The new renderer (None: the mass renderer of mass 0; a direct
            renderer brings its own M).

        Returns
        -------
        Controller
            A copy with `renderer`, checked as on construction.

        Raises
        ------
        TypeError
            `renderer` is not a Renderer or None.

        Examples
        --------
        >>> c = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), M=0.05)
        >>> c.with_renderer(mwidth.Renderer.direct(K=100.0)).M
        0.0
        """
        return dataclasses.replace(self, renderer=renderer, M=0.0)

    @property
    def cascade(self) -> bool:
        """Whether the filter is the paper's H(z)^n (carried as n, w0 in the C structs).

        Returns
        -------
        bool
            True for a cascade filter.

        Examples
        --------
        >>> mwidth.Controller(1e-3, mwidth.Filter.butter(2, 30.0)).cascade
        False
        """
        return self.filter.kind == "cascade"

    def _cascade_w0(self) -> float:
        """w0 [rad/s] of a cascade filter at T: 2 pi f0 (mw_cutoff_w0's formula),
        range-checked by C with the message naming f0 or w0."""
        if self._w0:
            return self._w0
        f = self.filter
        T = float(self.T)
        if f.order == 0 and f.f0 is None and f.w0 is None:
            return 0.0
        if f.w0 is None and 1e-6 <= T <= 1.0 and 1e-4 / (_TWO_PI * T) <= f.f0 < 0.5 / T:  # type: ignore[operator]
            w = _TWO_PI * f.f0  # type: ignore[operator]
        else:
            out = ffi.new("double *")
            perr = new_param_error()
            check(lib.mw_cutoff_w0(f.f0 or 0.0, f.w0 or 0.0, T, out, perr), "cut-off", perr)
            w = float(out[0])
        object.__setattr__(self, "_w0", w)
        return w

    def c_filter(self) -> Any:
        """The C filter designed for T (any kind; the cascade's too).

        Returns
        -------
        cffi.FFI.CData
            The ``mw_filter *``, designed once and kept.

        Raises
        ------
        TypeError
            `T` or `delay` is an array.

        Examples
        --------
        >>> mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0)).c_filter().order
        2
        """
        if self._cfilter is None:
            if self.is_array:
                raise TypeError("a controller with array T or delay has no single C filter")
            object.__setattr__(self, "_cfilter", self.filter._c(float(self.T)))
        return self._cfilter

    def fill_loop(self, loop: Any, _zeroed: bool = False) -> Any:
        """Fill a C mw_loop with this controller.

        The cascade goes in as n, w0 with loop.filter all zero (the library's
        results of before the filter value, bit for bit); any other filter in
        loop.filter with n = w0 = 0.

        Parameters
        ----------
        loop : cffi.FFI.CData
            The ``mw_loop *`` to fill.
        _zeroed : bool, default False
            `loop` is known to be all zero (its filter is then not cleared).

        Returns
        -------
        cffi.FFI.CData
            `loop`.

        Raises
        ------
        TypeError
            `T` or `delay` is an array.

        Examples
        --------
        >>> c = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0))
        >>> round(c.fill_loop(mwidth.ffi.new("mw_loop *")).w0, 3)
        188.496
        """
        if self.is_array:
            raise TypeError("a controller with array T or delay is taken by stability_bounds only")
        loop.T = self.T
        loop.delay = self.delay
        if self.cascade:
            loop.n = self.filter.order
            loop.w0 = self._cascade_w0()
            if not _zeroed:
                ffi.memmove(ffi.addressof(loop.filter), b"\0" * _FILTER_C_SIZE, _FILTER_C_SIZE)
        else:
            loop.n = 0
            loop.w0 = 0.0
            loop.filter = self.c_filter()[0]
        return loop

    def to_c(self) -> Any:
        """A new C mw_loop for this controller (checked when constructed).

        Returns
        -------
        cffi.FFI.CData
            A new ``mw_loop *``.

        Raises
        ------
        TypeError
            `T` or `delay` is an array.

        Examples
        --------
        >>> mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1).to_c().delay
        1
        """
        return self.fill_loop(ffi.new("mw_loop *"), _zeroed=True)

    def _c_loop(self) -> Any:
        """The mw_loop * the analyses are given, built once (C reads it only)."""
        if self._loop is None:
            object.__setattr__(self, "_loop", self.to_c())
        return self._loop

    def fill_law(self, law: Any) -> Any:
        """Fill a C mw_law_config with M, F_max, T and the filter.

        A cascade goes in as n and f0 / w0 as given, with the filter all zero;
        any other filter with n = f0 = w0 = 0 and law.filter.

        Parameters
        ----------
        law : cffi.FFI.CData
            The ``mw_law_config *`` to fill.

        Returns
        -------
        cffi.FFI.CData
            `law`.

        Raises
        ------
        TypeError
            `T` or `delay` is an array.

        Examples
        --------
        >>> c = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), M=0.05)
        >>> c.fill_law(mwidth.ffi.new("mw_law_config *")).f0
        30.0
        """
        if self.is_array:
            raise TypeError("a controller with array T or delay has no force law")
        law.M, law.F_max, law.T = self.M, self.F_max, self.T
        f = self.filter
        if self.cascade:
            law.n = f.order
            if f.f0 is None and f.w0 is None:       # n = 0: the cut-off is not used
                law.f0, law.w0 = 0.25 / self.T, 0.0
            else:
                law.f0, law.w0 = f.f0 or 0.0, f.w0 or 0.0
            ffi.memmove(ffi.addressof(law.filter), b"\0" * _FILTER_C_SIZE, _FILTER_C_SIZE)
        else:
            law.n, law.f0, law.w0 = 0, 0.0, 0.0
            law.filter = self.c_filter()[0]
        return law

    def force_law(self) -> Any:
        """The ForceLaw of this controller: M, F_max, T and the filter.

        Returns
        -------
        ForceLaw
            A new, unprimed law.

        Raises
        ------
        ValueError
            The law refuses M (|M| > 1000 kg).

        Examples
        --------
        >>> law = mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), M=0.05).force_law()
        >>> law.step(0.0)
        0.0
        """
        from .law import ForceLaw
        f = self.filter
        if not self.cascade:
            return ForceLaw(M=self.M, T=self.T, F_max=self.F_max, filter=f)
        cut = {"f0": 0.25 / self.T} if f.f0 is None and f.w0 is None else {"f0": f.f0, "w0": f.w0}
        return ForceLaw(M=self.M, n=f.order, T=self.T, F_max=self.F_max, **cut)

    def as_dict(self) -> dict[str, Any]:
        """The controller as a dict for JSON answers.

        Returns
        -------
        dict
            "T", "filter", "delay", "M", "F_max", and "renderer" when one is
            given.

        Examples
        --------
        >>> mwidth.Controller(1e-3, mwidth.Filter.cascade(2, 30.0), 1).as_dict()
        {'T': 0.001, 'filter': {'kind': 'cascade', 'order': 2, 'f0': 30.0}, 'delay': 1, 'M': 0.0, 'F_max': 10.0}
        """
        out = {"T": self.T, "filter": self.filter.as_dict(), "delay": self.delay,
               "M": self.M, "F_max": self.F_max}
        if self.renderer is not None:
            out["renderer"] = self.renderer.as_dict()
        return out


# ---- the keyword forms of earlier releases --------------------------------

#: each deprecated keyword and the value it belongs to
LEGACY_KEYWORDS = {
    "m": "device", "b": "device", "c": "device", "delta": "device",
    "me": "env", "be": "env", "ke": "env",
    "T": "controller", "n": "controller", "f0": "controller", "w0": "controller",
    "delay": "controller", "M": "controller", "F_max": "controller",
}
_REQUIRED = {"device": ("m", "b"), "controller": ("T", "n"), "env": ()}


def from_keywords(kw: dict[str, Any], what: str, need: tuple[str, ...]
                  ) -> dict[str, Any]:
    """{"device", "controller", "env"} (those in ``need``) from the old keyword
    values; TypeError for a missing one, as Python's own for a missing argument."""
    for part in need:
        for k in _REQUIRED[part]:
            if k not in kw:
                raise TypeError(f"{what}() missing keyword argument {k!r}")
    out: dict[str, Any] = {}
    if "device" in need:
        d = {k: kw[k] for k in ("m", "b", "c", "delta") if k in kw}
        out["device"] = Device(**d)
    if "env" in need:
        out["env"] = Environment(**{k: kw[k] for k in ("me", "be", "ke") if k in kw})
    if "controller" in need:
        out["controller"] = _legacy_controller(kw)
    return out


def _is_array(v: Any) -> bool:
    return type(v) not in (float, int, type(None)) and np.ndim(v) > 0


def _legacy_controller(kw: dict[str, Any]) -> Controller:
    n, f0, w0 = kw["n"], kw.get("f0"), kw.get("w0")
    extra = {k: kw[k] for k in ("M", "F_max") if k in kw}
    T, delay = kw["T"], kw.get("delay", 0)
    if _is_array(n) or _is_array(f0) or _is_array(w0):
        raise TypeError("n, f0 and w0 can be arrays only in stability_bounds")
    n = as_int("n", n)
    if not 0 <= n <= lib.MW_FILTER_MAX_ORDER:     # C's message of the n field, as before
        perr = new_param_error()
        check(lib.mw_loop_check(ffi.new("mw_loop *", {"T": 1e-3, "n": n}), perr), "controller", perr)
    if n == 0 and f0 is None and w0 is None:
        filt = Filter.cascade(0)
    else:
        filt = Filter.cascade(n, f0, w0=w0)
    return Controller(T, filt, delay, **extra)


F = TypeVar("F", bound=Callable[..., Any])


def deprecated(name: str, keywords: Any) -> None:
    """The DeprecationWarning of the old keyword form, at the caller's call."""
    warnings.warn(f"{name}: the keywords {', '.join(sorted(set(keywords) & set(LEGACY_KEYWORDS)))} "
                  f"are deprecated; pass mwidth.Device, mwidth.Controller and mwidth.Environment "
                  f"values instead", DeprecationWarning, stacklevel=3)


def deprecated_alias(new: str) -> Callable[[F], F]:
    """Marks an old name of one release: each call warns (DeprecationWarning at
    the caller) that ``new`` is the function to call, then runs as before."""
    def deco(fn: F) -> F:
        @functools.wraps(fn)
        def wrapper(*args: Any, **kw: Any) -> Any:
            warnings.warn(f"{fn.__name__} is deprecated; call {new} with "
                          f"Controller(..., renderer=...) instead", DeprecationWarning, stacklevel=2)
            return fn(*args, **kw)
        wrapper.__doc__ = f"Deprecated: {new} with Controller(..., renderer=...). " + (fn.__doc__ or "")
        return wrapper  # type: ignore[return-value]
    return deco


def legacy_keywords(*, takes: tuple[str, ...] = ("device", "controller", "env"), lead: int = 0,
                    positional: tuple[str, ...] = (), defaults: Optional[dict[str, Any]] = None,
                    arrays: Optional[Callable[..., Any]] = None) -> Callable[[F], F]:
    """Lets a function of (``lead`` arguments, then ``takes`` in order: device,
    controller positional, env keyword) be called with the old keywords too:
    those are mapped to the values (from_keywords) with a DeprecationWarning.
    ``positional`` names the old positional parameters after the lead ones
    (e.g. l1_norm(T, f0, w0, n)); ``defaults`` the old defaults; ``arrays``
    takes the old keywords as they are when n, f0 or w0 is an array (a grid
    of filters, which no one Filter holds)."""
    allowed = {k for k, part in LEGACY_KEYWORDS.items() if part in takes}
    pos_takes = tuple(t for t in takes if t != "env")

    def deco(fn: F) -> F:
        name = fn.__name__

        @functools.wraps(fn)
        def wrapper(*args: Any, **kw: Any) -> Any:
            rest = args[lead:]
            old_pos = bool(positional) and bool(rest) and not isinstance(rest[0], (Device, Controller))
            if not old_pos and allowed.isdisjoint(kw):
                return fn(*args, **kw)
            if any(t in kw for t in takes) or (rest and not old_pos):
                raise TypeError(f"{name}(): give either the values (device, controller, env=...) "
                                f"or the deprecated keywords, not both")
            if len(rest) > len(positional):
                raise TypeError(f"{name}() takes {lead + len(positional)} positional arguments "
                                f"in its deprecated form, got {len(args)}")
            given = dict(zip(positional, rest))
            for k in list(kw):
                if k in allowed or k in positional:
                    given[k] = kw.pop(k)
            deprecated(name, given)
            vals = {**(defaults or {}), **given}
            if arrays is not None and any(_is_array(vals.get(k)) for k in ("n", "f0", "w0")):
                return arrays(*args[:lead], **vals, **kw)
            objs = from_keywords({k: v for k, v in vals.items() if k in allowed}, name, takes)
            kw.update({k: v for k, v in vals.items() if k not in allowed})
            if "env" in takes:
                kw["env"] = objs["env"]
            return fn(*args[:lead], *(objs[t] for t in pos_takes), **kw)

        return wrapper  # type: ignore[return-value]

    return deco


def c_structs(device: Device, controller: Controller, env: Optional[Environment] = None,
              *, checked: bool = True) -> tuple[Any, Any, Any]:
    """(mw_device *, mw_env *, mw_loop *) for C: the one place that builds them.
    Ranges are checked by C (here too unless checked=False, when the call that
    takes them checks them)."""
    if not isinstance(device, Device):
        raise TypeError(f"device must be an mwidth.Device, got {type(device).__name__}")
    if not isinstance(controller, Controller):
        raise TypeError(f"controller must be an mwidth.Controller, got {type(controller).__name__}")
    env = Environment() if env is None else env
    if not isinstance(env, Environment):
        raise TypeError(f"env must be an mwidth.Environment, got {type(env).__name__}")
    dev = ffi.new("mw_device *", [device.m, device.b, device.c, device.delta])
    e = ffi.new("mw_env *", [env.me, env.be, env.ke])
    loop = controller._c_loop()
    if checked:
        perr = new_param_error()
        check(lib.mw_device_check(dev, perr), "device", perr)
        check(lib.mw_env_check(e, perr), "environment", perr)
        check(lib.mw_loop_check(loop, perr), "controller", perr)
    return dev, e, loop
