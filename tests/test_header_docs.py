# SPDX-License-Identifier: BSD-3-Clause
"""Every function declared in a public header (lib/include/mwidth.h,
lib/include/mwidth/*.h) has a ``/** ... */`` doc comment right before it, with
one ``@param`` line per parameter (no more, none repeated), a ``@return`` line
if and only if it returns something, a unit in brackets for every ``double``
parameter and an owner ("caller", "static", "NULL") for every pointer
parameter. The C API pages (docs/c_api.py) render these fields, so a function
added without them would get an undocumented parameter. Parses the headers on
its own (comments, preprocessor lines and brace blocks skipped), without Sphinx,
so it runs in ``make test``."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
INCLUDE = ROOT / "lib" / "include"
HEADERS = [INCLUDE / "mwidth.h", *sorted((INCLUDE / "mwidth").glob("*.h"))]


def declarations(src: str) -> list[tuple[str, str | None]]:
    """(function declaration, the doc comment right before it or None) of every
    function declared at file scope (inside extern "C" too)."""
    out: list[tuple[str, str | None]] = []
    i, n = 0, len(src)
    doc: str | None = None           # the last /** */ with only blanks after it
    while i < n:
        if src[i].isspace():
            i += 1
            continue
        if src.startswith("/*", i):
            j = src.index("*/", i) + 2
            doc = src[i:j] if src.startswith("/**", i) else None
            i = j
            continue
        if src[i] == "#":
            while True:                # continued preprocessor lines
                j = src.find("\n", i)
                j = n if j < 0 else j
                if src[j - 1] != "\\":
                    break
                i = j + 1
            i, doc = j, None
            continue
        if src.startswith('extern "C"', i):
            i, doc = src.index("{", i) + 1, None
            continue
        if src[i] == "}":              # the end of extern "C"
            i, doc = i + 1, None
            continue
        # a statement: up to ';' at brace depth 0, comments skipped
        j, depth, stmt = i, 0, []
        while j < n:
            if src.startswith("/*", j):
                j = src.index("*/", j) + 2
                stmt.append(" ")
                continue
            ch = src[j]
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
            elif ch == ";" and depth == 0:
                break
            stmt.append(ch)
            j += 1
        text = re.sub(r"\s+", " ", "".join(stmt)).strip()
        if "(" in text and "{" not in text and not text.startswith("typedef"):
            out.append((text, doc))
        i, doc = j + 1, None
    return out


def parameters(decl: str) -> list[tuple[str, str]]:
    """(name, type) of each parameter of a declaration."""
    inner = decl[decl.index("(") + 1:decl.rindex(")")].strip()
    if inner in ("", "void"):
        return []
    out = []
    for p in inner.split(","):
        p = p.strip()
        m = re.match(r"^(.*?)(\w+)\s*(\[[^]]*\])?$", p)
        assert m, (decl, p)
        out.append((m.group(2), (m.group(1).strip() + (" *" if m.group(3) else "")).strip()))
    return out


def return_type(decl: str) -> str:
    head = decl[:decl.index("(")].strip()
    return re.sub(r"\w+$", "", head).strip()


def fields(doc: str) -> tuple[list[tuple[str, str]], list[str]]:
    """([(parameter, text)], [return texts]) of a doc comment; a field runs to
    the next @ line or the end of the comment."""
    body = doc[3:-2]
    lines = [re.sub(r"^\s*\*(?!/) ?", "", ln) for ln in body.split("\n")]
    params: list[list] = []
    rets: list[list] = []
    cur = None
    for ln in lines:
        m = re.match(r"^\s*@(param|returns?)\b\s*(.*)$", ln)
        if m and m.group(1) == "param":
            name, _, rest = m.group(2).partition(" ")
            cur = [name, rest]
            params.append(cur)
        elif m:
            cur = ["", m.group(2)]
            rets.append(cur)
        elif cur is not None:
            cur[1] += " " + ln.strip()
    return [(a, b.strip()) for a, b in params], [b.strip() for _, b in rets]


def all_functions() -> list[tuple[str, str, str | None]]:
    out = []
    for h in HEADERS:
        for decl, doc in declarations(h.read_text()):
            out.append((h.relative_to(INCLUDE).as_posix(), decl, doc))
    return out


def problems(decl: str, doc: str | None) -> list[str]:
    """What is wrong with the documentation of one declaration (empty: fine)."""
    if doc is None:
        return ["no /** */ doc comment right before it"]
    out = []
    params, rets = fields(doc)
    documented = [p for p, _ in params]
    if not re.sub(r"[\s*]", "", doc[3:-2].split("@")[0]):
        out.append("no summary before the fields")
    for name, typ in parameters(decl):
        if name not in documented:
            out.append(f"parameter {name} has no @param")
            continue
        text = dict(params)[name]
        if "*" in typ and not re.search(r"caller|static|NULL", text):
            out.append(f"pointer {name}: @param says nothing of who owns it (caller / static / NULL)")
        if re.search(r"\bdouble\b", typ) and not re.search(r"\[[^]]+\]", text):
            out.append(f"double {name}: @param gives no [unit]")
        if not text:
            out.append(f"@param {name} is empty")
    names = [n for n, _ in parameters(decl)]
    for p in dict.fromkeys(documented):
        if p not in names:
            out.append(f"@param {p} is not a parameter")
        elif documented.count(p) > 1:
            out.append(f"@param {p} repeated")
    if return_type(decl) == "void":
        if rets:
            out.append("void function with @return")
    elif len(rets) != 1 or not rets[0]:
        out.append("non-void function without (exactly one, non-empty) @return")
    return out


def test_the_parser_sees_the_whole_api() -> None:
    funcs = all_functions()
    names = {re.search(r"(\w+)\s*\(", d).group(1) for _, d, _ in funcs}
    assert len(funcs) == len(names) > 50
    # declarations of several shapes: void, pointer return, array parameter, (void)
    for name in ("mw_law_step", "mw_strerror", "mw_plant_zoh", "mw_version", "mw_plant_events"):
        assert name in names
    assert parameters("int mw_plant_zoh(const mw_device *dev, const mw_env *env, double T, double num[2], "
                      "double den[2], mw_param_error *err)")[3] == ("num", "double *")
    assert parameters("const char *mw_version(void)") == []
    assert return_type("const char *mw_version(void)") == "const char *"


@pytest.mark.parametrize("header,decl,doc", all_functions(),
                         ids=[re.search(r"(\w+)\s*\(", d).group(1) for _, d, _ in all_functions()])
def test_every_function_is_documented(header: str, decl: str, doc: str | None) -> None:
    assert not problems(decl, doc), f"{header}: {decl}: {problems(decl, doc)}"


def test_the_checks_catch_missing_fields() -> None:
    decl = "int mw_f(const mw_law *law, double xq_m, double *out)"
    good = ("/** A summary.\n * @param law  the law (caller memory)\n * @param xq_m  position [m]\n"
            " * @param out  force [N] (caller memory, 1 double)\n * @return MW_OK */")
    assert problems(decl, good) == []
    assert problems(decl, good.replace(" * @param xq_m  position [m]\n", "")) == ["parameter xq_m has no @param"]
    assert problems(decl, good.replace(" * @return MW_OK", "")) == [
        "non-void function without (exactly one, non-empty) @return"]
    assert problems(decl, good.replace("position [m]", "position")) == ["double xq_m: @param gives no [unit]"]
    assert problems(decl, good.replace("(caller memory)", "")) == [
        "pointer law: @param says nothing of who owns it (caller / static / NULL)"]
    assert problems(decl, good.replace("@param xq_m", "@param x_m")) == [
        "parameter xq_m has no @param", "@param x_m is not a parameter"]
    assert problems("void mw_g(void)", "/** Summary.\n * @return 0 */") == ["void function with @return"]
    assert problems(decl, None) == ["no /** */ doc comment right before it"]
