"""Monte Carlo of identification: many perturbed rigs, each identified and then flown.

Chapter 10's robustness study (:ref:`sec-ctl-robustness`) flies the default controller on
rigs drawn by :meth:`~heli_lib.sim.batched.ParameterBatch.perturbed`; at a 5 % mass spread
about half of them fail. This module repeats that study with identification in between:

1. draw the rigs (:func:`draw_rigs`: chapter 10's spreads, the masses' raised to
   :data:`SPREAD` ``mass = 0.05``) and count the failures of the default controller on
   chapter 10's manoeuvre (:func:`default_failures`, :func:`~heli_lib.sim.batched.simulate_batch`
   exactly as chapter 10 runs it);
2. for each rig (:func:`study_rig`): fly the bootstrap (:mod:`heli_lib.identify.bootstrap`:
   model-free take-off and hover, which fits the gravity) and then a shortened experiment
   set (:func:`short_experiments`) on the simulated rig through the rig runtime (take-off,
   safety layer, landing; encoder quantization and noise), the rig's true parameters
   hidden from the estimator; fit the
   linear step (:func:`heli_lib.identify.fit.linear_fit`); compare what the controller
   uses with the truth (:func:`heli_lib.identify.hidden.recovery_errors`);
3. fly chapter 10's manoeuvre and the travel and elevation presets on the full plant with
   friction, the controller given the identified file, and count failures as chapter 10
   does: a run *fails* when the flatness controller reaches a singular configuration
   (``|cos q3|``, ``|cos q2|`` or the decoupling term w too small,
   :class:`~heli_lib.control.errors.SingularityError`).

:func:`run_study` runs the rigs on a process pool with a progress bar; every random draw is
fixed by the seed, so the outcome does not depend on the number of workers.

Examples
--------
>>> rigs = draw_rigs(4, seed=2004)
>>> len(rigs), rigs[0].source
(4, 'monte carlo rig 0 (seed 2004)')
>>> bool(abs(rigs[0].bodies[2].mass / 1.15 - 1) < 0.3)
True
"""
from __future__ import annotations

import dataclasses
import math
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..control.gevrey import Transition
from ..control.reference import Reference, Signal
from .experiments import ExcitedSignal, Multisine

__all__ = ["SPREAD", "SEED", "chapter10_reference", "draw_rigs", "rig_parameters",
           "default_failures", "short_experiments", "study_rig", "RigOutcome", "run_study",
           "Study", "hover_ratio", "full_experiments", "rig_time"]

#: Relative spreads of :meth:`ParameterBatch.perturbed`: chapter 10's, masses at 5 %.
SPREAD = dict(mass=0.05, inertia=0.10, com=0.001, friction=0.3, K_f=0.05)
#: Chapter 10's seed of the study.
SEED = 2004
#: The flights of step 3: chapter 10's manoeuvre and the two presets.
FLIGHTS = ("monte carlo", "travel", "elevation")


def chapter10_reference() -> Reference:
    """Chapter 10's Monte Carlo manoeuvre: travel 45° in 6 s, elevation up 10° in 4 s (8 s).

    >>> ref = chapter10_reference()
    >>> ref.duration, round(math.degrees(ref.evaluate_array(np.array([8.0]), 0)[0, 0, 0]), 1)
    (8.0, 45.0)
    """
    return Reference(Signal(0.0, (Transition(0.5, 6.0, 0.0, math.pi / 4),)),
                     Signal(0.0, (Transition(0.5, 4.0, 0.0, math.radians(-10.0)),)),
                     8.0, "monte carlo")


def _batch(n: int, seed: int, spread=None):
    from ..params import Parameters
    from ..sim.batched import ParameterBatch

    if n < 1:
        raise ValueError(f"the Monte Carlo study needs at least one rig, got n = {n}")
    spread = SPREAD if spread is None else spread
    return ParameterBatch.perturbed(Parameters.default(), n, seed=seed, include_nominal=False,
                                    **spread)


