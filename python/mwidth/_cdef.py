# SPDX-License-Identifier: BSD-3-Clause
"""The cffi ``cdef`` of libmwidth, generated from its public headers.

``cdef(include_dir)`` reads ``mwidth.h`` and, depth first as the C
preprocessor does, every ``#include "..."`` it names (each header once, after
the headers it includes), and returns text for ``FFI.cdef()``:

- comments go; ``#include <...>`` goes (cffi knows size_t, int32_t, ...);
  the include guard (``#ifndef G`` / ``#define G`` ... ``#endif``) goes, and so
  does everything inside ``#ifdef __cplusplus`` ... ``#endif`` (the
  ``extern "C" {`` and its ``}``);
- typedefs, structs, enums and prototypes stay as written, each header
  preceded by a line marker so that cffi's own errors name the header and line;
- a struct whose body opens with the comment ``/* private: */`` becomes
  ``{ ...; }``: cffi takes its size from the compiler and Python never sees
  its fields;
- ``#define NAME <integer literal>`` (decimal, octal or hex, u/l suffixes,
  optionally negated and parenthesised) stays ``#define NAME <value>``, which
  cffi uses in array sizes and checks against the compiler; another integer
  expression (operators over literals and integer macros) becomes
  ``#define NAME ...`` (the value from the compiler); a floating-point one
  ``static const double NAME;`` and a string literal
  ``static const char *const NAME;`` (the API-mode extension includes the real
  header, so the compiler gives every value).

Anything else (function-like macros, ``#if`` other than the guard and the
C++ block, ``#undef``, a macro of another form, an unterminated comment or
``private:`` anywhere but at the top of a struct body) raises ``CdefError``
naming the header and line: a declaration is never skipped silently.
"""
from __future__ import annotations

import re
from pathlib import Path

__all__ = ["CdefError", "cdef"]


class CdefError(ValueError):
    """A public header holds something the generator cannot express."""


_INCLUDE_LOCAL = re.compile(r'#\s*include\s*"([^"]+)"\s*$')
_INCLUDE_SYSTEM = re.compile(r"#\s*include\s*<[^>]+>\s*$")
_DIRECTIVE = re.compile(r"#\s*([A-Za-z_]\w*)\s*(.*)$", re.S)
_INT_LITERAL = re.compile(r"(0[xX][0-9a-fA-F]+|0[0-7]*|[1-9][0-9]*)([uU]?[lL]{0,2}|[lL]{0,2}[uU]?)")
_FLOAT_LITERAL = re.compile(r"((\d+\.\d*|\.\d+)([eE][+-]?\d+)?|\d+[eE][+-]?\d+)[fFlL]?")
_TOKEN = re.compile(r"""\s*(?:(?P<str>"(?:[^"\\\n]|\\.)*")|(?P<chr>'(?:[^'\\\n]|\\.)*')|(?P<float>{f})|(?P<int>{i})(?![\w.])|(?P<id>[A-Za-z_]\w*)|(?P<op><<|>>|[-+*/%&|^~()]))""".format(
    f=_FLOAT_LITERAL.pattern, i=_INT_LITERAL.pattern))


