"""Identification data from run logs: checked, filtered, ready for the regressor.

:func:`load_logs` reads each log (:func:`heli_lib.runlog.read_run`) and refuses, with a
message naming the file and what is wrong:

- a log that is not whole (a truncated row, fewer rows than its sidecar counts),
- a recorded fault or error (the sidecar's status is not ``complete``),
- rows with NaN or infinite angles or voltages,
- logs of different rigs (their sidecars disagree on the rig: kind, board, the rig file's
  encoders and motors, or for the sim rig the plant's parameters).

:func:`prepare` keeps the flight phase, low-passes the angles forward and backward
(:func:`scipy.signal.filtfilt` with a Butterworth filter: zero phase, so no lag between
angles and voltages), differentiates twice (Savitzky-Golay, :func:`scipy.signal.savgol_filter`),
filters the voltages and the directions of motion (the Coulomb friction's sgn q') with
the same filter, and decimates.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["IdentificationError", "Log", "load_logs", "prepare", "Prepared", "collect_logs"]

#: Index of the flight phase in a rig log's ``phase`` column (:data:`heli_lib.rig.plan.PHASES`).
FLIGHT = 2


class IdentificationError(ValueError):
    """Logs or an estimate are unfit for identification; the message says which and why."""


@dataclass
class Log:
    """One experiment's log: columns, sidecar, file."""

    path: Path
    columns: dict
    meta: dict

    @property
    def name(self) -> str:
        return str(self.meta.get("scenario") or self.path.stem)


def collect_logs(paths) -> list[Path]:
    """Run logs named by ``paths``: CSV files, or folders whose ``*.csv`` are taken (sorted)."""
    out: list[Path] = []
    for p in paths:
        p = Path(p)
        if p.is_dir():
            found = sorted(x for x in p.glob("*.csv") if not x.stem.endswith("-failed"))
            if not found:
                raise IdentificationError(f"{p}: no run logs (*.csv) in this folder")
            out.extend(found)
        else:
            out.append(p)
    if not out:
        raise IdentificationError("no run logs given")
    return out


def _rig_identity(meta: dict) -> dict:
    """What must agree between logs of one rig."""
    rig = meta.get("rig") or {}
    cfg = meta.get("rig_config") or {}
    ident = {"kind": meta.get("kind"), "board": rig.get("board"),
             "identifier": rig.get("identifier"),
             "encoders": cfg.get("encoders"), "motors": cfg.get("motors")}
    if meta.get("kind") == "rig-sim":   # the simulated rig records its true plant
        plant = rig.get("plant_parameters") or {}
        ident["plant"] = {k: plant.get(k) for k in ("values", "friction", "actuator")}
    return ident


def _first_difference(a, b, prefix=""):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            d = _first_difference(a.get(k), b.get(k), f"{prefix}{k}.")
            if d:
                return d
        return None
    if a != b:
        return f"{prefix.rstrip('.')}: {json.dumps(a)[:60]} vs {json.dumps(b)[:60]}"
    return None


def load_logs(paths) -> list[Log]:
    """Read and check the logs (see the module docstring); raises :class:`IdentificationError`."""
    from ..runlog import RunLogError, read_run

    logs = []
    for path in collect_logs(paths):
        try:
            cols, meta = read_run(path)
        except RunLogError as exc:
            raise IdentificationError(f"{exc}") from None
        status = meta.get("status")
        if status != "complete":
            why = meta.get("reason") or meta.get("error") or (meta.get("result") or {}).get("reason")
            raise IdentificationError(f"{path}: the run did not complete (status {status!r}"
                                      f"{': ' + str(why) if why else ''}); a log with a recorded "
                                      "fault is not used")
        need = ("t", "q1", "q2", "q3", "V_b", "V_f")
        for c in need:
            if c not in cols:
                raise IdentificationError(f"{path}: no column {c!r}")
        block = np.vstack([cols[c] for c in need])
        bad = ~np.isfinite(block)
        if bad.any():
            j = int(np.flatnonzero(bad.any(axis=0))[0])
            which = [need[i] for i in np.flatnonzero(bad[:, j])]
            raise IdentificationError(f"{path}: line {j + 2} (t = {cols['t'][j]:g} s) has "
                                      f"non-finite {', '.join(which)}; "
                                      f"{int(bad.any(axis=0).sum())} such rows in all")
        if "phase" not in cols:
            raise IdentificationError(f"{path}: no 'phase' column: not a rig run log")
        logs.append(Log(path, cols, meta))
    ref = _rig_identity(logs[0].meta)
    for lg in logs[1:]:
        d = _first_difference(ref, _rig_identity(lg.meta))
        if d:
            raise IdentificationError(f"{lg.path} and {logs[0].path} are logs of different rigs "
                                      f"(their sidecars disagree on {d}); fit one rig at a time")
    return logs


