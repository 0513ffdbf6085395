"""Offer each chapter of the book as a Jupyter notebook without outputs.

The chapters are MyST-markdown notebooks. At HTML time this extension converts the source
of every notebook page with jupytext (outputs empty, as students should run them
themselves), writes it next to the page sources as ``_sources/<page>.ipynb`` and tells
sphinx-book-theme about it, so the page's download menu gets an ``.ipynb`` entry.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any


def notebook_text(path: Path) -> str | None:
    """The .ipynb text of a MyST-markdown notebook, or None for a plain page.

    Parameters
    ----------
    path : Path
        A ``.md`` file; it is a notebook when its front matter has a ``jupytext`` or
        ``kernelspec`` entry.

    Returns
    -------
    str or None
        The notebook as JSON text with no outputs, or None when ``path`` is no notebook.
    """
    import jupytext

    text = path.read_text(encoding="utf-8")
    head = text.split("\n---", 1)[0] if text.startswith("---") else ""
    if "kernelspec" not in head and "jupytext" not in head:
        return None
    nb = jupytext.reads(text, fmt="md:myst")
    for cell in nb.cells:
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
    return jupytext.writes(nb, fmt="ipynb")


def _add_notebook(app: Any, pagename: str, templatename: str, context: dict, doctree: Any) -> None:
    if app.builder.format != "html" or doctree is None:
        return
    src = Path(app.env.doc2path(pagename))
    if src.suffix != ".md":
        return
    text = notebook_text(src)
    if text is None:
        return
    target = Path(app.outdir, "_sources", pagename).with_suffix(".ipynb")
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(text, encoding="utf-8")
    context["ipynb_source"] = pagename + ".ipynb"


def setup(app: Any) -> dict:
    """Register the page hook before the theme builds its header buttons (priority 501)."""
    app.connect("html-page-context", _add_notebook, priority=499)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
