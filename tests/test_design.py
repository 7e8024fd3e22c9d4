# SPDX-License-Identifier: BSD-3-Clause
"""mwidth.design / `mwidth design`: every reported design checked against the
independent API calls (stability_bounds per environment, eq. 37, eq. 40 on a
denser frequency grid) and the CLI commands bounds/noise/accuracy; optimality
against a brute-force dense grid over the same families and orders; the
uncertainty worst case against 1000 random draws in the box; the paper's
Sec. VIII trends as measured statements; the daemon's gate on .to_ini(); bad
input."""
from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest

import mwidth as mw
from mwidth.design import convergence
from cli_inproc import run_cli
from conftest import make

DEV = mw.device("phantom-l2")
ENV_NAMES = ("soft", "medium", "rigid")
ENVS = [mw.environment(n) for n in ENV_NAMES]
T, DELAY, MARGIN, TOL = 1e-3, 1, 0.1, 0.1
FAMILIES, ORDERS = ("cascade", "butter", "bessel"), (1, 2, 3, 4)


@pytest.fixture(scope="module")
def designs() -> dict[float, mw.Design]:
    return {M: mw.design(DEV, ENVS, M) for M in (0.2, -0.05)}


def ctl(f: mw.Filter, M: float = 0.0) -> mw.Controller:
    return mw.Controller(T, f, DELAY, M=M)


def band_of(dev: mw.Device, f: mw.Filter, M: float, tol: float = TOL) -> float:
    """The accurate band by its definition, on 100 frequencies per decade from
    0.01 Hz to 1/(2T), the first violation bisected on 400 frequencies."""
    c = ctl(f, M)
    target = dev.m + M

    def ok(fr: np.ndarray) -> np.ndarray:
        em = mw.effective_impedance(2 * np.pi * fr, dev, c)["EM"]
        return np.abs(em - target) <= tol * abs(target)

    fr = np.geomspace(0.01, 0.5 / T, 471)
    good = ok(fr)
    if good.all():
        return float(fr[-1])
    i = int(np.argmin(good))
    if i == 0:
        return 0.0
    g = np.geomspace(fr[i - 1], fr[i], 400)
    gg = ok(g)
    return float(g[int(np.argmin(gg)) - 1]) if not gg.all() else float(g[-1])


def allowed(dev: mw.Device, f: mw.Filter, envs=ENVS) -> tuple[float, float]:
    """The stable range with the margin over every environment, one
    stability_bounds call each."""
    bs = [mw.stability_bounds(dev, ctl(f), e) for e in envs]
    return (max((1 - MARGIN) * b.M_min for b in bs), min((1 - MARGIN) * b.M_max for b in bs))


@pytest.mark.parametrize("M", [0.2, -0.05])
def test_every_reported_design_is_feasible(designs, M: float) -> None:
    d = designs[M]
    assert d.feasible and d.best is not None and d.pareto
    for c in (d.best, *d.pareto):
        lo, hi = allowed(DEV, c.filter)
        assert lo < M < hi
        assert c.M_allowed == pytest.approx((lo, hi), rel=1e-9)
        nf = mw.noise_free_mass(DEV, ctl(c.filter))
        assert abs(M) <= nf and c.noise_free_M == pytest.approx(nf, rel=1e-12)
        # the effective mass within tolerance on a grid denser than the design's
        fr = np.linspace(0.01, c.band_hz, 1500)
        em = mw.effective_impedance(2 * np.pi * fr, DEV, ctl(c.filter, M))["EM"]
        assert np.all(np.abs(em - (DEV.m + M)) <= TOL * abs(DEV.m + M))
        # and the band is not short of its definition by more than 0.2 %
        assert band_of(DEV, c.filter, M) <= c.band_hz * 1.002


