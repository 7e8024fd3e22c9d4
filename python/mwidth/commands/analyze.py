# SPDX-License-Identifier: BSD-3-Clause
"""``mwidth analyze``: the design report for one device and controller; with no
options, the Phantom Premium 1.5 of Table IV (l2 row) with the daemon's defaults
(mwidth.gate.DEFAULTS: 1 kHz, n = 2, f0 = 30 Hz, one sample of delay, margin 0.1);
with --config FILE.ini, exactly the configuration mwidth-rtd would run.
Passive range (eq. 11), stable range per environment (eq. 21), noise-free limit
(eq. 37), predicted limit cycle (eq. 27), accuracy (eq. 40) at a few operator
frequencies, and a PNG of the design region stable (every preset environment)
and noise-free and accurate in the (f0, M) plane."""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from typing import Any, Optional

import numpy as np

from ..accuracy import closed_loop_impedance
from ..controller import Controller
from ..filter import Filter
from ..limitcycle import limit_cycle
from ..norm import l1_norm, noise_free_mass
from ..passivity import passivity_bounds
from ..gate import DEFAULTS, gate, read_daemon_config
from ..figures import PlottingUnavailable, require_matplotlib, write_through
from ..presets import Device, Environment, environment, environment_names
from ..stability import stability_bounds
from ._common import (FAMILY, IMAGE_SUFFIXES, VMASS, Num, OutPath, UsageError, add_controller, add_device, add_json,
                      device_name, emit, env_label, env_value, filter_given, get_controller, get_device, parse_env,
                      positive, write_error)

ORDER = 10
DEFAULT_DEVICE = DEFAULTS["device"]
ACCURACY_FREQS = (1.0, 3.0, 10.0, 30.0)
# plot titles: "l2" in a preset name reads as "12"
DISPLAY = {"phantom-l2": "Phantom Premium 1.5 (ℓ2 fit)", "phantom-l1": "Phantom Premium 1.5 (ℓ1 fit)"}


def register(sub) -> None:
    p = sub.add_parser("analyze", help="design report on a device (default: Phantom Premium 1.5)",
                       description="Which virtual masses are safe to render: passive range (eq. 11), "
                                   "stable range per environment (eq. 21), noise-free limit (eq. 37), "
                                   "accuracy (eq. 40), and a PNG of the design region.")
    add_device(p, friction=True)
    p.add_argument("--env", type=parse_env, action="append", metavar="NAME|ME:BE:KE",
                   help=f"environment the robot touches (eq. 1): a preset ({', '.join(environment_names())}) "
                        "or ME:BE:KE [kg:N*s/m:N/m]; repeatable (default: every preset)")
    add_controller(p, T=DEFAULTS["T"], n=DEFAULTS["n"])
    p.set_defaults(delay=DEFAULTS["delay"])
    p.add_argument("--margin", type=Num(0.0, 0.99), default=DEFAULTS["margin"],
                   help=f"relative stability margin of the preflight gate, 0..0.99 (default {DEFAULTS['margin']:g})")
    p.add_argument("--config", metavar="FILE.ini",
                   help="analyse the configuration of mwidth-rtd in this INI file (device, environments, "
                        "T, n, f0, delay, margin, M) through the daemon's own gate; not combined with "
                        "device, environment or controller options")
    p.add_argument("--M", type=Num(**VMASS), action="append", metavar="KG",
                   help="virtual mass(es) [kg] for the accuracy and limit-cycle rows "
                        "(repeatable; default 4 × m and -0.5 × m, Figs. 12-13)")
    p.add_argument("--accuracy-freq", type=positive("Hz", 1e6), default=5.0, metavar="HZ",
                   help="operator frequency [Hz] of the accuracy criterion of the design region (default 5)")
    p.add_argument("--tolerance", type=Num(0.0, 1.0, lo_open=True), default=0.1,
                   help="accurate: |E_M/(m+M) - 1| <= tolerance and E_D >= 0, in (0, 1] (default 0.1)")
    p.add_argument("--png", metavar="FILE", type=OutPath(IMAGE_SUFFIXES),
                   help="design-region PNG (default mwidth-design.png; with --json only when given; "
                        "needs mwidth[plot])")
    p.add_argument("--no-png", action="store_true", help="do not write the PNG")
    add_json(p, '"device": {"name", "preset", "m" [kg], "b" [N*s/m], "c" [N], "delta" [m]}, '
                '"controller": {"T" [s], "n", "f0" [Hz], "delay" [samples], "filter" (with --filter): '
                '{"kind", "order", "f0" [Hz] | "w0" [rad/s] | "sections"}}, "l1_norm" [1/s^2], '
                '"noise_free_M_max" [kg], "noise_free_table": [{"n", "f0" [Hz], "M_max" [kg]}] (of the '
                '--filter family; empty for sos), '
                '"passivity": {"M_min", "M_max", "m_width" [kg]}, "stability": [{"environment", '
                '"me" [kg], "be" [N*s/m], "ke" [N/m], "M_min", "M_max" [kg], "omega_star_pos", '
                '"omega_star_neg" [rad/s], "model"}], "stability_continuous_uncoupled", '
                '"stable_all_environments", "stable_and_noise_free": {"M_min", "M_max" [kg]}, '
                '"accuracy": [{"M" [kg], "frequency_hz" [Hz], "effective_mass" [kg], '
                '"effective_damping" [N*s/m]}], "accuracy_model", "limit_cycle": [{"M" [kg], '
                '"limit_cycle", "frequency_hz" [Hz], "amplitude_m" [m], ...}], "preflight": {"M" [kg], '
                '"M_stable" [lo, hi] [kg], "M_allowed" [lo, hi] [kg] (the range mwidth-rtd --dry-run prints), '
                '"margin", "environments", "noise_free_M_max" [kg], "stable_ok", "noise_ok", "config"}, '
                '"design_png" (path or null)')
    p.set_defaults(func=run)


