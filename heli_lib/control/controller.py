"""The flatness-based tracking controller (28)-(32) on generated code (no SymPy at run time).

The laws come from :mod:`heli_lib.symbolic.controller` through
``heli_lib/generated/controller_math.py``: u1 from (29) makes the elevation error obey (28),
u2 from (32) makes the travel error obey (31). Thrusts are ``F_b = (u1 + u2)/2``,
``F_f = (u1 - u2)/2``; the actuator (:class:`heli_lib.actuator.Actuator`) turns them into
voltages ``V = F / K_f`` within its voltage limit. A sample returns one
:class:`~heli_lib.actuator.Command`.

The controller interface every sampled loop uses (:mod:`heli_lib.sampling`)::

    controller.reset()
    cmd = controller.sample(t, q, dq, yd=None)   # -> Command (thrusts, voltages, limits)
    controller.applied(V_b, V_f)                 # what finally reached the motors

Integrators: ``e1I = ∫ e1``, ``e2I = ∫ e2``. In :meth:`FlatnessController.step` (sampled
use) they advance by the rectangle rule with the previous sample's error; the continuous
form (:meth:`~FlatnessController.integrator_rates`, :meth:`~FlatnessController.as_nlsys`)
integrates ``e`` exactly. Anti-windup by conditional integration: while the voltages
applied differ from the law's (the actuator's voltage limit, or, reported through
:meth:`~FlatnessController.applied`, the safety layer's slew limit or a ramp-down) the
integrators hold, so they do not accumulate error the motors cannot remove.

>>> from heli_lib import Parameters
>>> from heli_lib.control.reference import travel_preset
>>> ctl = FlatnessController(Parameters.default(), travel_preset())
>>> cmd = ctl.sample(0.0, [0, 0, 0], [0, 0, 0])          # hover: equal thrusts
>>> round(cmd.F_b + cmd.F_f, 4), round(cmd.F_b - cmd.F_f, 12) == 0, round(cmd.V_b, 3)
(0.9676, True, 4.072)
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..actuator import Actuator, Command
from ..generated import controller_math
from ..params import Parameters
from .coefficients import Coefficients
from .compensation import FrictionCompensation
from .errors import SingularityError

__all__ = ["Gains", "FlatnessController", "LawOutput"]

# The generated law's outputs, in the order FlatnessController._raw unpacks them.
if controller_math.CONTROL_OUTPUTS != ("u1", "u2", "w", "e1dd", "e1ddd", "c2", "c3"):  # pragma: no cover
    raise ImportError(f"generated control law outputs {controller_math.CONTROL_OUTPUTS} are not those "
                      "the controller unpacks: regenerate or update controller.py")


def _place(poles) -> tuple[float, ...]:
    """Gains (k_0, ..., k_{n-1}) of e⁽ⁿ⁾ = -Σ k_j e⁽ʲ⁻¹⁾ with ∫e as first state.

    The error system is a chain of integrators, so its characteristic polynomial is
    sⁿ + k_{n-1} sⁿ⁻¹ + ... + k_0: the gains are the coefficients of Π (s - p_i)
    (:func:`numpy.poly`), lowest power first.

    >>> _place([-2.5] * 3)                  # (s + 2.5)³ = s³ + 7.5 s² + 18.75 s + 15.625
    (15.625, 18.75, 7.5)
    """
    c = np.poly(np.asarray(poles, dtype=complex))
    if np.abs(c.imag).max() > 1e-9 * max(1.0, np.abs(c).max()):
        raise ValueError(f"Gains: complex poles {list(poles)} must come in conjugate pairs")
    return tuple(float(k) for k in c.real[:0:-1])


@dataclass(frozen=True)
class Gains:
    """Gains of the travel error system (31) ``k1 = (k10..k14)`` and of (28) ``k2 = (k20..k22)``.

    >>> g = Gains.from_poles([-1.5] * 5, [-2.5] * 3)     # (s + 1.5)^5, (s + 2.5)^3
    >>> [round(k, 4) for k in g.k2]
    [15.625, 18.75, 7.5]
    """

    k1: tuple[float, float, float, float, float]
    k2: tuple[float, float, float]
    travel_poles: tuple[complex, ...] = field(default=(), compare=False)
    elevation_poles: tuple[complex, ...] = field(default=(), compare=False)

    def __post_init__(self):
        if len(self.k1) != 5 or len(self.k2) != 3:
            raise ValueError(f"Gains: need 5 travel and 3 elevation gains, got {len(self.k1)}, {len(self.k2)}")
        for name, ks in (("k1", self.k1), ("k2", self.k2)):
            if not all(math.isfinite(k) and k > 0 for k in ks):
                raise ValueError(f"Gains: {name} = {ks} must be positive (a Hurwitz error system)")

    @classmethod
    def from_poles(cls, travel=(-1.5,) * 5, elevation=(-2.5,) * 3) -> "Gains":
        """Pole placement of both error systems: the gains are the coefficients of Π (s - p)."""
        for name, poles, n in (("travel", travel, 5), ("elevation", elevation, 3)):
            if len(poles) != n:
                raise ValueError(f"Gains: the {name} error system has order {n}, got {len(poles)} poles")
            if not all(complex(p).real < 0 for p in poles):
                raise ValueError(f"Gains: {name} poles {list(poles)} must lie in the open left half-plane")
        return cls(_place(travel), _place(elevation), tuple(travel), tuple(elevation))

    @classmethod
    def default(cls) -> "Gains":
        """(s + 1.5)⁵ for travel, (s + 2.5)³ for elevation."""
        return cls.from_poles()

    def as_tuple(self) -> tuple[float, ...]:
        """(k10..k14, k20..k22), as the generated code takes them."""
        return tuple(self.k1) + tuple(self.k2)

    def error_matrices(self) -> tuple[np.ndarray, np.ndarray]:
        """System matrices of the designed error systems, states (e1I, e1..e1⁽³⁾), (e2I, e2, e2')."""
        out = []
        for ks in (self.k1, self.k2):
            n = len(ks)
            A = np.diag(np.ones(n - 1), 1)
            A[-1, :] = -np.asarray(ks)
            out.append(A)
        return out[0], out[1]

    def to_dict(self) -> dict:
        """Plain-JSON form (for run logs)."""
        return {"k1": list(self.k1), "k2": list(self.k2),
                "travel_poles": [str(p) for p in self.travel_poles],
                "elevation_poles": [str(p) for p in self.elevation_poles]}


@dataclass(frozen=True)
class LawOutput:
    """Unsaturated law values: inputs, the u2 coefficient factor w and the travel error jet."""

    u1: float
    u2: float
    w: float
    e1: float
    e1d: float
    e1dd: float
    e1ddd: float
    e2: float
    e2d: float


class FlatnessController:
    """Flatness-based tracking controller of the paper's Section 4.3.

    Parameters
    ----------
    params : Parameters
        The model the law is designed on (coefficients of (27)).
    reference : Reference
        Desired outputs, with ``evaluate(t) -> (2, K)``.
    gains : Gains, optional
        Defaults to :meth:`Gains.default`.
    anti_windup : bool
        Hold the integrators while a voltage saturates.
    singular_tol : float
        Refuse configurations with ``|cos q2|``, ``|cos q3|`` below it, or with
        ``|w| = |a_x u1 + a3 sin q2 sin² q3|`` below ``singular_tol`` times the hover value.
    approximate : bool
        Passed to :meth:`Coefficients.from_parameters`: drop the asymmetry of the rig
        (``a4``, ``a_dy``), which is otherwise carried exactly.
    actuator : Actuator, optional
        K_f and the voltage limit; default ``params.actuator`` (on a rig: that with the rig
        file's limits, :meth:`Actuator.on_rig`).
    friction_compensation : FrictionCompensation or bool, optional
        Cancel this joint friction in the law (feed-forward at the reference velocity);
        ``True``: the friction of ``params``, all three joints.

    A symmetric rig without friction compensation runs the laws of the paper's (27), an
    asymmetric rig or one with compensation those of the extended (27); both from
    :mod:`heli_lib.symbolic.controller`.
    """

    def __init__(self, params: Parameters, reference, gains: Gains | None = None,
                 anti_windup: bool = True, singular_tol: float = 1e-3, approximate: bool = False,
                 actuator: Actuator | None = None,
                 friction_compensation: FrictionCompensation | bool | None = None):
        self.params = params
        self.reference = reference
        self.gains = Gains.default() if gains is None else gains
        self.coefficients = Coefficients.from_parameters(params, approximate)
        self.anti_windup = anti_windup
        self.singular_tol = float(singular_tol)
        if friction_compensation is True:
            friction_compensation = FrictionCompensation.from_parameters(params)
        self.friction_compensation = friction_compensation or None
        self.extended = self.friction_compensation is not None or not self.coefficients.is_symmetric
        self._c = self.coefficients.as_tuple()
        self._k = self.gains.as_tuple()
        if self.extended:
            self._kc = tuple(float(v) for v in controller_math.control_constants_ext(
                self.coefficients.as_extended_tuple(), self._k))
        else:
            self._kc = tuple(float(v) for v in controller_math.control_constants(self._c, self._k))
        self.actuator = params.actuator if actuator is None else actuator
        self._w_name = ("w = a_x u1 + sin q2 sin q3 (a3 sin q3 - a4 cos q3)" if self.extended
                        else "w = a_x u1 + a3 sin q2 sin² q3")
        self._w_min = self.singular_tol * abs(self.coefficients.a_x * self.coefficients.hover_thrust())
        self.reset()

    # -- state -------------------------------------------------------------------------
    def reset(self, xi=(0.0, 0.0)) -> None:
        """Integrators to ``xi`` (default 0), forget the previous sample."""
        self.xi = [float(xi[0]), float(xi[1])]
        self._t_prev: float | None = None
        self._e_prev = (0.0, 0.0)
        self._hold = False
        self._cmd = Command(0.0, 0.0, 0.0, 0.0, 0)
        self.saturated = False

    # -- the law -----------------------------------------------------------------------
    def law(self, t: float, q, dq, xi, yd=None) -> LawOutput:
        """The unsaturated law (29), (32) at time ``t`` with integrator states ``xi``."""
        q, dq, r1, r2 = self._inputs(t, q, dq, yd)
        u1, u2, w, e1dd, e1ddd, _, _ = self._raw(t, q, dq, xi, r1, r2)
        return LawOutput(u1, u2, w, q[0] - r1[0], dq[0] - r1[1], e1dd, e1ddd,
                         q[1] - r2[0], dq[1] - r2[1])

    def _inputs(self, t, q, dq, yd):
        # plain float lists: the generated math code is several times slower on numpy scalars
        if yd is None:
            r1, r2 = self.reference.jets(t, 4)
        else:
            if isinstance(yd, np.ndarray):
                yd = yd[:, :5].tolist()
            r1, r2 = yd[0][:5], yd[1][:5]
        if isinstance(q, np.ndarray):
            q = q.tolist()
        if isinstance(dq, np.ndarray):
            dq = dq.tolist()
        return q, dq, r1, r2

    def torques(self, r1, r2, dq) -> tuple:
        """The known joint torques (with derivatives) the extended law cancels (0 without
        friction compensation)."""
        fc = self.friction_compensation
        return (0.0,) * 7 if fc is None else fc.torques(r1, r2, dq[2])

    def _raw(self, t, q, dq, xi, r1, r2):
        try:
            if self.extended:
                out = controller_math.control_law_fast_ext(q, dq, xi, r1, r2, self.torques(r1, r2, dq), self._kc)
            else:
                out = controller_math.control_law_fast(q, dq, xi, r1, r2, self._kc)
        except ZeroDivisionError:  # exactly singular: cos q3 = 0, cos q2 = 0 or w = 0
            self._check_angles(t, math.cos(q[1]), math.cos(q[2]))
            raise SingularityError(t, self._w_name, 0.0, "w != 0",
                                   "the coefficient of u2 in q1⁽⁴⁾ vanishes") from None
        u1, u2, w, e1dd, e1ddd, c2, c3 = out       # controller_math.CONTROL_OUTPUTS, checked at import
        self._check_angles(t, c2, c3)
        if not abs(w) >= self._w_min or not math.isfinite(u2):
            raise SingularityError(t, self._w_name, w,
                                   f"|w| >= {self._w_min:.3g} N m",
                                   "the coefficient of u2 in q1⁽⁴⁾ vanishes")
        return out

    def _check_angles(self, t, c2, c3):
        if abs(c3) < self.singular_tol:
            raise SingularityError(t, "cos q3", c3, f"|cos q3| >= {self.singular_tol:g}",
                                   "pitch at ±90°: the thrust has no vertical part")
        if abs(c2) < self.singular_tol:
            raise SingularityError(t, "cos q2", c2, f"|cos q2| >= {self.singular_tol:g}",
                                   "elevation at ±90°: the travel torque vanishes")

    def saturate(self, u1: float, u2: float) -> tuple[float, float, float, float, bool]:
        """(F_b, F_f, V_b, V_f, saturated) from (u1, u2), by the actuator's limit."""
        c = self.actuator.command(0.5 * (u1 + u2), 0.5 * (u1 - u2))
        return c.F_b, c.F_f, c.V_b, c.V_f, bool(c.limited)

    # -- sampled use -------------------------------------------------------------------
    def sample(self, t: float, q, dq, yd=None) -> Command:
        """The command for the measured q, dq at sample time ``t``.

        ``yd`` (shape (2, K >= 5)): the reference jets at ``t`` if the caller has them
        precomputed (``reference.evaluate_array``); otherwise the reference is evaluated at
        ``t``. Report what reached the motors with :meth:`applied`.
        """
        if self._t_prev is not None:
            dt = t - self._t_prev
            if dt < 0:
                raise ValueError(f"FlatnessController.sample: time went back from {self._t_prev} to {t}")
            if not (self.anti_windup and self._hold):
                self.xi[0] += dt * self._e_prev[0]
                self.xi[1] += dt * self._e_prev[1]
        q, dq, r1, r2 = self._inputs(t, q, dq, yd)
        u1, u2 = self._raw(t, q, dq, self.xi, r1, r2)[:2]
        cmd = self.actuator.command(0.5 * (u1 + u2), 0.5 * (u1 - u2))
        self._t_prev = t
        self._e_prev = (q[0] - r1[0], q[1] - r2[0])
        self._hold = self.saturated = cmd.limited != 0
        self._cmd = cmd
        return cmd

    def applied(self, V_b: float, V_f: float) -> None:
        """Anti-windup feedback: the voltages that finally reached the motors this sample.

        When they differ from the last command's (a slew limit, a ramp-down, a soft
        landing), the integrators hold at the next sample as they do under saturation.
        """
        c = self._cmd
        if V_b != c.V_b or V_f != c.V_f:
            self._hold = True

    def step(self, t: float, q, dq, yd=None) -> tuple[float, float]:
        """Thrusts ``(F_b, F_f)`` of :meth:`sample` (for interactive use; loops use ``sample``)."""
        c = self.sample(t, q, dq, yd)
        return c.F_b, c.F_f

    # -- continuous use ----------------------------------------------------------------
    def output(self, t: float, q, dq, xi) -> tuple[float, float]:
        """Saturated thrusts of the continuous-time controller with integrator states ``xi``."""
        out = self.law(t, q, dq, xi)
        return self.saturate(out.u1, out.u2)[:2]

    def integrator_rates(self, t: float, q, dq, xi) -> tuple[float, float]:
        """d/dt (e1I, e2I): the errors, or 0 while saturated (anti-windup)."""
        out = self.law(t, q, dq, xi)
        if self.anti_windup and self.saturate(out.u1, out.u2)[4]:
            return 0.0, 0.0
        return out.e1, out.e2

    def as_nlsys(self, name: str = "flatness_controller"):
        """The continuous controller as a python-control ``nlsys``.

        States (e1I, e2I); inputs (q1, q2, q3, dq1, dq2, dq3); outputs (F_b, F_f). Time
        enters through the reference.
        """
        import control

        def upd(t, x, u, params):
            return np.array(self.integrator_rates(t, u[:3], u[3:6], x))

        def out(t, x, u, params):
            return np.array(self.output(t, u[:3], u[3:6], x))

        return control.nlsys(upd, out, name=name, states=["e1I", "e2I"],
                             inputs=["q1", "q2", "q3", "dq1", "dq2", "dq3"], outputs=["F_b", "F_f"])

    def check_feasibility(self, dt: float = 0.01, **limits):
        """Check the reference against the rig's limits before running (see
        :func:`heli_lib.control.feasibility.check_reference`); raises on violation,
        returns the :class:`~heli_lib.control.feasibility.FeasibilityReport`."""
        from .feasibility import check_reference

        return check_reference(self.params, self.reference, dt=dt, **limits)

    def to_dict(self) -> dict:
        """Settings for a run log's sidecar."""
        fc = self.friction_compensation
        return {"gains": self.gains.to_dict(), "anti_windup": self.anti_windup,
                "singular_tol": self.singular_tol, "actuator": self.actuator.to_dict(),
                "coefficients": asdict(self.coefficients),
                "friction_compensation": None if fc is None else fc.to_dict(),
                "reference": self.reference.to_dict()}
