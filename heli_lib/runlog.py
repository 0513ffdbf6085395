"""Run historian: one CSV row per sample, written as it happens, plus a JSON sidecar.

Simulated and rig runs share this format (book/notation.md, "Run logs"): a header row with at least
``t,q1,q2,q3,dq1,dq2,dq3,q1_ref,q2_ref,F_b,F_f,V_b,V_f`` (s, rad, rad/s, N, V) followed by any
extra columns, and ``<name>.json`` beside ``<name>.csv`` holding the parameters, gains,
trajectory and software version. Rows are flushed to the operating system every
``flush_every`` samples, so a crash of the writing process loses at most that many rows, and
a reader started while the run goes on sees every flushed row. A ``buffered`` log (a
simulation's) keeps those rows as numbers and formats them together when it flushes.

Examples
--------
>>> import tempfile, pathlib
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> with RunLog(d / "run.csv", extra_columns=("q1_meas",), meta={"note": "demo"}) as log:
...     log.write([0.0] * 13 + [0.1])
...     log.write([0.001] + [0.0] * 12 + [0.2])
>>> cols, meta = read_run(d / "run.csv")
>>> cols["t"].tolist(), cols["q1_meas"].tolist(), meta["note"], meta["rows"]
([0.0, 0.001], [0.1, 0.2], 'demo', 2)
"""
from __future__ import annotations

import io
import json
import math
import os
import warnings
from array import array
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

__all__ = ["BASE_COLUMNS", "COMMAND_COLUMNS", "RunLog", "RunLogError", "RunLogWarning",
           "read_run", "sidecar_path", "params_meta", "params_from_meta", "to_jsonable"]

BASE_COLUMNS: tuple[str, ...] = ("t", "q1", "q2", "q3", "dq1", "dq2", "dq3", "q1_ref", "q2_ref",
                                 "F_b", "F_f", "V_b", "V_f")
#: What the controller commanded, beside what was applied: in every log of a sampled loop
#: (simulator and rig) ``V_b``, ``V_f`` are the voltages *applied* to the motors and
#: ``F_b``, ``F_f`` their thrusts; ``V_*_cmd``, ``F_*_cmd`` are the controller's command
#: (within the actuator's voltage limit) and ``limited`` the bits of what limited the
#: sample (1 the voltage limit, 2 the slew limit, 4 a ramp-down; :mod:`heli_lib.actuator`).
COMMAND_COLUMNS: tuple[str, ...] = ("F_b_cmd", "F_f_cmd", "V_b_cmd", "V_f_cmd", "limited")


class RunLogError(ValueError):
    """A run log cannot be written or read; the message names the file and the problem."""


class RunLogWarning(UserWarning):
    """A run log was read with a part left out (a row still being written)."""


def sidecar_path(csv_path: str | Path) -> Path:
    """The JSON sidecar that belongs to a run CSV: same name, suffix ``.json``.

    >>> sidecar_path("runs/run.csv").as_posix()
    'runs/run.json'
    """
    return Path(csv_path).with_suffix(".json")


def to_jsonable(obj: Any) -> Any:
    """Turn numpy arrays and scalars (nested in dicts, lists, tuples) into plain JSON values.

    Non-finite floats become ``None`` so that the sidecar stays strict JSON.

    >>> to_jsonable({"a": np.arange(2.0), "b": np.float64(np.inf), "c": (1, "x")})
    {'a': [0.0, 1.0], 'b': None, 'c': [1, 'x']}
    """
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    if obj is None or isinstance(obj, str):
        return obj
    if hasattr(obj, "to_dict"):
        return to_jsonable(obj.to_dict())
    return str(obj)


