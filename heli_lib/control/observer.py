"""A model-based state estimate from quantized encoder angles and the applied voltages.

Why not differentiate the angles
--------------------------------
:class:`~heli_lib.control.estimator.VelocityEstimator` differentiates the encoder angles
through a 10 Hz low-pass. It knows nothing of the helicopter, so the only way it can tell
motion from quantization is by frequency: every one-count step of an encoder (0.088° for
elevation) reaches the rate estimate as a pulse of about ``δ ω`` (0.1 rad/s), and the
controller's rate and angle gains turn it into a voltage pulse. Near a hold the loop sits
on a count boundary, the count toggles, and the voltages chatter (the elevation preset:
0.47 V high-frequency standard deviation, 3.8 V peak to peak).

:class:`ModelObserver` predicts the motion instead: the simplified model (27), driven by
the voltages that were actually applied (after saturation, safety limits and ramps),
says where the helicopter goes within one sample, and the encoders only correct that
prediction. The correction is a constant Kalman gain: quantization is treated as white
measurement noise of variance ``δ²/12`` (plus the encoder noise, if any), and what the
model does not know (friction, the table, the full model's coupling, parameter errors) as
one *disturbance acceleration* per joint, a random walk the observer estimates alongside
angles and rates. Integrating that state makes the rate estimate unbiased under a
constant unknown torque, and lets the gain on the measurement be small: the estimate
follows the model between counts instead of jumping with them.

The model, per joint j, with ``a(q, u)`` from (27), ``u1 = K_f (V_b + V_f)``,
``u2 = K_f (V_b - V_f)`` and the disturbance ``d``::

    q_j+ = q_j + T q'_j + T²/2 (a_j + d_j)
    q'_j+ = q'_j + T (a_j + d_j)
    d_j+ = d_j                                  (+ process noise)
    y_j = q_j + quantization

Prediction uses the nonlinear (27) at the current estimate; the gain is the steady-state
Kalman gain of this map linearised at hover (``scipy.linalg.solve_discrete_are``), computed
once. One :meth:`~ModelObserver.update` is a prediction with the voltages held since the
previous sample, then the correction with the new angles ("current estimator": the
estimate at sample k already uses sample k).

Examples
--------
A constant unknown torque is learned as a disturbance. Here the observer starts believing
the body hovers under the hover voltages, but the motors get 0 V while the body rests on
its stop; the estimate stays put and the disturbance becomes the support of the stop:

>>> from heli_lib import Parameters
>>> obs = ModelObserver(Parameters.default())
>>> obs.reset([0.0, 0.3, 0.0], voltages=(obs.v_hover, obs.v_hover))
>>> for _ in range(3000):
...     q, dq = obs.update([0.0, 0.3, 0.0], (0.0, 0.0))
>>> round(q[1], 4), abs(dq[1]) < 1e-4
(0.3, True)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..generated import controller_math
from ..generated import controller_numpy
from ..params import Parameters
from .coefficients import Coefficients

__all__ = ["ObserverTuning", "ModelObserver", "BatchModelObserver", "ENCODER_COUNTS"]

#: Counts per revolution of travel, elevation and pitch encoders (as the simulated rig's).
ENCODER_COUNTS = (8192, 4096, 4096)


@dataclass(frozen=True)
class ObserverTuning:
    """Noise intensities of the Kalman design (continuous-time, per joint).

    Parameters
    ----------
    accel_std : tuple of 3 float
        White acceleration noise on each joint, rad/s² per √Hz: how far the model's
        one-sample prediction may be off.
    disturbance_std : tuple of 3 float
        Rate of change of the unknown disturbance acceleration, rad/s³ per √Hz (random
        walk): how fast friction, contact and model errors may change.
    noise_counts : float
        Encoder noise, standard deviation in counts, on top of quantization (δ²/12).
    """

    accel_std: tuple[float, float, float] = (0.01, 0.002, 0.2)
    disturbance_std: tuple[float, float, float] = (0.3, 0.03, 1.0)
    noise_counts: float = 0.0

    def with_noise(self, noise_counts: float) -> "ObserverTuning":
        """The same intensities for encoders with ``noise_counts`` of noise."""
        from dataclasses import replace

        return replace(self, noise_counts=float(noise_counts))

    def to_dict(self) -> dict:
        return {"accel_std": list(self.accel_std), "disturbance_std": list(self.disturbance_std),
                "noise_counts": self.noise_counts}


def _design(c: tuple, K_f: float, v_hover: float, dt: float, tuning: ObserverTuning,
            counts=ENCODER_COUNTS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(L, A, P): Kalman gain (9, 3), the linearised one-sample map (9, 9), and the a
    priori error covariance, at hover.

    Computed once per set of inputs and kept on disk (``heli_lib._cache.cached_array``,
    keyed by the inputs' exact values, this module's and the generated model's sources and
    the NumPy and SciPy versions): read back bit for bit, it spares a process the import of
    ``scipy.linalg`` and the Riccati equation (a tenth of ``heli sim``'s start-up).
    """
    import scipy

    from .._cache import cached_array

    inputs = (tuple(float(v) for v in c), float(K_f), float(v_hover), float(dt),
              tuning.to_dict(), tuple(int(n) for n in counts), scipy.__version__)
    LAP = cached_array("observer", inputs,
                       lambda: np.hstack(_solve_design(c, K_f, v_hover, dt, tuning, counts)),
                       sources=(__file__, controller_math.__file__))
    return LAP[:, :3].copy(), LAP[:, 3:12].copy(), LAP[:, 12:].copy()


