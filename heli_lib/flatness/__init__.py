"""Configuration flatness of Lagrangian systems underactuated by one control.

After Rathinam & Murray (1998), as applied to the 3-DOF helicopter in Section 4 of Kiefer,
Kugi & Kemmetmüller (2004). Generic: it takes a metric D(q), the input codistribution P and
the coordinates; nothing here is specific to the helicopter.

Modules: :mod:`.trigpoly` (exact arithmetic in q, sin q, cos q), :mod:`.rank` (proven
generic rank), :mod:`.connection` (Christoffel symbols, covariant derivatives),
:mod:`.analysis` (:func:`analyze`), :mod:`.outputs` (first integrals of η),
:mod:`.regularity` (conditions (19)), :mod:`.pde` (condition (24)), :mod:`.report`,
:mod:`.numeric` (finite-difference cross-check), :mod:`.helicopter` (the four cases of the
rig).

>>> import sympy as sp
>>> from heli_lib import flatness
>>> q1, q2 = sp.symbols("q1 q2")
>>> rep = flatness.analyze(sp.diag(1, 1), sp.Matrix([[0, 1]]), [q1, q2], U=0)
>>> rep.rank, rep.configuration_flat   # q1 of a free particle pushed along q2 is uncontrolled
(1, False)
"""
from .analysis import analyze, annihilator, cross_vector, normalize
from .connection import (christoffel_first_kind, christoffel_second_kind,
                         covariant_derivative, lowered_covariant_derivative,
                         lowered_covariant_derivative_along)
from .errors import FlatnessError
from .outputs import OutputsNotFound, first_integrals
from .pde import modified_annihilator_condition, rank_conditions
from .rank import RankResult, generic_rank
from .regularity import RegularityResult, check_regularity
from .report import FlatnessReport, ProvingMinor
from .trigpoly import TrigAlgebra

__all__ = ["analyze", "annihilator", "cross_vector", "normalize", "christoffel_first_kind",
           "christoffel_second_kind", "covariant_derivative", "lowered_covariant_derivative",
           "lowered_covariant_derivative_along", "FlatnessError", "OutputsNotFound",
           "first_integrals", "modified_annihilator_condition", "rank_conditions",
           "RankResult", "generic_rank", "RegularityResult", "check_regularity",
           "FlatnessReport", "ProvingMinor", "TrigAlgebra"]
