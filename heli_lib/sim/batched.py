"""Many closed-loop runs at once on numpy arrays: Monte-Carlo robustness studies.

Each of N runs has its own plant (perturbed masses, centres of mass, inertias, friction and
motor constant); all share the nominal controller, the reference, the encoders' resolution
and the 1 ms zero-order hold, exactly as :func:`heli_lib.sim.closed_loop.simulate` does for
one run. Every operation of the scalar loop is done elementwise over the runs: the plant
(``heli_lib/generated/plant_numpy.py``, Bogacki-Shampine with located stick/slip events,
per-run step sizes), the friction modes, the encoders, the velocity filter and the
flatness controller (``heli_lib/generated/controller_numpy.py``). The nominal run
(``ParameterBatch.perturbed(..., include_nominal=True)``, run 0) reproduces the scalar
simulation; a test checks it.

By default (``engine="auto"``) the batch runs on the compiled engine
(:mod:`heli_lib.fast`): each rig's scalar loop compiled, the rigs spread over all cores of
the machine; ``engine="python"`` runs the numpy code of this module. A study too large for
one machine is split into batches with different seeds, and an existing engine such as Dask
(``client.map(study, seeds)``, each task calling :func:`simulate_batch`) runs them on a
cluster; the README shows the few lines. heli_lib has no scheduler of its own.

Examples
--------
>>> import heli_lib
>>> from heli_lib.control.reference import elevation_preset
>>> batch = ParameterBatch.perturbed(heli_lib.Parameters.default(), 8, seed=1)
>>> res = simulate_batch(batch, elevation_preset(), duration=0.5)
>>> res.max_error_deg.shape, bool(res.failed.any())
((2, 8), False)
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np

from ..generated import plant_numpy
from ..params import PARAM_NAMES
from .friction import settle_modes_batch, solve3
from .sensors import Encoders

__all__ = ["ParameterBatch", "BatchPlant", "BatchResult", "simulate_batch"]

_IDX = {n: i for i, n in enumerate(PARAM_NAMES)}


@dataclass(frozen=True)
class ParameterBatch:
    """N parameter sets: ``p`` (38, N) in PARAM_NAMES order, friction (3, N) arrays,
    ``K_f`` (N,) and the common actuator limits (``actuator``, whose K_f is the nominal)."""

    p: np.ndarray
    viscous: np.ndarray
    coulomb: np.ndarray
    static_ratio: np.ndarray
    K_f: np.ndarray
    actuator: object
    nominal: object = None

    @property
    def n(self) -> int:
        return self.p.shape[1]

    @classmethod
    def perturbed(cls, params, n: int, seed: int = 0, mass: float = 0.01, inertia: float = 0.05,
                  com: float = 0.0005, friction: float = 0.3, K_f: float = 0.02,
                  include_nominal: bool = True) -> "ParameterBatch":
        """Random rigs around ``params``: relative standard deviations ``mass``, ``inertia``
        (each body's inertia scaled as a whole, so it stays positive definite), ``friction``
        (each coefficient), ``K_f``; ``com`` is an absolute standard deviation in m of each
        centre-of-mass coordinate. Geometry (axes, motor positions) is kept. Run 0 is the
        nominal rig when ``include_nominal``.
        """
        if n < 1:
            raise ValueError(f"ParameterBatch: need at least one run, got n = {n}")
        rng = np.random.default_rng(seed)
        p = np.repeat(np.asarray(params.vector(), float)[:, None], n, axis=1)
        for i in (1, 2, 3):
            p[_IDX[f"m{i}"]] *= 1 + mass * rng.standard_normal(n)
            for c in "xyz":
                p[_IDX[f"{c}{i}"]] += com * rng.standard_normal(n)
            scale = np.exp(inertia * rng.standard_normal(n))   # positive, mean about 1
            for key in ("xx", "xy", "xz", "yy", "yz", "zz"):
                p[_IDX[f"I{i}{key}"]] *= scale
        fr = params.friction
        visc = np.asarray(fr.viscous, float)[:, None] * np.exp(friction * rng.standard_normal((3, n)))
        coul = np.asarray(fr.coulomb, float)[:, None] * np.exp(friction * rng.standard_normal((3, n)))
        kf = params.actuator.K_f * (1 + K_f * rng.standard_normal(n))
        ratio = np.full(n, float(fr.static_ratio))
        if include_nominal:
            p[:, 0] = params.vector()
            visc[:, 0], coul[:, 0], kf[0] = fr.viscous, fr.coulomb, params.actuator.K_f
        if (p[[_IDX[f"m{i}"] for i in (1, 2, 3)]] <= 0).any() or (kf <= 0).any():
            raise ValueError("ParameterBatch: perturbation too large (a mass or K_f <= 0)")
        return cls(p, visc, coul, ratio, kf, params.actuator, params)

    def run_params(self, i: int):
        """Run ``i`` as a parameter object the scalar plant takes (``vector()``, ``friction``,
        ``actuator``)."""
        from ..params import Friction

        return SimpleNamespace(
            vector=lambda: self.p[:, i].copy(),
            friction=Friction(self.viscous[:, i].copy(), self.coulomb[:, i].copy(),
                              float(self.static_ratio[i])),
            actuator=replace(self.actuator, K_f=float(self.K_f[i])))


class BatchPlant:
    """The full plant for N runs; state arrays ``q``, ``v`` (3, N), modes ``stuck``, ``dirs``."""

    def __init__(self, batch: ParameterBatch, friction: bool = True):
        self.batch = batch
        n = batch.n
        self.k = [np.broadcast_to(np.asarray(c, float), (n,)).copy()
                  for c in plant_numpy.plant_constants(batch.p)]
        z = np.zeros((3, n))
        self.viscous = batch.viscous if friction else z
        self.coulomb = batch.coulomb if friction else z
        self.static = self.coulomb * batch.static_ratio
        self.active = bool(friction)
        self.K_f, self.actuator = batch.K_f, batch.actuator
        self.reset()

    def reset(self, q=None, v=None):
        n = self.batch.n
        self.q = np.zeros((3, n)) if q is None else np.array(q, float).reshape(3, n)
        self.v = np.zeros((3, n)) if v is None else np.array(v, float).reshape(3, n)
        self.stuck = (self.v == 0.0) & self.active
        self.dirs = np.where(self.v >= 0, 1.0, -1.0)
        self._cache = None
        self._scalar: dict = {}
        self.events = 0

    def terms(self, q, v):
        return plant_numpy.plant_terms(q, v, self.k)

    @staticmethod
    def _D(t):
        return np.array([[t[0], t[1], t[2]], [t[1], t[3], t[4]], [t[2], t[4], t[5]]])

    @staticmethod
    def _rhs(t, Fb, Ff):
        return np.array([t[9] * Fb + t[10] * Ff - t[6], t[11] * Fb + t[12] * Ff - t[7],
                         t[13] * Fb + t[14] * Ff - t[8]])

    def _acc(self, t, v, Fb, Ff, stuck, dirs):
        D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, B12, B21, B22, B31, B32 = t
        b, c = self.viscous, self.coulomb
        s1, s2, s3 = stuck
        r1 = np.where(s1, 0.0, B11 * Fb + B12 * Ff - h1 - b[0] * v[0] - c[0] * dirs[0])
        r2 = np.where(s2, 0.0, B21 * Fb + B22 * Ff - h2 - b[1] * v[1] - c[1] * dirs[1])
        r3 = np.where(s3, 0.0, B31 * Fb + B32 * Ff - h3 - b[2] * v[2] - c[2] * dirs[2])
        one, zero = 1.0, 0.0
        return np.array(solve3(np.where(s1, one, D11), np.where(s1, zero, D12),
                               np.where(s1, zero, D13), np.where(s2, zero, D12),
                               np.where(s2, one, D22), np.where(s2, zero, D23),
                               np.where(s3, zero, D13), np.where(s3, zero, D23),
                               np.where(s3, one, D33), r1, r2, r3))

    def _hold(self, t, v, Fb, Ff, stuck, dirs, a=None):
        """Holding torques of stuck joints (D a - rhs); 0 elsewhere. ``a``: the
        accelerations at (t, v) if known."""
        a = self._acc(t, v, Fb, Ff, stuck, dirs) if a is None else a
        D, rhs = self._D(t), self._rhs(t, Fb, Ff)
        return np.where(stuck, np.einsum("ijn,jn->in", D, a) - rhs, 0.0)

    def _bs3(self, q, v, t, h, Fb, Ff, stuck, dirs, a1=None):
        if a1 is None:
            a1 = self._acc(t, v, Fb, Ff, stuck, dirs)
        x = v + 0.5 * h * a1
        a2 = self._acc(self.terms(q + 0.5 * h * v, x), x, Fb, Ff, stuck, dirs)
        y = v + 0.75 * h * a2
        a3 = self._acc(self.terms(q + 0.75 * h * x, y), y, Fb, Ff, stuck, dirs)
        qn = q + h * (2.0 / 9.0 * v + 1.0 / 3.0 * x + 4.0 / 9.0 * y)
        vn = v + h * (2.0 / 9.0 * a1 + 1.0 / 3.0 * a2 + 4.0 / 9.0 * a3)
        return qn, vn, self.terms(qn, vn)

    def advance(self, V, h: float) -> None:
        """One hold interval of length ``h`` with voltages ``V`` (2, N), saturated here.

        All runs take one Bogacki-Shampine step together with the modes settled at the
        start. A run in which a joint stops or breaks away within the step is then redone
        by the scalar plant (:class:`~heli_lib.sim.plant.FullPlant`), which locates the
        event and switches the mode there: events are rare per run, and one scalar step
        costs far less than a second pass over all runs.
        """
        Vs = self.actuator.clip_array(V)
        Fb, Ff = self.K_f * Vs[0], self.K_f * Vs[1]
        if self._cache is None:
            self._cache = self.terms(self.q, self.v)
        t0 = self._cache
        qs, vs, st_s, dr_s = self.q, self.v, self.stuck, self.dirs   # before settling
        q0, v0, stuck, dirs = qs, vs, st_s, dr_s
        a0 = None
        if self.active:
            # settle the modes only if some run needs it (a stopped slipping joint, or a
            # stuck one over its breakaway torque); else the first stage is ready
            need = (~stuck & ((v0 * dirs <= 0.0) | (np.abs(v0) < 1e-9))).any()
            a0 = self._acc(t0, v0, Fb, Ff, stuck, dirs)
            if not need and stuck.any():
                f0 = np.abs(self._hold(t0, v0, Fb, Ff, stuck, dirs, a0))
                need = (stuck & (f0 > self.static)).any()
            if need:
                a0 = None
                stuck, dirs, vz = settle_modes_batch(self.viscous, self.coulomb, self.static,
                                                     self._D(t0), self._rhs(t0, Fb, Ff), v0,
                                                     stuck, dirs)
                if (vz != v0).any():   # zeroed velocities change the Coriolis terms
                    v0 = vz
                    t0 = self.terms(q0, v0)
        q1, v1, t1 = self._bs3(q0, v0, t0, h, Fb, Ff, stuck, dirs, a0)
        if self.active:
            # a slipping joint whose velocity changed sign, or a stuck joint whose holding
            # torque passed the breakaway torque, within the step
            event = (~stuck & (v0 * dirs > 0) & (v1 * dirs < 0)).any(axis=0)
            if stuck.any():
                f1 = np.abs(self._hold(t1, v1, Fb, Ff, stuck, dirs))
                event |= (stuck & (f1 > self.static)).any(axis=0)
            idx = np.flatnonzero(event)
            if idx.size:
                q1, v1 = q1.copy(), v1.copy()
                stuck, dirs = stuck.copy(), dirs.copy()
                for i in idx:
                    pl = self._scalar_plant(i)
                    pl.q, pl.v = qs[:, i].tolist(), vs[:, i].tolist()
                    pl.stuck, pl.dirs = st_s[:, i].tolist(), dr_s[:, i].tolist()
                    pl._cache = None
                    pl._step_with_events((float(Fb[i]), float(Ff[i])), h)
                    q1[:, i], v1[:, i] = pl.q, pl.v
                    stuck[:, i], dirs[:, i] = pl.stuck, pl.dirs
                t1 = self.terms(q1, v1)
                self.events += idx.size
        self.q, self.v, self.stuck, self.dirs, self._cache = q1, v1, stuck, dirs, t1

    def _scalar_plant(self, i: int):
        pl = self._scalar.get(i)
        if pl is None:
            from .friction import StickSlip
            from .plant import FullPlant

            rp = self.batch.run_params(i)
            fr = StickSlip.from_params(rp) if self.active else StickSlip.none()
            pl = self._scalar[i] = FullPlant(rp, friction=fr)
        return pl


@dataclass
class BatchResult:
    """Monte-Carlo outcome: recorded samples (every ``record_every``), per-run maxima."""

    t: np.ndarray              # (M,)
    q: np.ndarray              # (3, N, M) true angles at the recorded samples
    q_ref: np.ndarray          # (2, M)
    max_error_deg: np.ndarray  # (2, N): travel, elevation
    max_voltage: np.ndarray    # (N,)
    failed: np.ndarray         # (N,) runs stopped by a singular configuration
    wall: float                # seconds
    sim_seconds: float         # simulated seconds per run
    events: int                # stick/slip events located

    @property
    def throughput(self) -> float:
        """Simulated seconds per wall-clock second, summed over the runs."""
        return self.q.shape[1] * self.sim_seconds / self.wall


def simulate_batch(batch: ParameterBatch, reference, duration: float | None = None,
                   Ts: float = 1e-3, friction: bool = True, noise_counts: float = 0.0,
                   seed: int = 0, cutoff_hz: float = 10.0, record_every: int = 10,
                   gains=None, progress: bool = False, engine: str = "auto",
                   controller: str = "flatness", estimator: str = "observer",
                   lqr_weights=None) -> BatchResult:
    """Run the sampled closed loop for every run of ``batch`` at once, from steady hover.

    The controller and the estimator are designed on the nominal parameters
    (``batch.nominal``); the plants are the perturbed ones. ``controller`` is "flatness"
    (with ``gains``) or "lqr" (with ``lqr_weights``), ``estimator`` "observer" (the
    model-based :class:`~heli_lib.control.observer.ModelObserver`, designed for
    ``noise_counts``) or "differentiator" (the filtered differentiator at ``cutoff_hz``), as
    in :func:`heli_lib.sim.scenarios.make_scenario`. ``engine="python"`` runs the numpy
    code of this module; ``"compiled"`` and ``"auto"`` (default) run every rig's scalar
    loop compiled, the rigs spread over the cores (:mod:`heli_lib.fast`), which supports
    the flatness controller with the observer or the differentiator; ``"auto"`` falls back
    to numpy for anything else or when Numba is missing.
    """
    from ..fast import ENGINES, available

    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}: expected one of {ENGINES}")
    if engine == "compiled" and available() is not None:
        raise ValueError(f"engine='compiled': {available()}")
    if engine != "python" and available() is None:
        from ..fast.engine import batch_why_not, simulate_batch_compiled

        why = batch_why_not(batch, reference, gains)
        if why is None and (controller != "flatness"
                            or estimator not in ("observer", "differentiator")):
            why = (f"the {controller} controller with the {estimator} (compiled: the flatness "
                   "controller with the observer or the differentiator)")
        if why is None:
            return simulate_batch_compiled(batch, reference, duration, Ts, friction,
                                           noise_counts, seed, cutoff_hz, record_every, gains,
                                           progress, estimator)
        if engine == "compiled":
            raise ValueError(f"engine='compiled' cannot simulate {why}; use engine='python'")
    from ..control.batch import BatchFlatnessController
    from ..control.estimator import VelocityEstimator
    from ..control.observer import BatchModelObserver
    from .scenarios import CONTROLLERS, ESTIMATORS, make_estimator

    duration = float(reference.duration if duration is None else duration)
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"simulate_batch: duration must be positive, got {duration!r}")
    n_steps = int(round(duration / Ts))
    N = batch.n
    plant = BatchPlant(batch, friction)
    # the controller is designed once on the nominal rig; a run that reaches a singular
    # configuration gets 0 V from then on and is counted as failed
    if controller not in CONTROLLERS or estimator not in ESTIMATORS:
        raise ValueError(f"simulate_batch: controller {controller!r} / estimator {estimator!r}: "
                         f"expected one of {CONTROLLERS} / {ESTIMATORS}")
    if controller == "lqr":
        from ..control.lqr import BatchLQRController

        ctl = BatchLQRController(batch.nominal, reference, N, lqr_weights,
                                 actuator=batch.actuator)
    else:
        ctl = BatchFlatnessController(batch.nominal, reference, N, gains, on_singular="stop")
    enc = Encoders(noise_counts=noise_counts, seed=seed)
    est = make_estimator(estimator, batch.nominal, Ts, noise_counts, cutoff_hz,
                         enc.counts_per_rev)
    if isinstance(est, VelocityEstimator):
        Ad, Bd, C2, D2 = est.Ad, est.Bd, est.Cd[1], est.Dd[1]
        xe = np.zeros((2, 3, N))        # filter state: steady at q = 0
    else:
        obs = BatchModelObserver(est, N)
    applied = None
    t_arr = np.arange(n_steps) * Ts
    yd = np.asarray(reference.evaluate_array(t_arr, 4))       # (2, 5, n)
    rec = list(range(0, n_steps, record_every))
    q_rec = np.empty((3, N, len(rec)))
    max_err = np.zeros((2, N))
    max_v = np.zeros(N)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=n_steps, unit="sample", desc=f"batch of {N}")
    t0 = time.perf_counter()
    j = 0
    for k in range(n_steps):
        t = k * Ts
        q = plant.q
        qm = enc.measure(q)
        if estimator == "differentiator":
            qc = qm
            dq = np.einsum("s,sjn->jn", C2, xe) + D2 * qm
            xe = np.einsum("rs,sjn->rjn", Ad, xe) + Bd[:, None, None] * qm
        else:
            qc, dq = obs.update(qm, applied)
        r1, r2 = yd[0, :, k], yd[1, :, k]
        cmd = ctl.sample(t, qc, dq, yd[:, :, k])
        Vb, Vf = cmd.V_b, cmd.V_f
        # what the plant gets (within the limit, failed runs at 0 V), fed back to the observer
        applied = batch.actuator.clip_array(np.array([Vb, Vf]))
        err = np.abs(q[:2] - np.array([r1[0], r2[0]])[:, None])
        np.maximum(max_err, err, out=max_err)
        np.maximum(max_v, np.maximum(np.abs(Vb), np.abs(Vf)), out=max_v)
        if j < len(rec) and rec[j] == k:
            q_rec[:, :, j] = q
            j += 1
        plant.advance(applied, Ts)
        if bar is not None and (k + 1) % 1000 == 0:
            bar.update(1000)
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    return BatchResult(t_arr[rec], q_rec, yd[:, 0, rec], np.degrees(max_err), max_v,
                       ctl.failed.copy(), wall, duration, plant.events)
