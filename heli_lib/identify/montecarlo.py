"""Monte Carlo of identification: many perturbed rigs, each identified and then flown.

Chapter 10's robustness study (:ref:`sec-ctl-robustness`) flies the default controller on
rigs drawn by :meth:`~heli_lib.sim.batched.ParameterBatch.perturbed`; at a 5 % mass spread
about half of them fail. This module repeats that study with identification in between:

1. draw the rigs (:func:`rig_stream`: chapter 10's batch first, :func:`draw_rigs`, with
   chapter 10's spreads, the masses' raised to :data:`SPREAD` ``mass = 0.05``) and
   classify each (:func:`classify_rig`): a rig whose body does not rest on its table (the
   counterweight lifts it), or that fails chapter 10's manoeuvre or a preset even with
   its true parameters, flown from hover as the identified file will be, cannot be flown
   by any identified file with this controller; it does not count and the next draw
   replaces it;
2. count the failures of the default controller on chapter 10's manoeuvre
   (:func:`~heli_lib.sim.batched.simulate_batch` exactly as chapter 10 runs it), on the
   counted rigs and on the first ones drawn;
3. for each counted rig (:func:`study_rig`): fly the bootstrap
   (:mod:`heli_lib.identify.bootstrap`: model-free take-off and hover, which fits the
   gravity) and then a shortened experiment set (:func:`short_experiments`) on the
   simulated rig through :func:`heli_lib.identify.run.run_experiments` (the PID's
   take-off, the hand-over in the air, :mod:`heli_lib.identify.handover`; the safety
   layer; encoder quantization and noise), the rig's true parameters hidden from the
   estimator; fit the linear step (:func:`heli_lib.identify.fit.linear_fit`); compare
   what the controller uses with the truth
   (:func:`heli_lib.identify.hidden.recovery_errors`);
4. fly chapter 10's manoeuvre and the travel and elevation presets on the full plant with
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
from .experiments import full_experiments, short_experiments

__all__ = ["SPREAD", "SEED", "chapter10_reference", "draw_rigs", "rig_parameters",
           "default_failures", "short_experiments", "study_rig", "RigOutcome", "run_study",
           "Study", "hover_ratio", "full_experiments", "rig_time", "rig_stream",
           "classify_rig", "Draw", "CHUNK"]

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


#: Amplitude factors the study tries, in turn (:func:`heli_lib.identify.run.run_experiments`):
#: further down than the run's, for the light rigs' travel (its pitch grows as 1 / u1).
SCALES = (1.0, 0.85, 0.7, 0.55, 0.4, 0.3, 0.2, 0.15, 0.1)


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
                               names=names, progress=False, handover=handover, scales=SCALES)
    except ExperimentError as exc:
        msg = str(exc)
        stage = "bootstrap" if msg.startswith(("bootstrap", "the bootstrap")) else "experiments"
        raise _Stopped(stage, msg) from None
    return [r.path for r in runs]


def study_rig(index: int, true, experiments=None, seed: int = SEED,
              compare_true: bool = True, workdir=None, handover: bool = True) -> RigOutcome:
    """Identify rig ``true`` from ``experiments`` (``experiments(scale=s)`` gives the
    references; default :func:`short_experiments`) and fly the identified file (see the
    module docstring).

    ``seed`` and ``index`` fix the encoder noise. With ``compare_true`` the flights that
    failed, or all of them when the rig was not identified, are flown with the true
    parameters: is the rig flyable at all? ``handover=False`` flies the experiments'
    take-off from the table with the flatness controller instead of the PID's
    (:mod:`heli_lib.identify.handover`).
    """
    from ..params import Parameters
    from .data import IdentificationError, load_logs, prepare
    from .fit import identified_parameters, linear_fit
    from .hidden import recovery_errors

    make = short_experiments if experiments is None else experiments
    noise = _noise(seed, index)
    out = RigOutcome(index, hover_ratio(true), "experiments",
                     rig_time=rig_time(make))
    start = Parameters.default()
    with tempfile.TemporaryDirectory(dir=workdir) as tmp:
        t0 = time.perf_counter()
        try:
            paths = _fly_experiments(Path(tmp), true, make, noise, handover)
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


# -- which rigs count -------------------------------------------------------------------

#: Rigs per draw of :func:`rig_stream`: the first is chapter 10's batch, the next ones replace
#: the rigs that cannot be flown.
CHUNK = 100


def rig_stream(seed: int = SEED, spread=None):
    """Rigs ``(index, Parameters)`` in draw order, without end: chapter 10's batch of
    :data:`CHUNK` rigs at ``seed`` first (so rigs 0..99 are :func:`draw_rigs` ``(100,
    seed)``), then further batches drawn alike at the seeds ``[seed, k]``, k = 1, 2, ...

    >>> s = rig_stream()
    >>> [next(s)[0] for _ in range(3)]
    [0, 1, 2]
    >>> bool((next(s)[1].vector() == draw_rigs(100)[3].vector()).all())
    True
    """
    k = 0
    while True:
        b = _chunk_batch(k, seed, spread)
        for j in range(CHUNK):
            yield k * CHUNK + j, rig_parameters(b, j, f"monte carlo rig {k * CHUNK + j} "
                                                f"(seed {seed})")
        k += 1


def _chunk_batch(k: int, seed: int, spread=None):
    return _batch(CHUNK, seed if k == 0 else [seed, k], spread)


@dataclass
class Draw:
    """A drawn rig classified before the study (:func:`classify_rig`): ``reason`` is empty
    for a rig the controller flies with its true parameters, else why it does not count."""

    index: int
    hover_ratio: float
    reason: str = ""
    true_tracking: dict = field(default_factory=dict)
    wall: float = 0.0

    @property
    def flyable(self) -> bool:
        return not self.reason


def _noise(seed: int, index: int) -> int:
    return 1000 * seed + 10 * index


def classify_rig(index: int, true, seed: int = SEED, config=None) -> Draw:
    """Does rig ``true`` count? The physical rule of the hidden rigs first
    (:func:`heli_lib.identify.hidden.rests_on_table`: with the motors off gravity presses
    the body onto its table, :func:`~heli_lib.identify.hidden.hover_voltage_max`: it
    hovers within the pre-flight rule), then the flights of :data:`FLIGHTS` with the true
    parameters, from hover, with the same encoder noise as the identified file's flights
    will have: a rig on which one of them fails cannot be flown by any identified file
    with this controller.
    """
    from ..rig.config import RigConfig
    from .hidden import hover_voltage_max, rests_on_table

    t0 = time.perf_counter()
    cfg = RigConfig.example() if config is None else config
    d = Draw(index, hover_ratio(true))
    rest = float(cfg.rest_angles[1])
    allowed = cfg.supervisor.hover_margin * cfg.motors.voltage_limit
    if not rests_on_table(true, rest):
        d.reason = (f"does not rest on its table (hover x{d.hover_ratio:+.2f}): the "
                    "counterweight lifts the body off it with the motors off")
    elif hover_voltage_max(true) > allowed:
        d.reason = (f"hovers on more than the pre-flight rule's {allowed:g} V per motor "
                    f"(hover x{d.hover_ratio:+.2f})")
    else:
        noise = _noise(seed, index)
        for k, name in enumerate(FLIGHTS):
            d.true_tracking[name] = _fly(true, true, name, noise + k)
        bad = [k for k, v in d.true_tracking.items() if not math.isfinite(v)]
        if bad:
            d.reason = (f"fails with its true parameters (hover x{d.hover_ratio:+.2f}): "
                        f"{', '.join(bad)} reached a singular configuration")
    d.wall = time.perf_counter() - t0
    return d


# -- the study --------------------------------------------------------------------------

@dataclass
class Study:
    """The outcome of :func:`run_study`: which rigs were drawn and which counted, the
    default controller's failures, and each counted rig's outcome (:class:`RigOutcome`)."""

    n: int
    seed: int
    default_failed: dict          # index -> bool, every drawn rig
    rigs: list                    # RigOutcome of the counted rigs, in draw order
    wall: float
    draws: list = field(default_factory=list)    # Draw of every rig drawn, in order
    complete: bool = True         # False: interrupted, ``rigs`` holds the rigs done so far

    @property
    def failed(self) -> list[int]:
        """Indices of the counted rigs that failed with identification."""
        return [r.index for r in self.rigs if r.failed]

    @property
    def skipped(self) -> list:
        """The drawn rigs that did not count (:class:`Draw`, with the reason)."""
        return [d for d in self.draws if not d.flyable]

    def summary(self) -> list[str]:
        ok = [r for r in self.rigs if r.stage == "identified"]
        used = [r.index for r in self.rigs]
        first = [d.index for d in self.draws if d.index < self.n]
        df_used = sum(bool(self.default_failed.get(i)) for i in used)
        df_first = sum(bool(self.default_failed.get(i)) for i in first)
        counted = sum(d.flyable for d in self.draws)
        lines = ([] if self.complete else
                 [f"cut short: {len(used)} of the {counted} counted rigs identified and flown"])
        lines += [f"{len(used)} flyable rigs (seed {self.seed}, mass spread {SPREAD['mass']:.0%})"
                  f" of {len(self.draws)} drawn; identified file fails on {len(self.failed)}",
                 f"  default file fails on {df_used} of the {len(used)} flyable rigs and on "
                 f"{df_first} of the first {len(first)} drawn (chapter 10's manoeuvre)"]
        kinds = {}
        for d in self.skipped:
            kinds.setdefault(d.reason.split(" (")[0], []).append(d)
        for why, ds in kinds.items():
            hr = [d.hover_ratio for d in ds]
            lines.append(f"  skipped {len(ds)}: {why} (hover ratio {min(hr):+.2f} to "
                         f"{max(hr):+.2f}): rigs {[d.index for d in ds]}")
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
            lum = [r.lumped_error for r in ok]
            fri = [r.friction_error for r in ok]
            lines.append(f"  lumped error worst {100 * max(lum):.2f} % median "
                         f"{100 * np.median(lum):.2f} % (goal 3 %), friction error worst "
                         f"{100 * max(fri):.1f} % median {100 * np.median(fri):.1f} % (goal 25 %)")
        lines.append(f"  wall time {self.wall:.0f} s")
        return lines


def _work(args):
    kind, index, true, experiments, seed = args
    if kind == "classify":
        return classify_rig(index, true, seed)
    return study_rig(index, true, experiments, seed, compare_true=False)


def _ignore_sigint():
    # a Ctrl-C is the parent's to handle: the workers finish the rig they fly
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_study(n: int = 100, seed: int = SEED, workers: int = 2, experiments=None,
              progress: bool = True, rigs=None, on_result=None) -> Study:
    """The whole study (see the module docstring).

    1. Draw rigs (:func:`rig_stream`) and classify each (:func:`classify_rig`) until ``n``
       count; the skipped ones are replaced by the next draws.
    2. The default file on every drawn rig, batched as chapter 10 runs it
       (:func:`~heli_lib.sim.batched.simulate_batch`).
    3. Every counted rig identified and flown (:func:`study_rig`).

    ``workers`` processes share the rigs (``1``: in this process); ``rigs`` restricts the
    study to some indices of the first :data:`CHUNK` drawn (no replacements);
    ``experiments`` as in :func:`study_rig`. ``on_result(outcome)`` is called with each
    :class:`RigOutcome` as it arrives (in draw order). An interrupt (Ctrl-C) while the rigs
    are identified and flown ends the study with the rigs done so far
    (:attr:`Study.complete` False) instead of nothing.
    """
    from concurrent.futures import ProcessPoolExecutor

    from ..sim.batched import simulate_batch

    t0 = time.perf_counter()
    pool = (ProcessPoolExecutor(max_workers=workers, initializer=_ignore_sigint)
            if workers > 1 else None)
    complete = [True]

    def run(jobs, desc, each=None):
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=len(jobs), unit="rig", desc=desc)
        out = []
        it = (pool.map(_work, jobs) if pool is not None else map(_work, jobs))
        try:
            for r in it:
                out.append(r)
                if bar is not None:
                    bar.update(1)
                if each is not None:
                    each(r)
        except KeyboardInterrupt:
            if each is None:
                raise
            complete[0] = False
            if pool is not None:
                pool.shutdown(wait=True, cancel_futures=True)
        finally:
            if bar is not None:
                bar.close()
        return out

    try:
        stream = rig_stream(seed)
        params, draws = {}, []
        if rigs is not None:
            chosen = {int(i) for i in rigs}
            if not chosen or min(chosen) < 0 or max(chosen) >= CHUNK:
                raise ValueError(f"rigs: indices of the first {CHUNK} drawn, got {sorted(chosen)}")
            for i, p in stream:
                if i >= CHUNK:
                    break
                if i in chosen:
                    params[i] = p
            draws = run([("classify", i, params[i], experiments, seed) for i in sorted(chosen)],
                        "classify (true parameters)")
        else:
            need = n
            while need > 0:
                batch = [next(stream) for _ in range(max(need if draws else n, 4))]
                params.update(batch)
                got = run([("classify", i, p, experiments, seed) for i, p in batch],
                          "classify (true parameters)")
                draws.extend(got)
                need = n - sum(d.flyable for d in draws)
        used = [d.index for d in draws if d.flyable][: (None if rigs is not None else n)]
        # draws beyond the n-th flyable one were not needed: they do not count as drawn
        if rigs is None and used:
            draws = [d for d in draws if d.index <= used[-1]]
        default = {}
        for k in sorted({i // CHUNK for i in [d.index for d in draws]}):
            res = simulate_batch(_chunk_batch(k, seed), chapter10_reference(),
                                 estimator="differentiator")
            for j, f in enumerate(res.failed):
                default[k * CHUNK + j] = bool(f)
        flown = {d.index: d for d in draws}

        def arrived(r):
            r.true_tracking = dict(flown[r.index].true_tracking)
            if on_result is not None:
                on_result(r)

        outcomes = run([("study", i, params[i], experiments, seed) for i in used],
                       "identify and fly", each=arrived)
    finally:
        if pool is not None:
            pool.shutdown()
    return Study(n, seed, default, outcomes, time.perf_counter() - t0, draws, complete[0])