def params_meta(p: Any) -> dict[str, Any]:
    """Sidecar entry for a :class:`heli_lib.Parameters`: mechanical values, friction, actuator.

    >>> import heli_lib
    >>> m = params_meta(heli_lib.Parameters.default())
    >>> m["values"]["a_x3"], m["actuator"]["voltage_limit"], m["friction"]["static_ratio"]
    (0.66, 24.0, 1.5)
    """
    fr, act = p.friction, p.actuator
    lumped = getattr(p, "lumped", None)
    return ({} if lumped is None else {"lumped": lumped.to_dict()}) | {
        "source": str(getattr(p, "source", "")),
        "values": {k: float(v) for k, v in p.values().items()},
        "friction": {"viscous": np.asarray(fr.viscous, float).tolist(),
                     "coulomb": np.asarray(fr.coulomb, float).tolist(),
                     "static_ratio": float(fr.static_ratio)},
        "actuator": {k: float(v) for k, v in act.to_dict().items()},
    }


#: Actuator keys of sidecars written before the parameter file shared the rig file's names.
_RENAMED_ACTUATOR_KEYS = {"v_max": "voltage_limit", "amp_gain": "amplifier_gain"}


def params_from_meta(entry: Mapping[str, Any]) -> Any:
    """The :class:`heli_lib.Parameters` a sidecar's ``parameters`` entry records, exactly.

    The inverse of :func:`params_meta`: the values are rebuilt from the sidecar itself,
    not from the file named in ``source`` (which may have changed or moved since).

    >>> import heli_lib
    >>> p = heli_lib.Parameters.default().replace(a_x3=0.7)
    >>> q = params_from_meta(json.loads(json.dumps(params_meta(p))))
    >>> bool((q.vector() == p.vector()).all()), q.actuator == p.actuator
    (True, True)

    A fitted file's ``[lumped]`` coefficients, which its controller used, come back too:

    >>> import dataclasses
    >>> from heli_lib.params import Lumped
    >>> f = dataclasses.replace(p, lumped=Lumped(1.0, 2.0, 0.05, -0.7, 0.3, 0.15, 0.01, 0.66, 0.178))
    >>> params_from_meta(json.loads(json.dumps(params_meta(f)))).lumped == f.lumped
    True
    """
    from .params import Actuator, Friction, Lumped, Parameters, RigidBody
    from .params.names import GEOMETRY, INERTIA_KEYS

    try:
        v = {k: float(x) for k, x in entry["values"].items()}
        bodies = []
        for i in (1, 2, 3):
            I = np.empty((3, 3))
            for key, (r, c) in zip(INERTIA_KEYS, ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
                I[r, c] = I[c, r] = v[f"I{i}{key}"]
            bodies.append(RigidBody(v[f"m{i}"], np.array([v[f"x{i}"], v[f"y{i}"], v[f"z{i}"]]), I))
        fr, act = entry["friction"], entry["actuator"]
        return Parameters(**{k: v[k] for k in GEOMETRY}, bodies=tuple(bodies),
                          friction=Friction(np.asarray(fr["viscous"], float),
                                            np.asarray(fr["coulomb"], float),
                                            float(fr["static_ratio"])),
                          actuator=Actuator(**{_RENAMED_ACTUATOR_KEYS.get(k, k): float(x)
                                               for k, x in act.items()}),
                          lumped=(Lumped(**{k: float(x) for k, x in entry["lumped"].items()})
                                  if entry.get("lumped") else None),
                          source=str(entry.get("source", "")))
    except (KeyError, TypeError, ValueError, AttributeError) as exc:
        raise RunLogError(f"the sidecar's parameters entry is incomplete or malformed "
                          f"({type(exc).__name__}: {exc})") from None


def _write_json_atomic(path: Path, data: Mapping[str, Any]) -> None:
    # Write to a temporary file and rename: a reader never sees a half-written sidecar.
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(to_jsonable(data), indent=1, allow_nan=False) + "\n")
    os.replace(tmp, path)


