"""Simulated plants: the full model with stick-slip friction, and the simplified model (27).

Both plants take motor voltages and turn them into thrusts by their actuator
(:meth:`heli_lib.actuator.Actuator.thrusts`: clipped to the voltage limit, ``F = K_f V``;
motor dynamics neglected), and integrate

    D(q) q'' = B(q) F - h(q, q') + f + tau_ext,   h = C(q, q') q' + g(q),

with the friction ``f`` of :mod:`heli_lib.sim.friction`, by a fixed-step explicit
Runge-Kutta method over each zero-order-hold interval:

- ``"bs3"`` (default): Bogacki-Shampine, order 3, first same as last. Its last stage is the
  dynamics at the new state; the model terms there (D, h, B, which do not depend on the
  thrust) start the next step, so a step costs three model evaluations.
- ``"rk4"``: classical Runge-Kutta, order 4, four evaluations per step.

Inputs and friction modes are constant within a step, so each step integrates a smooth ODE
and keeps its order. A joint that stops, or a stuck joint whose holding torque passes the
breakaway torque, inside a step is an *event*: its instant is found by linear
interpolation over the step (of the velocity, or of the holding torque), the step is redone
up to there, the mode switched, and the rest of the step integrated. Against SciPy's
``solve_ivp`` with exactly located events the states agree to about 1e-9 rad (tests).

- :class:`FullPlant`: full D(q), C, g and the original forces (20), on the generated
  ``heli_lib/generated/plant_math.py`` (parameter-only work done once per rig).
- :class:`SimplifiedPlant`: constant ``diag(D(0))``, the exact potential and the modified
  forces (25), i.e. the simplified model (27) the controller is designed on.

Either may stand on the rig's mechanical stops (:class:`EndStops`: the table under the body
at rest, the top of the elevation range, the pitch stops), inelastic, acting between
integration steps; without them (the default of the classes) the model is free, as in the
paper. :func:`make_plant`, the simulator's and the simulated rig's plants have them.

Examples
--------
Steady hover at q = 0: the hover voltages hold the plant in place, friction or not.

>>> import heli_lib
>>> plant = FullPlant(heli_lib.Parameters.default())
>>> V = plant.hover_voltages()
>>> [round(v, 3) for v in V]
[4.072, 4.072]
>>> plant.reset()
>>> plant.advance(V, 1.0, n_sub=10)
>>> max(abs(x) for x in plant.q + plant.v) < 1e-12
True
"""
from __future__ import annotations

from abc import ABC, abstractmethod

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..generated import model_math
from ..generated import plant_math
from .friction import StickSlip, settle_modes, solve3

__all__ = ["ModelPlant", "FullPlant", "SimplifiedPlant", "EndStops", "make_plant", "METHODS"]

#: Fixed-step integrators: classical Runge-Kutta (4 evaluations per step, order 4) and
#: Bogacki-Shampine with first-same-as-last reuse (3 evaluations per step, order 3).
METHODS = ("bs3", "rk4")


@dataclass(frozen=True)
class EndStops:
    """Mechanical stops (lower, upper) of elevation q2 and pitch q3, rad; travel has none.

    The upper elevation stop is the table the body lies on at rest (q2 grows downwards).

    >>> s = EndStops.quanser(math.radians(27.5))
    >>> [round(math.degrees(x), 1) for x in s.elevation + s.pitch]
    [-36.0, 27.5, -32.0, 32.0]
    """

    elevation: tuple[float, float]
    pitch: tuple[float, float]

    @classmethod
    def quanser(cls, rest_elevation: float = math.radians(27.5)) -> "EndStops":
        """The stops of Quanser's stand (:mod:`heli_lib.stand`) around the rest elevation
        (the table)."""
        from ..stand import ELEVATION_RANGE_DEG, PITCH_STOP_DEG

        p = math.radians(PITCH_STOP_DEG)
        return cls((rest_elevation - math.radians(ELEVATION_RANGE_DEG), rest_elevation), (-p, p))

    def apply(self, q: list, v: list) -> None:
        """Stop the joints (in place) that are at or beyond a stop: inelastic, the joint rests
        against it; friction re-decides the mode at the next step (a zero velocity is a
        stick/slip boundary)."""
        for j, (lo, hi) in ((1, self.elevation), (2, self.pitch)):
            x = q[j]
            if x > hi:
                q[j] = hi
                if v[j] >= 0.0:
                    v[j] = 0.0
            elif x < lo:
                q[j] = lo
                if v[j] <= 0.0:
                    v[j] = 0.0


