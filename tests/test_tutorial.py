# SPDX-License-Identifier: BSD-3-Clause
"""The tutorial (docs/tutorial.sh, docs/tutorial.rst) without its daemon runs:
each check of docs/tutorial.py passes on the answers the tutorial gets and
fails (exit 1) on each wrong one, so that none of them can pass whatever it
is given; the tutorial takes its filter from ``mwidth design`` (--json and
--ini) and runs the daemon on that file with the instability detector on; and
it is the README's second section and a page of the docs."""
from __future__ import annotations

import configparser
import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType
from typing import Any, Callable

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
# the identified device of the tutorial (mwidth identify on its chirp), its data sheet's delta
ID = {"m": 0.0941922, "b": 0.130729, "c": 0.109704}
DEV = ["--m", str(ID["m"]), "--b", str(ID["b"]), "--c", str(ID["c"]), "--delta", "52.5e-6"]
DESIGN = ["design", *DEV, "--workspace", "0.19", "--env", "none,soft,medium,rigid", "--M", "0.1"]


def load_tutorial() -> ModuleType:
    """docs/tutorial.py as a module (it is a script, not part of the package)."""
    spec = importlib.util.spec_from_file_location("mw_tutorial", ROOT / "docs" / "tutorial.py")
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


tut = load_tutorial()


