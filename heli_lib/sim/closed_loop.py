"""Sampled closed loop: encoders, velocity estimate, controller, zero-order hold, plant.

Every sample time ``Ts`` (1 ms, as on the paper's rig) the loop

1. reads the encoders at the plant's true angles (quantized, optionally noisy),
2. estimates the velocities from those angles (the rig measures angles only),
3. asks the controller for thrusts ``(F_b, F_f)`` and turns them into motor voltages,
4. holds the voltages constant while the plant is integrated to the next sample.

The log keeps the plant's true state in ``q1..dq3`` and what the encoders gave in
``q1_meas..q3_meas`` (book/notation.md, "Run logs").

Examples
--------
A plant left in hover stays there:

>>> import heli_lib
>>> from heli_lib.sim.plant import FullPlant
>>> plant = FullPlant(heli_lib.Parameters.default())
>>> hover = [plant.K_f * v for v in plant.hover_voltages()]
>>> res = simulate(plant, lambda t, q, dq: hover, duration=0.5)
>>> res.t.size, float(abs(res.q).max()) < 1e-12
(500, True)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np

from ..runlog import BASE_COLUMNS
from .plant import Plant
from .sensors import Encoders

__all__ = ["SimResult", "simulate", "FiniteDifference", "EXTRA_COLUMNS"]

EXTRA_COLUMNS = ("q1_meas", "q2_meas", "q3_meas", "dq1_est", "dq2_est", "dq3_est")


class FiniteDifference:
    """The plainest velocity estimate: backward difference of successive encoder angles,
    low-pass filtered (first order, time constant ``tau``). A stand-in used only when no
    estimator is given; :mod:`heli_lib.control.estimator` has the rig's.

    >>> est = FiniteDifference(1e-3, tau=0.0)
    >>> est.reset([0.0, 0.0, 0.0]); est.update([1e-3, 0.0, 0.0])
    [1.0, 0.0, 0.0]
    """

    def __init__(self, Ts: float, tau: float = 0.01):
        self.Ts = float(Ts)
        self.alpha = self.Ts / (self.Ts + float(tau))
        self.reset()

    def reset(self, q0: Sequence[float] | None = None, dq0: Sequence[float] | None = None):
        self._q = None if q0 is None else [float(x) for x in q0]
        self._dq = [0.0, 0.0, 0.0] if dq0 is None else [float(x) for x in dq0]

    def update(self, q: Sequence[float]) -> list[float]:
        if self._q is None:
            self._q = list(q)
            return list(self._dq)
        a, Ts = self.alpha, self.Ts
        self._dq = [d + a * ((x - x0) / Ts - d) for d, x, x0 in zip(self._dq, q, self._q)]
        self._q = list(q)
        return list(self._dq)


@dataclass
class SimResult:
    """Sampled signals of a closed-loop run; arrays are (3, N) or (2, N) over samples.

    ``q``, ``dq`` are the plant's true state at the sample instants, ``q_meas`` the encoder
    readings, ``dq_est`` the velocity estimates, ``q_ref`` the desired travel and elevation,
    ``F`` the thrusts the controller asked for and ``V`` the (saturated) voltages applied.
    """

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q_meas: np.ndarray
    dq_est: np.ndarray
    q_ref: np.ndarray
    F: np.ndarray
    V: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def errors(self) -> np.ndarray:
        """Tracking errors ``q[:2] - q_ref`` of travel and elevation (true state), rad."""
        return self.q[:2] - self.q_ref

    def max_errors_deg(self) -> tuple[float, float]:
        """Largest travel and elevation tracking errors, degrees."""
        e = np.abs(self.errors).max(axis=1)
        return float(np.degrees(e[0])), float(np.degrees(e[1]))

    def columns(self) -> dict[str, np.ndarray]:
        """The run-log columns (book/notation.md) plus the simulator's extra columns."""
        rows = np.vstack([self.t[None], self.q, self.dq, self.q_ref, self.F, self.V,
                          self.q_meas, self.dq_est])
        return dict(zip(BASE_COLUMNS + EXTRA_COLUMNS, rows))


def _estimator_fn(estimator, q0, Ts):
    """A callable ``q_meas -> dq_est`` from whatever estimator object was given."""
    if estimator is None:
        estimator = FiniteDifference(Ts)
    if callable(getattr(estimator, "reset", None)):
        try:
            estimator.reset(q0)
        except TypeError:
            estimator.reset()
    if callable(getattr(estimator, "rate_updater", None)):
        return estimator.rate_updater()
    for name in ("update", "step", "estimate"):
        fn = getattr(estimator, name, None)
        if callable(fn):
            break
    else:
        if not callable(estimator):
            raise TypeError(f"estimator {estimator!r} has no update(q) method")
        fn = estimator

    def update(q):
        out = fn(q)
        if isinstance(out, tuple) and len(out) == 2:   # (filtered angles, rates)
            out = out[1]
        return [float(x) for x in out]
    return update


def _accepts_yd(step) -> bool:
    """Whether a controller's step takes precomputed reference jets as ``yd``."""
    import inspect

    try:
        return "yd" in inspect.signature(step).parameters
    except (TypeError, ValueError):
        return False


