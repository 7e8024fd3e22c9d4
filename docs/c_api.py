# SPDX-License-Identifier: BSD-3-Clause
"""c_api: the C API reference from libmwidth's public headers, as they are.

The headers document themselves in block comments: a leading comment that
says what the header is for, then each declaration preceded by a comment (and
struct fields, enumerators and macros followed by one on their line). A
function's comment is a ``/** ... */`` doc comment: prose, then one
``@param name text`` line per parameter (its unit, and for a pointer who owns
the memory and its size) and ``@return text`` for a non-void function; the
fields render as the "Parameters" and "Returns" field list of the C domain,
and a @param naming no parameter, or a parameter without one, is a build
warning.
``.. c-header:: mwidth/law.h`` turns one header into a page: the leading
comment as its introduction, then every function, struct, enum, typedef and
macro as a declaration of Sphinx's C domain with its comment as the text.
Comment text is never parsed as reStructuredText: paragraphs stay plain text
(backquoted spans become code, known ``mw_*`` names become links) and lines
indented deeper than their paragraph (formulas) stay literal.

Every header under ``c_api_headers_root`` (``mwidth.h`` and ``mwidth/*.h``)
must have a page: a header without one is a build warning, so ``make docs``
(warnings are errors) fails until it is added to ``docs/c_api/``.
"""
from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from docutils import nodes
from docutils.statemachine import StringList
from sphinx import addnodes
from sphinx.application import Sphinx
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

logger = logging.getLogger(__name__)


# --------------------------------------------------------------------------
# header scanner

@dataclass
class Member:
    decl: str                 # "double M" / "MW_OK = 0"
    comment: str = ""


@dataclass
class Decl:
    kind: str                 # function, struct, enum, typedef, macro
    name: str
    signature: str            # what the C domain directive gets
    comment: str = ""         # the preceding (or trailing) comment
    members: list[Member] = field(default_factory=list)
    private: bool = False     # struct has a "private:" part (not documented)
    text: str = ""            # the declaration as written (structs)


@dataclass
class Header:
    path: str                 # "mwidth/law.h"
    intro: str
    items: list = field(default_factory=list)   # Decl, or str (a free-standing comment)


_COMMENT = re.compile(r"/\*(.*?)\*/", re.S)


def _uncomment(body: str) -> str:
    """The text of a /* ... */ comment: leading ' * ' of each line removed,
    the common indentation of continuation lines removed."""
    if body.startswith("*"):          # a /** doc comment */
        body = body[1:]
    lines = body.split("\n")
    out = []
    for i, ln in enumerate(lines):
        s = ln.rstrip()
        if i > 0:
            s = re.sub(r"^\s*\* ?", "", s, count=1) if re.match(r"^\s*\*(?!/)", s) else s.strip()
        out.append(s)
    text = "\n".join(out).strip("\n")
    first, *rest = text.split("\n") if text else [""]
    return "\n".join([first.strip(), *rest]).strip()


def _squash(s: str) -> str:
    return re.sub(r"\s+", " ", s).strip()


def _strip_comments(s: str) -> str:
    return _COMMENT.sub(" ", s)


