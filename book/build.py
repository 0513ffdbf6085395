"""Build the heli-book HTML (what ``make book`` runs).

Steps
-----
1. Vendor MathJax 3 for offline use: ``npm pack mathjax@<pinned>`` into a cache folder
   (``book/_build/.cache/npm``, git-ignored), unpack its ``es5/`` folder into
   ``book/_build/vendor/mathjax``, which ``book/_config.yml`` lists in ``html_static_path``
   and points ``mathjax_path`` at. No page of the book loads anything from a CDN.
2. Run Jupyter Book from the repository root with warnings as errors and notebook
   execution through the jupyter-cache (rebuilds re-execute only changed chapters)::

       jupyter-book build . --config book/_config.yml --toc book/_toc.yml --path-output book \
           --all -W --keep-going

3. Scan the built HTML for references to remote assets (scripts, style sheets, fonts,
   images, frames) and fail if any is found: lab computers are often offline.

Examples
--------
From the repository root::

    python book/build.py            # build (reusing the execution cache)
    python book/build.py --check    # only scan an existing build for remote assets
"""
from __future__ import annotations

import argparse
import io
import re
import shutil
import subprocess
import sys
import tarfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUILD = ROOT / "book" / "_build"
HTML = BUILD / "html"
CACHE = BUILD / ".cache" / "npm"
VENDOR = BUILD / "vendor"
MATHJAX_VERSION = "3.2.2"

# Attributes through which a browser fetches something by itself while loading a page.
# (Plain <a href> links are navigation, not loads, and are allowed to point outside.)
_FETCHING = re.compile(
    r"""<(script|img|iframe|source|audio|video|embed)\b[^>]*?\bsrc=["']([^"']+)["']"""
    r"""|<link\b[^>]*?\bhref=["']([^"']+)["'][^>]*>""",
    re.IGNORECASE,
)
_CSS_URL = re.compile(r"""url\(\s*["']?(https?:)?//[^)"']+""", re.IGNORECASE)
_CSS_IMPORT = re.compile(r"""@import\s+(url\()?\s*["']?https?://""", re.IGNORECASE)


def _log(msg: str) -> None:
    print(f"[book] {msg}", flush=True)


def mathjax_tarball(version: str = MATHJAX_VERSION, cache: Path = CACHE) -> Path:
    """Return the npm tarball of MathJax ``version``, packing it into ``cache`` once.

    Parameters
    ----------
    version : str
        An exact 3.x version of the npm package ``mathjax``.
    cache : Path
        Folder that keeps the tarball between builds.

    Returns
    -------
    Path
        The ``mathjax-<version>.tgz`` file.

    Raises
    ------
    RuntimeError
        When npm is missing or cannot fetch the package.
    """
    tgz = cache / f"mathjax-{version}.tgz"
    if tgz.is_file() and tgz.stat().st_size > 0:
        return tgz
    npm = shutil.which("npm")
    if npm is None:
        raise RuntimeError("book/build.py: npm not found; it is needed once to fetch "
                           f"mathjax@{version} (install Node.js/npm, e.g. apt-get install npm)")
    cache.mkdir(parents=True, exist_ok=True)
    _log(f"fetching mathjax@{version} with npm pack")
    res = subprocess.run([npm, "pack", f"mathjax@{version}", "--silent"], cwd=cache,
                         capture_output=True, text=True)
    if res.returncode != 0 or not tgz.is_file():
        raise RuntimeError(f"book/build.py: `npm pack mathjax@{version}` failed "
                           f"(exit {res.returncode}): {res.stderr.strip()[-500:]}")
    return tgz


def vendor_mathjax(version: str = MATHJAX_VERSION, dest: Path = VENDOR / "mathjax") -> Path:
    """Unpack MathJax's ``es5/`` folder (scripts, fonts, extensions) into ``dest``.

    Parameters
    ----------
    version : str
        Pinned MathJax version.
    dest : Path
        Target folder; it is copied to ``_static/mathjax`` of the HTML output.

    Returns
    -------
    Path
        ``dest``, which then holds ``tex-chtml.js``.
    """
    stamp = dest / ".version"
    if stamp.is_file() and stamp.read_text().strip() == version and (dest / "tex-chtml.js").is_file():
        return dest
    tgz = mathjax_tarball(version)
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    prefix = "package/es5/"
    with tarfile.open(tgz, "r:gz") as tar:
        for member in tar.getmembers():
            if not member.isfile() or not member.name.startswith(prefix):
                continue
            rel = member.name[len(prefix):]
            out = dest / rel
            out.parent.mkdir(parents=True, exist_ok=True)
            with tar.extractfile(member) as fsrc:
                out.write_bytes(fsrc.read())
        lic = tar.extractfile("package/LICENSE")
        if lic is not None:
            (dest / "LICENSE").write_bytes(lic.read())
    stamp.write_text(version + "\n")
    _log(f"vendored MathJax {version} into {dest.relative_to(ROOT)}")
    return dest


