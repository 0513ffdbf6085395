"""Errors of the configuration-flatness analysis."""
from __future__ import annotations

__all__ = ["FlatnessError"]


class FlatnessError(ValueError):
    """Input that the Rathinam-Murray theory (one unactuated direction) does not cover.

    Raised for a metric that is not square, not symmetric or singular, a codistribution P
    whose rank is not n - 1 (none or more than one unactuated direction), and expressions
    that are not rational in the coordinates and their sines and cosines.

    >>> raise FlatnessError("P has rank 1, needs n - 1 = 2")
    Traceback (most recent call last):
    ...
    heli_lib.flatness.errors.FlatnessError: P has rank 1, needs n - 1 = 2
    """
