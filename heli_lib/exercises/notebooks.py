"""Write the exercise notebooks for students: ``python -m heli_lib.exercises.notebooks``.

The exercise pages live in ``chapters/exercises/ex*.md`` as MyST-markdown notebooks. Each
exercise is an ``{exercise}`` directive, a code cell whose answer is a placeholder
(``answer = ...``) followed by ``print(check("<id>", answer))``, and the reference solution
in a ``{solution}`` dropdown for the rendered book. The student copies written here are
``.ipynb`` files without outputs and *without* the solution blocks, one set, in
``exercises/`` at the repository root; the exercise boxes become plain headings, which
any Jupyter renders.

The folder is the students' work: writing the set again only adds the notebooks that are
missing and never overwrites one that exists, edited or not; ``--reset ex03_kinematics``
writes a fresh copy of that one (the old file is kept as ``ex03_kinematics.ipynb.bak``).
It lies outside ``book/_build``, so ``make clean`` does not delete it, and it is git-ignored:
the exercise sources are ``chapters/exercises/*.md``, and a student's answers are theirs,
not part of the project (``git pull`` never collides with them).

In a source checkout the pages are read from ``chapters/exercises``; an installed package
(``pip install .``) carries a copy of them in ``heli_lib/exercises/pages`` and writes the
notebooks to ``./exercises`` in the current folder unless ``--out`` says otherwise.

Examples
--------
>>> text = "Intro\\n\\n````{solution} chk-a\\n:class: dropdown\\n\\n```python\\nanswer = 1\\n```\\n````\\nAfter"
>>> strip_solutions(text)
'Intro\\n\\nAfter'
>>> solution_code(text)
[('chk-a', 'answer = 1')]
"""
from __future__ import annotations

import argparse
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

__all__ = ["ROOT", "SOURCE", "OUTPUT", "PACKAGED", "exercise_pages", "read_page",
           "strip_solutions", "plain_markdown", "solution_code", "checked_ids",
           "student_notebook", "write_notebooks", "Written", "main"]


def _checkout() -> Path | None:
    """The source checkout this module runs from, or None for an installed copy.

    In a checkout the package sits beside ``chapters/`` and ``pyproject.toml``; installed
    (``pip install .``), it sits in ``site-packages`` and carries the pages itself.
    """
    top = Path(__file__).resolve().parents[2]
    if (top / "chapters" / "exercises").is_dir() and (top / "pyproject.toml").is_file():
        return top
    return None


#: The exercise pages shipped inside an installed package (copied there at build time).
PACKAGED = Path(__file__).resolve().parent / "pages"
#: The checkout, when running from one; None when installed.
ROOT = _checkout()
SOURCE = ROOT / "chapters" / "exercises" if ROOT is not None else PACKAGED
OUTPUT = ROOT / "exercises" if ROOT is not None else Path("exercises")

# A solution directive fenced by four (or more) backticks or colons, up to its closing fence.
_SOLUTION = re.compile(r"^(?P<fence>`{4,}|:{3,})\{solution\}[^\n]*\n.*?^(?P=fence)[ \t]*(?:\n|$)",
                       re.S | re.M)
_LABEL = re.compile(r"\{solution\}\s*(\S+)")
_EXERCISE = re.compile(r"^(`{3,}):?\{exercise\}[ \t]*(?P<title>[^\n]*)\n(?P<body>.*?)^\1[ \t]*$",
                       re.S | re.M)
_TARGET = re.compile(r"^\([\w.-]+\)=[ \t]*\n", re.M)
_CODE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.S | re.M)
_CHECK = re.compile(r"check\(\s*[\"']([\w.]+)[\"']")


def exercise_pages(source: Path = SOURCE) -> list[Path]:
    """The exercise pages ``ex*.md`` in chapter order."""
    return sorted(Path(source).glob("ex*.md"))


def read_page(path: Path):
    """A page as an nbformat notebook (via jupytext)."""
    import jupytext

    return jupytext.read(str(path))


def strip_solutions(text: str) -> str:
    """Markdown text without its ``{solution}`` blocks."""
    return _SOLUTION.sub("", text)


def plain_markdown(text: str) -> str:
    r"""MyST-only markup turned into what Jupyter renders: exercise boxes become headings.

    >>> print(plain_markdown("(chk-a)=\n```{exercise} Twist\n:label: chk-b\n\nDerive it.\n```\n"))
    #### Exercise: Twist
    <BLANKLINE>
    Derive it.
    <BLANKLINE>
    """
    def box(m):
        body = "\n".join(line for line in m.group("body").splitlines()
                         if not line.startswith(":")).strip("\n")
        title = m.group("title").strip()
        return f"#### Exercise{': ' + title if title else ''}\n\n{body}"
    return _EXERCISE.sub(box, _TARGET.sub("", text))


