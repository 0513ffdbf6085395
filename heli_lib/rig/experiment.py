"""A complete experiment on a rig, and the replay of its log on the simulator.

:func:`run_experiment` is what ``heli run`` does: connect the rig, wrap the preset in a
:class:`~heli_lib.rig.plan.FlightPlan` (take-off from rest, the preset, landing), build the
flatness controller, open the run log, and fly under :class:`~heli_lib.rig.loop.Loop`.

:func:`replay` reads a log and runs the simulated plant on the logged voltages, from the
logged start, with the voltages held over each sample as the DAC held them. Where model and
measurement part is what the model misses (friction, parameters, the table...).

Examples
--------
>>> import math, tempfile, pathlib
>>> out = pathlib.Path(tempfile.mkdtemp()) / "run.csv"
>>> from heli_lib.rig import connect
>>> result, path = run_experiment(connect("sim", speedup=math.inf), "elevation", duration=0.5,
...                               out=out, takeoff_time=4.0, landing_time=5.0)
>>> result.status, result.samples, path.name
('complete', 11000, 'run.csv')
>>> rep = replay(path)
>>> bool(rep.max_difference_deg()[1] < 0.5)       # model and (simulated) measurement agree
True
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from .config import RigConfig

__all__ = ["run_experiment", "replay", "Replay", "preset", "fly_plan", "check_output"]


def preset(scenario: str):
    """The paper's manoeuvre ``scenario`` (:func:`heli_lib.control.reference.preset`)."""
    from ..control.reference import preset as control_preset

    return control_preset(scenario)


def run_experiment(rig, scenario: str = "travel", duration: float | None = None,
                   out: str | Path = "run.csv", params=None, overrun: str = "log",
                   status: Callable[[dict], None] | None = None, takeoff_time: float = 6.0,
                   landing_time: float = 6.0, overwrite: bool = False,
                   controller: str = "flatness", estimator: str = "observer"):
    """Fly ``scenario`` on ``rig``; returns ``(RunResult, csv path)``.

    Before the rig is started the plan is checked against the rig's voltage limit with the
    parameters (:func:`heli_lib.rig.supervisor.check_plan`); an infeasible one raises
    :class:`~heli_lib.rig.supervisor.PlanError` and the rig is closed untouched.

    Parameters
    ----------
    rig : Rig
        A rig from :func:`heli_lib.rig.connect`, not yet started (closed when done).
    scenario : {"travel", "elevation"} or Reference
        The preset flown between take-off and landing, or a reference of one's own (from
        hover at q = 0 to hover, e.g. an identification experiment; logged under its name).
    duration : float, optional
        Fly only the first ``duration`` seconds of the preset.
    out : path
        The run log (CSV; the JSON sidecar goes beside it).
    params : Parameters, optional
        The model the controller is designed on; default ``Parameters.default()``. (A
        simulated rig's true plant is its own, ``connect("sim", params=...)``.)
    overrun : {"log", "stop"}
        Deadline-miss policy of the loop.
    status : callable, optional
        Live status callback (see :class:`~heli_lib.rig.loop.Loop`).
    takeoff_time, landing_time : float
        Lengths of the take-off and landing transitions, s.
    overwrite : bool
        Replace an existing log of the same name; by default an existing log raises
        :class:`heli_lib.outfiles.OutputExistsError` before the rig is touched.
    controller : {"flatness", "lqr"}
        :class:`~heli_lib.control.controller.FlatnessController` or
        :class:`~heli_lib.control.lqr.LQRController` (:mod:`heli_lib.control.select`).
    estimator : {"observer", "differentiator"}
        The model-based :class:`~heli_lib.control.observer.ModelObserver` (designed for the
        encoders' resolution and, on the simulated rig, the noise it simulates) or the
        filtered differentiator :class:`~heli_lib.control.estimator.VelocityEstimator`.
    """
    from ..control.select import make_controller, make_estimator
    from ..params import Parameters
    from .plan import FlightPlan
    from .supervisor import check_plan

    params = Parameters.default() if params is None else params
    out = Path(out)
    try:
        # before the rig: a bad scenario must not touch the board
        ref = preset(scenario) if isinstance(scenario, str) else scenario
        scenario = scenario if isinstance(scenario, str) else ref.name
        check_output(out, overwrite)
        cfg = rig.config
        plan = FlightPlan(ref, float(cfg.rest_angles[1]), duration_preset=duration,
                          takeoff_time=takeoff_time, landing_time=landing_time,
                          sample_time=rig.sample_time)
        actuator = params.actuator.on_rig(cfg.motors)
        report = check_plan(params, plan, actuator, cfg.supervisor)
    except BaseException:
        rig.close()
        raise
    ctl = make_controller(controller, params, plan, actuator=actuator)
    est = make_estimator(estimator, params, rig.sample_time,
                         noise_counts=float(getattr(rig, "noise_counts", 0.0) or 0.0),
                         counts_per_rev=[e.counts_per_rev for e in cfg.encoders],
                         actuator=actuator)
    return fly_plan(rig, plan, ctl, est, actuator, params, report, out, scenario,
                    overrun=overrun, status=status, overwrite=overwrite)