def test_best_checked_with_the_cli_commands() -> None:
    """A cascade design (the filter the bounds/noise/accuracy options name)."""
    M = 0.2
    d = mw.design(DEV, ENVS, M, families=("cascade",))
    f = d.best.filter
    loop = ["--T", "1e-3", "--n", str(f.order), "--f0", repr(f.f0)]
    for name in ENV_NAMES:
        r = run_cli("bounds", "--device", "phantom-l2", "--env", name, *loop, "--delay", "1", "--json")
        assert r.returncode == 0, r.stderr
        b = json.loads(r.stdout)
        assert (1 - MARGIN) * b["M_min"] < M < (1 - MARGIN) * b["M_max"]
    r = run_cli("noise", "--c", repr(DEV.c), "--delta", repr(DEV.delta), *loop, "--json")
    assert M <= json.loads(r.stdout)["M_max"]
    for fr in np.linspace(0.05, d.best.band_hz, 12):
        r = run_cli("accuracy", "--device", "phantom-l2", *loop, "--delay", "1", "--M", "0.2",
                    "--freq", repr(float(fr)), "--json")
        assert abs(json.loads(r.stdout)["effective_mass"] - (DEV.m + M)) <= TOL * (DEV.m + M)
    # just past the band the mass is off: the band is the edge, not an underestimate
    past = [json.loads(run_cli("accuracy", "--device", "phantom-l2", *loop, "--delay", "1", "--M", "0.2",
                               "--freq", repr(float(x)), "--json").stdout)["effective_mass"]
            for x in np.linspace(d.best.band_hz, d.best.band_hz * 1.01, 5)[1:]]
    assert any(abs(e - (DEV.m + M)) > TOL * (DEV.m + M) for e in past)


def brute_force(M: float, passive_below: float = 0.0, *, envs=ENVS, tol: float = TOL, points: int = 300
                ) -> tuple[float, tuple[str, int, float]]:
    """The widest band over a dense grid (300 cut-offs per family and order),
    each point checked by the independent calls (and eq. 11 below
    passive_below Hz when given), with design's default noise margin (the
    stability margin): |M| <= (1 - margin) eq. 37."""
    best, arg = 0.0, ("", 0, 0.0)
    for kind in FAMILIES:
        for o in ORDERS:
            for f0 in np.geomspace(0.5, 450.0, points):
                f = getattr(mw.Filter, kind)(o, float(f0))
                if (1 - MARGIN) * mw.noise_free_mass(DEV, ctl(f)) < abs(M):
                    continue
                lo, hi = allowed(DEV, f, envs)
                if not lo < M < hi:
                    continue
                if passive_below and not passive(f, M, passive_below):
                    continue
                bd = band_of(DEV, f, M, tol)
                if bd > best:
                    best, arg = bd, (kind, o, float(f0))
    return best, arg


@pytest.mark.parametrize("M", [0.2, -0.05])
def test_optimal_against_a_dense_grid(designs, M: float) -> None:
    d = designs[M]
    bf, arg = brute_force(M)
    assert bf > 0
    assert bf <= d.best.band_hz * 1.01, (bf, arg, d.best)


def _random_case(seed: int) -> tuple[float, float, list]:
    rng = np.random.default_rng(seed)
    M = float(rng.uniform(0.01, 1.0) if seed % 2 else -rng.uniform(0.02, 0.15))
    names = rng.choice(["none", "soft", "medium", "rigid"], size=int(rng.integers(1, 4)), replace=False)
    return M, float(rng.uniform(0.03, 0.3)), [mw.environment(str(n)) for n in names]


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8))
def test_optimal_on_random_problems(seed: int) -> None:
    """Random M (cancel up to 1.6 m, add up to 10 m), tolerance 0.03-0.3 and 1-3 environments."""
    M, tol, envs = _random_case(seed)
    d = mw.design(DEV, envs, M, tolerance=tol)
    bf, arg = brute_force(M, envs=envs, tol=tol, points=120)
    assert d.feasible == (bf > 0)
    if d.feasible:
        assert bf <= d.best.band_hz * 1.01, (M, tol, bf, arg, d.best)
        lo, hi = allowed(DEV, d.best.filter, envs)
        assert lo < M < hi and abs(M) <= mw.noise_free_mass(DEV, ctl(d.best.filter))


