"""Paper-style figures of a run (simulated or from the rig), like Figs. 3 and 4 of the paper.

:func:`plot_run` draws, over time, the desired and the actual travel and elevation in
degrees with their tracking errors, the pitch angle and the motor voltages, from the run's
columns (a mapping of name to array: ``read_run(path)[0]`` or ``SimResult.columns()``) and,
optionally, its sidecar ``meta``. :func:`plot_log` does the same for a log file. The figures
are bare Matplotlib figures, so this works without a display.

Examples
--------
>>> import numpy as np, tempfile, pathlib
>>> t = np.linspace(0, 10, 101)
>>> cols = {"t": t, "q1": 0.01 * t, "q2": 0 * t, "q3": 0 * t, "q1_ref": 0.01 * t,
...         "q2_ref": 0 * t, "V_b": 4 + 0 * t, "V_f": 4 + 0 * t}
>>> png = pathlib.Path(tempfile.mkdtemp()) / "run.png"
>>> fig = plot_run(cols, png)
>>> len(fig.axes), [round(float(y), 3) for y in fig.axes[0].lines[0].get_ydata()[-1:]]
(6, [5.73])
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["plot_run", "plot_log", "tracking_summary"]


def tracking_summary(cols: Mapping[str, np.ndarray]) -> dict[str, float]:
    """Largest travel and elevation tracking errors (deg) of ``q`` against ``q_ref``.

    >>> tracking_summary({"q1": np.array([0.0, 0.01]), "q1_ref": np.zeros(2),
    ...                   "q2": np.zeros(2), "q2_ref": np.zeros(2)})["travel_max_deg"]
    0.573
    """
    out = {}
    for name, i in (("travel", 1), ("elevation", 2)):
        e = np.degrees(np.asarray(cols[f"q{i}"]) - np.asarray(cols[f"q{i}_ref"]))
        out[f"{name}_max_deg"] = round(float(np.abs(e).max()), 3) if e.size else float("nan")
    return out


def plot_run(columns: Mapping[str, Any], out_png: str | Path | None = None, *,
             meta: Mapping[str, Any] | None = None, title: str | None = None,
             label: str | None = None):
    """Draw a run like the paper's Figs. 3 and 4 and save it as PNG.

    Parameters
    ----------
    columns : mapping of str to array
        The run's columns (``read_run(path)[0]``, ``SimResult.columns()``). Needs
        ``t, q1, q2, q1_ref, q2_ref``; ``q3``, ``V_b``, ``V_f`` are drawn when present, the
        encoder readings ``q*_meas`` of a simulated run too.
    out_png : path, optional
        Where to save the figure (folders are created).
    meta : mapping, optional
        The run's sidecar: its ``kind``, ``scenario`` or ``trajectory`` name the run.
    title : str, optional
        Figure title; by default the scenario or reference name from ``meta``.
    label : str, optional
        Legend label of the actual angles: default ``"simulated"`` for simulated runs
        (``meta["kind"] == "simulation"``, or encoder columns without a sidecar), else
        ``"measured"``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(columns, Mapping):
        raise TypeError(f"plot_run: expected a mapping of columns (read_run(path)[0] or "
                        f"SimResult.columns()), got {type(columns).__name__}; for a log file "
                        "use plot_log(path)")
    cols, meta = columns, dict(meta or {})
    # a bare Figure, not pyplot: saving needs no backend switch, so a notebook's inline
    # plots keep working after a call
    from matplotlib.figure import Figure

    missing = [c for c in ("t", "q1", "q2", "q1_ref", "q2_ref") if c not in cols]
    if missing:
        raise ValueError(f"plot_run: the run lacks columns {missing}")
    t = np.asarray(cols["t"], float)
    if t.size == 0:
        raise ValueError("plot_run: the run has no samples")
    deg = np.degrees
    kind = meta.get("kind", "simulation" if "q1_meas" in cols else "")
    label = label or ("simulated" if kind == "simulation" else "measured")
    if title is None:
        traj = meta.get("trajectory") or {}
        name = meta.get("scenario") or (traj.get("name") if isinstance(traj, dict) else None)
        title = f"{name} manoeuvre" if name else "run"
    fig = Figure(figsize=(8, 10))
    axes = fig.subplots(4, 1, sharex=True, gridspec_kw={"height_ratios": [3, 3, 2, 2]})
    summ = tracking_summary(cols)
    for ax, i, name in ((axes[0], 1, "travel"), (axes[1], 2, "elevation")):
        ax.plot(t, deg(cols[f"q{i}_ref"]), "k--", lw=1.2, label="desired")
        ax.plot(t, deg(cols[f"q{i}"]), "C0", lw=1.0, label=label)
        if f"q{i}_meas" in cols and kind == "simulation":
            ax.plot(t, deg(cols[f"q{i}_meas"]), "C1", lw=0.6, alpha=0.7, label="encoder")
        ax.set_ylabel(f"{name} $q_{i}$ (deg)")
        err = ax.twinx()
        err.plot(t, deg(np.asarray(cols[f"q{i}"]) - np.asarray(cols[f"q{i}_ref"])), "C3",
                 lw=0.6, alpha=0.8)
        err.set_ylabel("error (deg)", color="C3")
        err.tick_params(axis="y", colors="C3")
        ax.legend(loc="upper left", fontsize=8, title=f"max |error| "
                  f"{summ[f'{name}_max_deg']:.3f}°", title_fontsize=8)
        ax.grid(alpha=0.3)
    if "q3" in cols:
        axes[2].plot(t, deg(cols["q3"]), "C2", lw=1.0, label=label)
        if "q3_meas" in cols and kind == "simulation":
            axes[2].plot(t, deg(cols["q3_meas"]), "C1", lw=0.6, alpha=0.7, label="encoder")
        axes[2].legend(loc="upper left", fontsize=8)
    axes[2].set_ylabel("pitch $q_3$ (deg)")
    axes[2].grid(alpha=0.3)
    for c, colr in (("V_b", "C4"), ("V_f", "C5")):
        if c in cols:
            axes[3].plot(t, cols[c], colr, lw=0.8, label=c.replace("_", "$_") + "$")
    if "V_b" in cols or "V_f" in cols:
        axes[3].legend(loc="upper left", fontsize=8, ncol=2)
    axes[3].set_ylabel("motor voltage (V)")
    axes[3].set_xlabel("time t (s)")
    axes[3].grid(alpha=0.3)
    fig.suptitle(title)
    return finish_figure(fig, out_png)


def plot_log(path: str | Path, out_png: str | Path | None = None, *,
             title: str | None = None, label: str | None = None):
    """:func:`plot_run` of a run log file (CSV and its sidecar, :func:`~heli_lib.runlog.read_run`)."""
    from .runlog import read_run

    cols, meta = read_run(path)
    return plot_run(cols, out_png, meta=meta, title=title, label=label)


def finish_figure(fig, out_png: str | Path | None = None):
    """Lay out ``fig`` and, when ``out_png`` is given, save it there (folders created)."""
    fig.tight_layout()
    if out_png is not None:
        out_png = Path(out_png)
        out_png.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out_png, dpi=110)
    return fig