def remote_assets(html_dir: Path = HTML) -> list[str]:
    """List remote assets that a browser would fetch while showing the built book.

    Parameters
    ----------
    html_dir : Path
        The HTML output folder.

    Returns
    -------
    list of str
        ``"<file>: <url>"`` for each ``src``/``<link href>`` with an ``http(s)://`` or
        protocol-relative URL, and each remote ``url(...)``/``@import`` in a style sheet.

    Examples
    --------
    >>> import tempfile
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "a.html").write_text('<script src="https://cdn.example/x.js"></script>'
    ...                               '<a href="https://example.org">ok</a>')
    >>> remote_assets(d)
    ['a.html: https://cdn.example/x.js']
    """
    found: list[str] = []
    for page in sorted(html_dir.rglob("*.html")):
        text = page.read_text(encoding="utf-8", errors="replace")
        for m in _FETCHING.finditer(text):
            url = m.group(2) or m.group(3) or ""
            tag = m.group(0).lower()
            if m.group(3) is not None and not re.search(
                    r"""rel=["'][^"']*(stylesheet|preload|icon|modulepreload|prefetch)""", tag):
                continue  # <link rel="canonical"> etc. are not fetched
            if re.match(r"(https?:)?//", url, re.IGNORECASE):
                found.append(f"{page.relative_to(html_dir)}: {url}")
    static = html_dir / "_static"
    for css in sorted(static.rglob("*.css")) if static.is_dir() else []:
        text = css.read_text(encoding="utf-8", errors="replace")
        for m in list(_CSS_URL.finditer(text)) + list(_CSS_IMPORT.finditer(text)):
            found.append(f"{css.relative_to(html_dir)}: {m.group(0)}")
    return found


def build(strict: bool = True) -> float:
    """Vendor MathJax and run Jupyter Book; return the build time in seconds.

    Parameters
    ----------
    strict : bool
        Pass ``-W`` (warnings are errors) and ``--keep-going`` (report them all).

    Raises
    ------
    SystemExit
        With Jupyter Book's exit code when the build fails.
    """
    vendor_mathjax()
    t0 = time.perf_counter()
    jb = Path(sys.executable).with_name("jupyter-book")
    cmd = [str(jb) if jb.exists() else "jupyter-book", "build", ".",
           "--config", "book/_config.yml", "--toc", "book/_toc.yml", "--path-output", "book"]
    # Read every page afresh: a saved Sphinx environment can keep labels of pages that
    # were renamed or changed (spurious duplicate-label warnings). Reading is cheap; the
    # expensive part, notebook execution, is cached by jupyter-cache all the same.
    cmd.append("--all")
    if strict:
        cmd += ["-W", "--keep-going"]
    _log("running " + " ".join(cmd[1:]))
    res = subprocess.run(cmd, cwd=ROOT)
    dt = time.perf_counter() - t0
    if res.returncode != 0:
        _log(f"jupyter-book failed (exit {res.returncode}) after {dt:.0f} s; reports of "
             "failed notebooks are in book/_build/html/reports/")
        raise SystemExit(res.returncode)
    return dt


def main(argv: list[str] | None = None) -> int:
    """Command line entry: build the book, then check it works offline."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--check", action="store_true",
                    help="only scan an existing build for remote assets")
    ap.add_argument("--no-strict", action="store_true", help="do not turn warnings into errors")
    args = ap.parse_args(argv)
    if not args.check:
        dt = build(strict=not args.no_strict)
        _log(f"built in {dt:.0f} s: {(HTML / 'index.html').relative_to(ROOT)}")
    if not HTML.is_dir():
        print("book/build.py: no build found at book/_build/html", file=sys.stderr)
        return 2
    remote = remote_assets()
    if remote:
        print("book/build.py: the built HTML would fetch remote assets (not offline):",
              file=sys.stderr)
        for line in remote[:50]:
            print("  " + line, file=sys.stderr)
        return 1
    _log("offline check passed: no remote scripts, styles, fonts or images")
    return 0


if __name__ == "__main__":
    sys.exit(main())
