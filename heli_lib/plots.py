"""Paper-style figures of a run (simulated or from the rig), like Figs. 3 and 4 of the paper.

:func:`plot_run` draws, over time, the desired and the actual travel and elevation in
degrees with their tracking errors, the pitch angle and the motor voltages, from the run's
columns (a mapping of name to array: ``read_run(path)[0]`` or ``SimResult.columns()``) and,
optionally, its sidecar ``meta``; :func:`plot_log` does the same for a log file. The
figures are bare Matplotlib figures, so this works without a display.

Examples
--------
>>> import numpy as np, tempfile, pathlib
>>> t = np.linspace(0, 10, 101)
>>> cols = {"t": t, "q1": 0.01 * t, "q2": 0 * t, "q3": 0 * t, "q1_ref": 0.01 * t,
...         "q2_ref": 0 * t, "V_b": 4 + 0 * t, "V_f": 4 + 0 * t}
>>> png = pathlib.Path(tempfile.mkdtemp()) / "run.png"
>>> fig = plot_run(cols, png)
>>> len(fig.axes) >= 6, [round(float(y), 3) for y in fig.axes[0].lines[0].get_ydata()[-1:]]
(True, [5.73])
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["plot_run", "plot_log", "tracking_summary", "run_phases", "run_source", "shade_phases",
           "figure_title", "plot_voltages", "finish_figure", "PHASE_STYLE", "RUN_LAYOUT",
           "PLOTTED_COLUMNS"]

_GROUPS = ("q1", "q2", "q3", "q1_ref", "q2_ref", "V_b", "V_f")

#: The columns :func:`plot_run` draws or reads (the rest of a log it leaves alone).
PLOTTED_COLUMNS = ("t", "q1", "q2", "q3", "q1_ref", "q2_ref", "V_b", "V_f",
                   "q1_meas", "q2_meas", "q3_meas", "phase")

#: The fixed layout of :func:`plot_run` (figure fractions): what ``tight_layout`` finds for
#: simulated and rig runs, with room for the phase names above the first panel and for
#: wider tick labels. Fixed, because ``tight_layout`` draws the whole figure once more
#: just to measure its text (more than a tenth of a second for a 70 s run at 1 kHz).
RUN_LAYOUT = {"left": 0.135, "right": 0.88, "bottom": 0.056, "top": 0.915, "hspace": 0.1}


#: Shading and label of the phases of a rig run (:data:`heli_lib.rig.plan.PHASES`) in plots;
#: "flight" is the preset itself and stays unshaded.
PHASE_STYLE = {"takeoff": ("#2ca02c", "take-off"), "flight": (None, "flight"),
               "landing": ("#ff7f0e", "landing"), "rampdown": ("#7f7f7f", "ramp-down"),
               "startup": ("#7f7f7f", "start-up"),
               "pid_takeoff": ("#17becf", "take-off (PID)"),
               "pid_landing": ("#bcbd22", "landing (PID)")}


def run_phases(cols: Mapping[str, np.ndarray], meta: Mapping[str, Any] | None = None):
    """The phase of every sample (``"takeoff"``, ``"flight"``, ``"landing"``, ...) or None.

    From the rig log's ``phase`` column (indices into :data:`heli_lib.rig.plan.PHASES`),
    else from the flight plan in the sidecar (``trajectory.takeoff_time``,
    ``preset_duration``, ``landing_time``). A simulated preset (``heli sim``) has no
    take-off or landing: None, the whole run is flight.

    >>> t = np.arange(0.0, 10.0, 1.0)
    >>> plan = {"trajectory": {"takeoff_time": 2.0, "preset_duration": 5.0, "landing_time": 2.0}}
    >>> list(run_phases({"t": t}, plan))[::3]
    ['takeoff', 'flight', 'flight', 'rampdown']
    """
    t = np.asarray(cols["t"], float)
    if "phase" in cols:
        from .rig.plan import PHASES

        idx = np.nan_to_num(np.asarray(cols["phase"], float), nan=len(PHASES) - 1)
        idx = np.clip(idx.astype(int), 0, len(PHASES) - 1)
        return np.asarray(PHASES, dtype=object)[idx]
    traj = (meta or {}).get("trajectory") or {}
    if isinstance(traj, Mapping) and {"takeoff_time", "preset_duration", "landing_time"} <= set(traj):
        t_to = float(traj["takeoff_time"])
        t_fl = t_to + float(traj["preset_duration"])
        t_la = t_fl + float(traj["landing_time"])
        return np.where(t < t_to, "takeoff", np.where(t < t_fl, "flight", np.where(
            t < t_la, "landing", "rampdown"))).astype(object)
    return None


def tracking_summary(cols: Mapping[str, np.ndarray],
                     meta: Mapping[str, Any] | None = None) -> dict[str, float]:
    """Largest travel and elevation tracking errors (deg) of ``q`` against ``q_ref``.

    ``<axis>_max_deg`` is over the whole run. When the run has phases (a rig run with
    take-off and landing, see :func:`run_phases`), ``<axis>_flight_max_deg`` is over the
    flight (the preset) and ``<axis>_transition_max_deg`` over take-off and landing, so
    that the tracking of the manoeuvre is not hidden behind the transitions; the ramp-down
    on the table counts in neither.

    >>> tracking_summary({"q1": np.array([0.0, 0.01]), "q1_ref": np.zeros(2),
    ...                   "q2": np.zeros(2), "q2_ref": np.zeros(2)})["travel_max_deg"]
    0.573
    >>> s = tracking_summary({"t": np.arange(3.0), "q1": np.array([0.02, 0.0, 0.01]),
    ...                       "q1_ref": np.zeros(3), "q2": np.zeros(3), "q2_ref": np.zeros(3),
    ...                       "phase": np.array([1, 2, 3])})
    >>> s["travel_flight_max_deg"], s["travel_transition_max_deg"]
    (0.0, 1.146)
    """
    def biggest(e):
        return round(float(np.abs(e).max()), 3) if e.size else float("nan")

    phases = run_phases(cols, meta) if "t" in cols else None
    out = {}
    for name, i in (("travel", 1), ("elevation", 2)):
        e = np.degrees(np.asarray(cols[f"q{i}"]) - np.asarray(cols[f"q{i}_ref"]))
        out[f"{name}_max_deg"] = biggest(e)
        if phases is not None:
            out[f"{name}_flight_max_deg"] = biggest(e[phases == "flight"])
            out[f"{name}_transition_max_deg"] = biggest(
                e[np.isin(phases, ("takeoff", "landing", "pid_takeoff", "pid_landing"))])
    return out


def run_source(meta: Mapping[str, Any]) -> str:
    """What flew the run, for titles: the plant of a simulation or the rig.

    >>> run_source({"kind": "simulation", "plant": "simplified"})
    'simulation, simplified plant'
    >>> run_source({"kind": "rig-quanser", "rig": {"board": "q8_usb"}})
    'Quanser rig (q8_usb)'
    >>> run_source({"kind": "rig-sim"})
    'simulated rig'
    """
    kind = str(meta.get("kind", ""))
    rig = meta.get("rig") if isinstance(meta.get("rig"), Mapping) else {}
    if kind == "simulation":
        return f"simulation, {meta.get('plant', 'full')} plant"
    if kind == "rig-sim":
        return "simulated rig"
    if kind == "rig-quanser":
        board = rig.get("board")
        return f"Quanser rig ({board})" if board else "Quanser rig"
    if kind.startswith("rig"):
        return "rig"
    return kind or "run"


def shade_phases(axes, t: np.ndarray, phases, label_ax=None) -> None:
    """Shade take-off, landing and ramp-down on every axis; name each phase on ``label_ax``."""
    if phases is None or not len(t):
        return
    change = np.flatnonzero(phases[1:] != phases[:-1]) + 1
    starts = np.r_[0, change]
    ends = np.r_[change, len(t) - 1]
    for a, b in zip(starts, ends):
        color, text = PHASE_STYLE.get(phases[a], (None, str(phases[a])))
        t0, t1 = t[a], t[b]
        for ax in axes:
            if color is not None:
                ax.axvspan(t0, t1, color=color, alpha=0.12, lw=0, zorder=0)
            ax.axvline(t0, color="0.5", lw=0.5, ls=":", zorder=0)
        if label_ax is not None and t1 > t0:
            label_ax.text((t0 + t1) / 2, 1.02, text, transform=label_ax.get_xaxis_transform(),
                          ha="center", va="bottom", fontsize=8, color=color or "k")


def figure_title(title: str | None, meta: Mapping[str, Any], what: str = "manoeuvre") -> str:
    """Title of a run's figure: the manoeuvre, then what flew it and the log file."""
    if title is None:
        traj = meta.get("trajectory") or {}
        name = meta.get("scenario") or (traj.get("name") if isinstance(traj, Mapping) else None)
        title = f"{name} {what}" if name else "run"
    second = run_source(meta)
    if meta.get("file"):
        second += f" · {meta['file']}"
    return f"{title}\n{second}"


