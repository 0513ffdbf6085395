"""Run a scenario or a batch on the compiled kernels; the readable objects stay the model.

The scenario's own objects (plant, controller, estimator, encoders) are read for their
constants, the kernels run the loop, and the objects are left in the state the readable
loop would leave them in (plant state and modes, controller integrators), so the two
engines can be swapped in the middle of a study.
"""
from __future__ import annotations

import math
import time

import numpy as np

__all__ = ["supports", "batch_why_not", "simulate_scenario", "simulate_batch_compiled"]

CHUNK = 1000          # samples per kernel call when a log or a progress bar is kept


def supports(plant, controller, estimator, encoders) -> str | None:
    """None if the compiled loop reproduces these parts, else what it cannot do."""
    from ..control.controller import FlatnessController
    from ..control.estimator import VelocityEstimator
    from ..control.observer import ModelObserver
    from ..sim.plant import FullPlant, SimplifiedPlant
    from ..sim.sensors import Encoders

    from ..actuator import Actuator
    from ..sim.plant import EndStops

    if type(plant) not in (FullPlant, SimplifiedPlant):
        return f"plant {type(plant).__name__} (compiled: FullPlant, SimplifiedPlant)"
    if plant.stops is not None and type(plant.stops) is not EndStops:
        return f"stops {type(plant.stops).__name__} (compiled: EndStops)"
    if type(controller) is not FlatnessController:
        return f"controller {type(controller).__name__} (compiled: FlatnessController)"
    if getattr(controller, "extended", False):
        return ("the extended law of an asymmetric rig or of friction compensation "
                "(compiled: the law of (27))")
    for who, act in (("plant", plant.actuator), ("controller", controller.actuator)):
        if type(act) is not Actuator:
            return f"{who} actuator {type(act).__name__} (compiled: Actuator)"
    if type(estimator) is ModelObserver:
        if type(estimator.actuator) is not Actuator:
            return f"observer actuator {type(estimator.actuator).__name__} (compiled: Actuator)"
        if len(estimator._c) != 8 or np.shape(estimator.L) != (9, 3):
            return "a model observer other than (27) with 3 disturbances"
    elif estimator is not None and not (type(estimator) is VelocityEstimator
                                        and estimator.n == 3):
        return (f"estimator {type(estimator).__name__} (compiled: VelocityEstimator of 3 "
                "joints, ModelObserver)")
    if type(encoders) is not Encoders:
        return f"encoders {type(encoders).__name__} (compiled: Encoders)"
    return None


def _plant_params(plant):
    from . import _kernels as kn
    from ..sim.plant import FullPlant

    fr = plant.friction
    fp = np.zeros(kn.NF)
    fp[kn.F_ACTIVE] = 1.0 if fr.active else 0.0
    fp[kn.F_VISC:kn.F_VISC + 3] = fr.viscous
    fp[kn.F_COUL:kn.F_COUL + 3] = fr.coulomb
    fp[kn.F_STATIC:kn.F_STATIC + 3] = fr.static
    fp[kn.F_VSTICK] = fr.v_stick
    fp[kn.F_TAU:kn.F_TAU + 3] = plant.tau_ext
    act = plant.actuator
    fp[kn.F_KF], fp[kn.F_VMAX] = act.K_f, act.voltage_limit
    if plant.stops is not None:
        fp[kn.F_STOPS] = 1.0
        fp[kn.F_STOP:kn.F_STOP + 4] = list(plant.stops.elevation) + list(plant.stops.pitch)
    fp[kn.F_METHOD] = kn.METHOD_RK4 if plant.method == "rk4" else kn.METHOD_BS3
    if type(plant) is FullPlant:
        fp[kn.F_KIND] = kn.KIND_FULL
        return fp, np.asarray(plant.k, float), np.zeros(kn.NL), np.zeros(3)
    fp[kn.F_KIND] = kn.KIND_SIMPLIFIED
    return fp, np.zeros(kn.NK), np.asarray(plant._lumped, float), np.asarray(plant.diag, float)