class RunLog:
    """Incremental CSV writer with a JSON sidecar.

    Parameters
    ----------
    path : str or Path
        The CSV file (created, parent folders too).
    extra_columns : sequence of str
        Columns after :data:`BASE_COLUMNS` (e.g. ``q1_meas`` or the rig's compute time).
    meta : mapping, optional
        Sidecar content (parameters, gains, trajectory, ...). ``software`` (the heli_lib
        version), ``columns`` and ``status`` are added; the sidecar is written at once, so
        a crashed run still has it, and rewritten by :meth:`close`.
    flush_every : int
        Rows between flushes to the operating system: the most a crash can lose.
    overwrite : bool
        Replace an existing log and sidecar (default). With ``False`` an existing CSV or
        sidecar raises :class:`heli_lib.outfiles.OutputExistsError` and is left untouched:
        a rig log records an experiment that cannot be repeated.
    buffered : bool
        Keep the rows as numbers and format them together at each flush
        (:func:`heli_lib.logformat.format_rows`, the same characters, several times
        faster): for simulations, which write thousands of rows a second. Without (the
        default, the rig loop), each row is formatted as it is written, the same small
        cost at every sample.

    Notes
    -----
    Rows are given as a sequence of numbers in column order (:meth:`write`) or by name
    (:meth:`write_named`). Numbers are written with 10 significant digits (``%.10g``),
    finer than any encoder or clock of the rig; :func:`heli_lib.logformat.as_logged` gives
    the numbers a reader gets back.
    """

    def __init__(self, path: str | Path, extra_columns: Sequence[str] = (),
                 meta: Mapping[str, Any] | None = None, flush_every: int = 50,
                 overwrite: bool = True, buffered: bool = False):
        from . import __version__

        self.path = Path(path)
        self.columns: tuple[str, ...] = BASE_COLUMNS + tuple(extra_columns)
        dupes = sorted({c for c in self.columns if self.columns.count(c) > 1})
        if dupes:
            raise RunLogError(f"{self.path}: duplicate column names {dupes}")
        bad = [c for c in self.columns if not c or "," in c or c.strip() != c]
        if bad:
            raise RunLogError(f"{self.path}: invalid column names {bad!r}")
        if int(flush_every) < 1:
            raise RunLogError(f"{self.path}: flush_every must be >= 1, got {flush_every}")
        self.flush_every = int(flush_every)
        self.meta: dict[str, Any] = dict(meta or {})
        self.meta.setdefault("software", {"heli_lib": __version__})
        self.meta["columns"] = list(self.columns)
        self.meta["status"] = "running"
        self.rows = 0
        self._n = len(self.columns)
        self._fmt = ",".join(["%.10g"] * self._n) + "\n"
        # buffered: the rows' numbers, in order, until the next flush formats them
        self._pending = array("d") if buffered else None
        self.sidecar = sidecar_path(self.path)
        self._file: io.TextIOBase | None = None
        if not overwrite:
            from .outfiles import OutputExistsError

            there = [str(p) for p in (self.path, self.sidecar) if p.exists()]
            if there:
                raise OutputExistsError(f"{' and '.join(there)} already exist"
                                        f"{'s' if len(there) == 1 else ''}; refusing to "
                                        "overwrite a run log")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            # "x" (create, fail if present) closes the race between the check and the open
            self._file = open(self.path, "w" if overwrite else "x", newline="\n")
        except FileExistsError:
            from .outfiles import OutputExistsError

            raise OutputExistsError(f"{self.path} already exists; refusing to overwrite a "
                                    "run log") from None
        except OSError as exc:
            raise RunLogError(f"{self.path}: cannot write the run log: "
                              f"{exc.strerror or exc}") from None
        self._file.write(",".join(self.columns) + "\n")
        self._file.flush()
        _write_json_atomic(self.sidecar, self.meta)
        self._since_flush = 0

    # -- writing ---------------------------------------------------------------------------
    def write(self, row: Sequence[float]) -> None:
        """Append one sample given as numbers in column order."""
        if self._file is None:
            raise RunLogError(f"{self.path}: log is closed")
        if len(row) != self._n:
            raise RunLogError(f"{self.path}: row {self.rows} has {len(row)} values, "
                              f"expected {self._n} ({', '.join(self.columns)})")
        pending = self._pending
        if pending is None:
            self._file.write(self._fmt % tuple(row))
        else:
            filled = len(pending)
            try:
                pending.extend(row)    # a value that is not a number raises here, as % would
            except BaseException:
                del pending[filled:]
                raise
        self.rows += 1
        self._since_flush += 1
        if self._since_flush >= self.flush_every:
            self.flush()

    def write_rows(self, block) -> None:
        """Append a block of samples, an array of rows x columns in column order.

        The same file as :meth:`write` of each row; a buffered log takes the block's numbers
        in one copy (no Python object per number), and flushes once after the block when a
        flush is due (a crash may lose up to the block or ``flush_every`` rows, whichever
        is more).
        """
        if self._file is None:
            raise RunLogError(f"{self.path}: log is closed")
        block = np.asarray(block, dtype=float)
        if block.ndim != 2 or block.shape[1] != self._n:
            raise RunLogError(f"{self.path}: a block of rows needs shape (rows, {self._n}) "
                              f"({', '.join(self.columns)}), got {block.shape}")
        if self._pending is None:
            for row in block.tolist():
                self.write(row)
            return
        self._pending.frombytes(np.ascontiguousarray(block).tobytes())
        self.rows += block.shape[0]
        self._since_flush += block.shape[0]
        if self._since_flush >= self.flush_every:
            self.flush()

    def write_named(self, **values: float) -> None:
        """Append one sample given by column name; every column must be present.

        Vectors may be given for ``q``, ``dq`` (3 each), ``F`` (F_b, F_f), ``V`` (V_b, V_f)
        and ``q_ref`` (q1_ref, q2_ref) instead of their columns.
        """
        flat: dict[str, float] = {}
        groups = {"q": ("q1", "q2", "q3"), "dq": ("dq1", "dq2", "dq3"), "F": ("F_b", "F_f"),
                  "V": ("V_b", "V_f"), "q_ref": ("q1_ref", "q2_ref"),
                  "q_meas": ("q1_meas", "q2_meas", "q3_meas")}
        for k, v in values.items():
            if k in groups and k not in self.columns:
                names = groups[k]
                v = list(np.asarray(v, float).ravel())
                if len(v) != len(names):
                    raise RunLogError(f"{self.path}: {k} needs {len(names)} values, got {len(v)}")
                flat.update(zip(names, v))
            else:
                flat[k] = v
        unknown = sorted(set(flat) - set(self.columns))
        missing = [c for c in self.columns if c not in flat]
        if unknown or missing:
            raise RunLogError(f"{self.path}: row {self.rows}: unknown columns {unknown}, "
                              f"missing columns {missing}")
        self.write([flat[c] for c in self.columns])

    def flush(self) -> None:
        """Hand every row written so far to the operating system."""
        if self._file is not None:
            self._write_pending()
            self._file.flush()
            self._since_flush = 0

    def _write_pending(self) -> None:
        """Format the rows a buffered log holds and write them to the file."""
        if self._pending:
            from .logformat import format_rows

            block = np.frombuffer(self._pending, dtype=float).reshape(-1, self._n)
            text = format_rows(block)
            self._pending = array("d")
            self._file.write(text)

    def update_meta(self, **entries: Any) -> None:
        """Add or replace sidecar entries and rewrite the sidecar now."""
        self.flush()            # the rows the sidecar counts are in the file
        self.meta.update(entries)
        _write_json_atomic(self.sidecar, self.meta | {"rows": self.rows})

    def close(self, status: str = "complete", **entries: Any) -> None:
        """Flush, close the CSV and finalize the sidecar (``status``, ``rows`` and ``entries``).

        Closing twice is harmless; the second call only updates the sidecar.
        """
        if self._file is not None:
            f = self._file
            try:
                self._write_pending()
                f.flush()
                f.close()
            except OSError as exc:  # a full disk: the sidecar still says what happened
                status = "failed"
                entries.setdefault("error", f"writing {self.path} failed: {exc.strerror or exc}")
                try:
                    f.close()
                except OSError:
                    pass
            self._file = None
        self.meta.update(entries)
        self.meta["status"] = status
        self.meta["rows"] = self.rows
        _write_json_atomic(self.sidecar, self.meta)

    @property
    def closed(self) -> bool:
        return self._file is None

    def __enter__(self) -> "RunLog":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.close("complete")
        else:
            self.close("failed", error=f"{exc_type.__name__}: {exc}")

    def __del__(self):  # a forgotten log still hands its rows to the OS
        f = getattr(self, "_file", None)
        if f is not None and not f.closed:
            self._write_pending()
            f.flush()


