# SPDX-License-Identifier: BSD-3-Clause
"""The cffi cdef generated from lib/include (python/mwidth/_cdef.py).

- Its functions are exactly the library's exports: the ``T mw_`` symbols of
  ``nm -D build/libmwidth.so``, compared with the functions of the freshly
  generated cdef and of the built extension.
- Every ``#define`` constant and every enumerator of the headers is reachable
  as ``lib.NAME`` with the value the C compiler gives: a C program, compiled
  against the headers, prints each with its C type (``_Generic``: integer,
  floating or string), found in the header text by a regex independent of the
  generator.
- What the generator cannot express fails with the header and line.
"""
from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import types
from pathlib import Path

import pytest
from cffi import FFI

from mwidth._ffi import ffi, lib

ROOT = Path(__file__).resolve().parent.parent
INCLUDE = ROOT / "lib" / "include"

_spec = importlib.util.spec_from_file_location("mwidth_cdef_under_test", ROOT / "python/mwidth/_cdef.py")
cdefgen = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(cdefgen)


def exported(built_lib: Path) -> set[str]:
    nm = subprocess.run(["nm", "-D", "--defined-only", str(built_lib / "libmwidth.so")],
                        capture_output=True, text=True, check=True).stdout
    return {f[2] for f in (ln.split() for ln in nm.splitlines()) if len(f) == 3 and f[1] == "T" and f[2].startswith("mw_")}


def test_functions_are_the_exports(built_lib: Path) -> None:
    want = exported(built_lib)
    assert len(want) > 50                      # the whole API, not an empty library
    # the cdef as generated now, parsed by cffi (ABI mode: names only)
    fresh = FFI()
    fresh.cdef(cdefgen.cdef(INCLUDE))
    names = set(dir(fresh.dlopen(str(built_lib / "libmwidth.so"))))
    declared = {n for n in names if n.startswith("mw_")}
    assert not want - declared, f"exported, not in the cdef: {sorted(want - declared)}"
    assert not declared - want, f"in the cdef, not exported: {sorted(declared - want)}"
    # and the extension the package was built with
    built = {n for n in dir(lib) if isinstance(getattr(lib, n), types.BuiltinFunctionType)}
    assert built == want, (sorted(want - built), sorted(built - want))


def header_constants() -> list[str]:
    """#define names with a value and enumerators, straight from the header text."""
    names: list[str] = []
    for h in [INCLUDE / "mwidth.h", *sorted((INCLUDE / "mwidth").glob("*.h"))]:
        text = re.sub(r"/\*.*?\*/", " ", h.read_text(), flags=re.S)
        names += re.findall(r"^[ \t]*#[ \t]*define[ \t]+(MW_\w+)[ \t]+\S", text, re.M)
        for body in re.findall(r"\benum\b[^{;]*\{([^}]*)\}", text):
            names += re.findall(r"\b(MW_\w+)\s*(?:=[^,]*)?(?:,|$)", body.strip())
    return names


@pytest.fixture(scope="module")
def compiler_values(tmp_path_factory) -> dict[str, tuple[str, str]]:
    cc = shutil.which("cc") or shutil.which("gcc")
    assert cc, "no C compiler"
    names = header_constants()
    src = ['#include <stdio.h>', '#include "mwidth.h"',
           'static void show_i(const char *n, long long v) { printf("%s i %lld\\n", n, v); }',
           'static void show_u(const char *n, unsigned long long v) { printf("%s i %llu\\n", n, v); }',
           'static void show_d(const char *n, double v) { printf("%s d %a\\n", n, v); }',
           'static void show_s(const char *n, const char *v) { printf("%s s %s\\n", n, v); }',
           '#define SHOW(N) _Generic((N), char *: show_s, const char *: show_s, float: show_d, double: show_d, '
           'unsigned: show_u, unsigned long: show_u, unsigned long long: show_u, default: show_i)(#N, N)',
           'int main(void) {'] + [f'    SHOW({n});' for n in names] + ['    return 0;', '}']
    d = tmp_path_factory.mktemp("cdef-constants")
    (d / "c.c").write_text("\n".join(src) + "\n")
    subprocess.run([cc, "-std=c11", "-Wall", "-Werror", "-I", str(INCLUDE), "-o", str(d / "c"), str(d / "c.c")],
                   check=True, capture_output=True, text=True)
    out = subprocess.run([str(d / "c")], check=True, capture_output=True, text=True).stdout
    values = {}
    for ln in out.splitlines():
        name, kind, value = ln.split(" ", 2)
        values[name] = (kind, value)
    assert len(values) == len(set(names))
    return values


def test_every_constant_has_the_compilers_value(compiler_values) -> None:
    kinds = [k for k, _ in compiler_values.values()]
    # integers, floating-point and strings all present (the test sees each path)
    assert kinds.count("i") > 40 and kinds.count("d") >= 3 and kinds.count("s") >= 3, kinds
    for name, (kind, value) in compiler_values.items():
        assert hasattr(lib, name), f"{name} is not reachable as lib.{name}"
        got = getattr(lib, name)
        if kind == "i":
            assert isinstance(got, int) and got == int(value), (name, got, value)
        elif kind == "d":
            assert float(got) == float.fromhex(value), (name, got, value)
        else:
            assert ffi.string(got).decode() == value, (name, got, value)


