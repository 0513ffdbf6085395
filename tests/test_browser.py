"""The rendered book in a real browser: headless Chromium, offline, every page.

The built HTML is served from localhost by ``http.server`` in a thread. Each page of the
table of contents (and the index) is loaded in Debian's Chromium driven by Playwright,
and we assert that

- the page logs no console error and throws no JavaScript error,
- MathJax typeset all math (no raw ``$$``, ``\\(`` or ``\\[`` left in the text, and pages
  with math hold MathJax output),
- every image loaded (``naturalWidth > 0``),
- every internal link resolves (the target file exists and its ``#fragment`` is an id),
- no request leaves localhost (every request is routed; remote ones are aborted and
  recorded).

A screenshot of every page goes to ``book/_build/screenshots/``.
"""
from __future__ import annotations

import contextlib
import functools
import http.server
import re
import shutil
import threading
import urllib.parse
from html.parser import HTMLParser
from pathlib import Path

import pytest

pytestmark = pytest.mark.browser

ROOT = Path(__file__).resolve().parent.parent
# Debian's and Fedora's package name the program chromium, Ubuntu's chromium-browser
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser") or "/usr/bin/chromium"
SHOTS = ROOT / "book" / "_build" / "screenshots"
LAUNCH_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
               "--disable-background-networking", "--disable-component-update", "--disable-sync"]

# Text left in the page that shows math MathJax did not typeset; code blocks are skipped.
_RAW_MATH_JS = r"""() => {
  const root = document.querySelector('main') || document.body;
  const clone = root.cloneNode(true);
  clone.querySelectorAll('pre, code, script, style, mjx-container, textarea, .highlight')
       .forEach(e => e.remove());
  return clone.textContent;
}"""

_IMAGES_JS = r"""async () => {
  const imgs = Array.from(document.images);
  imgs.forEach(i => { i.loading = 'eager'; });
  await Promise.all(imgs.map(i => i.complete ? null :
      new Promise(r => { i.addEventListener('load', r); i.addEventListener('error', r);
                         setTimeout(r, 5000); })));
  return imgs.map(i => ({src: i.currentSrc || i.src, w: i.naturalWidth}));
}"""

_MATHJAX_DONE_JS = r"""async () => {
  if (!window.MathJax) return 'none';
  if (MathJax.startup && MathJax.startup.promise) { await MathJax.startup.promise; }
  if (MathJax.typesetPromise) { await MathJax.typesetPromise(); }
  return 'done';
}"""


class _Ids(HTMLParser):
    """Collect every ``id`` and ``name`` of an HTML file (link targets)."""

    def __init__(self) -> None:
        super().__init__()
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        for k, v in attrs:
            if k in ("id", "name") and v:
                self.ids.add(v)


@functools.lru_cache(maxsize=None)
def _ids_of(path: Path) -> frozenset[str]:
    p = _Ids()
    p.feed(path.read_text(encoding="utf-8", errors="replace"))
    return frozenset(p.ids)


class _Quiet(http.server.SimpleHTTPRequestHandler):
    def log_message(self, *args):  # keep pytest output clean
        pass


@contextlib.contextmanager
def _serve(directory: Path):
    """Serve ``directory`` on an ephemeral localhost port in a thread; yield the base URL."""
    handler = functools.partial(_Quiet, directory=str(directory))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    finally:
        httpd.shutdown()
        httpd.server_close()
        thread.join(timeout=5)


@pytest.fixture(scope="module")
def server(built_book):
    """Serve the built HTML on localhost; yield the base URL."""
    if built_book.returncode != 0:
        pytest.fail(f"book build failed (exit {built_book.returncode}):\n{built_book.log}")
    with _serve(built_book.html) as url:
        yield url


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium for the module (Debian's package, driven by Playwright)."""
    if not Path(CHROMIUM).exists():
        pytest.fail("Chromium is missing: `make browser` installs it or says how")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=LAUNCH_ARGS)
        try:
            yield b
        finally:
            b.close()


