"""Write .ipynb copies of the book's chapters for students (what ``make notebooks`` runs).

The chapters are MyST-markdown notebooks (jupytext). This script converts every chapter
listed in ``book/_toc.yml`` to a Jupyter notebook *without outputs* (students run the
cells themselves) under ``book/_build/notebooks/``, keeping the folder layout
(``chapters/01_rig.ipynb``, ...). The rendered book offers the same files on every chapter
page (download menu, ``.ipynb``); see ``book/_ext/notebook_download.py``.

The exercise pages (``chapters/exercises/``) are left out: their solutions would be in
plain sight. The one exercise set for students, without solutions, is what
``make exercises`` writes into ``exercises/``. (``make lab`` opens the chapters
themselves as notebooks, which needs no copies at all.)

Examples
--------
From the repository root::

    python book/notebooks.py                 # -> book/_build/notebooks/chapters/*.ipynb
    python book/notebooks.py --out /some/dir
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "book" / "_ext"))

from notebook_download import notebook_text  # noqa: E402  (same conversion as the book)

OUT = ROOT / "book" / "_build" / "notebooks"
EXERCISE_PAGES = ROOT / "chapters" / "exercises"


def toc_docnames(toc: Path = ROOT / "book" / "_toc.yml") -> list[str]:
    """Docnames (paths without suffix) of every page in the book's table of contents.

    Parameters
    ----------
    toc : Path
        A jb-book ``_toc.yml`` with ``root``, ``parts``/``chapters`` and ``sections``.

    Returns
    -------
    list of str
        The root first, then the pages in reading order.
    """
    import yaml

    data = yaml.safe_load(toc.read_text(encoding="utf-8"))
    names = [data["root"]]

    def walk(entries):
        for e in entries or []:
            if "file" in e:
                names.append(str(e["file"]).removesuffix(".md").removesuffix(".ipynb"))
            walk(e.get("sections"))
            walk(e.get("chapters"))

    walk(data.get("parts"))
    walk(data.get("chapters"))
    return names


def toc_sources(toc: Path = ROOT / "book" / "_toc.yml") -> list[Path]:
    """The source files of all pages in the table of contents, in reading order.

    Parameters
    ----------
    toc : Path
        The jb-book table of contents.

    Returns
    -------
    list of Path
        Existing ``.md`` / ``.ipynb`` files (paths relative to the repository root resolved).
    """
    names = toc_docnames(toc)
    out = []
    for n in names:
        base = ROOT / n
        for cand in (base, base.with_name(base.name + ".md"), base.with_name(base.name + ".ipynb")):
            if cand.is_file():
                out.append(cand)
                break
        else:
            raise FileNotFoundError(f"book/_toc.yml lists {n!r}, but no {n}.md exists")
    return out


def write_notebooks(out: Path = OUT) -> list[Path]:
    """Convert every chapter of the book to ``out/<path>.ipynb`` without outputs.

    Exercise pages (in ``chapters/exercises/``) are skipped: ``make exercises`` writes the
    students' copies, without the solutions.

    Parameters
    ----------
    out : Path
        Target folder (created).

    Returns
    -------
    list of Path
        The written notebooks.
    """
    written = []
    for src in toc_sources():
        if src.suffix != ".md" or src.parent == EXERCISE_PAGES:
            continue
        text = notebook_text(src)
        if text is None:  # a plain page (front matter, bibliography)
            continue
        target = out / src.relative_to(ROOT).with_suffix(".ipynb")
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text, encoding="utf-8")
        written.append(target)
    return written


def main(argv: list[str] | None = None) -> int:
    """Command line entry."""
    ap = argparse.ArgumentParser(description="Write .ipynb copies (no outputs) of the chapters.")
    ap.add_argument("--out", type=Path, default=OUT, help="target folder (default %(default)s)")
    args = ap.parse_args(argv)
    written = write_notebooks(args.out)
    for w in written:
        print(w.relative_to(args.out.resolve()) if w.is_relative_to(args.out.resolve()) else w)
    print(f"wrote {len(written)} notebooks to {args.out}; "
          "the exercises (without solutions) come from `make exercises`, in exercises/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