def _split(text: str, where: str) -> tuple[str, list[tuple[int, str]], list[int]]:
    """Blanks comments and preprocessor lines, keeping the line numbers.

    Returns the code with comments and directives replaced by spaces (newlines
    kept), the directives as (line, text without comments) and the offsets in
    the code where a ``/* private: */`` comment stood."""
    out: list[str] = []
    directives: list[tuple[int, str]] = []
    private: list[int] = []
    i, n, line = 0, len(text), 1
    at_line_start = True
    while i < n:
        c = text[i]
        if text.startswith("/*", i):
            j = text.find("*/", i + 2)
            if j < 0:
                raise CdefError(f"{where}:{line}: unterminated comment")
            body = text[i + 2:j]
            if body.strip() == "private:":
                private.append(len("".join(out)))
            out.append(re.sub(r"[^\n]", " ", text[i:j + 2]))
            line += body.count("\n")
            i = j + 2
            continue
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            out.append(" " * (j - i))
            i = j
            continue
        if c == "#" and at_line_start:
            # a directive: up to the end of line, with backslash continuations,
            # comments inside it dropped
            start, buf = line, []
            while i < n and text[i] != "\n":
                if text.startswith("/*", i):
                    j = text.find("*/", i + 2)
                    if j < 0:
                        raise CdefError(f"{where}:{line}: unterminated comment")
                    nl = text.count("\n", i, j)
                    line += nl
                    out.append(" " * (j + 2 - i - nl) + "\n" * nl)
                    buf.append(" ")
                    i = j + 2
                    continue
                if text.startswith("//", i):
                    while i < n and text[i] != "\n":
                        out.append(" ")
                        i += 1
                    break
                if text.startswith("\\\n", i):
                    buf.append(" ")
                    out.append(" \n")
                    line += 1
                    i += 2
                    continue
                buf.append(text[i])
                out.append(" ")
                i += 1
            directives.append((start, "".join(buf).strip()))
            continue
        if c == '"' or c == "'":
            m = re.compile(r"%s(?:[^%s\\\n]|\\.)*%s" % (c, c, c)).match(text, i)
            if not m:
                raise CdefError(f"{where}:{line}: unterminated literal")
            out.append(m.group(0))
            i = m.end()
            continue
        if c == "\n":
            line += 1
            at_line_start = True
        elif not c.isspace():
            at_line_start = False
        out.append(c)
        i += 1
    return "".join(out), directives, private


def _classify(value: str, ints: set[str], where: str) -> str:
    """The kind of a macro's value: 'literal', 'int', 'double' or 'string'."""
    toks: list[tuple[str, str]] = []
    pos = 0
    while pos < len(value):
        m = _TOKEN.match(value, pos)
        if not m or m.end() == pos:
            if value[pos:].strip() == "":
                break
            raise CdefError(f"{where}: cannot read the macro value {value!r}")
        toks.append((m.lastgroup, m.group(m.lastgroup)))
        pos = m.end()
    kinds = {k for k, _ in toks}
    if not toks:
        raise CdefError(f"{where}: empty macro (only an include guard may be empty)")
    if kinds <= {"str"}:
        return "string"
    if "str" in kinds or "chr" in kinds:
        raise CdefError(f"{where}: cannot express the macro value {value!r} (string or character in an expression)")
    for k, t in toks:
        if k == "id" and t not in ints:
            raise CdefError(f"{where}: the macro value {value!r} uses {t}, which is not an integer macro "
                            "defined before it")
    if "float" in kinds:
        return "double"
    if re.fullmatch(r"-?" + _INT_LITERAL.pattern, re.sub(r"[()\s]", "", value)):
        return "literal"
    return "int"


def _literal_value(value: str) -> int:
    digits = re.sub(r"[()\s]", "", value)
    neg = digits.startswith("-")
    m = _INT_LITERAL.fullmatch(digits.lstrip("-"))
    assert m
    lit = m.group(1)
    v = int(lit, 16) if lit[:2].lower() == "0x" else int(lit, 8) if len(lit) > 1 and lit[0] == "0" else int(lit)
    return -v if neg else v