def accurate(M: np.ndarray, *, f: float, tol: float, m: float, b: float, T: float, n: int,
             f0: float, delay: int, kind: str = "cascade") -> np.ndarray:
    """Boolean mask: rendered effective mass within tol of m + M and E_D >= 0 at f [Hz]
    (kind: the filter family of order n at f0 [Hz], cascade, butter or bessel)."""
    w = 2 * math.pi * f
    out = np.zeros(len(M), dtype=bool)
    dev, filt = Device(m, b), FAMILY[kind](n, f0)
    for i, Mi in enumerate(M):
        Z = complex(closed_loop_impedance(w, dev, Controller(T, filt, delay, M=float(Mi))))
        EM, ED = Z.imag / w, Z.real
        out[i] = (m + Mi) > 0 and abs(EM / (m + Mi) - 1) <= tol and ED >= 0
    return out


def _accurate_at(M: float, **kw) -> bool:
    return bool(accurate(np.array([M]), **kw)[0])


def accuracy_edge(M_in: float, M_out: float, iters: int = 24, **kw) -> float:
    """Bisection in M between an accurate M_in and M_out (eq. 40 criterion of
    accurate()); returns M_out itself when it is accurate (the edge lies beyond)."""
    if _accurate_at(M_out, **kw):
        return M_out
    for _ in range(iters):
        mid = 0.5 * (M_in + M_out)
        if _accurate_at(mid, **kw):
            M_in = mid
        else:
            M_out = mid
    return 0.5 * (M_in + M_out)