def _check_page(browser, server: str, html_root: Path, rel: str, shots: Path = SHOTS) -> None:
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    ctx = browser.new_context(viewport={"width": 1280, "height": 900})
    page = ctx.new_page()
    errors: list[str] = []
    remote: list[str] = []

    def route(r):
        host = urllib.parse.urlsplit(r.request.url).hostname or ""
        if r.request.url.startswith(("data:", "blob:", "about:")) or host in ("127.0.0.1", "localhost"):
            r.continue_()
        else:
            remote.append(r.request.url)
            r.abort()

    ctx.route("**/*", route)
    page.on("console", lambda m: errors.append(f"console.{m.type}: {m.text}")
            if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"pageerror: {e}"))
    page.on("requestfailed", lambda r: errors.append(f"request failed: {r.url}")
            if urllib.parse.urlsplit(r.url).hostname in ("127.0.0.1", "localhost") else None)
    try:
        resp = page.goto(server + rel, wait_until="load")
        assert resp is not None and resp.ok, f"{rel}: HTTP {resp.status if resp else 'none'}"
        try:  # an animation (to_jshtml) may keep swapping data: images; don't wait forever
            page.wait_for_load_state("networkidle", timeout=10_000)
        except PlaywrightTimeout:
            pass
        mj = page.evaluate(_MATHJAX_DONE_JS)
        images = page.evaluate(_IMAGES_JS)
        text = page.evaluate(_RAW_MATH_JS)
        n_math = page.evaluate("() => document.querySelectorAll('mjx-container').length")
        n_src_math = page.evaluate("() => document.querySelectorAll('.math').length")
        links = page.evaluate("() => Array.from(document.querySelectorAll('a[href]'))"
                              ".map(a => a.href)")
        final_url = page.url
        shots.mkdir(parents=True, exist_ok=True)
        page.screenshot(path=str(shots / (rel.replace("/", "__").removesuffix(".html") + ".png")))
    finally:
        ctx.close()

    assert not remote, f"{rel}: requests left localhost: {remote[:10]}"
    assert not errors, f"{rel}: browser errors: {errors[:10]}"
    for pattern in (r"\$\$", r"\\\(", r"\\\[", r"\\begin\{"):
        m = re.search(pattern, text)
        assert m is None, (f"{rel}: raw math left untypeset: "
                           f"...{text[max(0, m.start() - 80):m.end() + 80]!r}...")
    if n_src_math:
        assert mj == "done" and n_math > 0, f"{rel}: {n_src_math} math nodes but MathJax ({mj}) typeset {n_math}"
    broken = [i["src"][:120] for i in images if not i["w"]]
    assert not broken, f"{rel}: images not loaded: {broken}"

    bad: list[str] = []
    for href in links:
        u = urllib.parse.urlsplit(urllib.parse.urljoin(final_url, href))
        if u.scheme not in ("http", "https") or u.hostname not in ("127.0.0.1", "localhost"):
            continue
        target = html_root / urllib.parse.unquote(u.path).lstrip("/")
        if target.is_dir():
            target = target / "index.html"
        if not target.is_file():
            bad.append(f"{href} (no file)")
        elif u.fragment and target.suffix == ".html" and \
                urllib.parse.unquote(u.fragment) not in _ids_of(target):
            bad.append(f"{href} (no anchor)")
    assert not bad, f"{rel}: internal links that do not resolve: {bad[:10]}"


def test_index_page(browser, server, built_book):
    """The start page loads offline, without errors (it redirects to the front matter)."""
    _check_page(browser, server, built_book.html, "index.html")


def test_book_page(browser, server, built_book, book_page):
    """Every page of the table of contents passes all browser checks."""
    _check_page(browser, server, built_book.html, book_page + ".html")


_BAD_PAGES = {
    "raw_math.html": ('<main><p class="math">\\(x^2\\)</p></main>', "raw math left untypeset"),
    "remote.html": ('<main><img src="https://cdn.example.invalid/logo.png"></main>', "requests left localhost"),
    "broken_img.html": ('<main><img src="missing.png"></main>', "browser errors"),
    "broken_link.html": ('<main><a href="nowhere.html">x</a><a href="ok.html#nope">y</a></main>',
                         "internal links that do not resolve"),
    "js_error.html": ("<main><script>undefinedFunction()</script></main>", "browser errors"),
}


@pytest.mark.parametrize("name", sorted(_BAD_PAGES))
def test_checks_catch_broken_pages(browser, tmp_path, name):
    """Each check fails on a page that breaks it (the checks can fail at all)."""
    (tmp_path / "ok.html").write_text("<main><p id='here'>fine</p></main>")
    body, message = _BAD_PAGES[name]
    (tmp_path / name).write_text(f"<!doctype html><html><body>{body}</body></html>")
    with _serve(tmp_path) as url:
        _check_page(browser, url, tmp_path, "ok.html", shots=tmp_path)   # a clean page passes
        with pytest.raises(AssertionError, match=message):
            _check_page(browser, url, tmp_path, name, shots=tmp_path)