def simulate(plant: Plant, controller, reference=None, duration: float | None = None,
             Ts: float = 1e-3, encoders: Encoders | None = None, estimator=None,
             exact_state: bool = False, n_sub: int = 1, q0: Sequence[float] = (0.0, 0.0, 0.0),
             dq0: Sequence[float] = (0.0, 0.0, 0.0), volts: Callable | None = None,
             log=None, progress: bool = False) -> SimResult:
    """Run the sampled closed loop.

    Parameters
    ----------
    plant : Plant
        :class:`~heli_lib.sim.plant.FullPlant` or :class:`~heli_lib.sim.plant.SimplifiedPlant`;
        reset to ``q0, dq0`` here.
    controller : object or callable
        ``controller.step(t, q, dq) -> (F_b, F_f)`` (e.g. the flatness controller), or a
        plain function of ``(t, q, dq)``. Its ``reset()`` is called first when it has one.
    reference : Reference, optional
        Desired outputs, for the log (``q1_ref``, ``q2_ref``) and the default duration.
    duration : float, optional
        Simulated time; default ``reference.duration``.
    Ts : float
        Sample time of the controller and the hold.
    encoders : Encoders, optional
        Default: noise-free quantizing encoders with the rig's resolutions.
    estimator : object, optional
        ``update(q_meas) -> dq``; default :class:`FiniteDifference`.
    exact_state : bool
        Give the controller the true state instead of encoder angles and estimates (for
        checks of the controller itself).
    n_sub : int
        Integration steps per sample.
    volts : callable, optional
        ``(F_b, F_f) -> (V_b, V_f)``; default: the controller's ``last_voltages`` when it
        has them (its own thrust-to-voltage map), else ``F / K_f`` with the plant's K_f.
        The plant saturates at ``v_max``.
    log : heli_lib.runlog.RunLog, optional
        Receives every sample (the run-log columns of book/notation.md plus :data:`EXTRA_COLUMNS`).
    progress : bool
        Show a tqdm progress bar.

    Returns
    -------
    SimResult
    """
    if duration is None:
        if reference is None:
            raise ValueError("simulate: give a duration or a reference")
        duration = float(reference.duration)
    if not (duration > 0 and math.isfinite(duration)):
        raise ValueError(f"simulate: duration must be positive, got {duration!r}")
    if not Ts > 0:
        raise ValueError(f"simulate: Ts must be positive, got {Ts!r}")
    n = int(round(duration / Ts))
    encoders = Encoders() if encoders is None else encoders
    plant.reset(q0, dq0)
    if callable(getattr(controller, "reset", None)):
        controller.reset()
    step = controller.step if hasattr(controller, "step") else controller
    t_arr = np.arange(n) * Ts
    yd_all = None
    if reference is not None:
        # the whole reference at once (vectorised): values for the log, and the jets for a
        # controller that accepts them precomputed (``step(t, q, dq, yd=...)``)
        yd_all = np.asarray(reference.evaluate_array(t_arr, 4))
        q_ref = yd_all[:, 0, :]
    else:
        q_ref = np.zeros((2, n))
    takes_yd = yd_all is not None and _accepts_yd(step)
    est = None if exact_state else _estimator_fn(estimator, list(q0), Ts)
    K_f = plant.K_f
    if volts is None and hasattr(controller, "last_voltages"):
        # the controller's own thrust-to-voltage map (its K_f may differ from the plant's)
        def volts(F):
            return controller.last_voltages
    elif volts is None:
        def volts(F):
            return F[0] / K_f, F[1] / K_f
    rows = []
    keep = rows.append
    measure = encoders.measure_scalar
    advance, saturate = plant.advance, plant.saturate
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=round(duration, 3), unit="s sim", desc=f"sim {plant.name}",
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]")
    chunk = max(1, int(round(1.0 / Ts)))
    write = log.write if log is not None else None
    for k in range(n):
        t = k * Ts
        q, v = plant.q, plant.v
        qm = measure(q[0], q[1], q[2])
        if est is None:
            qc, dqc = q, v
        else:
            dqc = est(qm)
            qc = qm
        if takes_yd:
            yd = yd_all[:, :, k].tolist()
            F = step(t, qc, dqc, yd)
            r1, r2 = yd[0][0], yd[1][0]
        else:
            F = step(t, qc, dqc)
            r1, r2 = float(q_ref[0, k]), float(q_ref[1, k])
        Vb, Vf = saturate(volts(F))
        row = (t, q[0], q[1], q[2], v[0], v[1], v[2], r1, r2,
               F[0], F[1], Vb, Vf, qm[0], qm[1], qm[2], dqc[0], dqc[1], dqc[2])
        keep(row)
        if write is not None:
            write(row)
        advance((Vb, Vf), Ts, n_sub)
        if bar is not None and (k + 1) % chunk == 0:
            bar.update(chunk * Ts)
    if bar is not None:
        bar.close()
    o = np.array(rows, dtype=float).reshape(n, 19).T
    return SimResult(t=o[0], q=o[1:4], dq=o[4:7], q_ref=o[7:9], F=o[9:11], V=o[11:13],
                     q_meas=o[13:16], dq_est=o[16:19],
                     meta={"plant": plant.name, "Ts": Ts, "n_sub": n_sub,
                           "exact_state": exact_state})