@pytest.mark.slow
def test_uncertainty_worst_case_against_random_draws() -> None:
    M, u = 0.2, 0.2
    d = mw.design(DEV, ENVS, M, uncertainty=u)
    assert d.feasible
    b = d.best
    rng = np.random.default_rng(1)
    n = 1000
    k = lambda: 1 + u * rng.uniform(-1, 1, n)  # noqa: E731
    m, bb, c = DEV.m * k(), DEV.b * k(), DEV.c * k()
    c_ctl = ctl(b.filter)
    lo_d, hi_d = np.full(n, -np.inf), np.full(n, np.inf)
    for e in ENVS:       # the array form: one call of 1000 draws per environment
        r = mw.stability_bounds(mw.Device(m, bb), c_ctl, mw.Environment(e.me * k(), e.be * k(), e.ke * k()))
        lo_d = np.maximum(lo_d, (1 - MARGIN) * r.M_min)
        hi_d = np.minimum(hi_d, (1 - MARGIN) * r.M_max)
    # the worst case reported is no better than any draw
    assert np.all(hi_d >= b.M_allowed[1] * (1 - 1e-9)) and np.all(lo_d <= b.M_allowed[0] * (1 - 1e-9))
    nf = np.array([mw.noise_free_mass(mw.Device(DEV.m, DEV.b, ci, DEV.delta), c_ctl) for ci in c])
    assert np.all(nf >= b.noise_free_M * (1 - 1e-12))
    bands = np.array([band_of(mw.Device(mi, bi, DEV.c, DEV.delta), b.filter, M) for mi, bi in zip(m, bb)])
    assert np.all(bands >= b.band_hz * (1 - 2e-3)), (bands.min(), b.band_hz)
    # and it is a real point of the box, reported
    w = d.worst_point
    assert w["noise"]["c"] == pytest.approx(DEV.c * (1 - u))
    assert band_of(mw.Device(w["band"]["m"], w["band"]["b"], DEV.c, DEV.delta), b.filter, M) == \
        pytest.approx(b.band_hz, rel=2e-3)
    s = w["stability"]
    e = mw.Environment(s["me"], s["be"], s["ke"])
    hi_w = (1 - MARGIN) * mw.stability_bounds(mw.Device(s["m"], s["b"]), c_ctl, e).M_max
    assert hi_w == pytest.approx(b.M_allowed[1], rel=1e-9)
    # the robust design is more conservative than the nominal one
    nominal = mw.design(DEV, ENVS, M)
    assert b.band_hz <= nominal.best.band_hz


def test_more_filtering_as_M_grows() -> None:
    """Sec. VIII: for +M on the Phantom the noise bound binds, and the best
    design moves to more filtering (lower f0 and/or higher order) as M grows."""
    prev = None
    for M in (0.05, 0.1, 0.2, 0.4, 0.8):
        b = mw.design(DEV, ENVS, M).best
        assert b.active_constraint == "noise"
        f = b.filter
        if prev is not None:
            assert f.f0 < prev.f0 or f.order > prev.order, (M, f, prev)
        prev = f


@pytest.mark.parametrize("M", [-0.03, -0.05, -0.1, -0.2])
def test_negative_M_is_stability_limited(M: float) -> None:
    """Cancelling a third of m or more (the paper's -M cases): stability binds.
    (Measured: at |M| <= 0.02 kg the noise bound still binds, at f0 of 60 Hz and up.)"""
    b = mw.design(DEV, ENVS, M).best
    assert b.active_constraint == "stability"
    assert b.slack["stability"] < b.slack["noise"]
    assert b.slack["stability"] < 1e-3          # on the bisected stable edge


def passive(f: mw.Filter, M: float, below: float) -> bool:
    """Eq. 11 on 2000 frequencies up to ``below`` Hz: b > M R(w)."""
    R = mw.passivity.passivity_rhs(2 * np.pi * np.geomspace(0.01, below, 2000), ctl(f))
    return bool(np.all(DEV.b > M * R))


