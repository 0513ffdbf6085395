"""Symbols shared by the exercise modules, taken from heli_lib's symbolic model."""
from __future__ import annotations

from functools import cache

import sympy as sp

from heli_lib.symbolic import model

__all__ = ["q", "dq", "ddq", "P", "thrusts", "model_symbols", "at_rest"]


def q() -> tuple[sp.Symbol, ...]:
    return model.coordinates()[0]


def dq() -> tuple[sp.Symbol, ...]:
    return model.coordinates()[1]


@cache
def ddq() -> tuple[sp.Symbol, ...]:
    """Accelerations ddq1..ddq3 (real symbols) for equations of motion."""
    return tuple(sp.symbols("ddq1:4", real=True))


def P() -> dict[str, sp.Symbol]:
    return model.parameter_symbols()


@cache
def thrusts() -> tuple[sp.Symbol, sp.Symbol]:
    """The thrusts F_b (back motor) and F_f (front motor)."""
    return sp.symbols("F_b F_f", real=True)


def model_symbols() -> list[sp.Symbol]:
    """Every symbol an answer about the full model may use."""
    return [*q(), *dq(), *ddq(), *P().values(), *thrusts()]


def at_rest(expr):
    """expr at q = 0."""
    return sp.sympify(expr).subs({s: 0 for s in q()}) if not isinstance(expr, sp.MatrixBase) \
        else expr.subs({s: 0 for s in q()})
