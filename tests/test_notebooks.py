"""Every chapter notebook executes top to bottom in a fresh kernel.

The chapters (and their exercise pages) are MyST-markdown notebooks. Each one is read with
jupytext and executed by nbclient in a new ``python3`` kernel whose working folder is the
notebook's own folder, as Jupyter Book does. A cell that raises fails the test with the
cell's traceback; the chapters end with cells that assert their step-by-step results
equal heli_lib's, so this also checks the book's derivations.

A notebook that ran cleanly is also stored in the book's execution cache
(``book/_build/.jupyter_cache``, the one ``book/_config.yml`` names), so that the book build
later in the same test run finds it there instead of executing it a second time. The cache
matches notebooks by a hash of their code, so a changed chapter is still re-executed.
"""
from __future__ import annotations

import fcntl
from pathlib import Path

import pytest

pytestmark = pytest.mark.book

ROOT = Path(__file__).resolve().parent.parent
CELL_TIMEOUT = 300  # seconds for one cell; a whole chapter is meant to run in < 2 min
BUILD = ROOT / "book" / "_build"


def _store_in_book_cache(path: Path, nb) -> None:
    """Add an executed notebook to the book's jupyter-cache, unless a build holds the lock."""
    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn

    BUILD.mkdir(parents=True, exist_ok=True)
    with open(BUILD / ".build.lock", "w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return  # a book build is running; it executes the chapter itself
        try:
            cache = get_cache(BUILD / ".jupyter_cache")
            cache.cache_notebook_bundle(CacheBundleIn(nb, str(path)), check_validity=False,
                                        overwrite=True)
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def chapter_notebooks() -> list[Path]:
    """MyST notebooks under chapters/ (front matter with a kernelspec)."""
    found = []
    for p in sorted((ROOT / "chapters").rglob("*.md")):
        if "_build" in p.parts or ".ipynb_checkpoints" in p.parts:
            continue
        head = p.read_text(encoding="utf-8").split("\n---", 1)[0]
        if "kernelspec" in head:
            found.append(p)
    return found


NOTEBOOKS = chapter_notebooks()


def test_chapters_exist():
    """The book has chapter notebooks to run at all."""
    assert NOTEBOOKS, "no MyST notebooks found under chapters/"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[str(p.relative_to(ROOT / "chapters")) for p in NOTEBOOKS])
def test_notebook_executes(path: Path):
    """The notebook runs without error in a fresh kernel."""
    import jupytext
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    nb = jupytext.read(path, fmt="md:myst")
    # record_timing=False keeps cell metadata as the book's own execution leaves it, so the
    # cached copy matches the book's notebook hash
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3", record_timing=False,
                            resources={"metadata": {"path": str(path.parent)}})
    try:
        client.execute()
    except CellExecutionError as exc:
        pytest.fail(f"{path.relative_to(ROOT)} failed:\n{exc}", pytrace=False)
    n_code = sum(c.cell_type == "code" for c in nb.cells)
    assert n_code > 0, f"{path.relative_to(ROOT)} has no code cells"
    assert all(c.get("execution_count") for c in nb.cells if c.cell_type == "code"), \
        "some code cells were not executed"
    _store_in_book_cache(path, nb)