def _controller_params(ctl):
    from . import _kernels as kn

    cp = np.zeros(5)
    act = ctl.actuator
    cp[kn.C_KF], cp[kn.C_VMAX], cp[kn.C_TOL] = act.K_f, act.voltage_limit, ctl.singular_tol
    cp[kn.C_WMIN], cp[kn.C_AW] = ctl._w_min, 1.0 if ctl.anti_windup else 0.0
    return cp, np.asarray(ctl._kc, float)


def _estimator_params(est, q0):
    """Estimator constants ``ep`` and its state after ``reset(q0)``, as the readable loop
    starts it: (ep, filter state (2, 3), observer state (9,))."""
    from . import _kernels as kn
    from ..control.observer import ModelObserver

    ep = np.zeros(kn.NE)
    if est is None:
        return ep, np.zeros((2, 3)), np.zeros(9)
    est.reset(list(q0))
    if type(est) is ModelObserver:
        ep[kn.E_KIND] = kn.EST_OBSERVER
        ep[kn.E_KF], ep[kn.E_VMAX], ep[kn.E_DT] = est.K_f, est.v_max, est.dt
        ep[kn.E_C:kn.E_C + 8] = est._c
        ep[kn.E_L:kn.E_L + 27] = np.asarray(est._Lrows, float).ravel()
        return ep, np.zeros((2, 3)), np.array(est.x, float)
    (a11, a12), (a21, a22) = est.Ad.tolist()
    b1, b2 = est.Bd.tolist()
    c21, c22 = est.Cd[1].tolist()
    ep[kn.E_KIND] = kn.EST_FILTER
    ep[:9] = [a11, a12, a21, a22, b1, b2, c21, c22, float(est.Dd[1])]
    return ep, np.array(est.x, float), np.zeros(9)


def _encoder_params(enc):
    return np.array(list(enc._res) + list(enc._z), float)


def _noise(enc, rows, n_runs=None):
    """The encoder noise the readable loop would draw for ``rows`` samples, in its order."""
    if not enc.noise_counts:
        return np.zeros((1, 3) if n_runs is None else (1, 3, n_runs)), False
    size = (rows, 3) if n_runs is None else (rows, 3, n_runs)
    return enc._rng.normal(scale=enc.noise_counts, size=size), True


def _initial_state(plant, ctl, xe, q0, dq0, xo=None):
    from . import _kernels as kn

    S = np.zeros(kn.NS)
    S[kn.Q:kn.Q + 3], S[kn.V:kn.V + 3] = q0, dq0
    active = plant.friction.active
    S[kn.STUCK:kn.STUCK + 3] = [1.0 if (active and x == 0.0) else 0.0 for x in dq0]
    S[kn.DIRS:kn.DIRS + 3] = [1.0 if x >= 0 else -1.0 for x in dq0]
    S[kn.XI:kn.XI + 2] = ctl.xi
    S[kn.EX1:kn.EX1 + 3], S[kn.EX2:kn.EX2 + 3] = xe[0], xe[1]
    if xo is not None:
        S[kn.OX:kn.OX + 9] = xo        # the observer after reset: its first update to come
    return S