def rig_parameters(batch, i: int, source: str | None = None):
    """Rig ``i`` of a :class:`~heli_lib.sim.batched.ParameterBatch` as a
    :class:`~heli_lib.params.Parameters` (one body each, as the batch perturbs them; no parts).

    >>> from heli_lib.params import Parameters
    >>> b = _batch(3, seed=1)
    >>> bool((rig_parameters(b, 2).vector() == b.p[:, 2]).all())
    True
    """
    from ..params import PARAM_NAMES, Friction
    from ..params.parts import RigidBody

    if not 0 <= i < batch.n:
        raise IndexError(f"rig {i}: the batch has rigs 0..{batch.n - 1}")
    v = dict(zip(PARAM_NAMES, batch.p[:, i].tolist()))
    bodies = []
    for k in (1, 2, 3):
        I = np.array([[v[f"I{k}{a}"] for a in row] for row in
                      (("xx", "xy", "xz"), ("xy", "yy", "yz"), ("xz", "yz", "zz"))])
        bodies.append(RigidBody(v[f"m{k}"], np.array([v[f"{c}{k}"] for c in "xyz"]), I))
    nominal = batch.nominal
    return dataclasses.replace(
        nominal, bodies=tuple(bodies), parts=(), lumped=None,
        friction=Friction(batch.viscous[:, i].copy(), batch.coulomb[:, i].copy(),
                          float(batch.static_ratio[i])),
        actuator=dataclasses.replace(nominal.actuator, K_f=float(batch.K_f[i])),
        source=source or f"batch rig {i}")


def draw_rigs(n: int = 100, seed: int = SEED, spread=None) -> list:
    """``n`` perturbed rigs (Parameters), as chapter 10 draws them but all perturbed."""
    b = _batch(n, seed, spread)
    return [rig_parameters(b, i, f"monte carlo rig {i} (seed {seed})") for i in range(n)]


def hover_ratio(params) -> float:
    """The rig's hover voltage (sum of both motors, at q = 0) over the defaults'.

    Negative when the counterweight lifts the body; near 0 the rig hovers with (almost) no
    thrust, and the flatness controller's singularity u1 = 0 is close.

    >>> from heli_lib.params import Parameters
    >>> hover_ratio(Parameters.default())
    1.0
    """
    from ..params import Parameters
    from ..sim.plant import FullPlant

    def v(p):
        return float(sum(FullPlant(p, friction=False).hover_voltages()))

    return v(params) / v(Parameters.default())


def default_failures(n: int = 100, seed: int = SEED, spread=None):
    """Chapter 10's study at ``spread``: the default controller on every rig (batched,
    filtered differentiator, as in the chapter). Returns the
    :class:`~heli_lib.sim.batched.BatchResult`; ``.failed`` marks the failed rigs."""
    from ..sim.batched import simulate_batch

    return simulate_batch(_batch(n, seed, spread), chapter10_reference(),
                          estimator="differentiator")


# -- the shortened experiment set -------------------------------------------------------

def _schroeder(n):
    return tuple(-math.pi * k * (k + 1) / n for k in range(1, n + 1))


