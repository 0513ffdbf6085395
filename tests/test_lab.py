"""`make lab` in a real browser: a chapter opens as a notebook with its MyST rendered.

JupyterLab is started exactly as ``make lab`` starts it (``book/lab.py``'s command line),
on an ephemeral localhost port with a random token, with workspaces and user settings in
a temporary folder (so neither a student's saved layout nor this test leaks into the
other). Debian's Chromium, driven by Playwright, opens a chapter by its path, as a double
click in the file browser would, and we assert that

- it opened as a notebook (jupytext), not in the text editor: notebook cells, no raw
  MyST front matter;
- its theorems are rendered (jupyterlab-myst): a ``Theorem`` box with its title, its math
  typeset by KaTeX, and no raw ``{prf:theorem}`` fence left in the page.
"""
from __future__ import annotations

import importlib.util
import json
import os
import secrets
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = "/usr/bin/chromium"
LAUNCH_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync"]
CHAPTER = "chapters/06_geometry.md"          # the first chapter with theorems
THEOREM = "Levi-Civita connection"            # the title of its first theorem


def _lab_module():
    spec = importlib.util.spec_from_file_location("book_lab", ROOT / "book" / "lab.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """JupyterLab as `make lab` starts it; yield (base URL, token)."""
    tmp = tmp_path_factory.mktemp("lab")
    port, token = _free_port(), secrets.token_hex(16)
    cmd = _lab_module().lab_command([
        "--no-browser", "--ServerApp.ip=127.0.0.1", f"--ServerApp.port={port}",
        "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}",
        f"--LabApp.workspaces_dir={tmp / 'workspaces'}",
        f"--LabApp.user_settings_dir={tmp / 'user-settings'}",
        # opening a file checkpoints it; keep those out of the repository's chapters/
        f"--AsyncFileCheckpoints.checkpoint_dir={tmp / 'checkpoints'}",
        f"--FileCheckpoints.checkpoint_dir={tmp / 'checkpoints'}",
    ])
    env = dict(os.environ, JUPYTER_RUNTIME_DIR=str(tmp / "runtime"),
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    log = open(tmp / "lab.log", "w")
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=log, stderr=subprocess.STDOUT)
    base = f"http://127.0.0.1:{port}/"
    try:
        deadline = time.monotonic() + 180   # generous: CI builds the book alongside
        while True:
            try:
                with urllib.request.urlopen(f"{base}api/status?token={token}", timeout=5) as r:
                    if r.status == 200:
                        break
            except OSError:
                pass
            if proc.poll() is not None or time.monotonic() > deadline:
                log.flush()
                pytest.fail(f"JupyterLab did not start (exit {proc.poll()}):\n"
                            f"{(tmp / 'lab.log').read_text()[-3000:]}")
            time.sleep(0.5)
        yield base, token
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        log.close()


def test_lab_settings_open_markdown_as_notebooks(lab):
    """The server hands JupyterLab our default viewers: Markdown and MyST open in jupytext."""
    base, token = lab
    url = f"{base}lab/api/settings/@jupyterlab/docmanager-extension:plugin?token={token}"
    with urllib.request.urlopen(url, timeout=30) as r:
        schema = json.load(r)["schema"]
    viewers = schema["properties"]["defaultViewers"]["default"]
    assert viewers.get("markdown") == "Jupytext Notebook", viewers
    assert viewers.get("myst") == "Jupytext Notebook", viewers


def test_chapter_is_served_as_a_notebook(lab):
    """jupytext's contents manager reads the MyST chapter as a notebook with code cells."""
    base, token = lab
    url = f"{base}api/contents/{CHAPTER}?type=notebook&content=1&token={token}"
    with urllib.request.urlopen(url, timeout=60) as r:
        nb = json.load(r)
    assert nb["type"] == "notebook"
    kinds = [c["cell_type"] for c in nb["content"]["cells"]]
    assert "code" in kinds and "markdown" in kinds


def test_chapter_opens_with_rendered_theorems(lab):
    """In Chromium, the chapter opens as a notebook and its theorems are MyST-rendered."""
    if not Path(CHROMIUM).exists():
        pytest.fail("Chromium is missing: `make browser` installs Debian's chromium package")
    from playwright.sync_api import sync_playwright

    base, token = lab
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            errors: list[str] = []
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(f"{base}lab/tree/{CHAPTER}?token={token}", wait_until="load",
                      timeout=120_000)
            page.wait_for_selector(".jp-NotebookPanel .jp-MarkdownCell .myst", timeout=180_000)
            title = page.wait_for_selector(f"aside.myst-proof .myst-proof-title >> text={THEOREM}",
                                           state="attached", timeout=120_000)
            box = title.evaluate("e => e.closest('aside.myst-proof').textContent")
            katex = title.evaluate(
                "e => e.closest('aside.myst-proof').querySelectorAll('.katex').length")
            n_theorems = page.evaluate(
                "() => [...document.querySelectorAll('aside.myst-proof .myst-proof-title')]"
                ".filter(t => t.textContent.startsWith('Theorem')).length")
            n_cells = page.evaluate("() => document.querySelectorAll('.jp-Notebook .jp-Cell').length")
            text = page.evaluate("() => document.querySelector('.jp-NotebookPanel').innerText")
            editors = page.evaluate("() => document.querySelectorAll('.jp-FileEditor').length")
        finally:
            browser.close()
    assert editors == 0, "the chapter opened in the text editor, not as a notebook"
    assert n_cells > 10, f"only {n_cells} notebook cells"
    assert box.startswith("Theorem"), box[:200]
    assert katex > 0, "the theorem's math is not typeset"
    assert n_theorems >= 1
    assert "{prf:theorem}" not in text and "kernelspec:" not in text, "raw MyST left in the page"
    assert not errors, errors[:5]


@pytest.mark.parametrize("page", ["chapters/exercises/ex01_rig.md", "chapters/11_lab_rig.md"])
def test_saving_from_jupyterlab_keeps_the_committed_source(tmp_path, page):
    """Open and save a page as JupyterLab does (jupytext's contents manager, the repository's
    chapters/jupytext.toml): the MyST source stays as committed, outputs go to the .ipynb."""
    import shutil

    from jupyter_server.services.contents.filemanager import FileContentsManager
    from jupytext.sync_contentsmanager import build_sync_jupytext_contents_manager_class

    src = ROOT / page
    shutil.copy(ROOT / "chapters" / "jupytext.toml", tmp_path / "jupytext.toml")
    (tmp_path / src.name).write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
    cm = build_sync_jupytext_contents_manager_class(FileContentsManager)(root_dir=str(tmp_path))
    model = cm.get(src.name, content=True, type="notebook")
    model["content"]["metadata"]["language_info"] = {"name": "python"}   # a kernel adds this
    code = next(c for c in model["content"]["cells"] if c["cell_type"] == "code")
    code["outputs"] = [{"output_type": "stream", "name": "stdout", "text": "output-marker-7f3\n"}]
    cm.save({"type": "notebook", "format": "json", "content": model["content"]}, src.name)
    saved = (tmp_path / src.name).read_text(encoding="utf-8")
    assert saved.split("\n---", 1)[0] == src.read_text(encoding="utf-8").split("\n---", 1)[0], \
        "saving rewrote the front matter"
    assert "output-marker-7f3" not in saved, "outputs must not go into the MyST source"
    paired = json.loads((tmp_path / src.with_suffix(".ipynb").name).read_text())
    assert any(c.get("outputs") for c in paired["cells"] if c["cell_type"] == "code")