def solution_code(text: str) -> list[tuple[str, str]]:
    """(exercise label, python code) for every ``{solution}`` block in the text."""
    out = []
    for m in _SOLUTION.finditer(text):
        block = m.group(0)
        label = _LABEL.search(block)
        code = "\n".join(c.group(1).rstrip("\n") for c in _CODE.finditer(block))
        out.append((label.group(1) if label else "", code))
    return out


def checked_ids(source: str) -> list[str]:
    """Exercise ids named in ``check("...")`` calls of a piece of code."""
    return _CHECK.findall(source)


def student_notebook(path: Path, solutions: bool = False):
    """The notebook of one exercise page, outputs cleared, solutions removed unless asked."""
    nb = read_page(path)
    cells = []
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            text = cell.source if solutions else strip_solutions(cell.source)
            cell.source = plain_markdown(text).strip("\n")
            if not cell.source:
                continue
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
        cells.append(cell)
    nb.cells = cells
    return nb


@dataclass(frozen=True)
class Written:
    """What :func:`write_notebooks` did with one notebook of the set.

    ``status`` is ``"new"`` (written, it was missing), ``"kept"`` (it exists and was left
    as it is) or ``"reset"`` (rewritten on request; the previous file is ``backup``).
    """

    path: Path
    status: str
    backup: Path | None = None


def write_notebooks(out: Path = OUTPUT, source: Path = SOURCE, solutions: bool = False,
                    reset: Iterable[str] = ()) -> list[Written]:
    """Write ``<stem>.ipynb`` for every exercise page into ``out`` unless it exists.

    Parameters
    ----------
    out : Path
        The students' folder (created).
    source : Path
        Folder of the ``ex*.md`` pages.
    solutions : bool
        Keep the solution blocks (for staff; never the default).
    reset : iterable of str
        Stems (``"ex03_kinematics"``) or file names of notebooks to write afresh; the file
        they replace is renamed to ``<name>.ipynb.bak``.

    Returns
    -------
    list of Written
        One entry per exercise page, in chapter order.

    Raises
    ------
    FileNotFoundError
        When ``source`` has no exercise pages.
    ValueError
        When ``reset`` names a notebook that is not part of the set.
    """
    import nbformat

    pages = exercise_pages(source)
    if not pages:
        raise FileNotFoundError(f"no exercise pages ex*.md in {source}")
    stems = {p.stem for p in pages}
    wanted = {Path(r).name.removesuffix(".ipynb") for r in reset}
    unknown = sorted(wanted - stems)
    if unknown:
        raise ValueError(f"--reset {', '.join(unknown)}: no such exercise notebook; "
                         f"the set is {', '.join(sorted(stems))}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    done = []
    for page in pages:
        target = out / f"{page.stem}.ipynb"
        backup = None
        if target.exists():
            if page.stem not in wanted:
                done.append(Written(target, "kept"))
                continue
            backup = target.with_name(target.name + ".bak")
            target.replace(backup)
        nb = student_notebook(page, solutions)
        # Write to a temporary name first: an interrupted run leaves no half notebook.
        tmp = target.with_name(target.name + ".part")
        nbformat.write(nb, str(tmp))
        tmp.replace(target)
        done.append(Written(target, "reset" if backup else "new", backup))
    return done


def main(argv: list[str] | None = None) -> int:
    """Command line: write the missing student notebooks (``make exercises``)."""
    ap = argparse.ArgumentParser(
        prog="python -m heli_lib.exercises.notebooks",
        description="Write the exercise notebooks (.ipynb, no outputs, no solutions). "
                    "Existing notebooks are never overwritten; --reset NAME rewrites one.")
    ap.add_argument("--out", type=Path, default=OUTPUT, help="output folder (default: %(default)s)")
    ap.add_argument("--source", type=Path, default=SOURCE, help="folder of the ex*.md pages")
    ap.add_argument("--solutions", action="store_true",
                    help="keep the solution blocks (staff copies; write them to another --out)")
    ap.add_argument("--reset", action="append", default=[], metavar="NAME",
                    help="write NAME (e.g. ex03_kinematics) afresh, keeping the old file as "
                         "NAME.ipynb.bak; may be repeated")
    args = ap.parse_args(argv)
    if args.solutions and Path(args.out).resolve() == OUTPUT.resolve():
        print(f"error: --solutions would put the solutions into the students' folder {OUTPUT}; "
              "give another --out", file=sys.stderr)
        return 2
    try:
        done = write_notebooks(args.out, args.source, args.solutions, args.reset)
    except (FileNotFoundError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    for w in done:
        if w.status == "new":
            print(f"wrote {w.path}")
        elif w.status == "reset":
            print(f"reset {w.path} (your previous file is {w.backup.name})")
    kept = [w for w in done if w.status == "kept"]
    if kept:
        print(f"kept {len(kept)} existing notebooks unchanged (--reset NAME writes one afresh)")
    print(f"{len(done)} exercise notebooks in {args.out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