def plot_run(columns: Mapping[str, Any], out_png: str | Path | None = None, *,
             meta: Mapping[str, Any] | None = None, title: str | None = None,
             label: str | None = None):
    """Draw a run like the paper's Figs. 3 and 4 and save it as PNG.

    The elevation panel is drawn with its axis reversed, so that up on the page is up on
    the rig (:math:`q_2 > 0` lowers the body). A rig run's take-off, flight and landing are
    shaded and named, and its largest tracking error is given for the flight apart from
    take-off and landing (:func:`tracking_summary`). :math:`V_b` is drawn solid and
    :math:`V_f` dashed over it, so both stay visible when they are equal.

    Parameters
    ----------
    columns : mapping of str to array
        The run's columns (``read_run(path)[0]``, ``SimResult.columns()``). Needs
        ``t, q1, q2, q1_ref, q2_ref``; ``q3``, ``V_b``, ``V_f`` are drawn when present, the
        encoder readings ``q*_meas`` of a simulated run too. For a log file use
        :func:`plot_log`.
    out_png : path, optional
        Where to save the figure (folders are created).
    meta : mapping, optional
        The run's sidecar (:func:`heli_lib.runlog.read_run`): its ``kind``, ``scenario``,
        ``trajectory``, ``file`` name and phases the run.
    title : str, optional
        First line of the title; by default the scenario or reference name from the
        sidecar. The second line names the plant or rig and the log file.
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

    if not isinstance(columns, Mapping):
        raise TypeError(f"plot_run: expected a mapping of columns (read_run(path)[0] or "
                        f"SimResult.columns()), got {type(columns).__name__}; for a log file "
                        "use plot_log(path)")
    cols, meta = columns, dict(meta or {})
    missing = [c for c in ("t", "q1", "q2", "q1_ref", "q2_ref") if c not in cols]
    if missing:
        raise ValueError(f"plot_run: the run lacks columns {missing}")
    t = np.asarray(cols["t"], float)
    if t.size == 0:
        raise ValueError("plot_run: the run has no samples")
    deg = np.degrees
    kind = meta.get("kind", "simulation" if "q1_meas" in cols else "")
    label = label or ("simulated" if kind == "simulation" else "measured")
    phases = run_phases(cols, meta)
    fig = Figure(figsize=(8, 10.5))
    axes = fig.subplots(4, 1, sharex=True,
                        gridspec_kw={"height_ratios": [3, 3, 2, 2]} | RUN_LAYOUT)
    summ = tracking_summary(cols, meta)
    for ax, i, name in ((axes[0], 1, "travel"), (axes[1], 2, "elevation")):
        ax.plot(t, deg(cols[f"q{i}_ref"]), "k--", lw=1.2, label="desired")
        ax.plot(t, deg(cols[f"q{i}"]), "C0", lw=1.0, label=label)
        if f"q{i}_meas" in cols and kind == "simulation":
            ax.plot(t, deg(cols[f"q{i}_meas"]), "C1", lw=0.6, alpha=0.7, label="encoder")
        err = ax.twinx()
        err.plot(t, deg(np.asarray(cols[f"q{i}"]) - np.asarray(cols[f"q{i}_ref"])), "C3",
                 lw=0.6, alpha=0.8)
        err.set_ylabel(f"error $q_{i} - q_{{{i},d}}$ (deg)", color="C3")
        err.tick_params(axis="y", colors="C3")
        if i == 2:
            ax.set_ylabel("elevation $q_2$ (deg)\n$q_2 > 0$ is down: axis reversed, up is up")
            ax.invert_yaxis()
            err.invert_yaxis()
        else:
            ax.set_ylabel(f"{name} $q_{i}$ (deg)")
        if f"{name}_flight_max_deg" in summ:
            head = (f"max |error| flight {summ[f'{name}_flight_max_deg']:.3f}°, "
                    f"take-off/landing {summ[f'{name}_transition_max_deg']:.3f}°")
        else:
            head = f"max |error| {summ[f'{name}_max_deg']:.3f}°"
        # on the error axis, which is drawn over the angles, so that no trace hides it
        handles, labels = ax.get_legend_handles_labels()
        err.legend(handles, labels, loc="upper left", fontsize=8, title=head, title_fontsize=8,
                   framealpha=0.9)
        ax.grid(alpha=0.3)
    if "q3" in cols:
        axes[2].plot(t, deg(cols["q3"]), "C2", lw=1.0, label=label)
        if "q3_meas" in cols and kind == "simulation":
            axes[2].plot(t, deg(cols["q3_meas"]), "C1", lw=0.6, alpha=0.7, label="encoder")
        axes[2].legend(loc="upper left", fontsize=8)
    axes[2].set_ylabel("pitch $q_3$ (deg)")
    axes[2].grid(alpha=0.3)
    plot_voltages(axes[3], t, cols)
    axes[3].set_xlabel("time t (s)")
    shade_phases(axes, t, phases, label_ax=axes[0])
    fig.suptitle(figure_title(title, meta))
    return finish_figure(fig, out_png, tight=False)


def plot_voltages(ax, t: np.ndarray, cols: Mapping[str, np.ndarray]) -> None:
    """V_b solid and wide, V_f dashed on top: equal voltages still show both lines."""
    styles = {"V_b": dict(color="C4", lw=2.0, ls="-", alpha=0.7),
              "V_f": dict(color="C5", lw=1.0, ls="--")}
    for c, style in styles.items():
        if c in cols:
            ax.plot(t, cols[c], label=c.replace("_", "$_") + "$", **style)
    if "V_b" in cols or "V_f" in cols:
        ax.legend(loc="upper left", fontsize=8, ncol=2)
    ax.set_ylabel("motor voltage (V)")
    ax.grid(alpha=0.3)


def plot_log(path: str | Path, out_png: str | Path | None = None, *,
             title: str | None = None, label: str | None = None):
    """:func:`plot_run` of a run log file (CSV and sidecar, :func:`heli_lib.runlog.read_run`).

    The log's file name goes into the title unless the sidecar names one.
    """
    from .runlog import read_run

    cols, meta = read_run(path)
    meta = dict(meta)
    meta.setdefault("file", Path(path).name)
    return plot_run(cols, out_png, meta=meta, title=title, label=label)


def finish_figure(fig, out_png: str | Path | None = None, tight: bool = True):
    """Lay out ``fig`` and, when ``out_png`` is given, save it there (folders created).

    ``tight``: lay the figure out by ``tight_layout``; False keeps the layout it was made
    with (:data:`RUN_LAYOUT` of :func:`plot_run`).
    """
    if tight:
        fig.tight_layout()
    if out_png is not None:
        out_png = Path(out_png)
        out_png.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out_png, dpi=110)
    return fig