@pytest.mark.parametrize("M, below", [(-0.01, 20.0), (-0.05, 5.0)])
def test_passive_below_is_a_constraint(M: float, below: float) -> None:
    free = mw.design(DEV, ENVS, M).best
    d = mw.design(DEV, ENVS, M, passive_below=below)
    assert d.feasible and not passive(free.filter, M, below)     # it binds: the free optimum is not passive
    b = d.best
    assert b.active_constraint == "passivity" and b.slack["passivity"] < 1e-3
    for c in (b, *d.pareto):
        assert passive(c.filter, M, below)
        lo, hi = allowed(DEV, c.filter)
        assert lo < M < hi and abs(M) <= mw.noise_free_mass(DEV, ctl(c.filter))
    assert b.band_hz < free.band_hz
    bf, arg = brute_force(M, below)
    assert bf <= b.band_hz * 1.01, (bf, arg, b)


def test_infeasible_reports_nearest_M() -> None:
    M = -10.0
    d = mw.design(DEV, ENVS, M)
    assert not d.feasible and d.best is None
    assert d.blocking_constraint == "stability"
    assert M < d.nearest_M < 0
    near = mw.design(DEV, ENVS, 0.98 * d.nearest_M)
    assert near.feasible
    r = run_cli("design", "--device", "phantom-l2", "--env", "soft,medium,rigid", "--M", "-10", "--json")
    assert r.returncode == 0
    out = json.loads(r.stdout)
    assert out["feasible"] is False and out["nearest_feasible_M"] == pytest.approx(d.nearest_M)


def test_converged_when_the_step_is_halved(designs) -> None:
    for M, d in designs.items():
        half = mw.design(DEV, ENVS, M, points=2 * d.resolution["f0_points"] - 1)
        c = convergence(d, half)
        assert c["band_rel_change"] < 0.01, (M, c)
    coarse = mw.design(DEV, ENVS, 0.2, points=32)
    c = convergence(coarse, mw.design(DEV, ENVS, 0.2, points=63))
    assert c["band_rel_change"] < 0.01