def short_experiments(excite_time: float = 20.0, travel_time: float = 8.0,
                      scale: float = 1.0, travel_scale: float = 1.0) -> dict[str, Reference]:
    """A shortened version of the experiments flown after the bootstrap
    (:data:`heli_lib.identify.run.DEFAULT_SET`).

    The same excitation (multisine lines and amplitudes, travel range) in less time:
    ``excite`` lasts ``excite_time`` s (45 s in the full set) with the same lines;
    ``travel`` turns out by 160° and back in ``travel_time`` s each way (16 s).
    ``validate`` is left out: the Monte Carlo judges the identified file by flying it.
    ``scale`` multiplies every amplitude, ``travel_scale`` the travel multisine of
    ``excite`` once more, as in :func:`~heli_lib.identify.experiments.experiment_set`.

    The defaults are the shortest set tried that identifies as well as the full one: on
    eight rigs of the study (indices 0-4 and 8-10, seed 2004) the full set (150 s of rig
    time with the bootstrap) recovered the lumped ratios within 1.5 % and the friction
    within 100 % (the pitch's viscous coefficient b3, 0.002 N m s/rad on the defaults,
    estimated at 0 on one rig); these defaults (110 s) within 1.9 % and 25.6 %. Fifteen seconds of
    ``excite`` (104 s) gave 2.0 % and 26.9 %, and three rigs over 25 %; the faster
    travel moves pitch faster, which the pitch friction needs.

    >>> refs = short_experiments()
    >>> {k: r.duration for k, r in refs.items()}
    {'excite': 20.0, 'travel': 19.0}
    """
    if not min(excite_time, travel_time, scale) > 0:
        raise ValueError("short_experiments: the times and the scale must be positive, got "
                         f"{excite_time}, {travel_time}, {scale}")

    def deg(x):
        return math.radians(scale * x)

    T = excite_time
    f2, a2 = (0.12, 0.23, 0.41, 0.63, 0.9), (2.1, 1.4, 0.7, 0.3, 0.1)
    f1, a1 = (0.07, 0.13, 0.21, 0.3, 0.55), (2.4, 1.8, 1.0, 0.5, 0.25)
    y2 = ExcitedSignal(Signal(0.0), Multisine(tuple(map(deg, a2)), f2, _schroeder(5), 1.0,
                                              T - 1.0, 4.0))
    y1 = ExcitedSignal(Signal(0.0), Multisine(tuple(deg(travel_scale * x) for x in a1), f1,
                                              _schroeder(5), 1.0, T - 1.0, 4.0))
    excite = Reference(y1, y2, T, "excite")
    a = deg(160.0)
    travel = Reference(Signal(0.0, (Transition(1.0, travel_time, 0.0, a),
                                    Transition(2.0 + travel_time, travel_time, a, 0.0))),
                       Signal(0.0), 3.0 + 2 * travel_time, "travel")
    return {"excite": excite, "travel": travel}


def full_experiments(scale: float = 1.0, travel_scale: float = 1.0) -> dict[str, Reference]:
    """The full experiments flown after the bootstrap, without ``validate``.

    >>> list(full_experiments())
    ['excite', 'travel']
    """
    from .experiments import experiment_set
    from .run import DEFAULT_SET

    return experiment_set([n for n in DEFAULT_SET if n != "validate"], scale=scale,
                          travel_scale=travel_scale)


# -- one rig ----------------------------------------------------------------------------

@dataclass
class RigOutcome:
    """What happened to one rig of the study.

    ``stage`` is ``"identified"`` when the experiments flew and the fit succeeded, else
    where it stopped (``"bootstrap"``, ``"experiments"``, ``"fit"``) with ``reason``.
    ``tracking`` holds the largest tracking error (deg, travel or elevation) of each flight
    of :data:`FLIGHTS` with the identified file, ``inf`` for a failed flight;
    ``failed_flights`` names those that reached a singular configuration.
    ``true_tracking`` is the same with the true parameters, flown only where the identified
    file failed or was not made (is the rig flyable at all?).
    """

    index: int
    hover_ratio: float
    stage: str
    reason: str = ""
    errors: dict = field(default_factory=dict)
    tracking: dict = field(default_factory=dict)
    failed_flights: list = field(default_factory=list)
    true_tracking: dict = field(default_factory=dict)
    rig_time: float = 0.0
    wall: dict = field(default_factory=dict)

    @property
    def failed(self) -> bool:
        """Not identified, or a flight with the identified file failed."""
        return self.stage != "identified" or bool(self.failed_flights)

    @property
    def lumped_error(self) -> float:
        """Largest relative error of the controller's ratios (nan if not identified)."""
        v = [abs(x) for k, x in self.errors.items() if "/" in k]
        return max(v) if v else math.nan

    @property
    def friction_error(self) -> float:
        """Largest relative error of the friction coefficients (nan if not identified)."""
        v = [abs(x) for k, x in self.errors.items() if "/" not in k]
        return max(v) if v else math.nan