def parse_header(path: Path, rel: str) -> Header:
    src = path.read_text()
    # the leading comment (the header's purpose)
    m = re.match(r"\s*(?:/\*\s*SPDX[^*]*\*/\s*)?/\*(.*?)\*/", src, re.S)
    intro = _uncomment(m.group(1)) if m else ""
    pos = m.end() if m else 0
    # drop a leading "name.h: " from the intro (the page title says it)
    intro = re.sub(r"^\S+\.h:\s*", "", intro)
    intro = intro[:1].upper() + intro[1:]
    hdr = Header(rel, intro)

    pending: Optional[str] = None      # the last comment not yet attached
    n = len(src)
    guard: Optional[str] = None
    while pos < n:
        if src[pos].isspace():
            # a blank line between a comment and what follows detaches it
            nl = src.count("\n", pos, _skip_ws(src, pos))
            if nl >= 2 and pending is not None:
                hdr.items.append(pending)
                pending = None
            pos = _skip_ws(src, pos)
            continue
        if src.startswith("/*", pos):
            end = src.index("*/", pos) + 2
            text = _uncomment(src[pos + 2:end - 2])
            if pending is not None:
                hdr.items.append(pending)
            pending = text
            pos = end
            continue
        if src.startswith("//", pos):
            pos = src.index("\n", pos) if "\n" in src[pos:] else n
            continue
        if src[pos] == "#":
            end = pos
            while True:                       # continued preprocessor lines
                e = src.find("\n", end)
                e = n if e < 0 else e
                if src[e - 1:e] == "\\":
                    end = e + 1
                    continue
                break
            line = src[pos:e]
            mm = re.match(r"#\s*define\s+(\w+)(\([^)]*\))?\s*(.*)$", line.replace("\\\n", " "), re.S)
            if mm and mm.group(1) != guard and not mm.group(1).endswith("_H"):
                value_and_comment = mm.group(3)
                cm = _COMMENT.search(value_and_comment)
                trailing = _uncomment(cm.group(1)) if cm else ""
                value = _squash(_strip_comments(value_and_comment))
                if pending is not None and trailing:
                    # a comment over a group of macros, each with its own
                    hdr.items.append(pending)
                    pending = None
                d = Decl("macro", mm.group(1), mm.group(1) + (mm.group(2) or ""),
                         comment=_join(pending, trailing))
                d.text = value
                hdr.items.append(d)
                pending = None
            else:
                mg = re.match(r"#\s*ifndef\s+(\w+)", line)
                if mg and guard is None:
                    guard = mg.group(1)
                if pending is not None:
                    hdr.items.append(pending)
                    pending = None
            pos = e
            continue
        # a C declaration: up to the ';' at brace depth 0
        end, depth = pos, 0
        while end < n:
            if src.startswith("/*", end):
                end = src.index("*/", end) + 2
                continue
            ch = src[end]
            if ch == "{":
                depth += 1
            elif ch == "}":
                depth -= 1
                if depth < 0:            # the closing brace of extern "C"
                    break
            elif ch == ";" and depth == 0:
                break
            end += 1
        stmt = src[pos:end]
        # the comment on the declaration's own line after the ';'
        eol = src.find("\n", end)
        eol = n if eol < 0 else eol
        tail = src[end + 1:eol]
        tm = _COMMENT.search(tail)
        trailing = _uncomment(tm.group(1)) if tm and not tail[:tm.start()].strip() else ""
        if trailing:
            end = end + 1 + tm.end() - 1
        if stmt.lstrip().startswith('extern "C"'):
            pos = src.index("{", pos) + 1
            continue
        if stmt.strip().startswith("}") or not stmt.strip():
            pos = end + 1
            continue
        d = _declaration(stmt, _join(pending, trailing))
        if d is not None:
            hdr.items.append(d)
        pending = None
        pos = end + 1
    if pending is not None:
        hdr.items.append(pending)
    return hdr


def _skip_ws(s: str, i: int) -> int:
    while i < len(s) and s[i].isspace():
        i += 1
    return i


def _join(a: Optional[str], b: str) -> str:
    return "\n\n".join(x for x in (a, b) if x)


def _body_items(body: str, sep: str) -> list[tuple[str, str, bool]]:
    """(declaration, its comment, seen 'private:' before it) of each statement
    of a struct (sep ';') or enumerator of an enum (sep ','). A comment on the
    line where a statement ended belongs to it; any other comment belongs to
    the statement it precedes or is inside."""
    out: list[tuple[str, str, bool]] = []
    i, n, private = 0, len(body), False
    cur, lead, last_end = "", "", -1
    while i < n:
        if body.startswith("/*", i):
            j = body.index("*/", i) + 2
            text = _uncomment(body[i + 2:j - 2])
            if text.rstrip(":").strip().lower() == "private":
                private = True
            elif out and not cur.strip() and last_end >= 0 and "\n" not in body[last_end:i]:
                decl, com, priv = out[-1]
                out[-1] = (decl, _join(com or None, text), priv)
            else:
                lead = _join(lead or None, text)
            i = j
            continue
        if body[i] == sep:
            if cur.strip():
                out.append((_squash(cur), lead, private))
            cur, lead = "", ""
            i += 1
            last_end = i
            continue
        cur += body[i]
        i += 1
    if cur.strip():
        out.append((_squash(cur), lead, private))
    return out


