"""Paper-style figures of a run (simulated or from the rig), like Figs. 3 and 4 of the paper.

:func:`plot_run` draws, over time, the desired and the actual travel and elevation in
degrees with their tracking errors, the pitch angle and the motor voltages. It takes a run
log (CSV path), the ``(columns, meta)`` pair of :func:`heli_lib.runlog.read_run`, a dict of
columns or a :class:`heli_lib.sim.closed_loop.SimResult`. Matplotlib runs with the
non-interactive Agg backend, so it works without a display.

Examples
--------
>>> import numpy as np, tempfile, pathlib
>>> t = np.linspace(0, 10, 101)
>>> cols = {"t": t, "q1": 0.01 * t, "q2": 0 * t, "q3": 0 * t, "q1_ref": 0.01 * t,
...         "q2_ref": 0 * t, "V_b": 4 + 0 * t, "V_f": 4 + 0 * t}
>>> png = pathlib.Path(tempfile.mkdtemp()) / "run.png"
>>> fig = plot_run(cols, png)
>>> png.stat().st_size > 10000, len(fig.axes)      # 4 panels, 2 error axes
(True, 6)
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["plot_run", "run_data", "tracking_summary"]

_GROUPS = ("q1", "q2", "q3", "q1_ref", "q2_ref", "V_b", "V_f")


def run_data(src) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """Columns and meta from any of the inputs :func:`plot_run` accepts."""
    from .runlog import read_run

    if isinstance(src, (str, Path)):
        return read_run(src)
    if isinstance(src, tuple) and len(src) == 2 and isinstance(src[0], Mapping):
        return dict(src[0]), dict(src[1])
    if hasattr(src, "columns") and callable(src.columns):
        return src.columns(), dict(getattr(src, "meta", {}))
    if isinstance(src, Mapping):
        return dict(src), {}
    raise TypeError(f"plot_run: expected a CSV path, (columns, meta), a dict of columns or a "
                    f"SimResult, got {type(src).__name__}")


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


def plot_run(src, out_png: str | Path | None = None, title: str | None = None,
             label: str | None = None):
    """Draw a run like the paper's Figs. 3 and 4 and save it as PNG.

    Parameters
    ----------
    src : path, (columns, meta), dict or SimResult
        The run. Needs ``t, q1, q2, q1_ref, q2_ref``; ``q3``, ``V_b``, ``V_f`` are drawn
        when present, the encoder readings ``q*_meas`` of a simulated run too.
    out_png : path, optional
        Where to save the figure (folders are created).
    title : str, optional
        Figure title; by default the scenario or reference name from the sidecar.
    label : str, optional
        Legend label of the actual angles: default ``"simulated"`` for simulated runs
        (sidecar ``kind = "simulation"``), else ``"measured"``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    # a bare Figure, not pyplot: saving needs no backend switch, so a notebook's inline
    # plots keep working after a call
    from matplotlib.figure import Figure

    cols, meta = run_data(src)
    missing = [c for c in ("t", "q1", "q2", "q1_ref", "q2_ref") if c not in cols]
    if missing:
        raise ValueError(f"plot_run: the run lacks columns {missing}")
    t = np.asarray(cols["t"], float)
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


def finish_figure(fig, out_png: str | Path | None = None):
    """Lay out ``fig`` and, when ``out_png`` is given, save it there (folders created)."""
    fig.tight_layout()
    if out_png is not None:
        out_png = Path(out_png)
        out_png.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out_png, dpi=110)
    return fig