def _fly(ctl_params, true, name: str, seed: int) -> float:
    """Largest tracking error (deg) of flight ``name``; inf if it reached a singularity."""
    from ..control.errors import SingularityError
    from ..sim.scenarios import make_scenario

    mc = name == "monte carlo"   # chapter 10 flies it with the filtered differentiator
    scn = make_scenario("travel" if mc else name, params=ctl_params, plant_params=true,
                        noise_counts=0.2, seed=seed,
                        estimator="differentiator" if mc else "observer")
    if mc:
        from ..control.select import make_controller

        scn.reference = chapter10_reference()
        scn.controller = make_controller("flatness", ctl_params, scn.reference)
    try:
        return float(max(scn.run().max_errors_deg()))
    except SingularityError:
        return math.inf


def rig_time(experiments=None, handover: bool = True) -> float:
    """Rig time, s, of the bootstrap and ``experiments(scale=1)`` (default
    :func:`short_experiments`), take-offs and landings included (with ``handover`` the
    PID's, :mod:`heli_lib.identify.handover`).

    >>> rig_time(), rig_time(full_experiments), rig_time(handover=False)
    (110.5, 151.5, 109.5)
    """
    from ..rig.config import RigConfig
    from .bootstrap import bootstrap_plan
    from .experiments import total_rig_time

    cfg = RigConfig.example()
    plan, _ = bootstrap_plan(float(cfg.rest_angles[1]), sample_time=1.0 / cfg.board.sample_rate)
    make = short_experiments if experiments is None else experiments
    return plan.duration + total_rig_time(make(scale=1.0), handover=handover)


def _true_flights(out: RigOutcome, true, noise: int) -> RigOutcome:
    t0 = time.perf_counter()
    for k, name in enumerate(FLIGHTS):
        out.true_tracking[name] = _fly(true, true, name, noise + k)
    out.wall["true flights"] = time.perf_counter() - t0
    return out


class _Stopped(RuntimeError):
    """Identification stopped at ``stage`` ("bootstrap" or "experiments") for ``reason``."""

    def __init__(self, stage: str, reason: str):
        super().__init__(reason)
        self.stage, self.reason = stage, reason


def _fly_experiments(out_dir: Path, true, make, seed: int, handover: bool = True):
    """The bootstrap, then the experiments of ``make``, each fitted before the next flies,
    on the sim rig whose plant is ``true``:
    :func:`heli_lib.identify.run.run_experiments` with the experiment set ``make``.
    Returns the log paths; a refusal or a fault raises :class:`_Stopped`."""
    from .experiments import ExperimentError
    from .run import run_experiments

    names = list(make(scale=1.0))
    try:
        runs = run_experiments(out_dir, plant_params=true, seed=seed, experiments=make,
                               names=names, progress=False, handover=handover)
    except ExperimentError as exc:
        msg = str(exc)
        stage = "bootstrap" if msg.startswith(("bootstrap", "the bootstrap")) else "experiments"
        raise _Stopped(stage, msg) from None
    return [r.path for r in runs]