def _members(body: str, sep: str) -> tuple[list[Member], bool]:
    members, private = [], False
    for decl, com, priv in _body_items(body, sep):
        if priv:
            private = True
            continue
        if sep == ";":
            # "double M_min, M_max" -> one member per declarator
            m = re.match(r"^(.*?)(\**\s*\w+(?:\s*\[[^]]*\])?)\s*((?:,\s*\**\s*\w+(?:\s*\[[^]]*\])?\s*)*)$", decl)
            if m and m.group(3):
                base = m.group(1).strip()
                names = [m.group(2)] + [x.strip() for x in m.group(3).split(",") if x.strip()]
                for nm in names:
                    members.append(Member(f"{base} {nm.strip()}", com))
                continue
        members.append(Member(decl, com))
    return members, private


def _declaration(stmt: str, comment: str) -> Optional[Decl]:
    s = stmt.strip()
    flat = _squash(_strip_comments(s))
    # struct / enum definitions, with or without typedef
    m = re.match(r"^(typedef\s+)?(struct|enum|union)\s+(\w+)?\s*\{(.*)\}\s*(\w+)?\s*$", s, re.S)
    if m:
        kind = m.group(2)
        name = m.group(5) or m.group(3)
        members, private = _members(m.group(4), ";" if kind != "enum" else ",")
        d = Decl(kind, name, name, comment=comment, members=members, private=private)
        d.text = s + ";"
        return d
    m = re.match(r"^typedef\s+(.*?)(\w+)\s*$", flat)
    if m and "(" not in flat:
        return Decl("typedef", m.group(2), flat[len("typedef "):], comment=comment)
    m = re.match(r"^(.*?)\b(\w+)\s*\((.*)\)\s*$", flat, re.S)
    if m and not flat.startswith("typedef"):
        return Decl("function", m.group(2), flat, comment=comment)
    if flat.startswith("extern"):
        return None
    logger.warning("c_api: cannot classify declaration %r", flat)
    return None


# --------------------------------------------------------------------------
# rendering: comment text to docutils nodes

_INLINE = re.compile(r"`([^`]+)`|\b(mw_\w+|MW_\w+)(\(\))?")


def _inline(text: str, known: set[str]) -> list[nodes.Node]:
    out: list[nodes.Node] = []
    i = 0
    for m in _INLINE.finditer(text):
        if m.start() > i:
            out.append(nodes.Text(text[i:m.start()]))
        if m.group(1) is not None:
            out.append(nodes.literal(m.group(1), m.group(1)))
        elif m.group(2) in known:
            target = m.group(2)
            label = target + (m.group(3) or "")
            ref = addnodes.pending_xref("", refdomain="c", reftype="identifier", reftarget=target,
                                        refexplicit=True, refwarn=False)
            ref += nodes.literal(label, label, classes=["xref", "c"])
            out.append(ref)
        else:
            label = m.group(0)
            out.append(nodes.literal(label, label))
        i = m.end()
    if i < len(text):
        out.append(nodes.Text(text[i:]))
    return out


def comment_nodes(text: str, known: set[str]) -> list[nodes.Node]:
    """Paragraphs (blank-line separated) of plain text; within a paragraph,
    lines indented deeper than its first line are a literal block (formulas)."""
    out: list[nodes.Node] = []
    for para in re.split(r"\n\s*\n", text.strip()):
        if not para.strip():
            continue
        lines = para.split("\n")
        base = len(lines[0]) - len(lines[0].lstrip())
        buf: list[str] = []
        lit: list[str] = []

        def flush_text() -> None:
            if buf:
                p = nodes.paragraph()
                p.extend(_inline(" ".join(x.strip() for x in buf), known))
                out.append(p)
                buf.clear()

        def flush_lit() -> None:
            if lit:
                ind = min(len(x) - len(x.lstrip()) for x in lit if x.strip())
                body = "\n".join(x[ind:] for x in lit)
                out.append(nodes.literal_block(body, body))
                lit.clear()

        for ln in lines:
            ind = len(ln) - len(ln.lstrip())
            deep = ind >= base + 2 or re.match(r"^\s*\S.*\s{3,}\S", ln) and ind > base
            if deep or (lit and ind > base):
                flush_text()
                lit.append(ln)
            else:
                flush_lit()
                buf.append(ln)
        flush_text()
        flush_lit()
    return out


# --------------------------------------------------------------------------
# @param / @return fields of a function's doc comment

_FIELD = re.compile(r"^\s*@(param|returns?)\b\s*(.*)$")