def mwidth(*args: str, cwd: Path) -> str:
    r = subprocess.run([sys.executable, "-W", "error::DeprecationWarning", "-m", "mwidth", *args],
                       cwd=cwd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "DeprecationWarning" not in r.stderr
    return r.stdout


@pytest.fixture(scope="module")
def answers(tmp_path_factory) -> Path:
    """design.json, design.ini and analyze-config.json as docs/tutorial.sh makes them."""
    d = tmp_path_factory.mktemp("tutorial-answers")
    mwidth(*DESIGN, "--ini", "design.ini", cwd=d)
    (d / "design.json").write_text(mwidth(*DESIGN, "--json", cwd=d))
    (d / "analyze-config.json").write_text(mwidth("analyze", "--config", "design.ini", "--json", "--no-png", cwd=d))
    return d


@pytest.fixture
def work(tmp_path: Path, answers: Path, monkeypatch) -> Path:
    """A working directory with the answers and the state after step 1."""
    for f in answers.iterdir():
        shutil.copy(f, tmp_path / f.name)
    monkeypatch.chdir(tmp_path)
    tut.save({"id": dict(ID), "chirp_stroke": 0.04})
    return tmp_path


def fails(step: Callable[..., None], *args: str) -> str:
    """The step exits 1; its message."""
    with pytest.raises(SystemExit) as e:
        step(*args)
    assert e.value.code == 1
    return str(e.value)


def check_design() -> None:
    tut.check_design("design.json", "design.ini", "analyze-config.json")


def edit_json(name: str, change: Callable[[dict[str, Any]], None]) -> None:
    p = Path(name)
    d = json.loads(p.read_text())
    change(d)
    p.write_text(json.dumps(d))


def edit_ini(section: str, key: str, value: str) -> None:
    cfg = configparser.ConfigParser(inline_comment_prefixes=(";",))
    cfg.optionxform = str           # type: ignore[assignment,method-assign]
    cfg.read("design.ini")
    cfg[section][key] = value
    with open("design.ini", "w") as f:
        cfg.write(f)


def test_check_design_passes_on_the_answer(work: Path) -> None:
    check_design()
    d = tut.load()["design"]
    assert d["allowed"][0] < d["M"] < d["allowed"][1] and d["M"] <= d["noise_free"]
    assert d["band"] > 0 and d["radius_M"] < 1


def test_check_readme(work: Path) -> None:
    """the README's section must state each of this run's numbers: one claim left out fails"""
    check_design()
    s = tut.load()
    s["run"] = {"peak": 0.0306, "peak_pred": 0.0307, "peak_M0": 0.0555}
    tut.save(s)
    claims = tut.readme_claims(s)
    body = "\n".join(claims)
    Path("README.md").write_text(f"# x\n\nintro\n\n## Tutorial: from a robot to a safe M\n\n{body}\n\n## Next\n")
    tut.check_readme("README.md")
    for k in range(len(claims)):
        body = "\n".join(c for j, c in enumerate(claims) if j != k)
        Path("README.md").write_text(f"## Tutorial\n\n{body}\n\n## Next\n{claims[k]}\n")
        fails(tut.check_readme, "README.md")
    Path("README.md").write_text("\n".join(claims))          # no section
    fails(tut.check_readme, "README.md")


WRONG_DESIGN: dict[str, Callable[[], None]] = {
    "infeasible": lambda: edit_json("design.json", lambda d: d.update(feasible=False)),
    "band too wide": lambda: edit_json("design.json", lambda d: d["best"].update(band_hz=d["best"]["band_hz"] * 1.02)),
    "band too narrow": lambda: edit_json("design.json", lambda d: d["best"].update(band_hz=d["best"]["band_hz"] * 0.98)),
    "noise bound": lambda: edit_json("design.json", lambda d: d["best"].update(
        noise_free_M=d["best"]["noise_free_M"] * 1.001)),
    "allowed high": lambda: edit_json("design.json", lambda d: d["best"]["M_allowed"].__setitem__(1, 0.37)),
    "allowed low": lambda: edit_json("design.json", lambda d: d["best"]["M_allowed"].__setitem__(0, -0.0145)),
    "device c": lambda: edit_json("design.json", lambda d: d["problem"]["device"].update(c=0.11)),
    "M outside": lambda: edit_json("design.json", lambda d: d.update(M=0.2)),
    "ini f0": lambda: edit_ini("law", "f0", "23.8"),
    "ini filter": lambda: edit_ini("law", "filter", "bessel"),
    "ini order": lambda: edit_ini("law", "n", "3"),
    "ini M": lambda: edit_ini("law", "M", "0.09"),
    "ini device m": lambda: edit_ini("device", "m", "0.094"),
    "ini workspace": lambda: edit_ini("device", "workspace_m", "0.2"),
    "ini envs": lambda: edit_ini("preflight", "envs", "none,rigid"),
    "ini margin": lambda: edit_ini("preflight", "margin", "0.05"),
    "gate allowed": lambda: edit_json("analyze-config.json", lambda d: d["preflight"]["M_allowed"].__setitem__(1, 0.3611)),
    "gate noise": lambda: edit_json("analyze-config.json", lambda d: d["preflight"].update(noise_free_M_max=0.1)),
    "gate verdict": lambda: edit_json("analyze-config.json", lambda d: d["preflight"].update(noise_ok=False)),
    # a stable edge where no pole crosses the unit circle (and the margin no longer matches either)
    "stable edge": lambda: edit_json("analyze-config.json", lambda d: d["preflight"]["M_stable"].__setitem__(1, 0.41)),
    "identified m": lambda: tut.save({"id": dict(ID, m=0.0942), "chirp_stroke": 0.04}),
    "device delta": lambda: edit_json("design.json", lambda d: d["problem"]["device"].update(delta=5e-5)),
    # the checks after the first ones, reached by answers consistent up to them
    "M outside, everywhere": lambda: (edit_json("design.json", lambda d: d.update(M=0.2)),
                                      edit_ini("law", "M", "0.2")),
    "margin, everywhere": lambda: (edit_json("design.json", lambda d: d["problem"].update(margin=0.05)),
                                   edit_ini("preflight", "margin", "0.05")),
    "noise bound, everywhere": lambda: (
        edit_json("design.json", lambda d: d["best"].update(noise_free_M=0.1001)),
        edit_json("analyze-config.json", lambda d: d["preflight"].update(noise_free_M_max=0.1001))),
}
# what each wrong answer is caught by
WRONG_MESSAGE = {
    "infeasible": "no feasible design", "band too wide": "leaves 0.1 of m + M",
    "band too narrow": "still within 0.1", "noise bound": "the gate's noise-free bound",
    "allowed high": "the gate's M_allowed high", "allowed low": "the gate's M_allowed low",
    "device c": "design's device c", "M outside": "law.M", "ini f0": "law.f0", "ini filter": "law.filter",
    "ini order": "law.n", "ini M": "law.M", "ini device m": "device.m", "ini workspace": "device.workspace_m",
    "ini envs": "preflight.envs", "ini margin": "preflight.margin", "gate allowed": "the gate's M_allowed high",
    "gate noise": "the gate's noise-free bound", "gate verdict": "the gate does not pass",
    "stable edge": "not where a pole leaves the unit circle", "identified m": "design's device m",
    "device delta": "design's delta", "M outside, everywhere": "is not inside design's own answer",
    "margin, everywhere": "less the margin", "noise bound, everywhere": "eq. 37 from the impulse response",
}


@pytest.mark.parametrize("wrong", list(WRONG_DESIGN))
def test_check_design_fails_on_a_wrong_answer(work: Path, wrong: str) -> None:
    WRONG_DESIGN[wrong]()
    assert WRONG_MESSAGE[wrong] in capture_fail(check_design)


def test_check_design_pole_check_fails_alone(work: Path, monkeypatch) -> None:
    """the poles are a check of their own: a stable range consistent with design and gate
    (both moved) but not where the poles cross fails"""
    def move(d: dict[str, Any]) -> None:
        d["best"]["M_allowed"] = [v * 1.01 for v in d["best"]["M_allowed"]]
    edit_json("design.json", move)
    edit_json("analyze-config.json", lambda d: d["preflight"].update(
        M_allowed=[v * 1.01 for v in d["preflight"]["M_allowed"]],
        M_stable=[v * 1.01 for v in d["preflight"]["M_stable"]]))
    assert "pole" in capture_fail(check_design)


def capture_fail(step: Callable[[], None]) -> str:
    import contextlib
    import io
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        fails(step)
    return err.getvalue()


def test_identified(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    Path("chirp.csv").write_text("# log\nt,x\n0,0\n0.001,0.04\n")
    Path("id.json").write_text(json.dumps(ID))
    tut.identified("id.json", "chirp.csv")
    assert tut.load()["id"]["m"] == ID["m"]
    for k, v in (("m", 0.1), ("b", 0.12), ("c", 0.1)):
        Path("id.json").write_text(json.dumps(dict(ID, **{k: v})))
        fails(tut.identified, "id.json", "chirp.csv")
    Path("id.json").write_text(json.dumps(ID))
    Path("chirp.csv").write_text("t,x\n0,0\n0.001,0.1\n")          # beyond half of the workspace
    fails(tut.identified, "id.json", "chirp.csv")


def dry_run_text(stable: list[float], allowed: list[float], nf: float, verdict: str = "stable, noise-free") -> str:
    """the preflight lines as rt/preflight.c prints them"""
    return (f"# preflight: stable range M in [{stable[0]:g}, {stable[1]:g}] kg (bounds set by env rigid / none), "
            f"allowed with margin [{allowed[0]:g}, {allowed[1]:g}] kg\n"
            f"# preflight: noise-free |M| <= {nf:g} kg (eq. 37)\n# preflight: M = 0.1 kg: {verdict}\n")


def test_check_dry_run(work: Path) -> None:
    check_design()
    d = tut.load()["design"]
    ok = (d["stable"], d["allowed"], d["noise_free"])
    Path("dry.txt").write_text(dry_run_text(*ok))
    tut.check_dry_run("dry.txt")
    for wrong in (dry_run_text([d["stable"][0], d["stable"][1] * 1.001], *ok[1:]),
                  dry_run_text(ok[0], [d["allowed"][0] * 1.001, d["allowed"][1]], ok[2]),
                  dry_run_text(*ok[:2], d["noise_free"] * 1.001),
                  dry_run_text(*ok, verdict="stable, outside the noise-free region"),
                  "# preflight: M = 0.1 kg: stable, noise-free\n"):
        Path("dry.txt").write_text(wrong)
        fails(tut.check_dry_run, "dry.txt")


def write_csv(path: str, t: np.ndarray, x: np.ndarray, flags: np.ndarray) -> None:
    rows = "\n".join(f"{a:.6f},{b:.9g},{int(c)}" for a, b, c in zip(t, x, flags))
    Path(path).write_text(f"# a log\nt,x,flags\n{rows}\n")


def test_plot(work: Path) -> None:
    pytest.importorskip("matplotlib")
    check_design()
    t = np.arange(1500) * 1e-3
    x = 0.03 * np.clip((t - 0.5) / 0.3, 0, 1)
    zero = np.zeros_like(t)
    write_csv("pred.csv", t, x, zero)
    write_csv("pred0.csv", t, 1.8 * x, zero)
    write_csv("run.csv", t, x * 1.01, zero)
    tut.plot("run.csv", "pred.csv", "pred0.csv", "run.png")
    assert Path("run.png").stat().st_size > 10000
    write_csv("run.csv", t, x * 1.1, zero)                  # 10 % off the prediction
    fails(tut.plot, "run.csv", "pred.csv", "pred0.csv", "run.png")
    write_csv("run.csv", t, x, np.where(t > 1, 0x08, 0))    # MW_REC_FAULT rows
    fails(tut.plot, "run.csv", "pred.csv", "pred0.csv", "run.png")
    write_csv("pred0.csv", t, x, zero)                      # the mass made no difference
    write_csv("run.csv", t, x, zero)
    fails(tut.plot, "run.csv", "pred.csv", "pred0.csv", "run.png")


def test_tutorial_uses_design_and_keeps_the_detector_on() -> None:
    sh = (ROOT / "docs" / "tutorial.sh").read_text()
    code = "\n".join(ln for ln in sh.splitlines() if not ln.lstrip().startswith("#"))
    # the filter is mwidth design's, with --json and --ini, and the daemon runs that file
    assert re.search(r"DESIGN=\(mwidth design [^)]*--workspace [^)]*--M ", code)
    assert re.search(r'"\$\{DESIGN\[@\]\}" --ini design\.ini', code)
    assert re.search(r'"\$\{DESIGN\[@\]\}" --json', code)
    assert "mwidth-rtd -c design.ini --dry-run" in code
    assert re.search(r"mwidth-rtd -c nonrt\.ini -c design\.ini -c robot\.ini --experiment impulse", code)
    # no design of its own, no deprecated forms: Python runs with DeprecationWarning as an error
    assert "export PYTHONWARNINGS=error::DeprecationWarning" in code
    assert '$HELP check-readme "$ROOT/README.md"' in code
    assert "-W error::DeprecationWarning" in code
    py = (ROOT / "docs" / "tutorial.py").read_text()
    for call in ("stability_bounds(", "noise_free_mass(", "Filter.cascade(", "mwidth.design("):
        assert call not in py, call
    # the detector stays on: nothing switches it off or tunes it
    for text in (code, py):
        assert "monitor" not in text and "osc_" not in text
    assert "safety." not in code


def test_tutorial_is_the_readmes_second_section_and_a_docs_page() -> None:
    readme = (ROOT / "README.md").read_text()
    heads = [ln for ln in readme.splitlines() if ln.startswith("## ")]
    assert heads[0].startswith("## Tutorial"), heads[:3]
    section = readme.split(heads[0], 1)[1].split(heads[1], 1)[0]
    assert "(docs/tutorial.rst)" in section
    for cmd in ("mwidth identify", "mwidth design", "--ini design.ini", "--workspace", "mwidth-rtd -c design.ini"):
        assert cmd in section, cmd
    index = (ROOT / "docs" / "index.rst").read_text()
    toctree = index.split(".. toctree::", 1)[1]
    assert "\n   tutorial\n" in toctree
