# SPDX-License-Identifier: BSD-3-Clause
"""The licence: LICENSE is BSD-3-Clause, the package metadata and CITATION.cff
say so, every source file carries the SPDX identifier (scripts/spdx.py), and
the script inserts it in each comment syntax without breaking a file."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "scripts"))
import spdx  # noqa: E402


def test_licence_file_is_bsd_3_clause() -> None:
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License")
    assert "Copyright (c) 2026, The libmwidth authors" in text
    # the three clauses and the disclaimer, in order
    pos = [text.index(s) for s in ("1. Redistributions of source code", "2. Redistributions in binary form",
                                   "3. Neither the name of the copyright holder", "THIS SOFTWARE IS PROVIDED")]
    assert pos == sorted(pos)


def test_package_metadata_names_the_licence() -> None:
    toml = (ROOT / "python/pyproject.toml").read_text()
    assert re.search(r'^license = "BSD-3-Clause"$', toml, re.M)
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.search(r"^license: BSD-3-Clause$", cff, re.M)


def test_citation_names_the_paper() -> None:
    cff = (ROOT / "CITATION.cff").read_text()
    assert re.search(r"^cff-version: 1\.2\.0$", cff, re.M)
    pref = cff[cff.index("preferred-citation:"):]
    assert 'title: "M-Width: Stability, Noise Characterization, and Accuracy of Rendering Virtual Mass"' in pref
    assert 'journal: "The International Journal of Robotics Research"' in pref
    assert re.search(r"family-names: Colonnese\s+given-names: Nick", pref)
    assert re.search(r"family-names: Okamura\s+given-names: Allison M\.", pref)


def test_every_source_file_carries_the_spdx_identifier() -> None:
    r = subprocess.run([sys.executable, str(ROOT / "scripts/spdx.py"), "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout
    n = int(re.search(r"spdx: (\d+) of \1 source files", r.stdout).group(1))
    # C, Python, shell, make at least: the scan found the tree
    assert n > 150


@pytest.mark.parametrize("name, before, after", [
    ("a.c", "/* a.c: x */\nint x;\n", "/* SPDX-License-Identifier: BSD-3-Clause */\n/* a.c: x */\nint x;\n"),
    ("b.h.in", "#define V \"@V@\"", "/* SPDX-License-Identifier: BSD-3-Clause */\n#define V \"@V@\""),
    ("s.sh", "#!/bin/sh\necho hi\n", "#!/bin/sh\n# SPDX-License-Identifier: BSD-3-Clause\necho hi\n"),
    ("p.py", "#!/usr/bin/env python3\n# -*- coding: utf-8 -*-\n\"\"\"doc\"\"\"\n",
     "#!/usr/bin/env python3\n# -*- coding: utf-8 -*-\n# SPDX-License-Identifier: BSD-3-Clause\n\"\"\"doc\"\"\"\n"),
    ("q.py", "\"\"\"doc\"\"\"\n", "# SPDX-License-Identifier: BSD-3-Clause\n\"\"\"doc\"\"\"\n"),
    ("Makefile", "all:\r\n\ttrue\r\n", "# SPDX-License-Identifier: BSD-3-Clause\r\nall:\r\n\ttrue\r\n"),
    ("x.ini", "[s]\nk = 1\n", "; SPDX-License-Identifier: BSD-3-Clause\n[s]\nk = 1\n"),
    ("only-shebang.sh", "#!/bin/sh", "#!/bin/sh\n# SPDX-License-Identifier: BSD-3-Clause\n"),
])
def test_apply_inserts_in_the_files_syntax(tmp_path: Path, name: str, before: str, after: str) -> None:
    (tmp_path / name).write_bytes(before.encode())
    assert spdx.main(["--check", "--root", str(tmp_path)]) == 1
    assert spdx.main(["--apply", "--root", str(tmp_path)]) == 0
    assert (tmp_path / name).read_bytes().decode() == after
    assert spdx.main(["--apply", "--root", str(tmp_path)]) == 0          # idempotent
    assert (tmp_path / name).read_bytes().decode() == after
    assert spdx.main(["--check", "--root", str(tmp_path)]) == 0


def test_apply_keeps_python_and_shell_working(tmp_path: Path) -> None:
    py = tmp_path / "m.py"
    py.write_text('#!/usr/bin/env python3\n"""the docstring"""\nfrom __future__ import annotations\nprint(__doc__)\n')
    sh = tmp_path / "t.sh"
    sh.write_text("#!/bin/sh\nset -eu\necho ok\n")
    spdx.main(["--apply", "--root", str(tmp_path)])
    assert subprocess.run([sys.executable, str(py)], capture_output=True, text=True,
                          check=True).stdout == "the docstring\n"
    assert subprocess.run(["sh", str(sh)], capture_output=True, text=True, check=True).stdout == "ok\n"


def test_other_identifiers_and_data_are_left_alone(tmp_path: Path, capsys) -> None:
    (tmp_path / "gpl.c").write_text("/* SPDX-License-Identifier: GPL-2.0-only */\nint x;\n")
    (tmp_path / "tests/fuzz/corpus/law").mkdir(parents=True)
    (tmp_path / "tests/fuzz/corpus/law/seed.c").write_bytes(b"\x00\x01raw")
    (tmp_path / "notes.md").write_text("# notes\n")
    assert spdx.main(["--apply", "--root", str(tmp_path)]) == 1
    assert "another licence identifier: gpl.c: other: GPL-2.0-only" in capsys.readouterr().out
    assert (tmp_path / "gpl.c").read_text().startswith("/* SPDX-License-Identifier: GPL-2.0-only */\nint")
    assert (tmp_path / "tests/fuzz/corpus/law/seed.c").read_bytes() == b"\x00\x01raw"
    assert (tmp_path / "notes.md").read_text() == "# notes\n"
