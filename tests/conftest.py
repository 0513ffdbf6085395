"""Shared fixtures of the book tests: one book build per test session.

The build test (tests/test_book_build.py) and the browser test (tests/test_browser.py) both
need the rendered HTML. ``built_book`` runs ``book/build.py`` once per pytest run, also
under pytest-xdist: the first worker that asks builds while holding a file lock, the
others wait for it and reuse the result (they share ``PYTEST_XDIST_TESTRUNUID``).
"""
from __future__ import annotations

import fcntl
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "book" / "_build"
HTML = BUILD / "html"


@dataclass(frozen=True)
class BuiltBook:
    """Result of the session's book build.

    Attributes
    ----------
    html : Path
        The HTML output folder.
    returncode : int
        Exit code of ``book/build.py`` (0 on success).
    seconds : float
        Wall time of the build in this session (0 when another worker built it).
    log : str
        The last part of the build output, for failure messages.
    """

    html: Path
    returncode: int
    seconds: float
    log: str


def _run_id() -> str:
    return os.environ.get("PYTEST_XDIST_TESTRUNUID") or f"pid{os.getpid()}"


@pytest.fixture(scope="session")
def built_book() -> BuiltBook:
    """Build the book once per test run (``python book/build.py``) and return the result."""
    BUILD.mkdir(parents=True, exist_ok=True)
    marker = BUILD / ".built_by_test_run"
    logfile = BUILD / "build.log"
    with open(BUILD / ".build.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            if marker.is_file():
                run, code, secs = marker.read_text().split()
                if run == _run_id():
                    return BuiltBook(HTML, int(code), 0.0, logfile.read_text()[-6000:])
            t0 = time.perf_counter()
            res = subprocess.run([sys.executable, str(ROOT / "book" / "build.py")], cwd=ROOT,
                                 capture_output=True, text=True)
            secs = time.perf_counter() - t0
            log = res.stdout + "\n" + res.stderr
            logfile.write_text(log)
            marker.write_text(f"{_run_id()} {res.returncode} {secs:.1f}\n")
            return BuiltBook(HTML, res.returncode, secs, log[-6000:])
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def _book_notebooks():
    """book/notebooks.py, which reads the table of contents for `make notebooks` too."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("book_notebooks", ROOT / "book" / "notebooks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


toc_docnames = _book_notebooks().toc_docnames


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Run the tests that need the built book last.

    The notebook tests then execute the chapters first (on all workers) and leave them in
    the book's execution cache, and the build reuses them instead of executing again.
    """
    needs_book = [it for it in items if "built_book" in getattr(it, "fixturenames", ())]
    if needs_book:
        rest = [it for it in items if "built_book" not in getattr(it, "fixturenames", ())]
        items[:] = rest + needs_book


def is_notebook_page(docname: str) -> bool:
    """True for a page whose source is a MyST notebook (it has a kernelspec)."""
    src = ROOT / f"{docname}.md"
    return src.is_file() and "kernelspec" in src.read_text(encoding="utf-8").split("\n---", 1)[0]


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """Parametrize ``book_page`` with every page of the table of contents, and
    ``notebook_page`` with those of them that are notebooks."""
    if "book_page" in metafunc.fixturenames:
        pages = toc_docnames()
        metafunc.parametrize("book_page", pages, ids=pages)
    if "notebook_page" in metafunc.fixturenames:
        pages = [p for p in toc_docnames() if is_notebook_page(p)]
        metafunc.parametrize("notebook_page", pages, ids=pages)