def simulate_scenario(plant, controller, reference, duration, Ts, encoders, estimator,
                      exact_state=False, q0=(0.0, 0.0, 0.0), dq0=(0.0, 0.0, 0.0), log=None,
                      progress=False):
    """:func:`heli_lib.sim.closed_loop.simulate` on the compiled kernels (same arguments,
    same :class:`~heli_lib.sim.closed_loop.SimResult`, same errors)."""
    from . import _kernels as kn
    from ..sim.closed_loop import COLUMNS, SimResult

    if len(COLUMNS) != kn.NCOL:        # pragma: no cover - a new log column needs the kernel
        raise RuntimeError(f"the compiled loop writes {kn.NCOL} columns, the log has "
                           f"{len(COLUMNS)}: update heli_lib/fast/_kernels.py")

    why = supports(plant, controller, estimator, encoders)
    if why is not None:
        raise ValueError(f"the compiled engine cannot simulate {why}; use engine='python'")
    duration = float(reference.duration if duration is None else duration)
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"simulate: duration must be positive, got {duration!r}")
    if not Ts > 0:
        raise ValueError(f"simulate: Ts must be positive, got {Ts!r}")
    n = int(round(duration / Ts))
    q0 = [float(x) for x in q0]
    dq0 = [float(x) for x in dq0]
    plant.reset(q0, dq0)
    controller.reset()
    t_arr = np.arange(n) * Ts
    yd = np.ascontiguousarray(reference.evaluate_array(t_arr, 4), dtype=float)
    fp, K, L, dg = _plant_params(plant)
    cp, kc = _controller_params(controller)
    ep, xe, xo = _estimator_params(None if exact_state else estimator, q0)
    en = _encoder_params(encoders)
    S = _initial_state(plant, controller, xe, q0, dq0, xo)
    out = np.empty((kn.NCOL, n))
    step = n if (log is None and not progress and not encoders.noise_counts) else CHUNK
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=round(duration, 3), unit="s sim", desc=f"sim {plant.name}",
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")
    write_rows = getattr(log, "write_rows", None)
    k = 0
    try:
        while k < n:
            k1 = min(n, k + step)
            noise, use_noise = _noise(encoders, k1 - k)
            done = kn.run_single(S, k, k1, Ts, 1, yd, noise, use_noise, bool(exact_state), en,
                                 ep, cp, kc, fp, K, L, dg, out)
            if log is not None:
                if write_rows is not None:          # a RunLog: the block in one copy
                    write_rows(out[:, k:done].T)
                else:
                    for row in out[:, k:done].T.tolist():
                        log.write(row)
            if bar is not None:
                bar.update((done - k) * Ts)
            if done < k1:
                _raise_singular(controller, S, done * Ts, yd[:, :, done])
            k = done
    finally:
        if bar is not None:
            bar.close()
        _sync_objects(plant, controller, S)
        if not exact_state and ep[kn.E_KIND] == kn.EST_OBSERVER:
            estimator.x = S[kn.OX:kn.OX + 9].tolist()
            estimator._start = int(S[kn.OSTART])
    return SimResult.from_columns(dict(zip(COLUMNS, out)),
                                  {"plant": plant.name, "Ts": Ts, "n_sub": 1,
                                   "exact_state": exact_state, "engine": "compiled"})


def _sync_objects(plant, ctl, S):
    """Leave the readable objects where the readable loop would have left them."""
    from . import _kernels as kn

    plant.q, plant.v = S[kn.Q:kn.Q + 3].tolist(), S[kn.V:kn.V + 3].tolist()
    plant.stuck = [bool(x) for x in S[kn.STUCK:kn.STUCK + 3]]
    plant.dirs = S[kn.DIRS:kn.DIRS + 3].tolist()
    plant._cache = None
    from ..actuator import VOLTAGE, Command

    ctl.xi = S[kn.XI:kn.XI + 2].tolist()
    if S[kn.HASPREV]:
        ctl._t_prev = float(S[kn.TPREV])
        ctl._e_prev = (float(S[kn.EPREV]), float(S[kn.EPREV + 1]))
        ctl._hold = bool(S[kn.HOLD])
        ctl.saturated = bool(S[kn.SAT])
        kf = ctl.actuator.K_f
        V_b, V_f = float(S[kn.VB]), float(S[kn.VF])
        ctl._cmd = Command(kf * V_b, kf * V_f, V_b, V_f, VOLTAGE if S[kn.SAT] else 0)


def _raise_singular(ctl, S, t, yd_k):
    """The law was refused at time t: raise the readable controller's own error there."""
    from . import _kernels as kn
    from ..control.errors import SingularityError

    qc = S[kn.QC:kn.QC + 3].tolist()
    dqc = S[kn.DQC:kn.DQC + 3].tolist()
    xi = S[kn.XI:kn.XI + 2].tolist()
    r1, r2 = yd_k[0, :5].tolist(), yd_k[1, :5].tolist()
    ctl._raw(t, qc, dqc, xi, r1, r2)       # raises SingularityError with the details
    raise SingularityError(t, "controller law", float("nan"), "finite inputs",
                           "the compiled law refused a configuration at the rounding limit")


def batch_why_not(batch, reference, gains) -> str | None:
    """None if the compiled batch reproduces :func:`heli_lib.sim.batched.simulate_batch` for
    this design, else why not (the controller designed on ``batch.nominal``)."""
    from ..control.controller import FlatnessController

    if FlatnessController(batch.nominal, reference, gains).extended:
        return ("the extended law of an asymmetric nominal rig (compiled: the law of (27))")
    return None


