"""LQR with integral action on the model linearised at hover: the controller lab courses teach.

The manufacturer's courseware and most university labs on this rig design a linear-quadratic
regulator on the equations of motion linearised at hover, with integrators on elevation
and travel so that the unknown parts of gravity, friction and the motor constant are
removed in steady state. :class:`LQRController` is that controller, behind the interface of
:class:`~heli_lib.control.controller.FlatnessController` (``reset``, ``sample``,
``applied``, ``step``, ``to_dict``), so the simulator, the batched Monte Carlo and
the rig loop run either.

Design (:func:`hover_linearization`, :func:`design`):

- the full model ``D(q) q'' + C q' + g = B(q) K_f V`` (generated code, no SymPy) is
  linearised at hover ``q = q' = 0``, ``V_b = V_f = V_h`` by central differences:
  ``x' = A x + B ΔV`` with ``x = (q1, q2, q3, q1', q2', q3')``, ``ΔV = V - V_h``;
- two integrator states ``ξ1' = q1 - r1``, ``ξ2' = q2 - r2`` are appended;
- ``K`` minimises ``∫ xᵀ Q x + ΔVᵀ R ΔV`` (``control.lqr``) with Bryson's weights: each
  state divided by the excursion one accepts (:class:`LQRWeights`).

Law, at each sample, with the reference jets ``r1, r2``::

    x_err = (q1 - r1, q2 - r2, q3, q1' - r1', q2' - r2', q3', ξ1, ξ2)
    V     = V_h(r2) - K x_err        (both motors; V_h(r2): hover voltage at elevation r2)

The reference rates enter the error (the courseware feeds back the set-point only; with
the smooth references of this book the rates are known, and using them is the better
tuning). ``V_h(r2)`` is the gravity feed-forward of the reference elevation; the
elevation integrator removes what it misses. Anti-windup as in the flatness controller: the
integrators hold while a voltage saturates.

>>> from heli_lib import Parameters
>>> from heli_lib.control.reference import travel_preset
>>> ctl = LQRController(Parameters.default(), travel_preset())
>>> F_b, F_f = ctl.step(0.0, [0, 0, 0], [0, 0, 0])          # hover: equal thrusts
>>> round(F_b + F_f, 4), F_b == F_f
(0.9676, True)
>>> bool(all(p.real < 0 for p in ctl.gains.closed_loop_poles))
True
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..params import Parameters
from .coefficients import Coefficients

__all__ = ["LQRWeights", "LQRGains", "LQRController", "BatchLQRController",
           "hover_linearization", "design"]

STATE_NAMES = ("q1", "q2", "q3", "dq1", "dq2", "dq3", "xi1", "xi2")


def hover_linearization(params: Parameters, eps: float = 1e-6):
    """``(A, B, V_h)`` of the full model at hover, inputs the motor voltages (V).

    Central differences of :meth:`heli_lib.model.HelicopterModel.forward_dynamics` (on the
    generated code) around ``q = q' = 0`` with both motors at the hover voltage ``V_h``.

    >>> from heli_lib import Parameters
    >>> A, B, V_h = hover_linearization(Parameters.default())
    >>> A.shape, B.shape, round(V_h, 3)
    ((6, 6), (6, 2), 4.072)
    >>> bool(B[4, 0] < 0 and B[4, 1] < 0)      # more thrust raises the body (q2 falls)
    True
    """
    from ..model import HelicopterModel

    model = HelicopterModel(params)
    K_f = float(params.actuator.K_f)
    # hover: both motors equal, gravity balanced in elevation (least squares on B(0))
    Bq = model.input_matrix(np.zeros(3))
    g = model.gravity_vector(np.zeros(3))
    F, *_ = np.linalg.lstsq(Bq, g, rcond=None)
    V_h = float(np.mean(F) / K_f)

    def f(x, V):
        return np.concatenate([x[3:], model.forward_dynamics(x[:3], x[3:], K_f * np.asarray(V))])

    x0, V0 = np.zeros(6), np.array([V_h, V_h])
    A = np.empty((6, 6))
    B = np.empty((6, 2))
    for i in range(6):
        e = np.zeros(6)
        e[i] = eps
        A[:, i] = (f(x0 + e, V0) - f(x0 - e, V0)) / (2 * eps)
    for i in range(2):
        e = np.zeros(2)
        e[i] = eps
        B[:, i] = (f(x0, V0 + e) - f(x0, V0 - e)) / (2 * eps)
    return A, B, V_h


@dataclass(frozen=True)
class LQRWeights:
    """Bryson's rule: the excursion of each state (rad, rad/s, rad s) and voltage (V) that
    one is willing to accept; ``Q = diag(1/x_max²)``, ``R = diag(1/V_max²)``.

    How the defaults were chosen: a first guess (travel 4°, elevation 2°, pitch 20°, rates
    10°/s, 10°/s, 60°/s, integrals 4° s and 1° s, 1 V) was scaled by
    :func:`heli_lib.sim.compare.tune_lqr_weights` until the LQR's peak voltage on the full
    plant equals the flatness controller's on each preset (both with the model observer):
    the travel states' excursions by 0.5623 on the travel preset, then the elevation
    states' by 0.5623 on the elevation preset (5.05 V against 5.08 V and 5.26 V against
    5.26 V); the defaults are these, rounded to 0.5625 (2.25° = 0.5625 × 4°).
    """

    travel: float = math.radians(2.25)
    elevation: float = math.radians(1.125)
    pitch: float = math.radians(20.0)
    travel_rate: float = math.radians(5.625)
    elevation_rate: float = math.radians(5.625)
    pitch_rate: float = math.radians(60.0)
    travel_integral: float = math.radians(2.25)
    elevation_integral: float = math.radians(0.5625)
    voltage: float = 1.0

    def matrices(self) -> tuple[np.ndarray, np.ndarray]:
        x = np.array([self.travel, self.elevation, self.pitch, self.travel_rate,
                      self.elevation_rate, self.pitch_rate, self.travel_integral,
                      self.elevation_integral])
        if not (np.all(x > 0) and self.voltage > 0):
            raise ValueError(f"LQRWeights: every excursion must be positive, got {self}")
        return np.diag(1.0 / x ** 2), np.eye(2) / self.voltage ** 2

    def scaled(self, travel: float = 1.0, elevation: float = 1.0) -> "LQRWeights":
        """Weights with the travel states' (q1, q1', ξ1) and the elevation states'
        (q2, q2', ξ2) excursions multiplied by ``travel`` and ``elevation``."""
        from dataclasses import replace

        return replace(self, travel=self.travel * travel,
                       travel_rate=self.travel_rate * travel,
                       travel_integral=self.travel_integral * travel,
                       elevation=self.elevation * elevation,
                       elevation_rate=self.elevation_rate * elevation,
                       elevation_integral=self.elevation_integral * elevation)

    def to_dict(self) -> dict:
        from dataclasses import asdict

        return asdict(self)


@dataclass(frozen=True)
class LQRGains:
    """The designed gain ``K`` (2, 8), the hover voltage and the closed-loop poles."""

    K: np.ndarray = field(compare=False)
    V_hover: float
    weights: LQRWeights
    closed_loop_poles: tuple[complex, ...] = field(default=(), compare=False)

    def to_dict(self) -> dict:
        return {"K": np.asarray(self.K).tolist(), "states": list(STATE_NAMES),
                "V_hover": self.V_hover, "weights": self.weights.to_dict(),
                "closed_loop_poles": [f"{p.real:.4g}{p.imag:+.4g}j" for p in self.closed_loop_poles]}


def design(params: Parameters, weights: LQRWeights | None = None) -> LQRGains:
    """LQR gain with integral action on the hover linearisation (python-control ``lqr``).

    >>> from heli_lib import Parameters
    >>> g = design(Parameters.default())
    >>> g.K.shape
    (2, 8)
    """
    import control

    weights = LQRWeights() if weights is None else weights
    A, B, V_h = hover_linearization(params)
    Aa = np.zeros((8, 8))
    Aa[:6, :6] = A
    Aa[6, 0] = 1.0          # ξ1' = q1 - r1
    Aa[7, 1] = 1.0          # ξ2' = q2 - r2
    Ba = np.vstack([B, np.zeros((2, 2))])
    Q, R = weights.matrices()
    K, _, poles = control.lqr(Aa, Ba, Q, R)
    K = np.asarray(K, dtype=float)
    return LQRGains(K, V_h, weights, tuple(complex(p) for p in np.asarray(poles).ravel()))


class LQRController:
    """LQR with integral action (see the module docstring), sampled.

    Parameters
    ----------
    params : Parameters
        The rig the design uses (linearisation; K_f and the voltage limit unless
        ``actuator`` is given).
    reference : Reference
        Desired outputs (``jets(t, 4)`` or precomputed ``yd``).
    weights : LQRWeights, optional
        Bryson's excursions; defaults to :class:`LQRWeights`.
    anti_windup : bool
        Hold the integrators while a voltage saturates.
    gravity_feedforward : bool
        Add the hover voltage at the reference elevation (else the constant hover voltage
        at q2 = 0, as the courseware does).
    actuator : Actuator, optional
        K_f and the voltage limit the commands go through; default ``params.actuator``
        (on a rig: that with the rig file's limits).

    The loop interface is that of :class:`~heli_lib.control.controller.FlatnessController`
    (:class:`heli_lib.sampling.Controller`): ``reset()``, ``sample(t, q, dq, yd) ->
    Command`` and ``applied(V_b, V_f)``; ``step`` returns the thrusts of ``sample``.
    """

    def __init__(self, params: Parameters, reference, weights: LQRWeights | None = None,
                 anti_windup: bool = True, gravity_feedforward: bool = True, actuator=None):
        self.params, self.reference = params, reference
        self.gains = design(params, weights)
        self.weights = self.gains.weights
        self.anti_windup = bool(anti_windup)
        self.gravity_feedforward = bool(gravity_feedforward)
        self.actuator = params.actuator if actuator is None else actuator
        self.K_f = float(self.actuator.K_f)
        self.v_max = float(self.actuator.voltage_limit)
        self.coefficients = Coefficients.from_parameters(params, approximate=True)
        self._c = self.coefficients.as_tuple()
        # hover voltage at elevation r2 from (27b): V_h(r2) = V_h(0) * u1(r2)/u1(0), so the
        # feed-forward agrees with the full model's hover at r2 = 0
        self._u1_0 = self.coefficients.hover_thrust()
        self._ff = (0.0, 0.0)
        self._Krows = [tuple(float(v) for v in row) for row in self.gains.K]
        self.reset()

    def reset(self, xi=(0.0, 0.0)) -> None:
        """Integrators to ``xi`` (default 0), forget the previous sample."""
        self.xi = [float(xi[0]), float(xi[1])]
        self._t_prev: float | None = None
        self._e_prev = (0.0, 0.0)
        self._hold = False
        self.last_voltages = (0.0, 0.0)
        self.saturated = False
        self._cmd = None

    def hover_voltage(self, r2: float) -> float:
        """Feed-forward voltage of each motor at reference elevation ``r2``."""
        V_h = self.gains.V_hover
        if not self.gravity_feedforward or r2 == 0.0:
            return V_h
        if r2 != self._ff[0]:       # the references hold most of the time: keep the last
            self._ff = (r2, V_h * self.coefficients.hover_thrust(r2) / self._u1_0)
        return self._ff[1]

    def sample(self, t: float, q, dq, yd=None):
        """The :class:`~heli_lib.actuator.Command` for the (estimated) q, dq at sample time
        ``t``; ``yd`` (shape (2, >= 2)): the reference jets at ``t`` if precomputed. Report
        what reached the motors with :meth:`applied`."""
        if self._t_prev is not None:
            dt = t - self._t_prev
            if dt < 0:
                raise ValueError(f"LQRController.sample: time went back from {self._t_prev} to {t}")
            if not (self.anti_windup and self._hold):
                self.xi[0] += dt * self._e_prev[0]
                self.xi[1] += dt * self._e_prev[1]
        if yd is None:
            r1, r2 = self.reference.jets(t, 1)
        else:
            if isinstance(yd, np.ndarray):
                yd = yd[:, :2].tolist()
            r1, r2 = yd[0], yd[1]
        e1, e2 = float(q[0]) - r1[0], float(q[1]) - r2[0]
        x = (e1, e2, float(q[2]), float(dq[0]) - r1[1], float(dq[1]) - r2[1], float(dq[2]),
             self.xi[0], self.xi[1])
        V0 = self.hover_voltage(r2[0])
        kb, kf = self._Krows
        V_b = V0 - sum(k * v for k, v in zip(kb, x))
        V_f = V0 - sum(k * v for k, v in zip(kf, x))
        cmd = self.actuator.command(self.K_f * V_b, self.K_f * V_f)
        self._t_prev = t
        self._e_prev = (e1, e2)
        self._hold = self.saturated = cmd.limited != 0
        self.last_voltages = (cmd.V_b, cmd.V_f)
        self._cmd = cmd
        return cmd

    def applied(self, V_b: float, V_f: float) -> None:
        """Anti-windup feedback: the voltages that reached the motors this sample; when a
        slew limit or a ramp changed them, the integrators hold at the next sample."""
        c = self._cmd
        if c is not None and (V_b != c.V_b or V_f != c.V_f):
            self._hold = True

    def step(self, t: float, q, dq, yd=None) -> tuple[float, float]:
        """Thrusts ``(F_b, F_f)`` of :meth:`sample` (interactive use; loops use ``sample``)."""
        c = self.sample(t, q, dq, yd)
        return c.F_b, c.F_f

    def check_feasibility(self, dt: float = 0.01, **limits):
        """The reference against the rig's limits (:func:`~heli_lib.control.feasibility.check_reference`)."""
        from .feasibility import check_reference

        return check_reference(self.params, self.reference, dt=dt, **limits)

    def to_dict(self) -> dict:
        """Settings for a run log's sidecar."""
        return {"type": "LQRController", "gains": self.gains.to_dict(),
                "anti_windup": self.anti_windup, "gravity_feedforward": self.gravity_feedforward,
                "actuator": self.actuator.to_dict(), "reference": self.reference.to_dict()}


class BatchLQRController:
    """:class:`LQRController` (same design, law, saturation, anti-windup) for ``n`` runs.

    ``sample(t, q, dq, yd)`` with arrays (3, n) returns a
    :class:`~heli_lib.actuator.Command` of arrays (n,); ``step`` its thrusts (2, n). It never
    fails (there is no singular configuration), so :attr:`failed` stays all False.
    """

    def __init__(self, params: Parameters, reference, n: int, weights: LQRWeights | None = None,
                 anti_windup: bool = True, gravity_feedforward: bool = True, actuator=None):
        self.scalar = LQRController(params, reference, weights, anti_windup, gravity_feedforward,
                                    actuator)
        self.reference, self.n = reference, int(n)
        self.reset()

    def reset(self) -> None:
        self.xi = np.zeros((2, self.n))
        self._t_prev = None
        self._e_prev = np.zeros((2, self.n))
        self._hold = np.zeros(self.n, dtype=bool)
        self.saturated = np.zeros(self.n, dtype=bool)
        self.last_voltages = np.zeros((2, self.n))
        self.failed = np.zeros(self.n, dtype=bool)

    def step(self, t: float, q: np.ndarray, dq: np.ndarray, yd=None) -> np.ndarray:
        """Thrusts (2, n) of :meth:`sample`."""
        c = self.sample(t, q, dq, yd)
        return np.stack([c.F_b, c.F_f])

    def sample(self, t: float, q: np.ndarray, dq: np.ndarray, yd=None):
        """The command (arrays (n,)) for states q, dq of shape (3, n) at time ``t``."""
        s = self.scalar
        if self._t_prev is not None:
            dt = t - self._t_prev
            if dt < 0:
                raise ValueError(f"BatchLQRController.step: time went back from {self._t_prev} to {t}")
            grow = ~self._hold if s.anti_windup else np.ones(self.n, dtype=bool)
            self.xi += dt * self._e_prev * grow
        yd = self.reference.evaluate(t) if yd is None else np.asarray(yd)
        r1, r2 = yd[0], yd[1]
        e = np.stack([q[0] - r1[0], q[1] - r2[0]])
        x = np.vstack([e, q[2:3], dq[0:1] - r1[1], dq[1:2] - r2[1], dq[2:3], self.xi])
        V = s.hover_voltage(float(r2[0])) - s.gains.K @ x
        cmd = s.actuator.command_array(s.K_f * V[0], s.K_f * V[1])
        self._t_prev = t
        self._e_prev = e
        self._hold = self.saturated = cmd.limited != 0
        self.last_voltages = np.stack([cmd.V_b, cmd.V_f])
        return cmd
