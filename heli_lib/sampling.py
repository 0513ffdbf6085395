"""One sample of a sampled control loop, shared by the simulator and the rig loop.

Every sample, in :func:`heli_lib.sim.closed_loop.simulate` and in
:class:`heli_lib.rig.loop.Loop` alike::

    q_meas             = measure()                        # encoders (the caller's part)
    q, dq              = estimator.update(q_meas, V_applied_before)
    cmd                = controller.sample(t, q, dq, yd)  # -> Command
    V_b, V_f, limited  = actuate(t, cmd)                  # what reaches the motors
    controller.applied(V_b, V_f)                          # anti-windup sees it

:class:`SampleStep` does the last four; measuring and holding the voltages over the sample
(the simulated plant, or the board) stay with the caller.

The interfaces, explicit (no method is guessed):

- **estimator**: ``reset(q0)`` at the start (at rest at the angles ``q0``) and
  ``update(q_meas, V_applied) -> (q, dq)``: the angles and rates the controller gets from
  this sample's encoder angles and the voltages applied over the previous sample (a
  model-based observer uses them, a filter ignores them). :class:`RateEstimator` wraps
  :class:`heli_lib.control.estimator.VelocityEstimator` (measured angles, filtered rates);
  :class:`ExactState` gives a simulated plant's true state (checks of a controller alone).
- **controller**: ``reset()``, ``sample(t, q, dq, yd=None) -> Command`` (``yd``: the
  reference jets at ``t``, shape (2, >= 5), when the caller has them precomputed; a
  controller may ignore it) and ``applied(V_b, V_f)``: the voltages that finally reached
  the motors, after the safety layer's slew limit or a ramp-down, for its anti-windup.
  :class:`~heli_lib.control.controller.FlatnessController` is one; :class:`ThrustLaw`
  makes one of a plain function of ``(t, q, dq)`` returning thrusts.
- **actuate**: ``actuate(t, cmd) -> (V_b, V_f, limited)``, the voltages applied and the
  bits (:data:`heli_lib.actuator.VOLTAGE`, ``SLEW``, ``RAMP``) of what limited them.

Examples
--------
>>> from heli_lib.actuator import Actuator
>>> act = Actuator(0.1188, 24.0, 3.0, 10.0)
>>> step = SampleStep(ExactState(lambda: ([0.0] * 3, [0.0] * 3)),
...                   ThrustLaw(lambda t, q, dq: (0.5, 3.0), act),
...                   lambda t, cmd: (cmd.V_b, cmd.V_f, cmd.limited))
>>> step.reset([0.0, 0.0, 0.0])
>>> s = step(0.0, [0.0, 0.0, 0.0])
>>> round(s.cmd.V_b, 3), s.V_f, s.limited
(4.209, 24.0, 1)
"""
from __future__ import annotations

from typing import Callable, NamedTuple, Protocol, Sequence

from .actuator import Actuator, Command

__all__ = ["Estimator", "Controller", "SampleStep", "Sample", "RateEstimator", "ExactState",
           "ThrustLaw", "as_estimator"]


class Estimator(Protocol):
    """What a loop asks of a state estimator (see the module docstring)."""

    def reset(self, q0: Sequence[float]) -> None: ...

    def update(self, q_meas: Sequence[float],
               V_applied: tuple[float, float]) -> tuple[Sequence[float], Sequence[float]]: ...


class Controller(Protocol):
    """What a loop asks of a controller (see the module docstring)."""

    def reset(self) -> None: ...

    def sample(self, t: float, q, dq, yd=None) -> Command: ...

    def applied(self, V_b: float, V_f: float) -> None: ...


class Sample(NamedTuple):
    """One sample's result: the controller's input, its command, and what was applied."""

    q: Sequence[float]
    dq: Sequence[float]
    cmd: Command
    V_b: float
    V_f: float
    limited: int