def test_cli_json_contract() -> None:
    r = run_cli("design", "--device", "phantom-l2", "--env", "soft,medium,rigid", "--M", "0.2", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["schema"] == "mwidth/1" and out["feasible"] is True
    b = out["best"]
    assert set(b) >= {"filter", "band_hz", "M_allowed", "noise_free_M", "active_constraint", "slack"}
    assert set(b["filter"]) == {"kind", "order", "f0"}
    assert len(b["M_allowed"]) == 2 and out["pareto"] and out["pareto"][0]["band_hz"] == b["band_hz"]
    lo, hi = allowed(DEV, mw.Filter(b["filter"]["kind"], b["filter"]["order"], b["filter"]["f0"]))
    assert b["M_allowed"] == pytest.approx([lo, hi], rel=1e-9)
    # a custom environment triple is the preset's values
    r2 = run_cli("design", "--device", "phantom-l2", "--env", "soft,0.2:5:500,rigid", "--M", "0.2", "--json")
    assert json.loads(r2.stdout)["best"] == b


@pytest.fixture(scope="module")
def rtd(root: Path, built_lib: Path) -> Path:
    make("build/mwidth-rtd")
    return root / "build" / "mwidth-rtd"


def dry_run(rtd: Path, ini: Path) -> subprocess.CompletedProcess:
    return subprocess.run([str(rtd), "--dry-run", "-c", str(ini)], capture_output=True, text=True, timeout=30)


@pytest.mark.parametrize("M", [0.2, -0.05])
def test_daemon_takes_to_ini(designs, rtd: Path, tmp_path: Path, M: float) -> None:
    d = designs[M]
    ini = tmp_path / "design.ini"
    ini.write_text(d.to_ini("phantom-l2"))
    assert "envs = soft,medium,rigid\n" in ini.read_text()     # the presets, recognised by value
    r = dry_run(rtd, ini)
    assert r.returncode == 0, r.stderr
    assert "# verdict: OK" in r.stdout
    f = d.best.filter
    assert f"filter {f.kind}, order {f.order}" in r.stdout
    import re
    lo, hi = map(float, re.search(r"allowed with margin \[(\S+), (\S+)\] kg", r.stdout).groups())
    assert (lo, hi) == pytest.approx(d.best.M_allowed, rel=1e-5)
    nf = float(re.search(r"noise-free \|M\| <= (\S+) kg", r.stdout).group(1))
    assert nf == pytest.approx(d.best.noise_free_M, rel=1e-5)
    # pushed 20 % past its stable limit: refused
    limit = d.best.M_allowed[1] if M > 0 else d.best.M_allowed[0]
    ini.write_text(d.to_ini("phantom-l2").replace(f"M = {M!r}\n", f"M = {1.2 * limit!r}\n"))
    r = dry_run(rtd, ini)
    assert r.returncode == 2 and "verdict: REFUSE" in r.stdout and "outside the allowed range" in r.stderr
    if M > 0:        # past the noise-free bound: the gate warns (limit cycles), as the design refuses
        ini.write_text(d.to_ini("phantom-l2").replace(f"M = {M!r}\n", f"M = {1.2 * d.best.noise_free_M!r}\n"))
        r = dry_run(rtd, ini)
        assert "exceeds the noise-free bound" in r.stderr
        assert not mw.design(DEV, ENVS, 1.2 * d.best.noise_free_M, families=(f.kind,),
                             orders=(f.order,), f0_lo=f.f0 * 0.999).feasible


def test_cli_ini_custom_device_runs_dry(rtd: Path, tmp_path: Path) -> None:
    ini = tmp_path / "d.ini"
    r = run_cli("design", "--m", "0.094", "--b", "0.13", "--c", "0.11", "--delta", "5.25e-5",
                "--env", "soft,rigid", "--M", "0.1", "--ini", str(ini), "--workspace", "0.12")
    assert r.returncode == 0, r.stderr
    assert "preset = custom" in ini.read_text() and "workspace_m = 0.12" in ini.read_text()
    dry = dry_run(rtd, ini)
    assert dry.returncode == 0, dry.stderr
    assert "workspace_m = 0.12" in dry.stdout
    # without the workspace the daemon would refuse the file: design refuses to write it
    r = run_cli("design", "--m", "0.094", "--b", "0.13", "--c", "0.11", "--delta", "5.25e-5",
                "--env", "soft,rigid", "--M", "0.1", "--ini", str(tmp_path / "e.ini"))
    assert r.returncode == 2 and "--workspace must be given" in r.stderr and not (tmp_path / "e.ini").exists()


@pytest.mark.parametrize("args, option", [
    (["--env", ""], "--env"),
    (["--env", ","], "--env"),
    (["--tolerance", "0"], "--tolerance"),
    (["--tolerance", "1"], "--tolerance"),
    (["--tolerance", "-0.1"], "--tolerance"),
    (["--orders", "0-3"], "--orders"),
    (["--orders", "9"], "--orders"),
    (["--orders", "1-9"], "--orders"),
    (["--orders", "4-1"], "--orders"),
    (["--families", "chebyshev"], "--families"),
    (["--families", ""], "--families"),
    (["--margin", "1"], "--margin"),
    (["--uncertainty", "-0.1"], "--uncertainty"),
    (["--passive-below", "600"], "--passive-below"),
])
def test_bad_input_exits_2_with_one_line(args: list, option: str) -> None:
    base = {"--device": "phantom-l2", "--env": "soft", "--M": "0.1"}
    for k, v in zip(args[::2], args[1::2]):
        base[k] = v
    argv = [x for kv in base.items() for x in kv]
    r = run_cli("design", *argv)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and r.stdout == "" and len(lines) == 1, r.stderr
    assert lines[0].startswith("mwidth design: ") and option in lines[0]
    assert "Traceback" not in r.stderr


def test_api_bad_input() -> None:
    with pytest.raises(ValueError, match="envs"):
        mw.design(DEV, [], 0.2)
    for tol in (0.0, 1.0, -0.5):
        with pytest.raises(ValueError, match="tolerance"):
            mw.design(DEV, ENVS, 0.2, tolerance=tol)
    for orders in ((0, 1), (9,), ()):
        with pytest.raises(ValueError, match="orders"):
            mw.design(DEV, ENVS, 0.2, orders=orders)
    with pytest.raises(ValueError, match="families"):
        mw.design(DEV, ENVS, 0.2, families=("sos",))
    with pytest.raises(TypeError, match="device"):
        mw.design("phantom-l2", ENVS, 0.2)
    with pytest.raises(ValueError, match="no feasible design"):
        mw.design(DEV, ENVS, -10.0).controller
    assert math.isfinite(mw.design(DEV, ENVS, 0.2).controller.M)


def test_to_ini_runs_on_the_sim_backend(designs, rtd: Path, tmp_path: Path) -> None:
    ini = tmp_path / "design.ini"
    ini.write_text(designs[0.2].to_ini("phantom-l2"))
    relax = ["--set", "daemon.overrun_fault_us=10000000", "--set", "daemon.overrun_max_consecutive=1000000",
             "--set", "daemon.dma_latency=false"]
    r = subprocess.run([str(rtd), "-c", str(ini), "--duration", "0.3", *relax], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 0, r.stderr
    assert "# Exit: 0 MW_OK" in r.stdout and "filter butter, order 2" in r.stdout


def test_help_states_the_problem_and_png(tmp_path: Path) -> None:
    r = run_cli("design", "--help")
    text = " ".join(r.stdout.split())
    assert r.returncode == 0
    for phrase in ("maximise the accurate band", "eq. 40", "eq. 37", "--margin", "worst case"):
        assert phrase in text, phrase
    pytest.importorskip("matplotlib")
    png = tmp_path / "front.png"
    r = run_cli("design", "--device", "phantom-l2", "--env", "soft,rigid", "--M", "0.1", "--png", str(png), "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["png"] == str(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# ---- the noise margin: eq. 37 gets the margin stability gets ----------------------

def test_noise_margin_defaults_to_the_stability_margin() -> None:
    d = mw.device("phantom-l2")
    envs = [mw.environment("soft"), mw.environment("rigid")]
    M = 0.05                                     # noise-limited on the Phantom (eq. 37 binds)
    dflt = mw.design(d, envs, M)
    none = mw.design(d, envs, M, noise_margin=0.0)
    assert dflt.noise_margin == dflt.margin == 0.1 and none.noise_margin == 0.0
    for des, k in ((dflt, 0.9), (none, 1.0)):
        b = des.best
        assert b.active_constraint == "noise"
        # the eq. 37 bound of the chosen filter, from the norm itself (not the design's number)
        nf = mw.noise_free_mass(d, mw.Controller(des.T, b.filter, des.delay, M=M))
        assert b.noise_free_M == pytest.approx(nf, rel=1e-12)
        assert b.slack["noise"] == pytest.approx(k * nf / M - 1.0, abs=1e-12)
        assert k * nf >= M * (1 - 1e-9) and k * nf <= M * (1 + 1e-4)    # on the edge, inside
    # the margin costs band: the bound must move away from M by 1/0.9
    assert dflt.best.noise_free_M > none.best.noise_free_M * 1.1
    assert dflt.best.band_hz < none.best.band_hz
    assert dflt.as_dict()["problem"]["noise_margin"] == 0.1
    with pytest.raises(ValueError, match="noise_margin must be in"):
        mw.design(d, envs, M, noise_margin=1.0)


def test_cli_noise_margin() -> None:
    args = ("design", "--device", "phantom-l2", "--env", "soft,rigid", "--M", "0.05", "--json")
    a = json.loads(run_cli(*args).stdout)
    b = json.loads(run_cli(*args, "--noise-margin", "0.3").stdout)
    assert a["problem"]["noise_margin"] == 0.1 and b["problem"]["noise_margin"] == 0.3
    assert b["best"]["noise_free_M"] * 0.7 >= 0.05 * (1 - 1e-9)
    assert b["best"]["noise_free_M"] > a["best"]["noise_free_M"]
    r = run_cli(*args, "--noise-margin", "1")
    assert r.returncode == 2 and "--noise-margin" in r.stderr