class ModelPlant(ABC):
    """Common part of the plants: state, voltages to thrusts, fixed-step RK4 with friction.

    Parameters
    ----------
    params : heli_lib.Parameters
    friction : bool or StickSlip
        ``True`` for the rig's stick-slip friction (``params.friction``), ``False`` for
        none, or a :class:`~heli_lib.sim.friction.StickSlip` of your own.
    tau_ext : 3 floats
        Constant external joint torques (disturbances, test loads), N m.
    method : {"bs3", "rk4"}
        The integrator.
    stops : EndStops, optional
        Mechanical stops; none by default (the free model).

    Attributes
    ----------
    q, v : list of 3 float
        The true joint angles and velocities.
    stuck, dirs : list
        Friction modes: stuck joints and the direction of motion of slipping ones.
    """

    name = "plant"

    def __init__(self, params, friction: bool | StickSlip = True,
                 tau_ext: Sequence[float] = (0.0, 0.0, 0.0), method: str = "bs3",
                 stops: EndStops | None = None):
        if method not in METHODS:
            raise ValueError(f"unknown integration method {method!r}: expected one of {METHODS}")
        self.method = method
        self.params = params
        if isinstance(friction, StickSlip):
            self.friction = friction
        else:
            self.friction = StickSlip.from_params(params) if friction else StickSlip.none()
        tau = [float(x) for x in tau_ext]
        if len(tau) != 3 or not all(math.isfinite(x) for x in tau):
            raise ValueError(f"tau_ext must be 3 finite numbers, got {tau_ext!r}")
        self.tau_ext = tau
        self.actuator = params.actuator
        self.stops = stops
        self.reset()

    # -- the model, one evaluation -----------------------------------------------------------
    #: ``terms(q, v) -> (D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, B12, B21, B22, B31, B32)``;
    #: each plant binds it in ``__init__`` to its generated code and constants, so the
    #: integrator's inner loop calls a plain function without attribute look-ups.
    terms: Callable[[Sequence[float], Sequence[float]], tuple]

    def mass_matrix(self, q) -> np.ndarray:
        t = self.terms(q, (0.0, 0.0, 0.0))
        return np.array([[t[0], t[1], t[2]], [t[1], t[3], t[4]], [t[2], t[4], t[5]]])

    def input_matrix(self, q) -> np.ndarray:
        return np.array(self.terms(q, (0.0, 0.0, 0.0))[9:15]).reshape(3, 2)

    def forces(self, q, v, F):
        """``(D as 9 floats, rhs)`` with rhs = B F - h + tau_ext (all but friction)."""
        D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, B12, B21, B22, B31, B32 = self.terms(q, v)
        Fb, Ff = F
        t1, t2, t3 = self.tau_ext
        return ((D11, D12, D13, D12, D22, D23, D13, D23, D33),
                (B11 * Fb + B12 * Ff - h1 + t1, B21 * Fb + B22 * Ff - h2 + t2,
                 B31 * Fb + B32 * Ff - h3 + t3))

    def accel(self, q, v, F, stuck=None, dirs=None) -> tuple[float, float, float]:
        """Joint accelerations for thrusts F; by default with the plant's current modes."""
        D, rhs = self.forces(q, v, F)
        stuck = self.stuck if stuck is None else stuck
        dirs = self.dirs if dirs is None else dirs
        return self.friction.accel(D, rhs, v, stuck, dirs)[0]

    # -- inputs -------------------------------------------------------------------------------
    def thrusts(self, V) -> tuple[float, float]:
        """Thrusts of motor voltages ``(V_b, V_f)`` (the actuator clips them)."""
        return self.actuator.thrusts(V[0], V[1])

    def hover_voltages(self, q: Sequence[float] = (0.0, 0.0, 0.0)) -> tuple[float, float]:
        """Voltages that hold the plant at rest at ``q`` (gravity balance, least squares)."""
        t = self.terms(q, (0.0, 0.0, 0.0))
        B = np.array(t[9:15]).reshape(3, 2)
        F, *_ = np.linalg.lstsq(B, np.array(t[6:9]) - np.array(self.tau_ext), rcond=None)
        K_f = self.actuator.K_f
        return float(F[0] / K_f), float(F[1] / K_f)

    # -- state ---------------------------------------------------------------------------------
    def reset(self, q: Sequence[float] = (0.0, 0.0, 0.0), v: Sequence[float] = (0.0, 0.0, 0.0)):
        """Set the state; joints at zero velocity start stuck (freed at the first step if
        their load exceeds the breakaway torque)."""
        self.q = [float(x) for x in q]
        self.v = [float(x) for x in v]
        if len(self.q) != 3 or len(self.v) != 3:
            raise ValueError("q and v need 3 values each")
        if self.friction.active:
            self.stuck = [x == 0.0 for x in self.v]
        else:
            self.stuck = [False, False, False]
        self.dirs = [1.0 if x >= 0 else -1.0 for x in self.v]
        self.n_evals = 0
        self._cache = None

    def energy(self) -> float:
        """Kinetic plus potential energy of the current state (J)."""
        D = self.mass_matrix(self.q)
        v = np.array(self.v)
        return float(0.5 * v @ D @ v + self.potential_energy(self.q))

    @abstractmethod
    def potential_energy(self, q) -> float:
        """U(q) of this plant's model, J."""

    # -- integration ------------------------------------------------------------------------
    def advance(self, V, T: float, n_sub: int = 1) -> None:
        """Integrate over ``T`` seconds with constant voltages ``V = (V_b, V_f)``.

        ``n_sub`` steps of ``T / n_sub`` each, by :attr:`method`. Friction modes change
        between steps; a stop or a breakaway inside a step is located (linear interpolation
        of the velocity, or of the holding torque, over the step), the step is redone up to
        that instant, the mode switched, and the rest of the step integrated.
        """
        F = self.thrusts(V)
        h = T / n_sub
        stops = self.stops
        # Stops that hold a state (a table) learn of a move made between samples, by hand.
        begin = getattr(stops, "begin", None)
        if begin is not None:
            begin(self.q, self.v)
        for _ in range(n_sub):
            self._step_with_events(F, h)
            if stops is not None:
                stops.apply(self.q, self.v)

    def _rhs(self, t, Fb, Ff):
        """rhs = B F - h + tau_ext from a terms tuple."""
        t1, t2, t3 = self.tau_ext
        return (t[9] * Fb + t[10] * Ff - t[6] + t1, t[11] * Fb + t[12] * Ff - t[7] + t2,
                t[13] * Fb + t[14] * Ff - t[8] + t3)

    @staticmethod
    def _D9(t):
        return (t[0], t[1], t[2], t[1], t[3], t[4], t[2], t[4], t[5])

    def _accel_from_terms(self, Fb, Ff, stuck, dirs):
        """``acc(terms, v1, v2, v3) -> a`` for fixed thrusts and friction modes.

        A stuck joint's row of ``D a = rhs + f`` becomes ``a_i = 0``; the holding torque
        itself is only needed at step boundaries (:func:`settle_modes`).
        """
        fr = self.friction
        b1, b2, b3 = fr.viscous
        cc1, cc2, cc3 = fr.coulomb
        t1, t2, t3 = self.tau_ext
        d1, d2, d3 = dirs
        s1, s2, s3 = stuck
        if not (s1 or s2 or s3):
            def acc(t, v1, v2, v3):
                # D a = r with D symmetric positive definite: Cramer's rule inline
                D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, B12, B21, B22, B31, B32 = t
                r1 = B11 * Fb + B12 * Ff - h1 + t1 - b1 * v1 - cc1 * d1
                r2 = B21 * Fb + B22 * Ff - h2 + t2 - b2 * v2 - cc2 * d2
                r3 = B31 * Fb + B32 * Ff - h3 + t3 - b3 * v3 - cc3 * d3
                m11 = D22 * D33 - D23 * D23
                m12 = D23 * D13 - D12 * D33
                m13 = D12 * D23 - D22 * D13
                m22 = D11 * D33 - D13 * D13
                m23 = D13 * D12 - D11 * D23
                m33 = D11 * D22 - D12 * D12
                inv = 1.0 / (D11 * m11 + D12 * m12 + D13 * m13)
                return ((m11 * r1 + m12 * r2 + m13 * r3) * inv,
                        (m12 * r1 + m22 * r2 + m23 * r3) * inv,
                        (m13 * r1 + m23 * r2 + m33 * r3) * inv)
            return acc

        def acc(t, v1, v2, v3):
            D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, B12, B21, B22, B31, B32 = t
            a11, a12, a13 = (1.0, 0.0, 0.0) if s1 else (D11, D12, D13)
            a21, a22, a23 = (0.0, 1.0, 0.0) if s2 else (D12, D22, D23)
            a31, a32, a33 = (0.0, 0.0, 1.0) if s3 else (D13, D23, D33)
            return solve3(a11, a12, a13, a21, a22, a23, a31, a32, a33,
                          0.0 if s1 else B11 * Fb + B12 * Ff - h1 + t1 - b1 * v1 - cc1 * d1,
                          0.0 if s2 else B21 * Fb + B22 * Ff - h2 + t2 - b2 * v2 - cc2 * d2,
                          0.0 if s3 else B31 * Fb + B32 * Ff - h3 + t3 - b3 * v3 - cc3 * d3)
        return acc

    def _holding(self, acc, t, v, Fb, Ff, stuck, a=None):
        """Holding torques of the stuck joints (``D a - rhs`` in their rows), else 0;
        ``a`` are the accelerations at (t, v) if already known."""
        a1, a2, a3 = acc(t, v[0], v[1], v[2]) if a is None else a
        D11, D12, D13, D22, D23, D33, h1, h2, h3, B11, B12, B21, B22, B31, B32 = t
        t1, t2, t3 = self.tau_ext
        return ((D11 * a1 + D12 * a2 + D13 * a3 - (B11 * Fb + B12 * Ff - h1 + t1))
                if stuck[0] else 0.0,
                (D12 * a1 + D22 * a2 + D23 * a3 - (B21 * Fb + B22 * Ff - h2 + t2))
                if stuck[1] else 0.0,
                (D13 * a1 + D23 * a2 + D33 * a3 - (B31 * Fb + B32 * Ff - h3 + t3))
                if stuck[2] else 0.0)

    def _step_with_events(self, F, h):
        Fb, Ff = F
        fr = self.friction
        active = fr.active
        static = fr.static
        terms = self.terms
        rk = self._rk4 if self.method == "rk4" else self._bs3
        stop: tuple = ()
        free: tuple = ()
        left = h
        for _ in range(8):  # events within one step (more would be chattering)
            q0 = tuple(self.q)
            v0 = tuple(self.v)
            c = self._cache
            if c is not None and c[0] == q0 + v0:
                t0 = c[1]
            else:
                t0 = terms(q0, v0)
                self.n_evals += 1
            stuck, dirs = self.stuck, self.dirs
            acc = self._accel_from_terms(Fb, Ff, stuck, dirs)
            f0 = a0 = None
            if active:
                anystuck = stuck[0] or stuck[1] or stuck[2]
                need = (stop or free or (not stuck[0] and v0[0] * dirs[0] <= 0.0)
                        or (not stuck[1] and v0[1] * dirs[1] <= 0.0)
                        or (not stuck[2] and v0[2] * dirs[2] <= 0.0))
                if not need and anystuck:
                    # the usual case: stuck joints stay within breakaway, nothing stopped;
                    # the accelerations found here are the step's first stage
                    a0 = acc(t0, v0[0], v0[1], v0[2])
                    f0 = self._holding(acc, t0, v0, Fb, Ff, stuck, a0)
                    need = ((stuck[0] and abs(f0[0]) > static[0])
                            or (stuck[1] and abs(f0[1]) > static[1])
                            or (stuck[2] and abs(f0[2]) > static[2]))
                if need:
                    f0 = a0 = None
                    stuck, dirs, vv = settle_modes(fr, self._D9(t0), self._rhs(t0, Fb, Ff),
                                                   v0, stuck, dirs, stop, free)
                    if tuple(vv) != v0:   # a velocity was zeroed: Coriolis terms change
                        v0 = tuple(vv)
                        t0 = terms(q0, v0)
                        self.n_evals += 1
                    self.stuck, self.dirs = stuck, dirs
                    acc = self._accel_from_terms(Fb, Ff, stuck, dirs)
            q1, v1, t1 = rk(acc, q0, v0, t0, left, a0)
            theta, stop, free = (None, (), ()) if not active else \
                self._event(acc, Fb, Ff, v0, v1, t0, t1, f0, stuck, dirs)
            if theta is not None and theta * left > 1e-12:
                hp = theta * left
                q1, v1, t1 = rk(acc, q0, v0, t0, hp, a0)
                left -= hp
            else:
                left = 0.0
            self.q, self.v = list(q1), list(v1)
            self._cache = (q1 + v1, t1)
            if left <= 0.0:
                return

    def _event(self, acc, Fb, Ff, v0, v1, t0, t1, f0, stuck, dirs):
        """Earliest stop or breakaway within the step: (fraction, stop, free) or Nones.

        ``t0``, ``t1`` are the model terms at the start and the end of the step, ``f0`` the
        holding torques at the start if already known.
        """
        static = self.friction.static
        s1, s2, s3 = stuck
        d1, d2, d3 = dirs
        f1 = None
        if s1 or s2 or s3:
            f1 = self._holding(acc, t1, v1, Fb, Ff, stuck)
        # quick test first: most steps have no event
        if not ((not s1 and v0[0] * d1 > 0.0 and v1[0] * d1 < 0.0)
                or (not s2 and v0[1] * d2 > 0.0 and v1[1] * d2 < 0.0)
                or (not s3 and v0[2] * d3 > 0.0 and v1[2] * d3 < 0.0)
                or (f1 is not None and ((s1 and abs(f1[0]) > static[0])
                                        or (s2 and abs(f1[1]) > static[1])
                                        or (s3 and abs(f1[2]) > static[2])))):
            return None, (), ()
        best, stop, free = None, (), ()
        for i in range(3):
            if not stuck[i] and v0[i] * dirs[i] > 0.0 and v1[i] * dirs[i] < 0.0:
                th = v0[i] / (v0[i] - v1[i])
                if best is None or th < best:
                    best, stop, free = th, (i,), ()
        if f1 is not None:
            for i in range(3):
                if stuck[i] and abs(f1[i]) > static[i]:
                    if f0 is None:  # holding torques at the start, only when needed
                        f0 = self._holding(acc, t0, v0, Fb, Ff, stuck)
                    a0, a1 = abs(f0[i]), abs(f1[i])
                    th = (static[i] - a0) / (a1 - a0) if a1 > a0 else 0.0
                    if best is None or th < best:
                        best, stop, free = th, (), (i,)
        return best, stop, free

    def _rk4(self, acc, q, v, t, h, a=None):
        """One classical Runge-Kutta step from terms ``t`` at (q, v); returns the new
        state and the terms there (reused by the next step)."""
        pt, k = self._pt, self._k
        q1, q2, q3 = q
        v1, v2, v3 = v
        hh, h6 = 0.5 * h, h / 6.0
        a1, a2, a3 = acc(t, v1, v2, v3) if a is None else a
        x1, x2, x3 = v1 + hh * a1, v2 + hh * a2, v3 + hh * a3
        e1, e2, e3 = acc(pt((q1 + hh * v1, q2 + hh * v2, q3 + hh * v3), (x1, x2, x3), k),
                         x1, x2, x3)
        y1, y2, y3 = v1 + hh * e1, v2 + hh * e2, v3 + hh * e3
        f1, f2, f3 = acc(pt((q1 + hh * x1, q2 + hh * x2, q3 + hh * x3), (y1, y2, y3), k),
                         y1, y2, y3)
        z1, z2, z3 = v1 + h * f1, v2 + h * f2, v3 + h * f3
        g1, g2, g3 = acc(pt((q1 + h * y1, q2 + h * y2, q3 + h * y3), (z1, z2, z3), k),
                         z1, z2, z3)
        qn = (q1 + h6 * (v1 + 2.0 * (x1 + y1) + z1), q2 + h6 * (v2 + 2.0 * (x2 + y2) + z2),
              q3 + h6 * (v3 + 2.0 * (x3 + y3) + z3))
        vn = (v1 + h6 * (a1 + 2.0 * (e1 + f1) + g1), v2 + h6 * (a2 + 2.0 * (e2 + f2) + g2),
              v3 + h6 * (a3 + 2.0 * (e3 + f3) + g3))
        self.n_evals += 4
        return qn, vn, pt(qn, vn, k)

    def _bs3(self, acc, q, v, t, h, a=None):
        """One Bogacki-Shampine step; its last stage is the dynamics at the new state
        (first same as last), whose terms the next step starts from."""
        pt, k = self._pt, self._k
        q1, q2, q3 = q
        v1, v2, v3 = v
        h2, h34 = 0.5 * h, 0.75 * h
        w1, w2, w3 = 2.0 / 9.0 * h, 1.0 / 3.0 * h, 4.0 / 9.0 * h
        a1, a2, a3 = acc(t, v1, v2, v3) if a is None else a
        x1, x2, x3 = v1 + h2 * a1, v2 + h2 * a2, v3 + h2 * a3
        e1, e2, e3 = acc(pt((q1 + h2 * v1, q2 + h2 * v2, q3 + h2 * v3), (x1, x2, x3), k),
                         x1, x2, x3)
        y1, y2, y3 = v1 + h34 * e1, v2 + h34 * e2, v3 + h34 * e3
        f1, f2, f3 = acc(pt((q1 + h34 * x1, q2 + h34 * x2, q3 + h34 * x3), (y1, y2, y3), k),
                         y1, y2, y3)
        qn = (q1 + w1 * v1 + w2 * x1 + w3 * y1, q2 + w1 * v2 + w2 * x2 + w3 * y2,
              q3 + w1 * v3 + w2 * x3 + w3 * y3)
        vn = (v1 + w1 * a1 + w2 * e1 + w3 * f1, v2 + w1 * a2 + w2 * e2 + w3 * f2,
              v3 + w1 * a3 + w2 * e3 + w3 * f3)
        self.n_evals += 3
        return qn, vn, pt(qn, vn, k)


