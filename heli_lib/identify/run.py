"""Fly the identification experiments on a rig and write one run log per experiment.

First the bootstrap (:mod:`heli_lib.identify.bootstrap`): model-free take-off and hover at
three elevations, which fits the gravity (a1, a2, a4) so that the flatness controller
flies the experiments on a rig whose balance the start file does not know. Its dithered
hovers take the place of the ``balance`` experiment in the default set; ``balance`` can
still be asked for by name.

>>> import math, tempfile, pathlib
>>> out = pathlib.Path(tempfile.mkdtemp())
>>> runs = run_experiments(out, names=["validate"], progress=False)
>>> [(r.name, r.result.status, r.path.name) for r in runs]
[('bootstrap', 'complete', 'bootstrap.csv'), ('validate', 'complete', 'validate.csv')]
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

from .experiments import (LANDING_TIME, MAX_RIG_TIME, TAKEOFF_TIME, ExperimentError,
                          check_envelope, experiment_set, total_rig_time)

__all__ = ["run_experiments", "ExperimentRun", "DEFAULT_SET"]

#: The experiments flown after the bootstrap when none are named.
DEFAULT_SET = ("excite", "travel", "validate")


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
                    staged: bool = True, controller: str = "flatness",
                    bootstrap: bool = True, plant_rest_offset: float = 0.0,
                    handover: bool | None = None, experiments=None,
                    scales=None) -> list[ExperimentRun]:
    """Fly the bootstrap, then the experiments ``names``; write ``<out_dir>/<name>.csv``.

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
        Sim rig only: pacing, encoder noise seed (experiment k uses ``seed + k``, the
        bootstrap ``seed + len(names)``), noise.
    confirm : callable, optional
        ``confirm(rig) -> bool`` asked once before the first real motor spins.
    staged : bool
        After each experiment, fit what the logs so far determine (the linear step, about a
        second) and fly the next experiment with it: after ``balance`` d22, a1, a2 and the
        elevation friction, after ``excite`` everything. The rig's own hover thrust and
        inertias make the later, livelier experiments safer than the start file would.
    controller : {"flatness", "lqr"}
        The controller that flies the experiments (:mod:`heli_lib.control.select`).
    bootstrap : bool
        Fly the bootstrap first (``bootstrap.csv``) and the experiments with its gravity fit
        (:func:`heli_lib.identify.bootstrap.run_bootstrap`). ``names`` defaults to
        :data:`DEFAULT_SET` with it, to all experiments without.
    plant_rest_offset : float
        Sim rig only: the true rest elevation minus the rig file's, rad (the encoders read
        the elevation off by this; :class:`heli_lib.rig.sim_rig.SimRig`).
    handover : bool, optional
        Take off and land with the bootstrap's model-free PID and hand over to the
        flatness controller in the air (:mod:`heli_lib.identify.handover`); the default
        with the flatness controller and the bootstrap (the PID's lift starts from what
        the bootstrap's fit says the table needs). Without, the flatness controller flies
        the take-off from the table too (:class:`~heli_lib.rig.plan.FlightPlan`).
    experiments : callable, optional
        ``experiments(scale=s, travel_scale=r) -> {name: Reference}``: the set to fly
        (``names`` picks from it). Default
        :func:`~heli_lib.identify.experiments.experiment_set`.
    scales : floats, optional
        Amplitude factors tried in turn when the rig as fitted so far needs more pitch than
        allowed (default :data:`SCALES`).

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
    from ..rig.supervisor import PlanError

    params = Parameters.default() if params is None else params
    start = fly = params
    if (plant_params is not None or plant_rest_offset) and rig != "sim":
        raise ExperimentError("plant_params and plant_rest_offset are for the simulated rig "
                              "only: a real rig is its own plant")
    if handover is None:
        handover = controller == "flatness" and bootstrap
    elif handover and controller != "flatness":
        raise ExperimentError(f"the hand-over in the air is to the flatness controller; "
                              f"controller {controller!r} takes off itself (handover=False)")
    if config is not None and not isinstance(config, RigConfig):
        config = RigConfig.from_toml(config)
    cfg = RigConfig.example() if config is None else config
    make = _experiment_maker(experiments)
    if names is None:
        names = (list(make(scale=1.0)) if experiments is not None
                 else list(DEFAULT_SET) if bootstrap else None)
    refs = _pick(make(scale=1.0), names)
    if bootstrap:
        # each experiment is flown at the largest amplitude the bootstrap's fit allows:
        # refuse now a set of which not even the gentlest version fits the start file
        for name in refs:
            _safe_version(name, refs[name], params, cfg, make=make, scales=scales,
                          handover=handover)
    else:
        check_envelope(refs, params, cfg, rig_time=False)
    total = total_rig_time(refs, handover=handover)
    out_dir = Path(out_dir)
    runs: list[ExperimentRun] = []

    def sim_kw(k):
        return ({"speedup": speedup, "params": plant_params or start, "seed": seed + k,
                 "noise_counts": noise_counts, "rest_offset": plant_rest_offset}
                if rig == "sim" else {})

    if bootstrap:
        from .bootstrap import bootstrap_plan, check_bootstrap_envelope

        try:
            check_bootstrap_envelope(cfg)
        except PlanError as exc:
            raise ExperimentError(str(exc)) from None
        plan, _ = bootstrap_plan(float(cfg.rest_angles[1]), sample_time=1.0 / cfg.board.sample_rate)
        total += plan.duration
    if total > MAX_RIG_TIME:
        raise ExperimentError(f"the {'bootstrap and the ' if bootstrap else ''}experiments "
                              f"take {total:.1f} s of rig time, more than {MAX_RIG_TIME:g} s")
    out_dir.mkdir(parents=True, exist_ok=True)

    confirmed = [confirm is None]

    def connected(kw):
        # asked once, before the first real motor spins
        rig_obj = connect(rig, config, **kw)
        if not confirmed[0] and not confirm(rig_obj):
            rig_obj.close()
            raise ExperimentError("not confirmed; the motors stayed off")
        confirmed[0] = True
        return rig_obj

    if bootstrap:
        from .bootstrap import run_bootstrap

        rig_obj = connected(sim_kw(len(refs)))
        if progress:
            print(f"bootstrap: model-free take-off and hover at three elevations "
                  f"({plan.duration:.0f} s)", file=sys.stderr)
        try:
            boot = run_bootstrap(rig_obj, out_dir / "bootstrap.csv", params=start, status=status,
                                 overwrite=overwrite)
        except PlanError as exc:
            raise ExperimentError(f"bootstrap: {exc}") from None
        runs.append(ExperimentRun("bootstrap", boot.result, Path(boot.path)))
        if boot.result.status != "complete":
            raise ExperimentError(f"the bootstrap ended by {boot.result.status}: "
                                  f"{boot.result.reason}; its log is {boot.path}")
        fly = _flyable(boot.params)
    fitted_all = False
    for k, (name, ref) in enumerate(refs.items()):
        kw = sim_kw(k)
        takeoff = TAKEOFF_TIME
        if fly is not start:  # a new estimate: the next experiment must still be safe with it
            # once a stage fitted everything (the pitch dynamics too), the envelope's own
            # pitch limit holds, not the cautious PITCH_MAX_DEG
            ref, takeoff = _safe_version(name, ref, fly, cfg, _travel_scale(fly, start),
                                         make=make, scales=scales, handover=handover,
                                         pitch_max_deg=math.inf if fitted_all else PITCH_MAX_DEG)
        if progress:
            print(f"experiment {k + 1}/{len(refs)}: {name} ({ref.duration:.0f} s + take-off "
                  f"and landing{', hand-over in the air' if handover else ''})",
                  file=sys.stderr)
        for attempt in range(1 + HANDOVER_RETRIES * handover):
            rig_obj = connected(kw)
            try:
                if handover:
                    from .handover import run_handover

                    result, path = run_handover(rig_obj, ref, out=out_dir / f"{name}.csv",
                                                params=fly, status=status,
                                                overwrite=overwrite or attempt > 0)
                else:
                    result, path = run_experiment(rig_obj, ref, out=out_dir / f"{name}.csv",
                                                  params=fly, status=status,
                                                  takeoff_time=takeoff,
                                                  landing_time=takeoff * LANDING_TIME / TAKEOFF_TIME,
                                                  overwrite=overwrite, controller=controller)
            except PlanError as exc:   # refused before the rig started
                raise ExperimentError(f"experiment {name!r}: {exc}") from None
            if not (result.status == "fault" and result.fault_kind == "handover"):
                break
            # the PID's hover had not settled when the flight was to start, and the PID
            # landed the body: take off once more (its log is flown again)
            if progress:
                print(f"  {result.reason}; taking off again", file=sys.stderr)
            if rig == "sim":
                kw = dict(kw, seed=kw["seed"] + RETRY_SEED)
        runs.append(ExperimentRun(name, result, Path(path)))
        if result.status != "complete":
            raise ExperimentError(f"experiment {name!r} ended by {result.status}: "
                                  f"{result.reason}; its log is {path}")
        if staged and k < len(refs) - 1 and name in STAGES:
            fly, complete = _stage_update([r.path for r in runs], start, STAGES[name], fly)
            fitted_all = fitted_all or complete
    return runs


def _experiment_maker(experiments):
    """``make(scale, travel_scale) -> {name: Reference}`` of ``experiments`` (default:
    :func:`~heli_lib.identify.experiments.experiment_set`, all of them)."""
    if experiments is None:
        return lambda scale=1.0, travel_scale=1.0: experiment_set(None, scale, travel_scale)
    return experiments


def _pick(refs, names):
    if names is None:
        return refs
    for n in names:
        if n not in refs:
            raise ExperimentError(f"unknown experiment {n!r}: expected one of {', '.join(refs)}")
    return {n: refs[n] for n in names}


#: Take-offs flown again after a refused hand-over (the PID's hover had not settled when
#: the flight was to start; the PID landed the body). On a light rig with an off-axis body
#: the pitch can still swing when the 2 s of hover end: hidden rig 15's third take-off
#: (±2.5° of pitch at 0.7 Hz, its travel stuck 2.5° off by its friction) was refused at
#: 5.1°/s, its first two had settled. Each costs the take-off and landing, about 12 s.
HANDOVER_RETRIES = 1
#: A sim rig's encoder-noise seed moves by this for a take-off flown again.
RETRY_SEED = 7919


#: Amplitude factors tried, in order, when a refitted rig needs more pitch than allowed (a
#: light rig's small thrust needs much pitch for the travel's acceleration).
SCALES = (1.0, 0.85, 0.7, 0.55, 0.4, 0.3)


#: Nominal pitch an experiment may need once the rig's gravity is known, deg: the flatness
#: controller's pitch overshoots on a rig whose pitch dynamics are not identified yet.
PITCH_MAX_DEG = 15.0
#: Most the travel multisine of ``excite`` grows on a rig that needs more hover thrust.
MAX_TRAVEL_SCALE = 2.5


def _travel_scale(params, start) -> float:
    """Hover thrust of ``params`` relative to ``start`` (within 1 and MAX_TRAVEL_SCALE):
    the travel multisine scaled by it asks the same pitch of a heavier rig as of the start
    file. A lighter rig keeps the travel multisine (its travel excites d11 and the travel
    friction; shrunk with its pitch, too little is left of it): the amplitude factors of
    :data:`SCALES` keep its pitch inside the envelope."""
    from ..control.coefficients import Coefficients

    r = Coefficients.from_parameters(params).hover_thrust() / Coefficients.from_parameters(
        start).hover_thrust()
    return float(min(max(r, 1.0), MAX_TRAVEL_SCALE))


#: Take-off times tried, in order (the landing scales with it): a light rig hovers on
#: little thrust, and a quick climb from the table would need even less when it slows
#: down (the controller's singularity w = 0 comes near). Each step adds 3 s of rig time
#: per experiment to what the budget check counted (the nominal times).
TAKEOFF_TIMES = (TAKEOFF_TIME, 1.3 * TAKEOFF_TIME, 1.6 * TAKEOFF_TIME)


def _safe_version(name, ref, params, cfg, travel_scale: float = 1.0, make=None, scales=None,
                  handover: bool = False, pitch_max_deg: float | None = None):
    """``(reference, take-off time)``: the largest of ``scales`` (default :data:`SCALES`) of
    experiment ``name`` of ``make`` (default
    :func:`~heli_lib.identify.experiments.experiment_set`; its travel multisine grown by
    ``travel_scale``) that stays inside the envelope with ``params`` (the pitch within
    ``pitch_max_deg`` too; default :data:`PITCH_MAX_DEG`, ``inf``: the envelope's limit
    alone), and with it the
    shortest of :data:`TAKEOFF_TIMES` whose plan passes the plan check. With ``handover``
    the take-off is the PID's: the plan check covers the reference alone
    (:func:`heli_lib.identify.handover.check_handover`). A rig found lighter or heavier
    than believed needs other excitation."""
    from ..rig.plan import FlightPlan
    from ..rig.supervisor import PlanError, check_plan

    make = _experiment_maker(make)
    pitch_max_deg = PITCH_MAX_DEG if pitch_max_deg is None else pitch_max_deg
    pitch_max_deg = None if pitch_max_deg == math.inf else pitch_max_deg   # the envelope's
    act = params.actuator.on_rig(cfg.motors)
    last = None
    for s in (SCALES if scales is None else scales):
        cand = make(scale=s, travel_scale=travel_scale)[name]
        try:
            check_envelope({name: cand}, params, cfg, pitch_max_deg=pitch_max_deg, rig_time=False)
        except ExperimentError as exc:
            last = exc
            continue
        if handover:
            from .handover import check_handover, handover_plan

            try:
                check_handover(params, handover_plan(cand, float(cfg.rest_angles[1]), 0.01),
                               act, cfg)
                return cand, TAKEOFF_TIME
            except PlanError as exc:
                last = ExperimentError(f"experiment {name!r}: {exc}")
                continue
        for T in TAKEOFF_TIMES:
            try:
                plan = FlightPlan(cand, float(cfg.rest_angles[1]), takeoff_time=T,
                                  landing_time=T * LANDING_TIME / TAKEOFF_TIME, sample_time=0.01)
                check_plan(params, plan, act, cfg.supervisor)
                return cand, T
            except PlanError as exc:
                last = ExperimentError(f"experiment {name!r}: {exc}")
    raise last


#: What the logs up to an experiment determine, refitted before the next one flies
#: (the bootstrap's log among them when it flew).
STAGES = {"balance": ("d22", "a1", "a2", "a4", "b2", "c2"), "excite": None, "travel": None}


#: The coordinates only the travel equation carries.
TRAVEL_ONLY = ("d11", "b1", "c1")


def _stage_update(paths, start, names, current):
    from .data import IdentificationError, load_logs, prepare
    from .fit import identified_parameters, linear_fit
    from .model import ESTIMATED

    """``(parameters, complete)``: the linear step on ``paths`` for the coordinates
    ``names`` (None: all), the others kept from ``current``; ``complete`` when all were
    fitted. Without the excitation it needs, ``current`` (and False)."""
    data = prepare(load_logs(paths))
    complete = names is None
    try:
        est = linear_fit(data, start, names=names)
    except IdentificationError:
        if names is not None:
            return current, False   # not enough excitation yet: keep flying with what we have
        # a light rig's excitation, scaled down for its pitch, may leave the travel too slow
        # for its equation (below the stick rate): fit the rest, the travel's later
        names, complete = [n for n in ESTIMATED if n not in TRAVEL_ONLY], False
        try:
            est = linear_fit(data, start, names=names)
        except IdentificationError:
            return current, False
    new = identified_parameters(est, start, source=f"{start.source} + fit of "
                                f"{', '.join(p.stem for p in paths)}")
    if "travel" not in {p.stem for p in paths}:
        new = _travel_of(current, new)
    if names is not None and current.lumped is not None:
        # what this stage did not fit stays what the last stage (or the bootstrap) found
        import dataclasses

        fitted = {n for n in names if n in ("a1", "a2", "a3", "a4", "d11", "d22", "d33")}
        keep = {k: getattr(current.lumped, k) for k in ("a1", "a2", "a3", "a4", "d11", "d22",
                                                        "d33") if k not in fitted}
        new = dataclasses.replace(new, lumped=dataclasses.replace(new.lumped, **keep))
    return _flyable(new), complete


def _travel_of(current, new):
    """``new`` with the travel's coordinates (d11, b1, c1; :data:`TRAVEL_ONLY`) of ``current``.

    The travel experiment is what determines them. Fitted before it flew, from the slow
    travel of ``excite`` (on a light rig mostly stuck, at rates up to 0.05 rad/s), they
    were far off on two Monte Carlo rigs at 0.6 times the default hover voltage: d11 at
    0.71 kg m² (true 1.08), and b1 = 0, c1 = 0.087 N m (true 0.035 N m s, 0.017 N m) on the
    other. Sized on them, the travel experiment either ran into the pitch stop (its pitch
    grows with d11) or found no amplitude that fits the envelope
    (:func:`~heli_lib.identify.experiments.friction_pitch`). Until the travel has flown,
    the experiments are flown and sized on the travel coordinates believed before.
    """
    import dataclasses

    import numpy as np

    from ..control.coefficients import Coefficients

    b, c = np.array(new.friction.viscous, float), np.array(new.friction.coulomb, float)
    b[0], c[0] = current.friction.viscous[0], current.friction.coulomb[0]
    new = dataclasses.replace(new, friction=dataclasses.replace(new.friction, viscous=b,
                                                                coulomb=c))
    if new.lumped is not None:
        d11 = Coefficients.from_parameters(current, approximate=True).d11
        new = dataclasses.replace(new, lumped=dataclasses.replace(new.lumped, d11=d11))
    return new


def _flyable(new):
    try:
        from ..control.coefficients import Coefficients

        Coefficients.from_parameters(new)
    except ValueError:
        # the controller refuses an off-axis body (a4 != 0): fly with it dropped
        import dataclasses

        new = dataclasses.replace(new, lumped=dataclasses.replace(new.lumped, a4=0.0))
    return new