def split_fields(text: str) -> tuple[str, list[tuple[str, str]], Optional[str]]:
    """(prose, [(parameter, text)], return text or None) of a comment: the
    prose is everything before the first @param/@return line; a field runs
    until the next one or the end of the comment."""
    prose: list[str] = []
    fields: list[list] = []          # [kind, name, lines]
    for ln in text.split("\n"):
        m = _FIELD.match(ln)
        if m:
            if m.group(1) == "param":
                name, _, rest = m.group(2).partition(" ")
                fields.append(["param", name, [rest.strip()]])
            else:
                fields.append(["return", "", [m.group(2).strip()]])
        elif fields:
            fields[-1][2].append(ln.strip())
        else:
            prose.append(ln)
    params = [(name, " ".join(x for x in ls if x)) for kind, name, ls in fields if kind == "param"]
    rets = [" ".join(x for x in ls if x) for kind, _, ls in fields if kind == "return"]
    return "\n".join(prose).strip(), params, (rets[0] if rets else None)


def parameter_names(signature: str) -> list[str]:
    """The parameter names of a C function declaration ("int f(double a, const
    double *w, double num[2])" -> a, w, num); none for (void)."""
    m = re.match(r"^.*?\b\w+\s*\((.*)\)\s*$", signature, re.S)
    inner = m.group(1).strip() if m else ""
    if inner in ("", "void"):
        return []
    names = []
    for p in inner.split(","):
        p = re.sub(r"\[[^]]*\]", "", p).strip()
        mm = re.search(r"(\w+)\s*$", p)
        if mm:
            names.append(mm.group(1))
    return names


def _field(name: str, items: list[list[nodes.Node]]) -> nodes.field:
    """One field of a field list as Sphinx's own doc fields render it: a
    single item as a paragraph, several as a bullet list."""
    f = nodes.field()
    f += nodes.field_name("", name)
    body = nodes.field_body()
    paras = []
    for it in items:
        p = nodes.paragraph()
        p.extend(it)
        paras.append(p)
    if len(paras) == 1:
        body += paras[0]
    else:
        bl = nodes.bullet_list()
        for p in paras:
            li = nodes.list_item()
            li += p
            bl += li
        body += bl
    f += body
    return f


def field_nodes(params: list[tuple[str, str]], ret: Optional[str], known: set[str]) -> list[nodes.Node]:
    """The "Parameters" and "Returns" fields of a function."""
    fl = nodes.field_list()
    if params:
        items = []
        for name, text in params:
            items.append([addnodes.literal_strong(name, name), nodes.Text(" \u2013 "), *_inline(text, known)])
        fl += _field("Parameters", items)
    if ret is not None:
        fl += _field("Returns", [_inline(ret, known)])
    return [fl] if fl.children else []


# --------------------------------------------------------------------------
# Sphinx side

def _headers(app: Sphinx) -> list[str]:
    root = Path(app.config.c_api_headers_root)
    found = sorted(str(p.relative_to(root)) for p in root.glob("mwidth/*.h"))
    return (["mwidth.h"] if (root / "mwidth.h").exists() else []) + found


def _known_names(app: Sphinx) -> set[str]:
    env = app.env
    cache = getattr(env, "_c_api_known", None)
    if cache is None:
        root = Path(app.config.c_api_headers_root)
        cache = set()
        for rel in _headers(app):
            for it in parse_header(root / rel, rel).items:
                if isinstance(it, Decl):
                    cache.add(it.name)
                    if it.kind == "enum":
                        cache.update(mb.decl.split("=")[0].strip() for mb in it.members)
        env._c_api_known = cache
    return cache