def design_region(dev, *, T: float, n: int, delay: int, f_acc: float, tol: float,
                  f0_grid: Optional[np.ndarray] = None, n_f0: int = 240,
                  envs: Optional[list] = None, kind: str = "cascade") -> dict[str, Any]:
    """Boundary curves of the design region in the (f0 [Hz], M [kg]) plane, per cut-off
    of a log grid (2 Hz .. min(200 Hz, 0.45/T)): ``stable_lo``/``stable_hi`` =
    max M_min / min M_max over every preset environment (eq. 21), ``noise_free`` = the
    eq. 37 bound |M| <= M_q, and ``acc_lo``/``acc_hi`` the accuracy edges (eq. 40,
    accurate() at f_acc) by bisection in M from M = 0 out to the plot window
    [``M_lo``, ``M_hi``] = [-min(2m, |M_min|max), min(20m, M_max max)]; the accurate
    set is taken as the interval around M = 0 (nan where M = 0 itself is not accurate).
    ``envs``: the environments (default every preset); ``kind``: the filter family
    (cascade, butter, bessel) of order n at each cut-off."""
    f0s = np.geomspace(2.0, min(200.0, 0.45 / T), n_f0) if f0_grid is None else np.asarray(f0_grid, float)
    envs = envs if envs is not None else [environment(en) for en in environment_names()]
    lo_s, hi_s, nq = np.empty(len(f0s)), np.empty(len(f0s)), np.empty(len(f0s))
    col = lambda k: np.array([getattr(e, k) for e in envs])[:, None]   # noqa: E731 (env x f0 grid)
    ctls = np.array([Controller(T, FAMILY[kind](n, float(f)), delay) for f in f0s], dtype=object)
    r = stability_bounds(Device(dev.m, dev.b), ctls[None, :],
                         Environment(col("me"), col("be"), col("ke")))
    lo_s[:], hi_s[:] = np.max(r.M_min, axis=0), np.min(r.M_max, axis=0)
    for i, c in enumerate(ctls):
        nq[i] = noise_free_mass(dev, c)
    M_hi = min(20 * dev.m, float(np.max(hi_s))) if np.all(hi_s > 0) else 20 * dev.m
    M_lo = -min(2 * dev.m, float(np.max(-lo_s)))
    acc_lo, acc_hi = np.full(len(f0s), np.nan), np.full(len(f0s), np.nan)
    for i, f0 in enumerate(f0s):
        kw = dict(f=f_acc, tol=tol, m=dev.m, b=dev.b, T=T, n=n, f0=float(f0), delay=delay, kind=kind)
        if not _accurate_at(0.0, **kw):
            continue
        # m + M > 0 is required: the lower search ends just above -m
        acc_lo[i] = accuracy_edge(0.0, max(M_lo, -dev.m * (1 - 1e-9)), **kw)
        acc_hi[i] = accuracy_edge(0.0, M_hi, **kw)
    return {"f0": f0s, "stable_lo": lo_s, "stable_hi": hi_s, "noise_free": nq,
            "acc_lo": acc_lo, "acc_hi": acc_hi, "M_lo": M_lo, "M_hi": M_hi}