def check_output(out: Path, overwrite: bool) -> None:
    """Refuse to replace an existing run log (or its sidecar) unless ``overwrite``
    (:class:`heli_lib.outfiles.OutputExistsError`); called before the rig is touched."""
    if not overwrite:
        from ..outfiles import OutputExistsError
        from ..runlog import sidecar_path

        out = Path(out)
        there = [str(p) for p in (out, sidecar_path(out)) if p.exists()]
        if there:
            raise OutputExistsError(f"{' and '.join(there)}: a run log exists; pass "
                                    "overwrite=True to replace it")


def fly_plan(rig, plan, controller, estimator, actuator, params, report, out: Path,
             scenario: str, overrun: str = "log", status: Callable[[dict], None] | None = None,
             overwrite: bool = False, meta: dict | None = None):
    """Open the run log of ``plan`` (its sidecar: the rig, the parameters, the plan check's
    ``report``, the controller's and the estimator's settings, and what ``meta`` adds or
    replaces) and fly it under :class:`~heli_lib.rig.loop.Loop`; returns
    ``(RunResult, out)``.

    What :func:`run_experiment` and the identification's hand-over runs
    (:func:`heli_lib.identify.handover.run_handover`) share, once their plan was checked.
    """
    from .. import __version__
    from ..runlog import RunLog, RunLogError, params_meta
    from .loop import LOG_COLUMNS, Loop

    cfg = rig.config
    est = estimator
    sidecar = {"kind": f"rig-{rig.kind}", "scenario": scenario,
            "software": {"heli_lib": __version__}, "parameters": params_meta(params),
            "actuator": actuator.to_dict(), "plan_check": report.to_dict(),
            "gains": controller.gains.to_dict(), "controller": controller.to_dict(),
            "estimator": est.to_dict() if hasattr(est, "to_dict") else type(est).__name__,
            "trajectory": plan.to_dict(),
            "rig": rig.info(), "rig_config": _config_meta(cfg),
            "overrun_policy": overrun, "sample_time": rig.sample_time} | (meta or {})
    log = RunLog(out, extra_columns=LOG_COLUMNS, meta=sidecar, overwrite=overwrite)
    try:
        result = Loop(rig, controller, plan, actuator, log=log, estimator=est, overrun=overrun,
                      status=status).run()
    except (OSError, RunLogError) as exc:  # the log itself failed (the loop stopped at 0 V)
        if not log.closed:
            try:
                log.close("failed", error=f"writing the run log failed: {exc}")
            except OSError:
                pass
        raise
    return result, out


def _config_meta(cfg: RigConfig) -> dict:
    from dataclasses import asdict

    return {"source": cfg.source, "board": asdict(cfg.board),
            "encoders": {a: asdict(e) for a, e in zip(("travel", "elevation", "pitch"),
                                                      cfg.encoders)},
            "motors": asdict(cfg.motors), "safety": asdict(cfg.safety),
            "supervisor": asdict(cfg.supervisor)}


