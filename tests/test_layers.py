# SPDX-License-Identifier: BSD-3-Clause
"""lib/ is built in layers, one folder each, lowest first as lib/layers.mk
lists them (the Makefile and the Python build read the same list). A file
includes only headers of its own layer and of the layers below it:

- a private header ``"X.h"`` belongs to the folder it lives in;
- a public header ``"mwidth/X.h"`` belongs to the lowest layer that holds its
  X.c or an X_*.c (filter.h: filter_core.c, in the core), so that an include
  through a public header cannot go up either;
- the umbrella ``mwidth.h`` is above every layer: no file of lib/ includes it.

Every .c and .h of lib/ outside lib/include/ and lib/examples/ must be in a
layer folder: a file directly in lib/ or in another folder is built by
nothing, so a new file has to choose its layer. The checker runs on the tree
and on a copy with planted defects (an include that goes up directly, one that
goes up through a public header, a file left in lib/, an include of nothing).
"""
from __future__ import annotations

import re
import shutil
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
INCLUDE_RE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*"([^"]+)"', re.M)
OUTSIDE = ("include", "examples")       # lib/ folders that are not layers


def layers(lib: Path) -> list[str]:
    """The layer folders, lowest first, from lib/layers.mk's MW_LAYERS."""
    m = re.search(r"^MW_LAYERS\s*:=(.*)$", (lib / "layers.mk").read_text(), re.M)
    assert m and m.group(1).split(), f"{lib / 'layers.mk'}: no MW_LAYERS line"
    return m.group(1).split()


def check(lib: Path) -> tuple[dict[str, list[str]], list[str]]:
    """(files per layer folder, problems) for the tree under ``lib``."""
    order = layers(lib)
    rank = {name: i for i, name in enumerate(order)}
    problems: list[str] = []
    per_folder: dict[str, list[str]] = {name: [] for name in order}
    private: dict[str, str] = {}                 # "X.h" -> its layer
    for p in sorted(lib.rglob("*.[ch]")):
        rel = p.relative_to(lib)
        if rel.parts[0] in OUTSIDE:
            continue
        if len(rel.parts) != 2 or rel.parts[0] not in rank:
            problems.append(f"lib/{rel}: not in a layer folder ({', '.join(f'lib/{n}/' for n in order)})")
            continue
        per_folder[rel.parts[0]].append(rel.name)
        if p.suffix == ".h":
            if rel.name in private:
                problems.append(f"lib/{rel}: a second {rel.name} (also in lib/{private[rel.name]}/)")
            private[rel.name] = rel.parts[0]

    def public_layer(name: str) -> str | None:
        stem = name[:-2]
        found = [layer for layer in order for c in per_folder[layer]
                 if c.endswith(".c") and (c == f"{stem}.c" or c.startswith(f"{stem}_"))]
        return found[0] if found else None

    public: dict[str, str | None] = {}
    for p in sorted((lib / "include" / "mwidth").glob("*.h")):
        public[p.name] = public_layer(p.name)
        if public[p.name] is None:
            problems.append(f"lib/include/mwidth/{p.name}: no {p.name[:-2]}.c or {p.name[:-2]}_*.c "
                            "in a layer folder gives it a layer")

    def target(inc: str) -> tuple[str | None, str]:
        """(layer of an included header or None if above all, what it is)"""
        if inc.startswith("mwidth/") and inc[len("mwidth/"):] in public:
            return public[inc[len("mwidth/"):]], f"lib/include/{inc}"
        if inc == "mwidth.h":
            return None, "the umbrella header lib/include/mwidth.h"
        if inc in private:
            return private[inc], f"lib/{private[inc]}/{inc}"
        return "", f"{inc}, which is no header of lib/"

    files = [(lib / layer / f, layer) for layer in order for f in per_folder[layer]]
    files += [(lib / "include" / "mwidth" / h, public[h]) for h in public if public[h] is not None]
    for path, layer in files:
        for inc in INCLUDE_RE.findall(path.read_text()):
            to, what = target(inc)
            rel = path.relative_to(lib)
            if to == "":
                problems.append(f"lib/{rel}: includes {what}")
            elif to is None or rank[to] > rank[layer]:
                problems.append(f"lib/{rel} (layer {layer}) includes {what} "
                                f"(layer {to or 'above all'}): an include that goes up")
    return per_folder, problems


def show(per_folder: dict[str, list[str]]) -> str:
    return "\n".join(f"lib/{layer}/ ({len(fs)}): {' '.join(fs)}" for layer, fs in per_folder.items())


def test_no_include_goes_up_and_every_file_has_a_layer() -> None:
    per_folder, problems = check(ROOT / "lib")
    print("\n" + show(per_folder))
    print(f"includes that go up or name nothing, files outside a layer: {len(problems)}")
    assert problems == [], "\n".join(problems)
    # the layers are the ones the build has: the core's archive is its folder
    assert layers(ROOT / "lib")[0] == "core"
    assert "CORE_SRC  := $(sort $(wildcard lib/core/*.c))" in (ROOT / "lib/core.mk").read_text()
    assert "include lib/layers.mk" in (ROOT / "Makefile").read_text()
    assert all(fs for fs in per_folder.values()), show(per_folder)


