# SPDX-License-Identifier: BSD-3-Clause
"""The docstrings of the public API are numpydoc docstrings whose examples run.

Every name of ``mwidth.__all__`` that is a function or a class, and every
public method and property a class defines itself, is validated with
``numpydoc.validate.validate`` for the checks of ``CHECKS``; the failures are
listed in the assert message. The ``Examples`` of those docstrings are run as
doctests (``doctest.DocTestFinder`` over each object, with ``mwidth`` and
``np`` in the namespace, as numpydoc's examples assume).

Nothing is exempted silently: ``NOT_CALLABLE`` lists the names of
``__all__`` that are data or a module (not validated as callables),
``DEPRECATED`` the aliases of one release whose docstring is the summary
naming what to call instead (the summary checks only), each with the reason.
"""
from __future__ import annotations

import doctest
import inspect
import warnings

import numpy as np
import pytest

numpydoc_validate = pytest.importorskip(
    "numpydoc.validate", reason="numpydoc is not installed in this venv (python/requirements-test.txt)")

import mwidth  # noqa: E402

#: the numpydoc checks every documented callable passes
CHECKS = {
    "GL08",                          # the object has a docstring
    "SS01", "SS02", "SS03",          # a summary, starting with a capital, ending with a period
    "SS04", "SS06",                  # no leading whitespace; on one line
    "PR01", "PR02",                  # every parameter documented, none unknown
    "PR04", "PR07",                  # each parameter with a type and a description
    "RT01", "RT03",                  # a Returns section where the callable returns, described
    "EX01",                          # an Examples section
}

#: the summary checks only, for the deprecated aliases: their summary says
#: what to call instead ("Deprecated: ...", written by
#: controller.deprecated_alias for the functions), and nothing more is asked
SUMMARY_ONLY = {"GL08", "SS01", "SS02", "SS03", "SS04"}

#: names of __all__ that are not callables, with the reason they are not validated
NOT_CALLABLE = {
    "__version__": "a str (the package version), documented in python_api.rst",
    "DEFAULTS": "a dict of the daemon's defaults, documented by its #: comment and python_api.rst",
    "monitor": "a module: its module docstring is validated (summary checks) below; its members "
               "(monitor.__all__, not mwidth.__all__) are documented with monitor.py, which "
               "another branch is rewriting",
}

#: deprecated aliases of one release (see SUMMARY_ONLY)
DEPRECATED = {
    "RendererLimitCycle", "renderer_bounds", "renderer_passivity", "renderer_noise",
    "renderer_impedance", "effective_mass_damping", "renderer_response", "renderer_radius",
    "renderer_limit_cycle",
}

def _members(cls: type) -> list[str]:
    """The public methods and properties ``cls`` defines itself (a classmethod
    and the Filter.sos descriptor included; dataclass fields are not)."""
    out = []
    for name, attr in vars(cls).items():
        if name.startswith("_"):
            continue
        if isinstance(attr, (property, classmethod, staticmethod)) or inspect.isfunction(attr) \
                or hasattr(attr, "__get__") and callable(getattr(cls, name, None)):
            out.append(name)
    return out


def _targets() -> list[tuple[str, set[str]]]:
    """(import path, checks) of every validated object."""
    out: list[tuple[str, set[str]]] = []
    for name in mwidth.__all__:
        if name in NOT_CALLABLE:
            continue
        obj = getattr(mwidth, name)
        checks = SUMMARY_ONLY if name in DEPRECATED else CHECKS
        out.append((f"mwidth.{name}", checks))
        if isinstance(obj, type):
            out += [(f"mwidth.{name}.{m}", checks) for m in _members(obj)]
    return out


def _load(path: str) -> object:
    """The object of an import path, by attribute: ``mwidth.identify`` is the
    function (numpydoc's own loader would import the module of that name)."""
    obj: object = mwidth
    for p in path.split(".")[1:]:
        obj = getattr(obj, p)
    return obj


def test_the_exemptions_are_names_of_all() -> None:
    assert set(NOT_CALLABLE) <= set(mwidth.__all__)
    assert DEPRECATED <= set(mwidth.__all__)
    for name in mwidth.__all__:
        if name not in NOT_CALLABLE:
            assert callable(getattr(mwidth, name)), name


def test_numpydoc_validation() -> None:
    targets = _targets()
    assert len(targets) > 100          # the whole API with its methods, not an empty list
    failures = []
    for path, checks in targets:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = numpydoc_validate.validate(numpydoc_validate.get_doc_object(_load(path)))
        for code, msg in res["errors"]:
            if code in checks:
                failures.append(f"{path}: {code} {msg}")
    assert not failures, f"{len(failures)} numpydoc errors:\n" + "\n".join(failures)


def test_deprecated_summaries_name_the_replacement() -> None:
    for name in sorted(DEPRECATED):
        summary = numpydoc_validate.get_doc_object(getattr(mwidth, name))["Summary"]
        assert summary and summary[0].startswith("Deprecated: "), (name, summary)


def test_monitor_module_summary() -> None:
    res = numpydoc_validate.validate("mwidth.monitor")
    bad = [f"{c} {m}" for c, m in res["errors"] if c in SUMMARY_ONLY]
    assert not bad, bad


def _resolve(path: str) -> object:
    """The function (a property's getter, a decorated function's own: its
    line numbers) or class named by an import path."""
    parts = path.split(".")[1:]
    obj: object = mwidth
    for p in parts:
        static = inspect.getattr_static(obj, p)
        obj = static.fget if isinstance(static, property) else getattr(obj, p)
    return inspect.unwrap(getattr(obj, "__func__", obj))


def _doctests() -> list[doctest.DocTest]:
    finder = doctest.DocTestFinder(recurse=False)
    tests: list[doctest.DocTest] = []
    seen: set[int] = set()
    for path, _ in _targets():
        obj = _resolve(path)
        if id(obj) in seen:
            continue
        seen.add(id(obj))
        for t in finder.find(obj, path, globs={"mwidth": mwidth, "np": np}):
            if t.examples:
                t.name = path
                tests.append(t)
    return tests


def test_the_examples_run() -> None:
    tests = _doctests()
    assert len(tests) > 100
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    failed = []
    for t in tests:
        out: list[str] = []
        with warnings.catch_warnings():
            warnings.simplefilter("error", DeprecationWarning)   # an example calls no deprecated form
            r = runner.run(t, out=out.append, clear_globs=True)
        if r.failed:
            failed.append("".join(out))
    assert not failed, f"{len(failed)} docstrings whose examples fail:\n" + "\n".join(failed)