class RateEstimator:
    """A :class:`~heli_lib.control.estimator.VelocityEstimator` as a loop's estimator.

    ``update(q_meas, V_applied) -> (q_meas, rates)``: the controller gets the measured angles
    and the filter's rates, stepped on plain floats
    (:meth:`~heli_lib.control.estimator.VelocityEstimator.rate_updater`).

    >>> from heli_lib.control.estimator import VelocityEstimator
    >>> est = RateEstimator(VelocityEstimator(1e-3))
    >>> est.reset([0.0, 0.1, 0.0])
    >>> q, dq = est.update([0.0, 0.1, 0.0], (0.0, 0.0))
    >>> q, max(abs(w) for w in dq) < 1e-12              # at rest: measured angles, no rate
    ([0.0, 0.1, 0.0], True)
    """

    def __init__(self, estimator):
        self.est = estimator
        self._rates = None

    def reset(self, q0) -> None:
        self.est.reset(q0)
        self._rates = self.est.rate_updater()

    def update(self, q_meas, V_applied=(0.0, 0.0)):
        return q_meas, self._rates(q_meas)

    def to_dict(self) -> dict:
        e = self.est
        return {"type": type(e).__name__, "cutoff_hz": getattr(e, "cutoff_hz", None),
                "damping": getattr(e, "damping", None)}


class ExactState:
    """The true state of a simulated plant instead of an estimate.

    ``state()`` returns the plant's ``(q, dq)``; the encoder angles are ignored.
    """

    def __init__(self, state: Callable[[], tuple]):
        self.state = state

    def reset(self, q0) -> None:
        pass

    def update(self, q_meas, V_applied=(0.0, 0.0)):
        return self.state()


class ThrustLaw:
    """A function ``law(t, q, dq) -> (F_b, F_f)`` (thrusts, N) as a loop's controller.

    The actuator turns the thrusts into the :class:`~heli_lib.actuator.Command`; the law
    has no integrators, so :meth:`applied` has nothing to do.
    """

    def __init__(self, law: Callable, actuator: Actuator):
        self.law, self.actuator = law, actuator

    def reset(self) -> None:
        pass

    def sample(self, t, q, dq, yd=None) -> Command:
        F_b, F_f = self.law(t, q, dq)
        return self.actuator.command(float(F_b), float(F_f))

    def applied(self, V_b: float, V_f: float) -> None:
        pass


def as_estimator(estimator):
    """``estimator`` as the loop's estimator: a
    :class:`~heli_lib.control.estimator.VelocityEstimator` is wrapped in
    :class:`RateEstimator`; anything else must implement :class:`Estimator` itself."""
    from .control.estimator import VelocityEstimator

    if isinstance(estimator, VelocityEstimator):
        return RateEstimator(estimator)
    for name in ("reset", "update"):
        if not callable(getattr(estimator, name, None)):
            raise TypeError(f"estimator {estimator!r} lacks {name}(); an estimator has "
                            "reset(q0) and update(q_meas, V_applied) -> (q, dq)")
    return estimator


class SampleStep:
    """estimate → control → actuate, for one sample (see the module docstring).

    Parameters
    ----------
    estimator : Estimator
    controller : Controller
    actuate : callable
        ``actuate(t, cmd) -> (V_b, V_f, limited)``.
    check_rates : callable, optional
        ``check_rates(dq)`` between estimate and control (the rig's safety layer); raises
        to stop.
    recover : callable, optional
        ``recover(t, q, dq, fault) -> yd``: a controller that refuses to go on with a fault
        asking for a soft landing (``fault.land``) is asked once more, with the reference
        ``yd`` that ``recover`` returns (the rig loop's soft landing). Without it, or for
        another exception, the exception stops the run.
    """

    def __init__(self, estimator, controller, actuate: Callable, check_rates=None,
                 recover: Callable | None = None):
        self.estimator, self.controller = estimator, controller
        self.actuate, self.check_rates = actuate, check_rates
        self.recover = recover
        self.V = (0.0, 0.0)

    def reset(self, q0) -> None:
        """Start at rest at ``q0`` with the motors off."""
        self.estimator.reset(q0)
        self.controller.reset()
        self.V = (0.0, 0.0)

    def __call__(self, t: float, q_meas, yd=None) -> Sample:
        q, dq = self.estimator.update(q_meas, self.V)
        if self.check_rates is not None:
            self.check_rates(dq)
        try:
            cmd = self.controller.sample(t, q, dq, yd)
        except Exception as exc:   # noqa: BLE001 - only a fault that asks to land is recovered
            if self.recover is None or not getattr(exc, "land", False):
                raise
            cmd = self.controller.sample(t, q, dq, self.recover(t, q, dq, exc))
        V_b, V_f, limited = self.actuate(t, cmd)
        self.controller.applied(V_b, V_f)
        self.V = (V_b, V_f)
        return Sample(q, dq, cmd, V_b, V_f, limited)
