# SPDX-License-Identifier: BSD-3-Clause
"""The paper's figures regenerated from the library, one module per figure
(``figNN.py`` defines ``FIGURE = NN``, ``TITLE`` and ``render(path) -> None``).
A figure that also defines ``data_json() -> dict`` has its numbers written as
JSON beside the image (``render``), and its ``render(path, data)`` draws them."""
from __future__ import annotations

import importlib
import json
import math
import os
import pkgutil
import tempfile
from types import ModuleType
from typing import Any, Callable, Optional


def available() -> dict[str, ModuleType]:
    """Figure id (e.g. '11', '3-4') -> its module."""
    out = {}
    for m in pkgutil.iter_modules(__path__):
        if m.name.startswith("fig"):
            mod = importlib.import_module(f"{__name__}.{m.name}")
            out[str(mod.FIGURE)] = mod
    return out


def data_path(path: str) -> str:
    """Where a figure's JSON data go: the image's path with .json."""
    return os.path.splitext(path)[0] + ".json"


def _nulls(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _nulls(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_nulls(x) for x in v]
    return None if isinstance(v, float) and not math.isfinite(v) else v


def render(fig: str, path: str) -> Optional[str]:
    """Draws figure ``fig`` into ``path``; returns the path of its JSON data
    (``data_path``) for a figure that has them, else None."""
    figs = available()
    if fig not in figs:
        raise ValueError(f"figure must be one of {', '.join(sorted(figs, key=_key))}, got {fig!r}")
    mod = figs[fig]
    if not hasattr(mod, "data_json"):
        write_through(path, mod.render)
        return None
    d = mod.data_json()
    write_through(path, lambda p: mod.render(p, d))
    out = data_path(path)
    text = json.dumps(_nulls(d), indent=1) + "\n"

    def dump(p: str) -> None:
        with open(p, "w", encoding="utf-8") as fh:
            fh.write(text)
    write_through(out, dump)
    return out


def write_through(path: str, draw: Callable[[str], None]) -> None:
    """draw(tmp) into a private temporary file of path's type, then copy it to
    path with an explicit flush: a failed write (a full disk, /dev/full) is an
    OSError here, where matplotlib's own writer may lose it."""
    with tempfile.TemporaryDirectory() as d:
        tmp = os.path.join(d, "figure" + os.path.splitext(path)[1])
        draw(tmp)
        with open(tmp, "rb") as src:
            data = src.read()
    with open(path, "wb") as dst:
        dst.write(data)
        dst.flush()


def _key(s: str) -> tuple:
    head = s.split("-")[0]
    return (int(head) if head.isdigit() else 999, s)


class PlottingUnavailable(RuntimeError):
    """matplotlib is not installed (it is the optional extra mwidth[plot])."""


def require_matplotlib() -> None:
    """PlottingUnavailable unless matplotlib can be imported: plotting is optional,
    and only plotting imports it."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise PlottingUnavailable("plotting needs matplotlib: install mwidth[plot] "
                                  "(pip install 'mwidth[plot]')") from None


def pyplot():
    """matplotlib with a file-only backend (no display needed)."""
    require_matplotlib()
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt
