"""Controllers and state estimators by name: what ``--controller`` and ``--estimator`` pick.

The simulator (:func:`heli_lib.sim.scenarios.make_scenario`), the batched runs
(:func:`heli_lib.sim.batched.simulate_batch`) and the rig
(:func:`heli_lib.rig.experiment.run_experiment`) build theirs here, so that one name means
one design everywhere.

>>> from heli_lib import Parameters
>>> from heli_lib.control.reference import travel_preset
>>> type(make_controller("lqr", Parameters.default(), travel_preset())).__name__
'LQRController'
>>> type(make_estimator("observer", Parameters.default())).__name__
'ModelObserver'
"""
from __future__ import annotations

__all__ = ["CONTROLLERS", "ESTIMATORS", "make_controller", "make_estimator"]

#: Controllers and estimators by name (``--controller``, ``--estimator`` of the CLI).
CONTROLLERS = ("flatness", "lqr")
ESTIMATORS = ("observer", "differentiator")


def make_controller(kind: str, params, reference, gains=None, lqr_weights=None, actuator=None,
                    approximate: bool = False, friction_compensation=None):
    """The controller ``kind`` ("flatness" or "lqr") for ``reference`` on ``params``,
    commanding through ``actuator`` (default ``params.actuator``). ``gains``,
    ``approximate`` and ``friction_compensation`` are the flatness controller's,
    ``lqr_weights`` the LQR's."""
    if kind == "flatness":
        from .controller import FlatnessController

        return FlatnessController(params, reference, gains, approximate=approximate,
                                  actuator=actuator, friction_compensation=friction_compensation)
    if kind == "lqr":
        if friction_compensation:
            raise ValueError("friction compensation is a feature of the flatness controller's "
                             "feed-forward; the LQR has none")
        from .lqr import LQRController

        return LQRController(params, reference, lqr_weights, actuator=actuator)
    raise ValueError(f"unknown controller {kind!r}: expected one of {', '.join(CONTROLLERS)}")


def make_estimator(kind: str, params, Ts: float = 1e-3, noise_counts: float = 0.0,
                   cutoff_hz: float = 10.0, counts_per_rev=None, actuator=None):
    """The state estimator ``kind`` ("observer" or "differentiator") at sample time ``Ts``;
    the observer's model uses ``actuator`` (default ``params.actuator``)."""
    if kind == "observer":
        from .observer import ENCODER_COUNTS, ModelObserver, ObserverTuning

        counts = ENCODER_COUNTS if counts_per_rev is None else tuple(int(c) for c in counts_per_rev)
        return ModelObserver(params, Ts, ObserverTuning().with_noise(noise_counts), counts,
                             actuator=actuator)
    if kind == "differentiator":
        from .estimator import VelocityEstimator

        return VelocityEstimator(Ts, cutoff_hz=cutoff_hz)
    raise ValueError(f"unknown estimator {kind!r}: expected one of {', '.join(ESTIMATORS)}")