class CHeader(SphinxDirective):
    """``.. c-header:: mwidth/law.h``: the page of one public header."""
    required_arguments = 1
    has_content = False

    def run(self) -> list[nodes.Node]:
        rel = self.arguments[0]
        root = Path(self.config.c_api_headers_root)
        path = root / rel
        if not path.is_file():
            raise self.error(f"c-header: no header {path}")
        self.env.note_dependency(str(path))
        hdr = parse_header(path, rel)
        known = _known_names(self.env.app)
        sec = nodes.section(ids=[nodes.make_id("c-header-" + rel)])
        sec += nodes.title(text=f"<{rel}>")
        intro = comment_nodes(hdr.intro, known)
        sec.extend(intro)
        inc = f"#include <{rel}>"
        sec += nodes.literal_block(inc, inc, language="c")
        for it in hdr.items:
            if isinstance(it, str):
                # a one-line comment over a group ("status bits of ...") is its heading
                if "\n" not in it.strip() and len(it) < 80:
                    r = nodes.rubric()
                    r.extend(_inline(it.strip(), known))
                    sec += r
                else:
                    sec.extend(comment_nodes(it, known))
                continue
            sec.extend(self._decl(it, known))
        return [sec]

    def _directive(self, lines: list[str]) -> list[nodes.Node]:
        holder = nodes.container()
        self.state.nested_parse(StringList(lines, source=self.arguments[0]), self.content_offset, holder)
        return list(holder.children)

    @staticmethod
    def _content(ns: list[nodes.Node]) -> Optional[nodes.Element]:
        for n in ns:
            for c in n.findall(addnodes.desc_content):
                return c
        return None

    def _decl(self, d: Decl, known: set[str]) -> list[nodes.Node]:
        directive = {"function": "c:function", "struct": "c:struct", "union": "c:union",
                     "enum": "c:enum", "typedef": "c:type", "macro": "c:macro"}[d.kind]
        lines = [f".. {directive}:: {d.signature}", ""]
        members = d.members if d.kind in ("struct", "union", "enum") else []
        sub = "c:enumerator" if d.kind == "enum" else "c:member"
        for mb in members:
            sig = mb.decl.split("=")[0].strip() if d.kind == "enum" else mb.decl
            lines += [f"   .. {sub}:: {sig}", ""]
        ns = self._directive(lines)
        descs = [x for n in ns for x in n.findall(addnodes.desc)]
        if len(descs) != 1 + len(members):
            return ns
        content = self._content([descs[0]])
        # the declaration's own text goes first, before the nested members
        head: list[nodes.Node] = []
        if d.kind == "macro" and d.text:
            p = nodes.paragraph()
            p += nodes.Text("Value: ")
            p += nodes.literal(d.text, d.text)
            head.append(p)
        if d.kind == "function":
            prose, params, ret = split_fields(d.comment)
            head.extend(comment_nodes(prose, known))
            if params or ret is not None:
                self._check_fields(d, params)
            head.extend(field_nodes(params, ret, known))
        else:
            head.extend(comment_nodes(d.comment, known))
        for i, h in enumerate(head):
            content.insert(i, h)
        for mb, desc in zip(members, descs[1:]):
            ic = self._content([desc])
            if d.kind == "enum" and "=" in mb.decl:
                v = mb.decl.split("=", 1)[1].strip()
                p = nodes.paragraph()
                p += nodes.Text("Value: ")
                p += nodes.literal(v, v)
                ic += p
            ic.extend(comment_nodes(mb.comment, known))
        if d.private:
            content += nodes.paragraph(text="The remaining fields are private: use the functions.")
        return ns


    def _check_fields(self, d: Decl, params: list[tuple[str, str]]) -> None:
        """A function documented with fields documents each parameter once,
        and only its parameters (a renamed parameter is a build warning)."""
        names = parameter_names(d.signature)
        documented = [p for p, _ in params]
        for p in names:
            if p not in documented:
                logger.warning("c_api: %s: parameter %s has no @param", d.name, p,
                               location=(self.env.docname, self.lineno))
        for p in dict.fromkeys(documented):
            if p not in names or documented.count(p) > 1:
                logger.warning("c_api: %s: @param %s is not a parameter (or repeated)", d.name, p,
                               location=(self.env.docname, self.lineno))


def _check_pages(app: Sphinx, env) -> None:
    """Every public header has a page (a ``c-header`` directive)."""
    documented = set()
    srcdir = Path(app.srcdir)
    for doc in env.found_docs:
        p = srcdir / (doc + ".rst")
        if p.is_file():
            documented.update(re.findall(r"^\.\. c-header::\s*(\S+)", p.read_text(), re.M))
    for rel in _headers(app):
        if rel not in documented:
            logger.warning("c_api: header %s has no page (add docs/c_api/<name>.rst with "
                           "'.. c-header:: %s')", rel, rel)


def setup(app: Sphinx) -> dict:
    app.add_config_value("c_api_headers_root", "", "env")
    app.add_directive("c-header", CHeader)
    app.connect("env-check-consistency", _check_pages)
    # a change of this file re-reads every page (Sphinx compares env_version)
    env_version = int(hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:8], 16)
    return {"version": "0.1", "env_version": env_version, "parallel_read_safe": True, "parallel_write_safe": True}