# -- reading -------------------------------------------------------------------------------
def read_run(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Read a run log: ``(columns, meta)``.

    Parameters
    ----------
    path : str or Path
        The CSV file; its sidecar ``<name>.json`` is read when present (else ``meta`` is
        ``{}``).

    Returns
    -------
    columns : dict of str to ndarray
        One float array per column, in file order.
    meta : dict
        The sidecar.

    Notes
    -----
    A last line without its newline is a row still being written: it is left out while the
    sidecar says the run is ``running`` (so a log can be read while it is written, or after
    its writer was killed). A log whose sidecar says the run ended must be whole: a cut-off
    last row, or fewer rows than the sidecar counts, raises :class:`RunLogError`.
    """
    path = Path(path)
    if path.is_dir():
        raise RunLogError(f"{path}: is a folder; expected a run log (.csv)")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RunLogError(f"{path}: file not found") from None
    except UnicodeDecodeError as exc:
        raise RunLogError(f"{path}: not a text run log (byte {exc.object[exc.start]:#04x} at "
                          f"offset {exc.start} is not UTF-8); expected a CSV written by heli"
                          ) from None
    except OSError as exc:
        raise RunLogError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if not text.strip():
        raise RunLogError(f"{path}: empty file, expected a header row")
    header, _, body = text.partition("\n")
    names = [c.strip() for c in header.split(",")]
    missing = [c for c in BASE_COLUMNS if c not in names]
    if missing:
        raise RunLogError(f"{path}: header lacks columns {missing}")
    meta = _read_sidecar(path)
    ended = meta.get("status") not in (None, "running")
    if body and not body.endswith("\n"):
        cut = body[body.rfind("\n") + 1:]
        if ended:
            raise RunLogError(f"{path}: line {text.count(chr(10)) + 1} is cut off mid-row "
                              f"({cut.count(',') + 1} of {len(names)} values) though its "
                              f"sidecar says the run ended ({meta['status']}): the file is "
                              "truncated")
        warnings.warn(RunLogWarning(
            f"{path}: the run is still being written, or its writer stopped: the cut-off "
            f"last line {text.count(chr(10)) + 1} is left out"), stacklevel=2)
        body = body[: body.rfind("\n") + 1]
    lines = [ln for ln in body.split("\n") if ln]
    if ended and isinstance(meta.get("rows"), int) and meta["rows"] != len(lines):
        raise RunLogError(f"{path}: {len(lines)} rows, but its sidecar counts {meta['rows']}: "
                          "the file is truncated or was edited")
    if lines:
        widths = sorted({ln.count(",") + 1 for ln in lines})
        if widths != [len(names)]:
            raise RunLogError(f"{path}: rows have {widths} values, header has {len(names)}")
        try:
            data = np.loadtxt(io.StringIO("\n".join(lines)), delimiter=",", ndmin=2)
        except ValueError as exc:
            raise RunLogError(f"{path}: not a number in the data ({exc})") from None
    else:
        data = np.zeros((0, len(names)))
    columns = {n: data[:, j].copy() for j, n in enumerate(names)}
    return columns, meta


def _read_sidecar(path: Path) -> dict[str, Any]:
    side = sidecar_path(path)
    if not side.exists():
        return {}
    try:
        meta = json.loads(side.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise RunLogError(f"{side}: not valid JSON: {exc}") from None
    except OSError as exc:
        raise RunLogError(f"{side}: cannot read: {exc.strerror or exc}") from None
    if not isinstance(meta, dict):
        raise RunLogError(f"{side}: expected a JSON object, got {type(meta).__name__}")
    return meta


def stack(columns: Mapping[str, np.ndarray], names: Iterable[str]) -> np.ndarray:
    """Columns side by side as an ``(n_rows, len(names))`` array.

    >>> stack({"a": np.zeros(2), "b": np.ones(2)}, ("b", "a")).tolist()
    [[1.0, 0.0], [1.0, 0.0]]
    """
    return np.column_stack([np.asarray(columns[n], float) for n in names])