def test_the_checker_finds_planted_defects(tmp_path: Path) -> None:
    lib = tmp_path / "lib"
    shutil.copytree(ROOT / "lib", lib, ignore=shutil.ignore_patterns("examples", "*.in", "abi"))
    _, clean = check(lib)
    assert clean == []
    sim = [f.name for f in (lib / "sim").glob("*.c")]
    analysis_h = [f.name for f in (lib / "analysis").glob("*.h")]
    assert sim and analysis_h
    # sim below analysis: a direct include of analysis's private header
    with (lib / "sim" / sim[0]).open("a") as f:
        f.write(f'#include "{analysis_h[0]}"\n')
    # the core through a public header of analysis (stability.h: stability.c)
    with (lib / "include/mwidth/law.h").open("a") as f:
        f.write('#include "mwidth/stability.h"\n')
    # the umbrella from a layer file, and a header that does not exist
    with (lib / "model/device.c").open("a") as f:
        f.write('#include "mwidth.h"\n#include "nowhere.h"\n')
    (lib / "stray.c").write_text("int mw_stray;\n")
    (lib / "extra").mkdir()
    (lib / "extra/more.h").write_text("\n")
    _, problems = check(lib)
    text = "\n".join(problems)
    assert len(problems) == 6, text
    assert f'lib/sim/{sim[0]} (layer sim) includes lib/analysis/{analysis_h[0]} (layer analysis)' in text
    assert "lib/include/mwidth/law.h (layer core) includes lib/include/mwidth/stability.h (layer analysis)" in text
    assert "includes the umbrella header" in text and "nowhere.h, which is no header of lib/" in text
    assert "lib/stray.c: not in a layer folder" in text and "lib/extra/more.h: not in a layer folder" in text


def test_a_public_header_takes_the_layer_of_its_lowest_source(tmp_path: Path) -> None:
    lib = tmp_path / "lib"
    (lib / "include/mwidth").mkdir(parents=True)
    (lib / "layers.mk").write_text("MW_LAYERS := low high\n")
    for d in ("low", "high"):
        (lib / d).mkdir()
    (lib / "include/mwidth/a.h").write_text('#include "mwidth/b.h"\n')
    (lib / "include/mwidth/b.h").write_text("\n")
    (lib / "include/mwidth/c.h").write_text("\n")        # no c.c: no layer
    (lib / "low/a_step.c").write_text('#include "mwidth/a.h"\n')
    (lib / "high/a.c").write_text('#include "mwidth/a.h"\n')
    (lib / "high/b.c").write_text("\n")
    per_folder, problems = check(lib)
    assert per_folder == {"low": ["a_step.c"], "high": ["a.c", "b.c"]}
    # a.h is low (a_step.c), b.h is high: a.h including b.h goes up
    assert sorted(problems) == sorted([
        "lib/include/mwidth/a.h (layer low) includes lib/include/mwidth/b.h (layer high): an include that goes up",
        "lib/include/mwidth/c.h: no c.c or c_*.c in a layer folder gives it a layer"])


def concept_cycles(lib: Path) -> list[list[str]]:
    """The circles between concepts: concept X (its X.c / X_*.c and its
    public mwidth/X.h) uses Y when one of those files includes mwidth/Y.h;
    returns every circle found (as the concepts on it), [] when the uses
    form a partial order."""
    uses: dict[str, set[str]] = {}

    def concept(p: Path) -> str:
        return p.stem.split("_")[0] if p.suffix == ".c" and p.stem.split("_")[0] else p.stem

    files = [p for p in lib.rglob("*.[ch]") if p.relative_to(lib).parts[0] != "examples"]
    names = {p.stem for p in (lib / "include" / "mwidth").glob("*.h")}
    for p in files:
        x = p.stem if p.suffix == ".h" else next((n for n in sorted(names, key=len, reverse=True)
                                                   if p.stem == n or p.stem.startswith(n + "_")), concept(p))
        for inc in INCLUDE_RE.findall(p.read_text()):
            if inc.startswith("mwidth/") and inc[7:-2] != x:
                uses.setdefault(x, set()).add(inc[7:-2])
    cycles, state = [], {}

    def visit(x: str, path: list[str]) -> None:
        state[x] = 1
        for y in sorted(uses.get(x, ())):
            if state.get(y) == 1:
                cycles.append(path[path.index(y):] + [y] if y in path else [x, y])
            elif y not in state:
                visit(y, path + [y])
        state[x] = 2

    for x in sorted(uses):
        if x not in state:
            visit(x, [x])
    return cycles


def test_no_two_concepts_use_each_other() -> None:
    """monitor.h's mw_detector once lived in sweep.h while sweep.c ran the
    monitor: a circle. The uses between concepts must have none."""
    assert concept_cycles(ROOT / "lib") == []


def test_the_circle_check_finds_a_planted_circle(tmp_path: Path) -> None:
    lib = tmp_path / "lib"
    shutil.copytree(ROOT / "lib", lib)
    h = lib / "include/mwidth/monitor.h"
    h.write_text(h.read_text().replace('#include "mwidth/errors.h"', '#include "mwidth/errors.h"\n#include "mwidth/sweep.h"', 1))
    cycles = concept_cycles(lib)
    assert any(set(c) >= {"monitor", "sweep"} for c in cycles), cycles
