"""Start JupyterLab for students (what ``make lab`` runs).

JupyterLab runs from the repository root with

- the chapters opening as notebooks on a double click: ``book/jupyterlab/overrides.json``
  makes jupytext's "Jupytext Notebook" the default viewer of Markdown and MyST files, and
  ``chapters/jupytext.toml`` pairs every chapter with a git-ignored ``.ipynb`` that keeps
  its outputs;
- MyST rendered in the markdown cells (theorems, proofs, exercises, math, labels) by the
  jupyterlab-myst extension;
- the student exercise set in ``exercises/`` (``make exercises`` writes it; ``make lab``
  runs that first, which only adds missing notebooks and never overwrites one).

Versions: jupytext 1.19's JupyterLab extension needs JupyterLab 4.6. jupyterlab-myst 2.7
declares ``@jupyter/ydoc`` 3 while JupyterLab 4.6 ships 4, so ``jupyter labextension list``
flags it; it renders all the same (it does not use the shared-document model), which
``tests/test_lab.py`` checks in a real browser.

Examples
--------
From the repository root::

    python book/lab.py                        # opens a browser tab on the book's root
    python book/lab.py --no-browser --port 8899
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SETTINGS = ROOT / "book" / "jupyterlab"


def lab_command(extra: list[str] | None = None, python: str = sys.executable) -> list[str]:
    """The command line that starts JupyterLab on the repository.

    Parameters
    ----------
    extra : list of str, optional
        More JupyterLab options (``--no-browser``, ``--port=...``, ``--IdentityProvider.token=...``).
    python : str
        The interpreter of the environment that has JupyterLab.

    Returns
    -------
    list of str
        ``[python, "-m", "jupyterlab", ...]``.

    Examples
    --------
    >>> cmd = lab_command(["--no-browser"], python="python")
    >>> cmd[:3], cmd[-1]
    (['python', '-m', 'jupyterlab'], '--no-browser')
    >>> any(a.startswith("--LabApp.app_settings_dir=") for a in cmd)
    True
    """
    return [python, "-m", "jupyterlab",
            f"--ServerApp.root_dir={ROOT}",
            # Our overrides.json (default viewers) is the only application setting; the
            # user's own settings stay in their usual place.
            f"--LabApp.app_settings_dir={SETTINGS}",
            # Containers and lab images often run as root, which JupyterLab refuses by default.
            *(["--allow-root"] if hasattr(os, "geteuid") and os.geteuid() == 0 else []),
            *(extra or [])]


def main(argv: list[str] | None = None) -> int:
    """Command line entry: replace this process with JupyterLab."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    _, extra = ap.parse_known_args(argv)
    cmd = lab_command(extra)
    os.chdir(ROOT)
    os.execv(cmd[0], cmd)
    return 0  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
