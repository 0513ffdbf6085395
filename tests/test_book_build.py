"""`make book` builds the whole book: execution on, warnings as errors, offline HTML.

The session fixture ``built_book`` (tests/conftest.py) runs ``book/build.py`` once; these
tests inspect what it produced.
"""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.book

ROOT = Path(__file__).resolve().parent.parent


def _build_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("book_build", ROOT / "book" / "build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_build_succeeds(built_book):
    """book/build.py (jupyter-book -W with execution) exits 0."""
    assert built_book.returncode == 0, f"book build failed:\n{built_book.log}"
    assert (built_book.html / "index.html").is_file()


def test_every_toc_page_rendered(built_book, book_page):
    """Each page of the table of contents has its HTML page."""
    assert built_book.returncode == 0, built_book.log
    page = built_book.html / f"{book_page}.html"
    assert page.is_file(), f"{book_page}.html missing from the build"
    text = page.read_text(encoding="utf-8")
    assert "<h1" in text, f"{book_page}.html has no title"


def test_notebook_pages_executed_and_downloadable(built_book, notebook_page):
    """Notebook pages show outputs and offer their .ipynb (without outputs) for download."""
    book_page = notebook_page
    html = (built_book.html / f"{book_page}.html").read_text(encoding="utf-8")
    assert "cell_output" in html, f"{book_page}: no executed output in the page"
    nb_path = built_book.html / "_sources" / f"{book_page}.ipynb"
    assert nb_path.is_file(), f"{book_page}: no downloadable notebook"
    assert re.search(rf'href="(\.\./)*_sources/{re.escape(book_page)}\.ipynb"', html), \
        f"{book_page}: the page offers no .ipynb download link"
    nb = json.loads(nb_path.read_text(encoding="utf-8"))
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code and all(not c.get("outputs") for c in code), \
        f"{book_page}: downloadable notebook must have no outputs"


def test_mathjax_is_vendored(built_book):
    """MathJax comes from the book's own _static folder, fonts included."""
    mj = built_book.html / "_static" / "mathjax"
    assert (mj / "tex-chtml.js").is_file()
    assert list((mj / "output" / "chtml" / "fonts").rglob("*.woff")), "MathJax fonts missing"
    intro = (built_book.html / "book" / "intro.html").read_text(encoding="utf-8")
    assert re.search(r'src="[./]*_static/mathjax/tex-chtml\.js', intro), \
        "pages do not load the vendored MathJax"


def test_no_remote_assets(built_book):
    """No page fetches a script, style sheet, font or image from the internet."""
    assert built_book.returncode == 0, built_book.log
    remote = _build_module().remote_assets(built_book.html)
    assert remote == [], f"remote assets in the built HTML: {remote[:20]}"


def test_remote_asset_scan_detects_cdn(tmp_path):
    """The offline scan flags CDN scripts, style sheets and CSS urls, not plain links."""
    (tmp_path / "_static").mkdir()
    (tmp_path / "p.html").write_text(
        '<script defer src="https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-chtml.js"></script>'
        '<link rel="stylesheet" href="//fonts.example/f.css">'
        '<link rel="canonical" href="https://example.org/p.html">'
        '<a href="https://example.org">paper</a><img src="_static/x.png">')
    (tmp_path / "_static" / "s.css").write_text("@font-face{src:url(https://f.example/a.woff)}")
    found = _build_module().remote_assets(tmp_path)
    assert len(found) == 3, found
    assert any("jsdelivr" in f for f in found) and any("fonts.example" in f for f in found)


def test_execution_cache_reused(built_book, notebook_page):
    """Every executed chapter, as it is now, has its outputs in the execution cache.

    jupyter-cache matches a notebook by the hash of its code cells, so a rebuild of
    unchanged chapters takes their outputs from the cache instead of executing them.
    """
    assert built_book.returncode == 0, built_book.log
    import jupytext
    from jupyter_cache import get_cache

    cache = get_cache(ROOT / "book" / "_build" / ".jupyter_cache")
    nb = jupytext.read(ROOT / f"{notebook_page}.md", fmt="md:myst")
    try:
        cache.match_cache_notebook(nb)
    except KeyError:
        pytest.fail(f"{notebook_page}: no cached outputs")