def _header(path: Path, include_dir: Path, rel: str, seen: set[str], ints: set[str], out: list[str]) -> None:
    if rel in seen:
        return
    seen.add(rel)
    text = path.read_text()
    code, directives, private = _split(text, rel)
    # the private structs: everything between the body's braces becomes ...;
    for off in sorted(private, reverse=True):
        open_ = code.rfind("{", 0, off)
        line = code.count("\n", 0, off) + 1
        if open_ < 0 or code[open_ + 1:off].strip() or not re.search(r"\bstruct\s+\w*\s*$", code[:open_]):
            raise CdefError(f"{rel}:{line}: '/* private: */' must open a struct body")
        close = code.find("}", off)
        if close < 0 or "{" in code[off:close]:
            raise CdefError(f"{rel}:{line}: cannot find the end of the private struct body")
        body = code[open_ + 1:close]
        code = code[:open_ + 1] + " ...; " + "\n" * body.count("\n") + code[close:]
    # the directives: guard, C++ block, includes, macros
    lines = code.split("\n")
    guard: str | None = None
    stack: list[tuple[str, int]] = []          # open conditionals: ("guard" | "cplusplus", line)
    macros: list[tuple[int, str]] = []
    first_code = next((k + 1 for k, ln in enumerate(lines) if ln.strip()), len(lines) + 1)
    for line, d in directives:
        where = f"{rel}:{line}"
        m = _DIRECTIVE.match(d)
        if not m:
            raise CdefError(f"{where}: cannot read the directive {d!r}")
        name, rest = m.group(1), m.group(2).strip()
        if name == "include":
            loc = _INCLUDE_LOCAL.match(d)
            if loc:
                dep = include_dir / loc.group(1)
                if not dep.is_file():
                    raise CdefError(f"{where}: {loc.group(1)} not found in {include_dir}")
                _header(dep, include_dir, loc.group(1), seen, ints, out)
            elif not _INCLUDE_SYSTEM.match(d):
                raise CdefError(f"{where}: cannot read the include {d!r}")
        elif name == "ifndef" and guard is None and not stack and line < first_code:
            guard = rest
            stack.append(("guard", line))
        elif name == "ifdef" and rest == "__cplusplus":
            stack.append(("cplusplus", line))
        elif name == "endif":
            if not stack:
                raise CdefError(f"{where}: #endif without #if")
            kind, start = stack.pop()
            if kind == "cplusplus":
                for k in range(start, line - 1):     # lines start+1 .. line-1 (1-based)
                    lines[k] = ""
        elif name == "define":
            dm = re.match(r"([A-Za-z_]\w*)(\(?)\s*(.*)$", rest, re.S)
            if not dm:
                raise CdefError(f"{where}: cannot read the macro {d!r}")
            mname, paren, value = dm.group(1), dm.group(2), dm.group(3).strip()
            if paren:
                raise CdefError(f"{where}: function-like macro {mname}: cffi cannot declare it")
            if mname == guard and not value:
                continue
            if any(k == "cplusplus" for k, _ in stack):
                continue
            kind = _classify(value, ints, where)
            if kind == "literal":
                macros.append((line, f"#define {mname} {_literal_value(value)}"))
                ints.add(mname)
            elif kind == "int":
                macros.append((line, f"#define {mname} ..."))
                ints.add(mname)
                ints.add("..." + mname)     # value known to the compiler only
            elif kind == "double":
                macros.append((line, f"static const double {mname};"))
            else:
                macros.append((line, f"static const char *const {mname};"))
        else:
            raise CdefError(f"{where}: the generator cannot express #{name} (only the include guard, "
                            "#ifdef __cplusplus, #include and object-like #define)")
    if stack:
        raise CdefError(f"{rel}:{stack[-1][1]}: #{'ifndef' if stack[-1][0] == 'guard' else 'ifdef'} without #endif")
    # a `#define NAME ...` has no value cffi could use inside a declaration
    # (an array size): say where, rather than cffi's bare "unsupported expression"
    opaque = {n[3:] for n in ints if n.startswith("...")}
    for k, ln in enumerate(lines):
        used = opaque.intersection(re.findall(r"[A-Za-z_]\w*", ln))
        if used:
            raise CdefError(f"{rel}:{k + 1}: {sorted(used)[0]} is an integer expression whose value only the "
                            "compiler knows (#define ... in the cdef): cffi cannot use it in a declaration")
    # the macros go where they stood (cffi needs them before an array size uses them)
    for line, decl in macros:
        lines[line - 1] = (lines[line - 1].rstrip() + " " + decl) if lines[line - 1].strip() else decl
    # a line marker for each run, so that cffi's errors name the header's lines;
    # a #define line must start a line of its own (cffi reads them by regex)
    out.append(f'# 1 "{rel}"')
    for ln in lines:
        if "#define" in ln and not ln.lstrip().startswith("#define"):
            raise CdefError(f"{rel}: a macro shares its line with code: {ln.strip()!r}")
        out.append(ln.rstrip())


def cdef(include_dir: Path | str) -> str:
    """The cdef text of every declaration of ``include_dir/mwidth.h``."""
    include_dir = Path(include_dir)
    if not (include_dir / "mwidth.h").is_file():
        raise CdefError(f"{include_dir}/mwidth.h not found")
    out: list[str] = []
    _header(include_dir / "mwidth.h", include_dir, "mwidth.h", set(), set(), out)
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    import sys
    sys.stdout.write(cdef(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "lib" / "include"))