def region_bands(reg: dict[str, Any]) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(lower, upper) M [kg] per f0 of the three nested regions, clipped to the plot
    window: stable; stable and noise-free; stable, noise-free and accurate."""
    lo = np.clip(reg["stable_lo"], reg["M_lo"], reg["M_hi"])
    hi = np.clip(reg["stable_hi"], reg["M_lo"], reg["M_hi"])
    nlo, nhi = np.maximum(lo, -reg["noise_free"]), np.minimum(hi, reg["noise_free"])
    alo = np.maximum(nlo, np.where(np.isnan(reg["acc_lo"]), np.inf, reg["acc_lo"]))
    ahi = np.minimum(nhi, np.where(np.isnan(reg["acc_hi"]), -np.inf, reg["acc_hi"]))
    return {"stable": (lo, hi), "noise_free": (nlo, nhi), "accurate": (alo, ahi)}


def plot_design(reg: dict[str, Any], path: str, dev, f0_sel: float, title: str,
                env_text: str = "every preset environment") -> None:
    from ..figures import pyplot
    plt = pyplot()
    f0 = reg["f0"]
    bands = region_bands(reg)
    fig, ax = plt.subplots(figsize=(7.5, 5))
    styles = {"stable": ("#cde", 0.8, f"stable, {env_text} (eq. 21)"),
              "noise_free": ("#9c9", 0.8, "and noise-free (eq. 37)"),
              "accurate": ("#3a3", 0.9, "and accurate (eq. 40)")}
    for key, (color, alpha, label) in styles.items():
        lo, hi = bands[key]
        if key != "stable" and not np.any(hi > lo):
            label += ": empty" + (" (c = 0: eq. 37 allows no M)" if dev.c == 0.0 else "")
        ax.fill_between(f0, lo / dev.m, hi / dev.m, where=hi > lo, interpolate=True,
                        color=color, alpha=alpha, lw=0, label=label)
    ax.plot(f0, np.clip(reg["stable_hi"], reg["M_lo"], reg["M_hi"]) / dev.m, color="#58a", lw=0.8)
    ax.plot(f0, np.clip(reg["stable_lo"], reg["M_lo"], reg["M_hi"]) / dev.m, color="#58a", lw=0.8)
    ax.axvline(f0_sel, color="k", ls=":", lw=1)
    ax.annotate(f"f0 = {f0_sel:g} Hz (this report)", xy=(f0_sel, 0.04), xycoords=("data", "axes fraction"),
                xytext=(4, 0), textcoords="offset points", va="bottom", fontsize=8,
                bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="none", alpha=0.85))
    ax.axhline(0, color="k", lw=0.5)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_xscale("log")
    # linear within |M| <= 0.1 m, logarithmic beyond: the accurate band near M = 0
    # and the stability edges at many m both stay visible
    ax.set_yscale("symlog", linthresh=0.1, linscale=0.6)
    ax.set_xlim(f0[0], f0[-1])
    ax.set_ylim(reg["M_lo"] / dev.m, reg["M_hi"] / dev.m)
    ax.set_xlabel("filter cut-off f0 [Hz]")
    ax.set_ylabel("virtual mass M / m (linear in |M| < 0.1 × m, log beyond)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def environments(args: argparse.Namespace) -> list[tuple[str, Any]]:
    """(label, Environment) of each --env, or of every preset."""
    if args.env:
        return [(env_label(e), env_value(e)) for e in args.env]
    return [(en, environment(en)) for en in environment_names()]


CONFIG_EXCLUSIVE = ("device", "m", "b", "c", "delta", "env", "f0", "w0", "filter")


def apply_config(args: argparse.Namespace) -> None:
    """--config FILE.ini: the daemon's device, environments and loop replace
    the defaults (an explicit option beside it is refused)."""
    given = [f"--{k}" for k in CONFIG_EXCLUSIVE if getattr(args, k, None) is not None]
    if given:
        raise UsageError(f"--config cannot be combined with {', '.join(given)}: the file defines them")
    try:
        cfg = read_daemon_config(args.config)
    except ValueError as e:
        raise UsageError(f"--config: {e}") from None
    args.device = cfg.device_name
    if cfg.device_name is None:
        args.m, args.b, args.c, args.delta = cfg.device.m, cfg.device.b, cfg.device.c, cfg.device.delta
    args.env = cfg.env_names
    args.T, args.n, args.f0, args.delay, args.margin = cfg.T, cfg.n, cfg.f0, cfg.delay, cfg.margin
    args.gate_M = cfg.M
    if cfg.filter is not None:           # [law] filter / sos: the daemon runs that filter
        kind = cfg.filter.kind
        args.filter = (kind, cfg.filter if kind == "sos" else None)
        if kind == "sos":
            args.n, args.f0 = None, None


def report(args: argparse.Namespace) -> tuple[dict, str]:
    if args.config:
        apply_config(args)
    dev = get_device(args, default=DEFAULT_DEVICE)
    name = device_name(args, DEFAULT_DEVICE)
    preset = args.device or (DEFAULT_DEVICE if name != "custom" else None)
    ctl = get_controller(args, default_f0=DEFAULTS["f0"])
    filt = ctl.filter
    kind = filt.kind
    w0 = filt.w0 if filt.w0 is not None else 0.0
    f0 = filt.f0 if filt.f0 is not None else w0 / (2 * math.pi) if kind != "sos" else None
    if kind == "cascade" and filt.f0 is None and filt.w0 is None:   # n = 0: the cut-off is unused
        f0 = DEFAULTS["f0"]
    T, n, delay = args.T, args.n, args.delay
    dmb = Device(dev.m, dev.b)             # the loop analyses take m and b only
    l1 = l1_norm(ctl)
    Mq = noise_free_mass(dev, ctl)
    table = [] if kind == "sos" else \
        [{"n": nn, "f0": f, "M_max": noise_free_mass(dev, Controller(T, FAMILY[kind](nn, f)))}
         for nn in (1, 2, 3, 4) for f in (5.0, 15.0, 30.0, 50.0)]
    pas = passivity_bounds(Device(1.0, dev.b), ctl)     # eq. 11 at the controller's own delay
    envs = environments(args)
    stab = [(en, e, stability_bounds(dmb, ctl, e)) for en, e in envs]
    cont = stability_bounds(dmb, ctl, model="continuous")
    Ms = args.M or [4 * dev.m, -0.5 * dev.m]
    acc, lcs = [], []
    for M in Ms:
        w = 2 * np.pi * np.array(ACCURACY_FREQS)
        Z = closed_loop_impedance(w, dmb, replace(ctl, M=M))
        acc += [{"M": M, "frequency_hz": f, "effective_mass": float(z.imag / ww), "effective_damping": float(z.real)}
                for f, ww, z in zip(ACCURACY_FREQS, w, Z)]
        lcs.append({"M": M, **limit_cycle(Device(dev.m, dev.b, delta=dev.delta), replace(ctl, M=M)).as_dict()})
    lo = max(r.M_min for _, _, r in stab)
    hi = min(r.M_max for _, _, r in stab)
    M_gate = getattr(args, "gate_M", Ms[0])
    # the gate is given the cut-off in Hz, as the daemon's configuration holds it
    gate_filter = Filter.cascade(n, f0) if kind == "cascade" else filt
    try:
        g = gate(dev, [e for _, e in envs], Controller(T, gate_filter, delay, M=M_gate), margin=args.margin)
    except ValueError as e:
        raise UsageError(f"preflight gate: {e}") from None
    safe = (max(lo, -Mq), min(hi, Mq))
    out = {"device": {"name": name, "preset": preset, "m": dev.m, "b": dev.b, "c": dev.c, "delta": dev.delta},
           "controller": {"T": T, "n": n, "f0": f0, "delay": delay,
                          **({"filter": filt.as_dict()} if filter_given(args) else {})},
           "l1_norm": l1, "noise_free_M_max": Mq,
           "noise_free_table": table,
           "passivity": pas.as_dict(),
           "stability": [{"environment": en, "me": e.me, "be": e.be, "ke": e.ke, **r.as_dict()}
                         for en, e, r in stab],
           "stability_continuous_uncoupled": cont.as_dict(),
           "stable_all_environments": {"M_min": lo, "M_max": hi},
           "stable_and_noise_free": {"M_min": safe[0], "M_max": safe[1]},
           "accuracy": acc, "accuracy_model": "continuous",
           "limit_cycle": lcs,
           "preflight": {"M": g.M, "M_stable": [g.M_min, g.M_max], "M_allowed": [g.M_lo, g.M_hi],
                         "margin": args.margin, "environments": [en for en, _ in envs],
                         "noise_free_M_max": g.M_noise_free, "stable_ok": g.stable_ok, "noise_ok": g.noise_ok,
                         "config": args.config},
           "design_png": None}
    label = name if preset is None or name == preset else f"{name} (from {preset})"
    lines = [f"Device {label}: m = {dev.m:g} kg, b = {dev.b:g} N*s/m, "
             f"c = {dev.c:g} N, delta = {dev.delta * 1e6:g} um",
             f"Controller: T = {T * 1e3:g} ms, n = {n}, "
             + (f"f0 = {f0:g} Hz, " if f0 is not None else "")
             + (f"filter {kind}, " if kind != "cascade" else "") + f"delay = {delay} samples",
             "",
             f"Passive (eq. 11): {pas.M_min * 1e3:.3f} g < M < {pas.M_max * 1e3:.3f} g, "
             f"M-Width {pas.m_width * 1e3:.3f} g",
             "Stable (eq. 21, discrete model) per environment:"]
    width = max(7, *(len(en) for en, _, _ in stab))
    for en, _, r in stab:
        lines.append(f"  {en:{width}s} {r.M_min:9.4f} kg < M < {r.M_max:9.4f} kg   "
                     f"({r.M_min / dev.m:7.3f} × m .. {r.M_max / dev.m:7.3f} × m)")
    every = "every environment" if len(stab) > 1 else "the environment"
    lines += [f"  (continuous model, uncoupled: {cont.M_min:.4f} kg < M < {cont.M_max:.4f} kg)",
              f"Quantization noise (eq. 37): ||D H^n||_1 = {l1:.4g} 1/s^2 -> noise-free |M| <= "
              f"{Mq * 1e3:.1f} g ({Mq / dev.m:.2f} × m)",
              f"Stable in {every} and noise-free: {safe[0] * 1e3:.1f} g < M < {safe[1] * 1e3:.1f} g",
              f"Preflight gate of mwidth-rtd (margin {args.margin:g}): allowed {g.M_lo:.6g} kg <= M <= "
              f"{g.M_hi:.6g} kg; M = {g.M:g} kg is {'allowed' if g.stable_ok else 'REFUSED'}"
              + ("" if g.noise_ok else ", outside the noise-free region"),
              "  noise-free |M| [g] by filter order and cut-off"
              + (f" ({kind}):" if kind != "cascade" else ":"),
              "     n " + "".join(f"{f:>9g} Hz" for f in (5.0, 15.0, 30.0, 50.0))]
    for nn in ((1, 2, 3, 4) if table else ()):
        lines.append(f"     {nn} " + "".join(f"{r['M_max'] * 1e3:12.1f}" for r in table if r["n"] == nn))
    lines.append("Accuracy (eq. 40, continuous model): effective mass [kg] / damping [N*s/m]")
    for M, lc in zip(Ms, lcs):
        cells = "  ".join(f"{r['frequency_hz']:g} Hz: {r['effective_mass']:.4f}/{r['effective_damping']:.3f}"
                          for r in acc if r["M"] == M)
        lcs_txt = (f"limit cycle {lc['frequency_hz']:.1f} Hz, {lc['amplitude_m'] * 1e6:.2f} um"
                   if lc["limit_cycle"] else "no stable limit cycle")
        lines.append(f"  M = {M:+.4f} kg (ideal {dev.m + M:.4f}): {cells}  [{lcs_txt}]")
    return out, "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    path = None if args.no_png or (args.json and not args.png) else (args.png or "mwidth-design.png")
    note = None
    if path:
        try:
            require_matplotlib()
        except PlottingUnavailable as e:
            if args.png:            # asked for explicitly: refuse before computing
                raise
            path, note = None, f"Design region not drawn: {e}"
    out, text = report(args)
    kind = (args.filter or ("cascade", None))[0]
    if path and kind == "sos":          # user sections have no cut-off to vary
        path, note = None, "Design region not drawn: --filter sos:FILE has no cut-off to vary"
    if path:
        dev = get_device(args, default=DEFAULT_DEVICE)
        envs = environments(args)
        reg = design_region(dev, T=args.T, n=args.n, delay=args.delay, f_acc=args.accuracy_freq,
                            tol=args.tolerance, envs=[e for _, e in envs], kind=kind)
        env_text = "every preset environment" if not args.env else ", ".join(en for en, _ in envs)
        name = DISPLAY.get(out["device"]["name"], out["device"]["name"])
        title = (f"Design region, {name}, " + (f"{kind} " if kind != "cascade" else "")
                 + f"n = {args.n}, T = {args.T * 1e3:g} ms\n"
                 f"accurate: |E_M/(m+M) - 1| <= {args.tolerance:g} and E_D >= 0 at {args.accuracy_freq:g} Hz")
        try:
            write_through(path, lambda p: plot_design(reg, p, dev, out["controller"]["f0"], title,
                                                      env_text=env_text))
        except OSError as e:
            raise write_error("--png", path, e) from None
        out["design_png"] = path
        text += f"\nDesign region (stable in {env_text}, noise-free, accurate): {path}"
    emit(args, out, text)
    if note:                # a note, not the report: stderr, so that stdout stays the report
        print(f"mwidth analyze: note: {note}", file=sys.stderr)
    return 0