class FullPlant(ModelPlant):
    """The full model: D(q), C(q, q'), g(q) and the original forces (20).

    The dynamics come from ``heli_lib/generated/plant_math.py`` (see
    :mod:`heli_lib.symbolic.plant_codegen`), which a test checks against the general model code.
    """

    name = "full"

    def __init__(self, params, friction: bool | StickSlip = True,
                 tau_ext: Sequence[float] = (0.0, 0.0, 0.0), method: str = "bs3",
                 stops: EndStops | None = None):
        p = tuple(float(x) for x in params.vector())
        self.k = tuple(plant_math.plant_constants(p))
        self._lumped = tuple(model_math.lumped_parameters(p))
        super().__init__(params, friction, tau_ext, method, stops)
        k, pt = self.k, plant_math.plant_terms
        self._pt, self._k = pt, k               # the integrators call pt(q, v, k) directly
        self.terms = lambda q, v: pt(q, v, k)

    def potential_energy(self, q) -> float:
        return float(model_math.potential_energy(tuple(q), self._lumped))


class SimplifiedPlant(ModelPlant):
    """The simplified model (27): ``diag(D(0)) q'' = B_mod(q) F - ∂U/∂q`` (plus friction).

    Built from the same generated model as the full plant: the constant diagonal of D(0),
    the exact gravity vector, the modified input matrix (25).
    """

    name = "simplified"

    def __init__(self, params, friction: bool | StickSlip = False,
                 tau_ext: Sequence[float] = (0.0, 0.0, 0.0), method: str = "bs3",
                 stops: EndStops | None = None):
        p = tuple(float(x) for x in params.vector())
        L = tuple(model_math.lumped_parameters(p))
        self._lumped = L
        D0 = model_math.mass_matrix((0.0, 0.0, 0.0), L)
        d11, d22, d33 = float(D0[0][0]), float(D0[1][1]), float(D0[2][2])
        self.diag = (d11, d22, d33)
        super().__init__(params, friction, tau_ext, method, stops)
        gv, Bm = model_math.gravity_vector, model_math.input_matrix_modified

        def terms(q, v):
            g1, g2, g3 = gv(q, L)
            (B11, B12), (B21, B22), (B31, B32) = Bm(q, L)
            return (d11, 0.0, 0.0, d22, 0.0, d33, g1, g2, g3, B11, B12, B21, B22, B31, B32)

        self.terms = terms
        self._pt, self._k = (lambda q, v, k: terms(q, v)), None

    def potential_energy(self, q) -> float:
        return float(model_math.potential_energy(tuple(q), self._lumped))


def make_plant(kind: str, params, friction: bool | None = None,
               stops: EndStops | None | str = "quanser", **kw) -> ModelPlant:
    """``"full"`` or ``"simplified"``; friction defaults to on for the full plant only.

    ``stops``: the plant's mechanical stops, by default those of Quanser's stand
    (:meth:`EndStops.quanser`); ``None`` for a free body.

    >>> import heli_lib
    >>> make_plant("simplified", heli_lib.Parameters.default()).name
    'simplified'
    """
    if isinstance(stops, str):
        if stops != "quanser":
            raise ValueError(f"unknown stops {stops!r}: expected 'quanser', an EndStops or None")
        stops = EndStops.quanser()
    if kind == "full":
        return FullPlant(params, True if friction is None else friction, stops=stops, **kw)
    if kind == "simplified":
        return SimplifiedPlant(params, False if friction is None else friction, stops=stops,
                               **kw)
    raise ValueError(f"unknown plant {kind!r}: expected 'full' or 'simplified'")
