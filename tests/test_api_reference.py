"""The API reference of the book: one page per subpackage, generated from the docstrings,
linked from the chapters and the paper-to-code map.

The first tests need no build: the committed pages list every public module (a new module
cannot go undocumented), and the link resolver of ``book/_ext/api_links.py`` works. The
others inspect the HTML of the session's book build (``-W``: a broken docstring fails it).
"""
from __future__ import annotations

import doctest
import importlib.util
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _load(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def api_pages():
    return _load("book_api_pages", ROOT / "book" / "api_pages.py")


def test_every_public_module_has_its_api_page_entry(api_pages):
    """The committed pages are what book/api_pages.py writes: every module, none stale."""
    pages = api_pages.pages()
    documented = [m for mods in pages.values() for m in mods]
    assert sorted(documented) == api_pages.public_modules()
    assert len(set(documented)) == len(documented), "a module on two pages"
    for name, mods in pages.items():
        path = ROOT / "book" / "api" / f"{name}.md"
        assert path.is_file(), f"no API page for {mods[0]}: run python book/api_pages.py"
        assert path.read_text(encoding="utf-8") == api_pages.page_text(name, mods), \
            f"{path.name} is stale: run python book/api_pages.py"


def test_one_page_per_subpackage_and_all_in_the_toc(api_pages):
    toc = (ROOT / "book" / "_toc.yml").read_text()
    subs = {m.split(".")[1] for m in api_pages.public_modules()
            if m.count(".") == 1 and api_pages.is_package(m)}
    assert subs >= {"control", "sim", "rig", "symbolic", "flatness", "params", "exercises"}
    for name in subs | {"heli_lib", "index"}:
        assert f"file: book/api/{name}\n" in toc, f"book/api/{name} is not in the toc"


def test_link_resolver_examples():
    sys.path.insert(0, str(ROOT / "book" / "_ext"))
    try:
        mod = _load("api_links", ROOT / "book" / "_ext" / "api_links.py")
    finally:
        sys.path.pop(0)
    res = doctest.testmod(mod)
    assert res.attempted >= 3 and res.failed == 0


def test_module_section_headings_become_rubrics():
    sys.path.insert(0, str(ROOT / "book" / "_ext"))
    try:
        mod = _load("api_links", ROOT / "book" / "_ext" / "api_links.py")
    finally:
        sys.path.pop(0)
    lines = ["Summary.", "", "Examples", "--------", ">>> 1", "1"]
    mod.rubric_sections(None, "module", "m", None, None, lines)
    assert lines == ["Summary.", "", ".. rubric:: Examples", "", ">>> 1", "1"]
    fn = ["Examples", "--------"]
    mod.rubric_sections(None, "function", "f", None, None, fn)
    assert fn == ["Examples", "--------"], "numpydoc handles functions itself"


# -- the built HTML ------------------------------------------------------------------------

def _html(built_book, page: str) -> str:
    assert built_book.returncode == 0, built_book.log
    return (built_book.html / page).read_text(encoding="utf-8")


@pytest.mark.book
@pytest.mark.parametrize("page", ["heli_lib", "params", "symbolic", "generated", "flatness",
                                  "control", "sim", "rig", "exercises", "cli"])
def test_api_page_documents_its_modules(built_book, api_pages, page):
    html = _html(built_book, f"book/api/{page}.html")
    for module in api_pages.pages()[page]:
        assert f'id="module-{module}"' in html, f"{module} missing on api/{page}.html"
    if page not in ("cli", "generated"):
        n = len(re.findall(r'<dl class="py (function|class|method)', html))
        assert n >= 3, f"api/{page}.html documents only {n} functions and classes"
    assert "rubric" in html or page in ("cli", "generated")


@pytest.mark.book
def test_numpydoc_renders_parameters_and_examples(built_book):
    html = _html(built_book, "book/api/heli_lib.html")
    start = html.find('id="heli_lib.plots.plot_run"')
    assert start > 0, "plots.plot_run is not documented"
    end = html.find('<dt class="sig sig-object py"', start + 1)
    body = html[start:end]
    assert 'class="field-list' in body and "Parameters" in body and "Returns" in body
    assert "out_png" in body and "matplotlib.figure.Figure" in body
    se3 = re.search(r'id="heli_lib\.se3\.adjoint">(.*?)</dd>', html, re.S)
    assert se3 and "doctest" in se3.group(1), "the worked example of se3.adjoint is not shown"


@pytest.mark.book
def test_paper_map_links_to_the_api(built_book):
    html = _html(built_book, "book/paper_map.html")
    links = re.findall(r'<a class="api-link reference internal" href="([^"]+)"', html)
    assert len(links) >= 50, f"only {len(links)} API links in the paper-to-code map"
    assert any(h.startswith("api/heli_lib.html#heli_lib.se3.adjoint") for h in links), links[:5]
    assert any("api/flatness.html#" in h for h in links), "re-exported names not linked"


@pytest.mark.book
def test_chapters_link_to_the_api(built_book):
    """Every chapter links to the API reference (at least its closing "heli_lib on this page")."""
    toc = _load("book_notebooks", ROOT / "book" / "notebooks.py").toc_docnames()
    chapters = [d for d in toc if d.startswith("chapters/") and "/exercises/" not in d]
    assert len(chapters) >= 11
    unlinked = [d for d in chapters if not re.search(
        r'class="api-link reference internal" href="(\.\./)+book/api/', _html(built_book, f"{d}.html"))]
    assert not unlinked, f"chapters without a link to the API reference: {unlinked}"
