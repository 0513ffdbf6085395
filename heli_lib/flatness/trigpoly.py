"""The trigonometric algebra of the flatness analysis: :mod:`heli_lib.symbolic.trig`'s, raising
:class:`~heli_lib.flatness.errors.FlatnessError` for expressions it cannot treat.
"""
from __future__ import annotations

from ..symbolic.trig import RationalPoint
from ..symbolic.trig import TrigAlgebra as _TrigAlgebra
from .errors import FlatnessError

__all__ = ["TrigAlgebra", "RationalPoint"]


class TrigAlgebra(_TrigAlgebra):
    """:class:`heli_lib.symbolic.trig.TrigAlgebra` with flatness-analysis errors.

    >>> import sympy as sp
    >>> TrigAlgebra([sp.Symbol("x")]).to_poly(sp.exp(sp.Symbol("x")))
    Traceback (most recent call last):
    ...
    heli_lib.flatness.errors.FlatnessError: cannot treat exp(x) exactly: ...
    """

    error = FlatnessError
