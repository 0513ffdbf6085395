"""Fly the identification experiments on a rig and write one run log per experiment.

>>> import math, tempfile, pathlib
>>> out = pathlib.Path(tempfile.mkdtemp())
>>> runs = run_experiments(out, names=["balance"], progress=False)
>>> [(r.name, r.result.status, r.path.name) for r in runs]
[('balance', 'complete', 'balance.csv')]
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

from .experiments import (LANDING_TIME, TAKEOFF_TIME, ExperimentError, check_envelope,
                          experiment_set)

__all__ = ["run_experiments", "ExperimentRun"]


@dataclass
class ExperimentRun:
    """One flown experiment: its name, how the run ended, its log."""

    name: str
    result: object
    path: Path


def run_experiments(out_dir, rig: str = "sim", config=None, params=None, plant_params=None,
                    speedup: float = math.inf, names=None, seed: int = 0,
                    noise_counts: float = 0.2, overwrite: bool = False, status=None,
                    progress: bool = True, confirm=None,
                    staged: bool = True, controller: str = "flatness") -> list[ExperimentRun]:
    """Fly the experiments ``names`` (default: all) on ``rig``; write ``<out_dir>/<name>.csv``.

    Parameters
    ----------
    out_dir : path
        Folder of the logs (made if missing).
    rig : {"sim", "quanser"}
    config : RigConfig or path, optional
        Rig file (required for "quanser").
    params : Parameters, optional
        What the controller believes (the start of identification); default the defaults.
    plant_params : Parameters, optional
        Sim rig only: the simulated plant's own (hidden) parameters.
    speedup, seed, noise_counts : float, int, float
        Sim rig only: pacing, encoder noise seed (experiment k uses ``seed + k``), noise.
    confirm : callable, optional
        ``confirm(rig) -> bool`` asked once before the first real motor spins.
    staged : bool
        After each experiment, fit what the logs so far determine (the linear step, about a
        second) and fly the next experiment with it: after ``balance`` d22, a1, a2 and the
        elevation friction, after ``excite`` everything. The rig's own hover thrust and
        inertias make the later, livelier experiments safer than the start file would.
    controller : {"flatness", "lqr"}
        The controller that flies the experiments (:mod:`heli_lib.control.select`).

    Raises
    ------
    ExperimentError
        The set would leave the rig's envelope (checked for all before the first flies), or
        an experiment ended in a fault (the logs so far are kept; the message names it).
    """
    from ..params import Parameters
    from ..rig import connect
    from ..rig.config import RigConfig
    from ..rig.experiment import run_experiment

    params = Parameters.default() if params is None else params
    start = fly = params
    if plant_params is not None and rig != "sim":
        raise ExperimentError("plant_params is for the simulated rig only: a real rig is its "
                              "own plant")
    if config is not None and not isinstance(config, RigConfig):
        config = RigConfig.from_toml(config)
    cfg = RigConfig.example() if config is None else config
    refs = experiment_set(names)
    check_envelope(refs, params, cfg)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    runs: list[ExperimentRun] = []
    for k, (name, ref) in enumerate(refs.items()):
        kw = ({"speedup": speedup, "params": plant_params or start, "seed": seed + k,
               "noise_counts": noise_counts} if rig == "sim" else {})
        if fly is not start:  # a new estimate: the next experiment must still be safe with it
            ref = _safe_version(name, ref, fly, cfg)
        rig_obj = connect(rig, config, **kw)
        if k == 0 and confirm is not None and not confirm(rig_obj):
            rig_obj.close()
            raise ExperimentError("not confirmed; the motors stayed off")
        if progress:
            print(f"experiment {k + 1}/{len(refs)}: {name} ({ref.duration:.0f} s + take-off "
                  f"and landing)", file=sys.stderr)
        from ..rig.supervisor import PlanError

        try:
            result, path = run_experiment(rig_obj, ref, out=out_dir / f"{name}.csv", params=fly,
                                          status=status, takeoff_time=TAKEOFF_TIME,
                                          landing_time=LANDING_TIME, overwrite=overwrite,
                                          controller=controller)
        except PlanError as exc:   # refused before the rig started
            raise ExperimentError(f"experiment {name!r}: {exc}") from None
        runs.append(ExperimentRun(name, result, Path(path)))
        if result.status != "complete":
            raise ExperimentError(f"experiment {name!r} ended by {result.status}: "
                                  f"{result.reason}; its log is {path}")
        if staged and k < len(refs) - 1 and name in STAGES:
            fly = _stage_update([r.path for r in runs], start, STAGES[name], fly)
    return runs


#: Amplitude factors tried, in order, when a refitted rig needs more pitch than allowed.
SCALES = (1.0, 0.85, 0.7, 0.55)


def _safe_version(name, ref, params, cfg):
    """``ref``, or the largest of :data:`SCALES` of it that stays inside the envelope with
    ``params``: a rig found lighter or heavier than believed needs gentler excitation."""
    last = None
    for s in SCALES:
        cand = experiment_set([name], scale=s)[name] if s != 1.0 else ref
        try:
            check_envelope({name: cand}, params, cfg)
            return cand
        except ExperimentError as exc:
            last = exc
    raise last


#: What the logs up to an experiment determine, refitted before the next one flies.
STAGES = {"balance": ("d22", "a1", "a2", "b2", "c2"), "excite": None, "travel": None}


def _stage_update(paths, start, names, current):
    from .data import IdentificationError, load_logs, prepare
    from .fit import identified_parameters, linear_fit

    try:
        est = linear_fit(prepare(load_logs(paths)), start, names=names)
    except IdentificationError:
        return current   # not enough excitation yet: keep flying with what we have
    new = identified_parameters(est, start, source=f"{start.source} + fit of "
                                f"{', '.join(p.stem for p in paths)}")
    try:
        from ..control.coefficients import Coefficients

        Coefficients.from_parameters(new)
    except ValueError:
        # the controller refuses an off-axis body (a4 != 0): fly with it dropped
        import dataclasses

        new = dataclasses.replace(new, lumped=dataclasses.replace(new.lumped, a4=0.0))
    return new
