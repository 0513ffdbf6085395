'''Flatness-based tracking control of the 3-DOF helicopter (the paper's Sections 4.3 and 5).

Runtime modules (no SymPy): :mod:`.gevrey` (Gevrey transitions), :mod:`.reference`
(references and the presets of Figs. 3 and 4), :mod:`.coefficients` (the simplified model
(27) numerically, extended for asymmetric rigs), :mod:`.compensation` (friction in the
feed-forward), :mod:`.flat` (flat parametrization), :mod:`.feasibility`,
:mod:`.controller` (:class:`FlatnessController`), :mod:`.batch` (N runs at once),
:mod:`.estimator` (velocity estimation), :mod:`.errors`.

Everything here runs without SymPy. The laws are derived at build time in
:mod:`heli_lib.symbolic` (:mod:`~heli_lib.symbolic.simplified` for (27),
:mod:`~heli_lib.symbolic.flat`, :mod:`~heli_lib.symbolic.controller` for (28)-(32)) and
reach this package as ``heli_lib/generated/controller_*.py``.

>>> from heli_lib.control import FlatnessController, travel_preset
>>> travel_preset().duration
70.0
'''
from __future__ import annotations

from .controller import FlatnessController, Gains
from .errors import (ControlError, InfeasibleReferenceError, ModelStructureError,
                     NoPitchSolutionError, SingularityError)
from .estimator import VelocityEstimator
from .feasibility import check_reference
from .flat import FlatParametrization
from .coefficients import Coefficients, SimplifiedModel
from .compensation import FrictionCompensation
from .gevrey import Transition
from .reference import Reference, Signal, elevation_preset, travel_preset

__all__ = ["FlatnessController", "Gains", "ControlError", "InfeasibleReferenceError",
           "ModelStructureError", "NoPitchSolutionError", "SingularityError", "VelocityEstimator",
           "check_reference", "FlatParametrization", "Coefficients", "SimplifiedModel", "FrictionCompensation",
           "Transition", "Reference", "Signal", "elevation_preset", "travel_preset"]
