"""Vendor MathJax before Sphinx copies static files, so any build of the book is offline.

``book/build.py`` (``make book``) vendors MathJax itself; this hook makes the plain
``jupyter-book build . --config book/_config.yml --toc book/_toc.yml --path-output book``
work the same way on a fresh clone: at ``config-inited`` (before Sphinx checks that the
``html_static_path`` entries exist) it unpacks the pinned MathJax
into ``book/_build/vendor/mathjax`` (the ``html_static_path`` entry of the config) unless
it is already there.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

_BUILD_PY = Path(__file__).resolve().parent.parent / "build.py"


def _vendor(app: Any, config: Any) -> None:
    spec = importlib.util.spec_from_file_location("heli_book_build", _BUILD_PY)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.vendor_mathjax()


def setup(app: Any) -> dict:
    """Register the hook."""
    app.connect("config-inited", _vendor, priority=100)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
