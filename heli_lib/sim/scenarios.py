"""The paper's manoeuvres as ready simulations: plant, controller, encoders, estimator, log.

Both presets start in steady hover at q = 0: the plant at rest (all joints stuck), the
controller's integrators at zero and the reference at rest, so the first command is the
hover thrust that balances gravity (``u1 = F_b + F_f``, equal motors).

- ``travel``: the paper's Fig. 3, travel 0 to 360° at constant elevation (70 s).
- ``elevation``: the paper's Fig. 4, elevation up by 15° and back, travel held (70 s).

Examples
--------
>>> scn = make_scenario("elevation", plant="simplified")
>>> res = scn.run(duration=0.2)
>>> res.t.size, scn.plant.name
(200, 'simplified')
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..control.select import CONTROLLERS, ESTIMATORS, make_controller, make_estimator
from ..fast.engine import simulate_scenario
from ..runlog import BASE_COLUMNS
from .closed_loop import COLUMNS, SimResult, simulate
from .plant import ModelPlant, make_plant
from .sensors import Encoders

__all__ = ["Scenario", "make_scenario", "reference_for", "run_scenario", "SAMPLE_TIME",
           "make_controller", "make_estimator", "CONTROLLERS", "ESTIMATORS"]

#: The controller's sample time, s: 1 ms as in the paper.
SAMPLE_TIME = 1e-3


def reference_for(name: str):
    """The preset reference of a scenario (:func:`heli_lib.control.reference.preset`)."""
    from ..control.reference import preset

    return preset(name)


@dataclass
class Scenario:
    """Everything one simulated run needs; :meth:`run` runs it."""

    name: str
    params: Any
    plant: ModelPlant
    controller: Any
    reference: Any
    encoders: Encoders
    estimator: Any
    Ts: float = SAMPLE_TIME
    settings: dict = field(default_factory=dict)
    plant_params: Any = None

    def meta(self) -> dict:
        """Sidecar content: what was simulated, with which parameters, gains and trajectory."""
        from ..runlog import params_meta

        ctl = self.controller
        gains = ctl.gains.to_dict() if hasattr(getattr(ctl, "gains", None), "to_dict") else None
        return {
            "kind": "simulation",
            "scenario": self.name,
            "plant": self.plant.name,
            "parameters": params_meta(self.params),
            "gains": gains,
            "trajectory": self.reference.to_dict(),
            "controller": ctl.to_dict() if hasattr(ctl, "to_dict") else repr(ctl),
            "sample_time": self.Ts,
            "integrator": {"method": self.plant.method, "steps_per_sample": 1},
            "friction": self.plant.friction.active,
            "encoders": {"counts_per_rev": self.encoders.counts_per_rev.tolist(),
                         "noise_counts": self.encoders.noise_counts},
            "estimator": (self.estimator.to_dict() if hasattr(self.estimator, "to_dict") else
                          {"type": type(self.estimator).__name__,
                           "cutoff_hz": getattr(self.estimator, "cutoff_hz", None),
                           "damping": getattr(self.estimator, "damping", None)}),
        } | ({} if self.plant_params is None else
             {"plant_parameters": params_meta(self.plant_params)}) | self.settings

    def run(self, duration: float | None = None, log_path: str | Path | None = None,
            progress: bool = False, exact_state: bool = False,
            engine: str = "auto") -> SimResult:
        """Simulate from steady hover; with ``log_path`` write the run log as it goes.

        ``engine``: ``"python"`` runs the readable loop
        (:func:`~heli_lib.sim.closed_loop.simulate`), ``"compiled"`` the same loop compiled
        (:mod:`heli_lib.fast`, equal to rounding), ``"auto"`` the compiled one when it
        supports the scenario's parts and else the readable one; ``res.meta["engine"]``
        says which ran. The log is handed to the operating system every simulated second.
        """
        from ..fast import resolve

        used, why = resolve(engine, self.plant, self.controller, self.estimator, self.encoders)
        log = None
        if log_path is not None:
            from ..runlog import RunLog

            # rows in blocks of one simulated second, formatted together (the same text)
            log = RunLog(log_path, extra_columns=COLUMNS[len(BASE_COLUMNS):],
                         meta=self.meta() | {"duration": duration or self.reference.duration,
                                             "engine": used},
                         flush_every=max(1, round(1.0 / self.Ts)), buffered=True)
        try:
            if used == "compiled":
                res = simulate_scenario(self.plant, self.controller, self.reference, duration,
                                        self.Ts, self.encoders, self.estimator,
                                        exact_state=exact_state, log=log, progress=progress)
            else:
                res = simulate(self.plant, self.controller, self.reference, duration=duration,
                               Ts=self.Ts, encoders=self.encoders, estimator=self.estimator,
                               exact_state=exact_state, log=log, progress=progress)
                res.meta["engine"] = "python"
                if why is not None:
                    res.meta["engine_fallback"] = f"compiled engine does not support {why}"
        except BaseException as exc:
            if log is not None:
                log.close("failed", error=f"{type(exc).__name__}: {exc}")
            raise
        e_travel, e_elev = res.max_errors_deg()
        res.meta.update(scenario=self.name, max_error_deg={"travel": e_travel,
                                                            "elevation": e_elev})
        if log is not None:
            log.close("complete", max_error_deg=res.meta["max_error_deg"])
        return res


def make_scenario(name: str, plant: str = "full", params=None, friction: bool | None = None,
                  noise_counts: float = 0.0, seed: int = 0, method: str = "bs3", gains=None,
                  cutoff_hz: float = 10.0, Ts: float = SAMPLE_TIME, approximate: bool = False,
                  friction_compensation=None, plant_params=None, controller: str = "flatness",
                  estimator: str = "observer", lqr_weights=None) -> Scenario:
    """Build a scenario.

    Parameters
    ----------
    name : {"travel", "elevation"}
    plant : {"full", "simplified"}
        The full plant has stick-slip friction unless ``friction=False``; the simplified
        plant has none unless ``friction=True``.
    params : Parameters, optional
        What the controller believes (and, without ``plant_params``, the plant); default
        ``Parameters.default()``.
    noise_counts, seed : float, int
        Encoder noise (counts, before rounding) and its seed.
    method : {"bs3", "rk4"}
        The plant's integrator.
    gains : heli_lib.control.controller.Gains, optional
    cutoff_hz : float
        Cut-off of the velocity estimator (``estimator="differentiator"``).
    approximate, friction_compensation
        Passed to :class:`~heli_lib.control.controller.FlatnessController`.
    controller : {"flatness", "lqr"}
        :class:`~heli_lib.control.controller.FlatnessController` (with ``gains``,
        ``approximate``, ``friction_compensation``) or
        :class:`~heli_lib.control.lqr.LQRController` (with ``lqr_weights``).
    estimator : {"observer", "differentiator"}
        :class:`~heli_lib.control.observer.ModelObserver` (designed for the encoders'
        quantization and ``noise_counts``) or the filtered differentiator
        :class:`~heli_lib.control.estimator.VelocityEstimator`.
    plant_params : Parameters, optional
        The plant's own parameters, for a plant unlike the controller's model (mismatch
        studies); recorded in the sidecar as ``plant_parameters``.
    """
    from .. import Parameters

    params = Parameters.default() if params is None else params
    ref = reference_for(name)
    pl = make_plant(plant, params if plant_params is None else plant_params, friction,
                    method=method)
    ctl = make_controller(controller, params, ref, gains=gains, lqr_weights=lqr_weights,
                          approximate=approximate, friction_compensation=friction_compensation)
    enc = Encoders(noise_counts=noise_counts, seed=seed)
    est = make_estimator(estimator, params, Ts, noise_counts=noise_counts, cutoff_hz=cutoff_hz,
                         counts_per_rev=enc.counts_per_rev)
    return Scenario(name, params, pl, ctl, ref, enc, est, Ts, plant_params=plant_params)


def run_scenario(name: str, out: str | Path | None = None, plant: str = "full",
                 duration: float | None = None, plot: bool = True, progress: bool = False,
                 engine: str = "auto", **kw) -> tuple[SimResult, dict[str, Path]]:
    """Make and run a scenario; with ``out`` (a CSV path) write the log, sidecar and PNG.

    ``engine`` as in :meth:`Scenario.run`. Returns the result and the written files
    (``csv``, ``json``, ``png``).

    The outputs are written under temporary names and moved into place together when the
    run succeeded (:class:`heli_lib.outfiles.OutputSet`): a failed run leaves an earlier
    log, sidecar and figure of the same name as they were and keeps its own log, marked
    failed with the reason, as ``<name>-failed.csv`` and ``.json``. ``duration`` must lie
    between one sample time and the manoeuvre's length.
    """
    scn = make_scenario(name, plant=plant, **kw)
    if duration is not None:
        longest = scn.reference.duration
        if not (math.isfinite(duration) and scn.Ts <= duration <= longest):
            raise ValueError(f"duration {duration!r} s: must lie between one sample "
                             f"({scn.Ts:g} s) and the {name} manoeuvre's {longest:g} s")
    if out is None:
        return scn.run(duration=duration, progress=progress, engine=engine), {}
    from ..outfiles import run_outputs

    outputs = run_outputs(out, figure=plot)
    try:
        res = scn.run(duration=duration, log_path=outputs.staged("csv"), progress=progress,
                      engine=engine)
        if plot:
            _plot_logged(res, outputs.staged("csv"), outputs.staged("png"))
    except BaseException:
        outputs.keep_failed()
        raise
    outputs.commit()
    return res, dict(outputs.targets)


def _plot_logged(res: SimResult, csv: Path, png: Path) -> None:
    """``plot_log(csv, png)`` from the numbers in memory: the same figure (the columns as the
    log holds them, ten digits, and its sidecar) without reading back the file just written.

    Reads the file back after all where the ten-digit numbers would be computed one by one
    (:func:`heli_lib.logformat.compiled` is False: a run of the readable loop), which is
    slower than reading them.
    """
    from ..logformat import as_logged, compiled
    from ..plots import PLOTTED_COLUMNS, plot_log, plot_run
    from ..runlog import _read_sidecar

    if not compiled():
        plot_log(csv, png)
        return
    cols = {c: as_logged(v) for c, v in res.columns().items() if c in PLOTTED_COLUMNS}
    plot_run(cols, png, meta={"file": csv.name} | _read_sidecar(csv))
