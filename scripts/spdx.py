#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""spdx.py: the SPDX licence identifier in every source file of the repository.

    python3 scripts/spdx.py --check   # list the files without it; exit 1 if any
    python3 scripts/spdx.py --apply   # insert it where it is missing
    python3 scripts/spdx.py --apply FILE...   # only in these files

The files are those git tracks or would track (else every file under the
root), chosen by name (SYNTAX below); data (test corpora, figures, CSV),
documentation and VERSION/LICENSE are not source and carry no header. The identifier goes
  - C and C headers (also *.h.in):  first line, /* SPDX-License-Identifier: ... */
  - Python, shell, make, TOML, YAML, CMake, pkg-config, systemd, udev,
    pip requirements: # SPDX-License-Identifier: ...  as the first line, or
    after a shebang (and a Python coding line) if there is one;
  - INI:  ; SPDX-License-Identifier: ...
A file "has" it when one of its first HEAD_LINES lines carries the tag; another
licence identifier there is reported and never overwritten.
"""
from __future__ import annotations

import argparse
import fnmatch
import re
import subprocess
import sys
from pathlib import Path

LICENSE_ID = "BSD-3-Clause"
TAG = "SPDX-License-Identifier:"
HEAD_LINES = 5
ROOT = Path(__file__).resolve().parent.parent

# (glob on the path relative to the root, comment syntax); first match wins
SYNTAX: list[tuple[str, str]] = [
    ("tests/fuzz/corpus/*", "skip"),       # fuzzer inputs: data, byte for byte
    ("*.c", "c"), ("*.h", "c"), ("*.h.in", "c"),
    ("*.py", "hash"), ("*.sh", "hash"), ("*.mk", "hash"), ("Makefile", "hash"), ("*/Makefile", "hash"),
    (".ci/run", "hash"), ("*.toml", "hash"), ("*.cff", "hash"), ("*.cmake", "hash"), ("*.cmake.in", "hash"),
    ("*.pc.in", "hash"), ("*.service.in", "hash"), ("*.rules", "hash"), ("*MANIFEST.in", "hash"),
    ("*requirements*.txt", "hash"),
    ("*.ini", "semicolon"), ("*.ini.example", "semicolon"),
]
LINE = {"c": f"/* {TAG} {LICENSE_ID} */", "hash": f"# {TAG} {LICENSE_ID}",
        "semicolon": f"; {TAG} {LICENSE_ID}"}


def tracked_files(root: Path) -> list[str]:
    try:
        top = subprocess.run(["git", "rev-parse", "--show-toplevel"], cwd=root, check=True,
                             capture_output=True, text=True).stdout.strip()
        if Path(top).resolve() != root.resolve():
            raise OSError(f"{root} is not the top of a git work tree")
        out = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
                             cwd=root, check=True, capture_output=True).stdout
        return sorted(set(f for f in out.decode().split("\0") if f and (root / f).exists()))
    except (OSError, subprocess.CalledProcessError):
        skip = {".git", ".venv", "build", "__pycache__"}
        return sorted(str(p.relative_to(root)) for p in root.rglob("*")
                      if p.is_file() and not skip & set(p.relative_to(root).parts))


def syntax_of(rel: str) -> str | None:
    for pattern, syntax in SYNTAX:
        if fnmatch.fnmatchcase(rel, pattern):
            return None if syntax == "skip" else syntax
    return None


def source_files(root: Path) -> list[tuple[str, str]]:
    """(path relative to root, comment syntax) of every source file: regular
    files only (a symbolic link is checked where it points)."""
    out = []
    for rel in tracked_files(root):
        syntax = syntax_of(rel)
        p = root / rel
        if syntax and p.is_file() and not p.is_symlink():
            out.append((rel, syntax))
    return out


def status(text: str) -> str:
    """'ok', 'missing', or 'other: <id>' for another licence identifier."""
    for line in text.splitlines()[:HEAD_LINES]:
        m = re.search(re.escape(TAG) + r"\s*([^\s*]+)", line)
        if m:
            return "ok" if m.group(1) == LICENSE_ID else f"other: {m.group(1)}"
    return "missing"


def with_header(text: str, syntax: str) -> str:
    """text with the identifier line inserted: after a shebang (and, in Python,
    a coding line, which must stay within the first two lines) or first."""
    lines = text.splitlines(keepends=True)
    at = 0
    if syntax == "hash" and lines and lines[0].startswith("#!"):
        at = 1
        if len(lines) > 1 and re.match(r"^[ \t\f]*#.*?coding[:=]", lines[1]):
            at = 2
    nl = "\r\n" if lines and lines[0].endswith("\r\n") else "\n"
    if at and not lines[at - 1].endswith(("\n", "\r")):
        lines[at - 1] += nl
    return "".join(lines[:at]) + LINE[syntax] + nl + "".join(lines[at:])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="SPDX licence identifiers in the repository's source files")
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--check", action="store_true", help="list the files without it; exit 1 if any")
    g.add_argument("--apply", action="store_true", help="insert it where it is missing")
    ap.add_argument("--root", type=Path, default=ROOT, help="repository root (default: this script's)")
    ap.add_argument("paths", nargs="*", type=Path, help="only these files (default: every source file)")
    args = ap.parse_args(argv)

    missing, other, changed = [], [], []
    files = source_files(args.root)
    if args.paths:
        want = {str(p.resolve().relative_to(args.root.resolve())) for p in args.paths}
        files = [(rel, syntax) for rel, syntax in files if rel in want]
    for rel, syntax in files:
        p = args.root / rel
        raw = p.read_bytes()
        if b"\0" in raw:
            continue
        text = raw.decode("utf-8")
        st = status(text)
        if st.startswith("other"):
            other.append(f"{rel}: {st}")
        elif st == "missing":
            if args.apply:
                p.write_bytes(with_header(text, syntax).encode("utf-8"))
                changed.append(rel)
            else:
                missing.append(rel)
    for line in other:
        print(f"spdx: another licence identifier: {line}")
    if args.apply:
        print(f"spdx: inserted '{TAG} {LICENSE_ID}' in {len(changed)} of {len(files)} source files")
    else:
        for rel in missing:
            print(f"spdx: no '{TAG} {LICENSE_ID}' in the first {HEAD_LINES} lines: {rel}")
        print(f"spdx: {len(files) - len(missing) - len(other)} of {len(files)} source files carry "
              f"'{TAG} {LICENSE_ID}'" + (f"; run python3 scripts/spdx.py --apply" if missing else ""))
    return 1 if other or missing else 0


if __name__ == "__main__":
    sys.exit(main())