@dataclass
class Prepared:
    """Filtered samples of the flight phases of several logs (arrays (3, N) / (2, N))."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    V: np.ndarray
    segment: np.ndarray          # index of the log each sample comes from
    names: list = field(default_factory=list)
    Ts: float = 1e-3
    #: sgn q', filtered like the angles (3, N); None: the sign of ``dq`` (unfiltered data)
    sgn: np.ndarray | None = None

    def directions(self) -> np.ndarray:
        """What multiplies the Coulomb friction c_i in each sample's equations."""
        return np.sign(self.dq) if self.sgn is None else self.sgn


def _flight_mask(cols) -> np.ndarray:
    return np.asarray(cols["phase"]) == FLIGHT


def prepare(logs: list[Log], cutoff_hz: float = 2.5, order: int = 4, decimate: int = 10,
            edge_s: float = 1.0) -> Prepared:
    """Rates and accelerations by zero-phase filtering; flight phase only.

    The cut-off is a compromise: the excitation reaches 0.9 Hz, while encoder steps
    (0.09° on elevation and pitch) differentiated twice are noise that grows with
    frequency squared; noise in q'' would bias the least squares towards small inertias.
    Voltages are held over a sample by the DAC, so sample k's voltage acts half a sample
    later on average; they are shifted by half a sample and filtered like the angles.

    The Coulomb torque c_i sgn q'_i is a signal of the log like the voltages, and the
    filter turns its steps at each reversal into ramps a few tenths of a second long. The
    filtered equations hold with the *filtered* sign, not with the sign of the filtered
    rate: with the latter, the regressor's Coulomb column jumps where the data's torque
    ramps, and the mismatch, odd in q' about each reversal, went into the viscous
    coefficients (elevation b2 -62 % on a hidden rig whose elevation turns back often in
    the multisine). So the sign of the filtered rate at the full rate is filtered like the
    angles (:attr:`Prepared.sgn`).
    ``edge_s`` at both ends of each flight is dropped (the filter's start-up).
    """
    from scipy.signal import butter, filtfilt, savgol_filter

    out = {k: [] for k in ("t", "q", "dq", "ddq", "V", "seg", "sgn")}
    Ts = None
    for i, lg in enumerate(logs):
        c = lg.columns
        t = np.asarray(c["t"], float)
        dt = float(np.median(np.diff(t))) if t.size > 1 else math.nan
        if Ts is None:
            Ts = dt
        elif not math.isclose(dt, Ts, rel_tol=1e-6):
            raise IdentificationError(f"{lg.path}: sample time {dt:g} s differs from "
                                      f"{Ts:g} s of the other logs")
        idx = np.flatnonzero(_flight_mask(c))
        edge = int(round(edge_s / Ts))
        if idx.size < 4 * edge:
            raise IdentificationError(f"{lg.path}: only {idx.size} flight samples "
                                      f"({idx.size * Ts:.2f} s); need at least {4 * edge_s:g} s")
        a, b = idx[0], idx[-1] + 1
        q = np.vstack([c["q1"][a:b], c["q2"][a:b], c["q3"][a:b]])
        V = np.vstack([c["V_b"][a:b], c["V_f"][a:b]])
        V = np.concatenate([V[:, :1], 0.5 * (V[:, 1:] + V[:, :-1])], axis=1)
        B, A = butter(order, cutoff_hz, fs=1.0 / Ts)
        qf = filtfilt(B, A, q, axis=1)
        Vf = filtfilt(B, A, V, axis=1)
        n = int(round(0.02 / Ts)) | 1
        dq = savgol_filter(qf, n, 3, deriv=1, delta=Ts, axis=1)
        ddq = savgol_filter(qf, n, 3, deriv=2, delta=Ts, axis=1)
        sgn = filtfilt(B, A, np.sign(dq), axis=1)
        keep = slice(edge, q.shape[1] - edge, decimate)
        out["t"].append(t[a:b][keep])
        out["q"].append(qf[:, keep])
        out["dq"].append(dq[:, keep])
        out["ddq"].append(ddq[:, keep])
        out["V"].append(Vf[:, keep])
        out["sgn"].append(sgn[:, keep])
        out["seg"].append(np.full(out["t"][-1].size, i))
    cat = {k: np.concatenate(v, axis=-1) for k, v in out.items()}
    return Prepared(cat["t"], cat["q"], cat["dq"], cat["ddq"], cat["V"], cat["seg"],
                    [lg.name for lg in logs], Ts, cat["sgn"])