def study_rig(index: int, true, experiments=None, seed: int = SEED,
              compare_true: bool = True, workdir=None) -> RigOutcome:
    """Identify rig ``true`` from ``experiments`` (``experiments(scale=s)`` gives the
    references; default :func:`short_experiments`) and fly the identified file (see the
    module docstring).

    ``seed`` and ``index`` fix the encoder noise. With ``compare_true`` the flights that
    failed, or all of them when the rig was not identified, are flown with the true
    parameters: is the rig flyable at all?
    """
    from ..params import Parameters
    from .data import IdentificationError, load_logs, prepare
    from .fit import identified_parameters, linear_fit
    from .hidden import recovery_errors

    make = short_experiments if experiments is None else experiments
    noise = 1000 * seed + 10 * index
    out = RigOutcome(index, hover_ratio(true), "experiments",
                     rig_time=rig_time(make))
    start = Parameters.default()
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        t0 = time.perf_counter()
        try:
            paths = _fly_experiments(Path(tmp), true, make, noise)
        except _Stopped as exc:   # a refusal or a fault is this rig's outcome
            out.stage, out.reason = exc.stage, exc.reason
            out.wall["experiments"] = time.perf_counter() - t0
            return _true_flights(out, true, noise) if compare_true else out
        out.wall["experiments"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        out.stage = "fit"
        try:
            ident = identified_parameters(linear_fit(prepare(load_logs(paths)), start), start)
        except IdentificationError as exc:
            out.reason = f"{type(exc).__name__}: {exc}"
            return _true_flights(out, true, noise) if compare_true else out
        out.wall["fit"] = time.perf_counter() - t0
    out.stage = "identified"
    out.errors = {k: float(v) for k, v in recovery_errors(ident, true).items()}
    t0 = time.perf_counter()
    for k, name in enumerate(FLIGHTS):
        out.tracking[name] = _fly(ident, true, name, noise + k)
        if not math.isfinite(out.tracking[name]):
            out.failed_flights.append(name)
            if compare_true:
                out.true_tracking[name] = _fly(true, true, name, noise + k)
    out.wall["flights"] = time.perf_counter() - t0
    return out


# -- the study --------------------------------------------------------------------------

@dataclass
class Study:
    """The outcome of :func:`run_study`: the default controller's failures and each rig's."""

    n: int
    seed: int
    default_failed: np.ndarray
    rigs: list
    wall: float

    @property
    def failed(self) -> list[int]:
        """Indices of the rigs that failed with identification."""
        return [r.index for r in self.rigs if r.failed]

    def summary(self) -> list[str]:
        ok = [r for r in self.rigs if r.stage == "identified"]
        lines = [f"{self.n} rigs (seed {self.seed}, mass spread {SPREAD['mass']:.0%}): "
                 f"default file fails on {int(self.default_failed.sum())} (chapter 10's "
                 f"manoeuvre); identified file fails on {len(self.failed)}"]
        stages = {}
        for r in self.rigs:
            if r.stage != "identified":
                stages.setdefault(r.stage, []).append(r.index)
        for s, idx in stages.items():
            lines.append(f"  not identified ({s} failed): rigs {idx}")
        for name in FLIGHTS:
            e = [r.tracking[name] for r in ok]
            bad = [r.index for r in ok if name in r.failed_flights]
            fin = [x for x in e if math.isfinite(x)]
            if fin:
                lines.append(f"  {name}: worst tracking error {max(fin):.3f}° (median "
                             f"{np.median(fin):.3f}°) over {len(fin)} flights; failed: "
                             f"{bad or 'none'}")
        if ok:
            lines.append(f"  worst lumped error {100 * max(r.lumped_error for r in ok):.2f} % "
                         f"(goal 3 %), worst friction error "
                         f"{100 * max(r.friction_error for r in ok):.1f} % (goal 25 %)")
        lines.append(f"  wall time {self.wall:.0f} s")
        return lines


def _study_one(args):
    index, true, experiments, seed, compare_true = args
    return study_rig(index, true, experiments, seed, compare_true)


def run_study(n: int = 100, seed: int = SEED, workers: int = 2, experiments=None,
              compare_true: bool = True, progress: bool = True, rigs=None) -> Study:
    """The whole study: defaults (batched) first, then every rig identified and flown.

    ``workers`` processes share the rigs (``1``: in this process); ``rigs`` restricts the
    study to some indices of the ``n`` drawn; ``experiments`` as in :func:`study_rig`.
    """
    from concurrent.futures import ProcessPoolExecutor, as_completed

    t0 = time.perf_counter()
    default = default_failures(n, seed)
    params = draw_rigs(n, seed)
    todo = list(range(n)) if rigs is None else list(rigs)
    jobs = [(i, params[i], experiments, seed, compare_true) for i in todo]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), unit="rig", desc="identify and fly")
    done = {}
    if workers <= 1:
        for j in jobs:
            done[j[0]] = _study_one(j)
            if bar is not None:
                bar.update(1)
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futs = [pool.submit(_study_one, j) for j in jobs]
            for f in as_completed(futs):
                r = f.result()
                done[r.index] = r
                if bar is not None:
                    bar.update(1)
    if bar is not None:
        bar.close()
    return Study(n, seed, default.failed.copy(), [done[i] for i in todo],
                 time.perf_counter() - t0)