def _solve_design(c: tuple, K_f: float, v_hover: float, dt: float, tuning: ObserverTuning,
                  counts=ENCODER_COUNTS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`_design` computed: the steady-state Kalman filter of the one-sample map."""
    from scipy.linalg import solve_discrete_are

    u_h = (2 * K_f * v_hover, 0.0)

    def step(x):
        a = controller_math.simplified_rhs(x[0:3], u_h, c)
        q, v, d = x[0:3], x[3:6], x[6:9]
        acc = [a[j] + d[j] for j in range(3)]
        return np.array([q[j] + dt * v[j] + 0.5 * dt * dt * acc[j] for j in range(3)]
                        + [v[j] + dt * acc[j] for j in range(3)] + list(d))

    x0 = np.zeros(9)
    x0[6:9] = -np.asarray(controller_math.simplified_rhs([0.0, 0.0, 0.0], u_h, c))  # rest exactly
    A = np.empty((9, 9))
    h = 1e-6
    for i in range(9):
        e = np.zeros(9)
        e[i] = h
        A[:, i] = (step(x0 + e) - step(x0 - e)) / (2 * h)
    C = np.zeros((3, 9))
    C[:, :3] = np.eye(3)
    Q = np.diag([0.0] * 3 + [(s * s) * dt for s in tuning.accel_std]
                + [(s * s) * dt for s in tuning.disturbance_std])
    res = 2 * math.pi / np.asarray(counts, float)
    R = np.diag(res ** 2 * (1.0 / 12.0 + tuning.noise_counts ** 2))
    P = solve_discrete_are(A.T, C.T, Q, R)
    L = P @ C.T @ np.linalg.inv(C @ P @ C.T + R)
    return L, A, P


class ModelObserver:
    """Kalman observer on the simplified model (27) with disturbance states, one rig.

    Parameters
    ----------
    params : Parameters
        The rig the model is built from (coefficients of (27), K_f).
    dt : float
        Sample time, s.
    tuning : ObserverTuning, optional
        Noise intensities of the design.
    counts_per_rev : 3 ints
        Encoder resolutions (quantization noise of the design).
    approximate : bool
        Passed to :meth:`Coefficients.from_parameters`: a rig whose motors or body 3 are
        not symmetric is modelled by (27) with mean offsets; the disturbance states take
        up the rest.

    Attributes
    ----------
    L : ndarray (9, 3)
        Steady-state gain on the innovation ``y - q_pred``.
    """

    #: the loop passes it the voltages applied since the previous sample
    uses_inputs = True

    def __init__(self, params: Parameters | None = None, dt: float = 1e-3,
                 tuning: ObserverTuning | None = None, counts_per_rev=ENCODER_COUNTS,
                 approximate: bool = True, actuator=None):
        params = Parameters.default() if params is None else params
        if not dt > 0:
            raise ValueError(f"ModelObserver: dt must be positive, got {dt!r}")
        self.params, self.dt = params, float(dt)
        self.tuning = ObserverTuning() if tuning is None else tuning
        self.coefficients = Coefficients.from_parameters(params, approximate)
        self._c = self.coefficients.as_tuple()
        self.actuator = params.actuator if actuator is None else actuator
        self.K_f = float(self.actuator.K_f)
        self.v_max = float(self.actuator.voltage_limit)
        self.v_hover = 0.5 * self.coefficients.hover_thrust() / self.K_f
        self.counts_per_rev = tuple(int(c) for c in counts_per_rev)
        self.L, self.A, self.P = _design(self._c, self.K_f, self.v_hover, self.dt, self.tuning,
                                         self.counts_per_rev)
        self._Lrows = [tuple(float(v) for v in row) for row in self.L]
        self.reset([0.0, 0.0, 0.0])

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of the estimation error map (I - L C) A, as continuous rates log(z)/dt."""
        C = np.zeros((3, 9))
        C[:, :3] = np.eye(3)
        z = np.linalg.eigvals((np.eye(9) - self.L @ C) @ self.A)
        return np.log(z.astype(complex)) / self.dt

    def reset(self, q0, dq0=None, voltages=None) -> None:
        """Start at angles ``q0`` (rates ``dq0``, default 0).

        With ``voltages`` the disturbances are those that hold the model at rest at ``q0``
        under them. Without (what a loop does), the helicopter is taken to be at rest at
        the start under whatever the first sample applies: the first :meth:`update` only
        corrects with the angles, the second sets the disturbances that hold the model at
        rest under the voltages applied over the first sample, then predicts. So a run
        from hover and a rig lifting off its table both start without a transient.
        """
        q0 = [float(v) for v in q0]
        if len(q0) != 3:
            raise ValueError(f"ModelObserver.reset: expected 3 angles, got {len(q0)}")
        dq0 = [0.0, 0.0, 0.0] if dq0 is None else [float(v) for v in dq0]
        self.x = q0 + dq0 + [0.0, 0.0, 0.0]
        self._start = 0 if voltages is None else 2     # samples until the start is settled
        if voltages is not None:
            self._settle(voltages)

    def _settle(self, V) -> None:
        """Disturbances that hold the model at rest at the current angles under ``V``."""
        vb, vf = float(V[0]), float(V[1])
        a = controller_math.simplified_rhs(self.x[0:3], (self.K_f * (vb + vf), self.K_f * (vb - vf)), self._c)
        self.x[6:9] = [-a[0], -a[1], -a[2]]

    @property
    def disturbance(self) -> list[float]:
        """Estimated disturbance accelerations, rad/s²."""
        return self.x[6:9]

    def update(self, q_meas, applied_V=None) -> tuple[list[float], list[float]]:
        """One sample: predict with the voltages ``applied_V = (V_b, V_f)`` held since the
        previous sample, correct with the angles ``q_meas``; returns (angles, rates).

        At the first sample after :meth:`reset` (without ``voltages``) ``applied_V`` is not
        used (see :meth:`reset`).
        """
        if self._start < 2:
            if self._start == 0:       # the start: correct the angles only
                self._start = 1
                e = [q_meas[j] - self.x[j] for j in range(3)]
                self.x = [x + l1 * e[0] + l2 * e[1] + l3 * e[2]
                          for x, (l1, l2, l3) in zip(self.x, self._Lrows)]
                self.x[3:9] = [0.0] * 6
                return self.x[0:3], self.x[3:6]
            self._start = 2
            self._settle(self.actuator.clip(*applied_V))
        x = self.x
        vm, kf, T = self.v_max, self.K_f, self.dt
        vb, vf = float(applied_V[0]), float(applied_V[1])
        vb = vm if vb > vm else (-vm if vb < -vm else vb)
        vf = vm if vf > vm else (-vm if vf < -vm else vf)
        a1, a2, a3 = controller_math.simplified_rhs(x[0:3], (kf * (vb + vf), kf * (vb - vf)), self._c)
        c1, c2, c3 = a1 + x[6], a2 + x[7], a3 + x[8]
        h2 = 0.5 * T * T
        p1 = x[0] + T * x[3] + h2 * c1
        p2 = x[1] + T * x[4] + h2 * c2
        p3 = x[2] + T * x[5] + h2 * c3
        e1, e2, e3 = q_meas[0] - p1, q_meas[1] - p2, q_meas[2] - p3
        pred = (p1, p2, p3, x[3] + T * c1, x[4] + T * c2, x[5] + T * c3, x[6], x[7], x[8])
        x = [p + l1 * e1 + l2 * e2 + l3 * e3 for p, (l1, l2, l3) in zip(pred, self._Lrows)]
        self.x = x
        return x[0:3], x[3:6]

    def to_dict(self) -> dict:
        """Settings for a run log's sidecar."""
        return {"type": "ModelObserver", "model": "simplified (27) + disturbance accelerations",
                "dt": self.dt, "tuning": self.tuning.to_dict(),
                "counts_per_rev": list(self.counts_per_rev),
                "poles": [f"{p.real:.4g}{p.imag:+.4g}j" for p in self.poles]}


class BatchModelObserver:
    """:class:`ModelObserver` for ``n`` runs at once; states (9, n), angles (3, n).

    The gain comes from the design of ``scalar`` (one nominal design for all runs).
    """

    uses_inputs = True

    def __init__(self, scalar: ModelObserver, n: int):
        self.scalar, self.n = scalar, int(n)
        self.L = scalar.L
        self.reset(np.zeros((3, self.n)))

    def reset(self, q0, dq0=None, voltages=None) -> None:
        """As :meth:`ModelObserver.reset`, for angles (3, n) or (3,)."""
        q0 = np.broadcast_to(np.asarray(q0, float), (3, self.n)).copy()
        dq0 = np.zeros((3, self.n)) if dq0 is None else np.broadcast_to(
            np.asarray(dq0, float), (3, self.n)).copy()
        self.x = np.vstack([q0, dq0, np.zeros((3, self.n))])
        self._start = 0 if voltages is None else 2
        if voltages is not None:
            self._settle(np.broadcast_to(np.asarray(voltages, float).reshape(2, -1), (2, self.n)))

    def _settle(self, V) -> None:
        s = self.scalar
        u = (s.K_f * (V[0] + V[1]), s.K_f * (V[0] - V[1]))
        a = np.asarray(controller_numpy.simplified_rhs(self.x[0:3], u, s._c), dtype=float)
        self.x[6:9] = -np.broadcast_to(a, (3, self.n))

    def update(self, q_meas: np.ndarray, applied_V=None) -> tuple[np.ndarray, np.ndarray]:
        """As :meth:`ModelObserver.update` for arrays: ``q_meas`` (3, n), ``applied_V`` (2, n)."""
        s = self.scalar
        if self._start == 0:
            self._start = 1
            x = self.x + self.L @ (np.asarray(q_meas, float) - self.x[0:3])
            x[3:9] = 0.0
            self.x = x
            return self.x[0:3], self.x[3:6]
        V = s.actuator.clip_array(np.asarray(applied_V, float))
        if self._start == 1:
            self._start = 2
            self._settle(V)
        x, T = self.x, s.dt
        u = (s.K_f * (V[0] + V[1]), s.K_f * (V[0] - V[1]))
        a = np.asarray(controller_numpy.simplified_rhs(x[0:3], u, s._c), dtype=float)
        c = a + x[6:9]
        pred = np.vstack([x[0:3] + T * x[3:6] + 0.5 * T * T * c, x[3:6] + T * c, x[6:9]])
        self.x = pred + self.L @ (q_meas - pred[0:3])
        return self.x[0:3], self.x[3:6]