def test_integer_macros_are_usable_in_the_cdef() -> None:
    # an integer literal stays a number cffi knows (array sizes use it)
    text = cdefgen.cdef(INCLUDE)
    assert re.search(r"^#define MW_FILTER_MAX_SECTIONS 4$", text, re.M)
    assert ffi.sizeof("mw_filter_state") == 2 * lib.MW_FILTER_MAX_SECTIONS * ffi.sizeof("double")
    assert ffi.typeof("mw_filter").fields[[f for f, _ in ffi.typeof("mw_filter").fields].index("sos")][1].type \
        is ffi.typeof("double[%d][6]" % lib.MW_FILTER_MAX_SECTIONS)


def gen(tmp_path: Path, body: str, **extra: str) -> str:
    d = tmp_path / "inc"
    (d / "mwidth").mkdir(parents=True, exist_ok=True)
    (d / "mwidth.h").write_text('#ifndef MWIDTH_H\n#define MWIDTH_H\n#include <stddef.h>\n#include "mwidth/x.h"\n#endif\n')
    (d / "mwidth/x.h").write_text(body)
    for name, text in extra.items():
        (d / f"mwidth/{name}.h").write_text(text)
    return cdefgen.cdef(d)


HEADER = '''/* SPDX-License-Identifier: BSD-3-Clause */
/* x.h: a test header */
#ifndef MWIDTH_X_H
#define MWIDTH_X_H
#include "mwidth/y.h"
#ifdef __cplusplus
extern "C" {
#endif
#define MW_A 0x10u   /* hex, unsigned */
#define MW_B (-3)
#define MW_C (2 * MW_A + MW_Y)
#define MW_D (1.0 - 1e-6)
#define MW_E "a string"
typedef struct mw_open { double v[MW_A]; int n; } mw_open;
typedef struct mw_closed {
    /* private: */
    double secret;
} mw_closed;
/** @param o  a struct */
int mw_use(const mw_open *o, mw_closed *c);
#ifdef __cplusplus
}
#endif
#endif
'''


def test_what_each_declaration_becomes(tmp_path: Path) -> None:
    text = gen(tmp_path, HEADER, y="#define MW_Y 7\ntypedef int mw_y;\n")
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    assert "#define MW_A 16" in lines and "#define MW_B -3" in lines and "#define MW_Y 7" in lines
    assert "#define MW_C ..." in lines
    assert "static const double MW_D;" in lines
    assert "static const char *const MW_E;" in lines
    assert "typedef struct mw_open { double v[MW_A]; int n; } mw_open;" in lines
    assert "typedef struct mw_closed { ...;" in lines and "double secret;" not in text
    assert "int mw_use(const mw_open *o, mw_closed *c);" in lines
    assert 'extern "C"' not in text and "@param" not in text and "SPDX" not in text
    # the included header comes first, with a line marker per header
    assert text.index('# 1 "mwidth/y.h"') < text.index("typedef int mw_y;") < text.index('# 1 "mwidth/x.h"')
    # and cffi takes it
    FFI().cdef(text)
    # the line markers keep the header's own line numbers
    after = text.split('# 1 "mwidth/x.h"\n', 1)[1].split("\n")
    assert after[HEADER.split("\n").index("int mw_use(const mw_open *o, mw_closed *c);")].startswith("int mw_use")


@pytest.mark.parametrize("bad, line, what", [
    ("#define MW_F(x) ((x) + 1)\n", 5, "function-like macro MW_F"),
    ("#if MW_Z\nint mw_z(void);\n#endif\n", 5, "#if"),
    ("#undef MW_Q\n", 5, "#undef"),
    ("#define MW_G mw_nothing\n", 5, "mw_nothing"),
    ("#define MW_H 'c'\n", 5, "character"),
    ("#define MW_I\n", 5, "empty macro"),
    ("typedef struct mw_s {\n    int a;\n    /* private: */\n    int b;\n} mw_s;\n", 7, "private"),
    ("int mw_f(void); /* unterminated\n", 5, "unterminated comment"),
    ("#ifdef __cplusplus\nextern \"C\" {\n", 2, "#ifndef without #endif"),
])
def test_what_cannot_be_expressed_fails_naming_the_line(tmp_path: Path, bad: str, line: int, what: str) -> None:
    head = "/* SPDX-License-Identifier: BSD-3-Clause */\n#ifndef MWIDTH_X_H\n#define MWIDTH_X_H\n\n"
    with pytest.raises(cdefgen.CdefError) as e:
        gen(tmp_path, head + bad + "#endif\n")
    assert f"mwidth/x.h:{line}:" in str(e.value) and what in str(e.value), str(e.value)


def test_an_expression_macro_in_a_declaration_fails_naming_the_line(tmp_path: Path) -> None:
    with pytest.raises(cdefgen.CdefError) as e:
        gen(tmp_path, "#define MW_A 4\n#define MW_B (MW_A * 2)\n\ntypedef struct mw_s { double v[MW_B]; } mw_s;\n")
    assert "mwidth/x.h:4: MW_B" in str(e.value), str(e.value)