@dataclass
class Replay:
    """Measured and replayed (model) angles of a run log, shape (3, N) each, rad.

    ``phases`` holds the flight phase of every sample when the log has them
    (:func:`heli_lib.plots.run_phases`), ``meta`` the sidecar (with ``file``, the log's name).
    """

    t: np.ndarray
    measured: np.ndarray
    model: np.ndarray
    V: np.ndarray
    meta: dict
    phases: np.ndarray | None = None

    @property
    def residual(self) -> np.ndarray:
        """Model minus measurement, shape (3, N), rad: what the model misses."""
        return self.model - self.measured

    def max_difference_deg(self) -> tuple[float, float, float]:
        """Largest ``|model - measured|`` per joint over the run, degrees."""
        d = np.abs(self.residual)
        return tuple(float(x) for x in np.degrees(np.nanmax(d, axis=1)))

    def plot(self, out_png: str | Path | None = None):
        """Model over measurement for travel, elevation, pitch; their residual; the voltages.

        The residual panel shows model minus measurement of each joint, the part of the
        motion the model misses; as in :func:`heli_lib.plots.plot_run` the elevation axis is
        reversed (up is up) and take-off, flight and landing are shaded.
        """
        # a bare Figure, not pyplot: saving needs no backend switch, so a notebook's inline
        # plots keep working after a call
        from matplotlib.figure import Figure

        from ..plots import figure_title, finish_figure, plot_voltages, shade_phases

        fig = Figure(figsize=(8, 11))
        axes = fig.subplots(5, 1, sharex=True, gridspec_kw={"height_ratios": [2, 2, 2, 2, 1.5]})
        names = ("travel $q_1$", "elevation $q_2$", "pitch $q_3$")
        for i, ax in enumerate(axes[:3]):
            ax.plot(self.t, np.degrees(self.measured[i]), "C0", lw=1.0, label="measured")
            ax.plot(self.t, np.degrees(self.model[i]), "C3--", lw=1.0, label="model (replay)")
            ax.set_ylabel(f"{names[i]} (deg)")
            ax.grid(alpha=0.3)
            ax.legend(loc="upper left", fontsize=8)
        axes[1].set_ylabel("elevation $q_2$ (deg)\n$q_2 > 0$ is down: reversed")
        axes[1].invert_yaxis()
        d = self.max_difference_deg()
        for i, colr in enumerate(("C0", "C1", "C2")):
            axes[3].plot(self.t, np.degrees(self.residual[i]), colr, lw=0.9,
                         label=f"$q_{i + 1}$ (max {d[i]:.2f}°)")
        axes[3].axhline(0.0, color="k", lw=0.5)
        axes[3].set_ylabel("residual\nmodel − measured (deg)")
        axes[3].legend(loc="upper left", fontsize=8, ncol=3)
        axes[3].grid(alpha=0.3)
        plot_voltages(axes[4], self.t, {"V_b": self.V[0], "V_f": self.V[1]})
        axes[4].set_xlabel("time t (s)")
        shade_phases(axes, self.t, self.phases, label_ax=axes[0])
        fig.suptitle(figure_title(f"replay of {self.meta.get('scenario', 'a run')} on the model",
                                  self.meta))
        return finish_figure(fig, out_png)


def replay(path: str | Path, params=None) -> Replay:
    """Run the simulated plant (:func:`~heli_lib.rig.sim_rig.stand_plant`) on a log's
    applied voltages.

    The plant starts at the first logged angles at rest; sample k's voltages are held from
    ``t_k`` to ``t_{k+1}``, as the rig's DAC held them. The parameters are the ones the
    sidecar records (its ``parameters`` entry), unless ``params`` is given; a log without
    them replays on the defaults with a :class:`~heli_lib.runlog.RunLogWarning`.
    """
    from ..params import Parameters
    from ..runlog import (RunLogError, RunLogWarning, params_from_meta, read_run,
                          sidecar_path)
    from .sim_rig import stand_plant

    cols, meta = read_run(path)
    t = np.asarray(cols["t"], float)
    if t.size < 2:
        raise ValueError(f"{path}: a replay needs at least two samples, the log has {t.size}")
    if params is None:
        # "params" is the key rig logs used before they shared the simulator's "parameters"
        entry = meta.get("parameters") or meta.get("params")
        if entry:
            try:
                params = params_from_meta(entry)
            except RunLogError as exc:
                raise RunLogError(f"{sidecar_path(path)}: {exc}") from None
        else:
            warnings.warn(RunLogWarning(f"{sidecar_path(path)}: no parameters recorded; "
                                        "replaying on heli_lib's default parameters"),
                          stacklevel=2)
            params = Parameters.default()
    q_meas = np.array([cols["q1"], cols["q2"], cols["q3"]])
    V = np.array([cols["V_b"], cols["V_f"]])
    q0 = q_meas[:, 0]
    # the stand of the logged rig: its table at the rig file's rest elevation (a log
    # without a rig file, a simulation's: the shipped rig file's)
    enc = (meta.get("rig_config") or {}).get("encoders") or {}
    axes = ("travel", "elevation", "pitch")
    rest = [float(enc[a]["offset"]) for a in axes] if all(a in enc for a in axes) else None
    plant = stand_plant(params, rest=rest)
    plant.reset(q0)
    model = np.empty_like(q_meas)
    model[:, 0] = q0
    for k in range(t.size - 1):
        dt = t[k + 1] - t[k]
        if dt > 0:
            v_b, v_f = V[0, k], V[1, k]
            plant.advance((v_b, v_f), dt)     # the actuator takes NaN for 0 V
        model[:, k + 1] = plant.q
    from ..plots import run_phases

    meta = dict(meta)
    meta.setdefault("file", Path(path).name)
    return Replay(t, q_meas, model, V, meta, run_phases(cols, meta))
