"""Output files that are complete or absent: checked paths, staged writes, one rename.

A run writes a CSV log, its JSON sidecar and a figure that belong together. They are written
under a hidden staging folder beside the targets and moved into place only when the run
succeeded (:meth:`OutputSet.commit`), so a reader never finds a half-written file, and a
failed run leaves the earlier outputs as they were. A failed run's own log is kept beside
them as ``<name>-failed.csv`` with its sidecar (:meth:`OutputSet.keep_failed`).

Errors are :class:`OutputError` with one line that names the option, the path and what
would be accepted.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> out = OutputSet({"csv": d / "run.csv", "png": d / "run.png"})
>>> _ = out.staged("csv").write_text("t\\n0\\n")
>>> out.commit()
>>> sorted(p.name for p in d.iterdir())      # the figure was never made: none is left
['run.csv']
>>> check_output_path(d / "run.csv", suffix=".png")
Traceback (most recent call last):
...
heli_lib.outfiles.OutputError: --out ...run.csv: expected a file name ending in .png
"""
from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path
from typing import Iterable, Mapping

__all__ = ["OutputError", "OutputExistsError", "check_output_path", "OutputSet",
           "failed_path", "run_outputs", "derived_figures"]


class OutputError(ValueError):
    """An output path cannot be written; the message names the option and the path."""


class OutputExistsError(OutputError):
    """An output that must not be replaced silently (a rig log) already exists."""


def check_output_path(path: str | Path, option: str = "--out", suffix: str | None = None) -> Path:
    """``path`` as a file that can be created: suffix, parent folders, write permission.

    Creates missing parent folders and probes the folder by creating and removing a file,
    so a read-only file system, a missing permission or a pseudo file system (``/proc``)
    is found before any work is done.
    """
    path = Path(path)
    if suffix is not None and path.suffix.lower() != suffix:
        raise OutputError(f"{option} {path}: expected a file name ending in {suffix}")
    if path.is_dir():
        raise OutputError(f"{option} {path}: is a folder; give a file name such as "
                          f"{path / ('run' + (suffix or ''))}")
    parent = path.parent
    for anc in (parent, *parent.parents):
        if anc.exists():
            if not anc.is_dir():
                raise OutputError(f"{option} {path}: {anc} is a file, not a folder")
            break
    try:
        parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".heli-probe-", dir=parent)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{option} {path}: cannot write in {parent or '.'}: "
                          f"{exc.strerror or exc}; choose a folder you can write to") from None
    if path.exists() and not os.access(path, os.W_OK):
        raise OutputError(f"{option} {path}: the existing file is not writable")
    return path


def failed_path(path: str | Path) -> Path:
    """Where the log of a failed run is kept: ``<name>-failed<suffix>``.

    >>> failed_path("runs/travel.csv").as_posix()
    'runs/travel-failed.csv'
    """
    path = Path(path)
    return path.with_name(f"{path.stem}-failed{path.suffix}")


def derived_figures(csv_path: str | Path) -> list[Path]:
    """The figures ``heli plot`` and ``heli replay`` draw of a log by default.

    >>> [p.name for p in derived_figures("runs/x.csv")]
    ['x.png', 'x-replay.png']
    """
    csv_path = Path(csv_path)
    return [csv_path.with_suffix(".png"), csv_path.with_name(csv_path.stem + "-replay.png")]


class OutputSet:
    """Files written under temporary names and moved to their targets together.

    Parameters
    ----------
    targets : mapping of str to path
        Kind (``"csv"``, ``"json"``, ``"png"``, ...) to final path; all in one folder.
    stale : paths, optional
        Further files that belong to the set (a figure drawn of an earlier log): removed
        on :meth:`commit`, since they would no longer match.
    option : str
        The command-line option the paths came from, for messages.
    """

    def __init__(self, targets: Mapping[str, str | Path], stale: Iterable[str | Path] = (),
                 option: str = "--out"):
        self.targets = {k: Path(v) for k, v in targets.items()}
        folders = {p.parent.resolve() for p in self.targets.values()}
        if len(folders) != 1:
            raise OutputError(f"{option}: outputs must share one folder, got {sorted(folders)}")
        first = next(iter(self.targets.values()))
        check_output_path(first, option)
        self.stale = [Path(p) for p in stale]
        self.stage = Path(tempfile.mkdtemp(prefix=f".{first.stem}.", suffix=".partial",
                                           dir=first.parent))

    def staged(self, kind: str) -> Path:
        """The temporary path to write ``kind`` to (same file name as the target)."""
        return self.stage / self.targets[kind].name

    def commit(self) -> None:
        """Move every staged file to its target; remove targets and stale files not made."""
        made = {k: self.staged(k) for k in self.targets if self.staged(k).exists()}
        for k, p in self.targets.items():
            if k not in made:
                p.unlink(missing_ok=True)
        for p in self.stale:
            if p not in made.values():
                p.unlink(missing_ok=True)
        for k, src in made.items():
            os.replace(src, self.targets[k])
        self.discard()

    def keep_failed(self, kinds: Iterable[str] = ("csv", "json")) -> list[Path]:
        """Move the staged ``kinds`` to ``<name>-failed.*`` beside the targets; drop the rest.

        The targets themselves (an earlier good run) are left as they were.
        """
        kept = []
        for k in kinds:
            src = self.staged(k) if k in self.targets else None
            if src is not None and src.exists():
                dst = failed_path(self.targets[k])
                os.replace(src, dst)
                kept.append(dst)
        self.discard()
        return kept

    def discard(self) -> None:
        """Remove the staging folder and whatever is still in it."""
        shutil.rmtree(self.stage, ignore_errors=True)


def run_outputs(csv_path: str | Path, figure: bool = True, option: str = "--out") -> OutputSet:
    """The output set of a simulated run: the CSV, its sidecar and (optionally) the figure.

    Without ``figure`` a figure left from an earlier run of the same name is removed on
    commit, as is an earlier replay figure: neither would show the new log.
    """
    from .runlog import sidecar_path

    csv_path = check_output_path(csv_path, option, ".csv")
    targets = {"csv": csv_path, "json": sidecar_path(csv_path)}
    png, replay_png = derived_figures(csv_path)
    if figure:
        targets["png"] = png
    return OutputSet(targets, stale=[png, replay_png], option=option)