def simulate_batch_compiled(batch, reference, duration, Ts, friction, noise_counts, seed,
                            cutoff_hz, record_every, gains, progress, estimator="differentiator"):
    """:func:`heli_lib.sim.batched.simulate_batch` on the compiled kernels, runs spread over
    the cores; same :class:`~heli_lib.sim.batched.BatchResult`."""
    from . import _kernels as kn
    from ..control.controller import FlatnessController
    from ..control.select import make_estimator
    from ..sim.batched import BatchResult
    from ..sim.friction import StickSlip
    from ..sim.plant import FullPlant
    from ..sim.sensors import Encoders

    duration = float(reference.duration if duration is None else duration)
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"simulate_batch: duration must be positive, got {duration!r}")
    n_steps = int(round(duration / Ts))
    N = batch.n
    ctl = FlatnessController(batch.nominal, reference, gains)
    enc = Encoders(noise_counts=noise_counts, seed=seed)
    # the estimator designed on the nominal rig, as the readable batch designs it
    est = make_estimator(estimator, batch.nominal, Ts, noise_counts, cutoff_hz,
                         enc.counts_per_rev)
    cp, kc = _controller_params(ctl)
    ep, xe, xo = _estimator_params(est, [0.0, 0.0, 0.0])
    en = _encoder_params(enc)
    # one parameter row per run: the nominal plant's layout with the run's values
    FP = np.empty((N, kn.NF))
    K = np.empty((N, kn.NK))
    S = np.empty((N, kn.NS))
    for i in range(N):
        rp = batch.run_params(i)
        pl = FullPlant(rp, friction=StickSlip.from_params(rp) if friction else StickSlip.none())
        FP[i], K[i], _, _ = _plant_params(pl)
        # the batch kernel steps full plants by Bogacki-Shampine (its lockstep stages)
        assert FP[i, kn.F_KIND] == kn.KIND_FULL and FP[i, kn.F_METHOD] == kn.METHOD_BS3
        S[i] = _initial_state(pl, ctl, xe, [0.0] * 3, [0.0] * 3, xo)
    t_arr = np.arange(n_steps) * Ts
    yd = np.ascontiguousarray(reference.evaluate_array(t_arr, 4), dtype=float)
    n_rec = len(range(0, n_steps, record_every))
    q_rec = np.empty((3, N, n_rec))
    max_err = np.zeros((2, N))
    max_v = np.zeros(N)
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=n_steps, unit="sample", desc=f"batch of {N}")
    t0 = time.perf_counter()
    # chunks of samples: bounded memory for the noise, a progress bar that moves; with
    # neither, one call (each call ends where the cores wait for the last block)
    chunk = (max(1, min(n_steps, 2_000_000 // max(N, 1))) if enc.noise_counts or progress
             else n_steps)
    # the blocks handed to the cores one at a time as they come free, not in two fixed
    # halves: a core that another process slows down then does fewer blocks
    numba = kn.numba
    chunksize = numba.set_parallel_chunksize(1)
    k = 0
    try:
        while k < n_steps:
            k1 = min(n_steps, k + chunk)
            noise, use_noise = _noise(enc, k1 - k, N)
            # run g's noise in columns 3 g .. 3 g + 2 (the values as drawn, in a layout
            # where a run's three joints lie side by side)
            noise = np.ascontiguousarray(noise.transpose(0, 2, 1)).reshape(noise.shape[0],
                                                                            3 * N)
            kn.run_batch(S, k, k1, Ts, yd, noise, use_noise, en, ep, cp, kc, FP, K,
                         np.zeros(kn.NL), np.zeros(3), record_every, q_rec, max_err, max_v)
            if bar is not None:
                bar.update(k1 - k)
            k = k1
    finally:
        numba.set_parallel_chunksize(chunksize)
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    return BatchResult(t_arr[::record_every], q_rec, yd[:, 0, ::record_every],
                       np.degrees(max_err), max_v, S[:, kn.FAILED] != 0.0, wall, duration,
                       int(S[:, kn.EVENTS].sum()))
