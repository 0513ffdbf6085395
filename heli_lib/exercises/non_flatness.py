"""Exercises of chapter 7, the rig is not configuration flat: γ1, the distribution V, its rank."""
from __future__ import annotations

from functools import cache

import sympy as sp

from heli_lib import flatness
from heli_lib.symbolic.simplified import coefficient_symbols
from heli_lib.symbolic import model

from ._common import P, model_symbols, q
from .compare import Mistake, Spec
from .geometry import normalized_annihilator
from .registry import exercise

CH = "07_non_flatness"


def diagonal_metric() -> sp.Matrix:
    """The simplified constant metric diag(d11, d22, d33) of the paper."""
    c = coefficient_symbols()
    return sp.diag(c["d11"], c["d22"], c["d33"])


def symbols() -> list[sp.Symbol]:
    return [*model_symbols(), *coefficient_symbols().values()]


@cache
def analysis(modified: bool, full: bool = False):
    """heli_lib's flatness analysis of the rig (diagonal or full D; original or modified B)."""
    D = model.mass_matrix() if full else diagonal_metric()
    return flatness.analyze(D, model.input_codistribution(modified), q())


@exercise("non_flatness.gamma_back", CH, "The travel torque of the back thrust, γ1 of (21)")
def _gamma() -> Spec:
    g1 = model.input_matrix()[0, 0]
    s2, s3 = sp.sin(q()[1]), sp.sin(q()[2])
    return Spec(g1, symbols=model_symbols(), what="coefficient", mistakes=[
        Mistake("a_y4 sign", g1 + 2 * P()["a_y4"] * s2,
                "sign of the a_y4 term: the back motor sits on the -y side (at -a_y4)."),
        Mistake("no a_z3", g1 - P()["a_z3"] * s2 * s3,
                "the pitch axis lies a_z3 below the elevation axis; that offset gives the term a_z3 s2 s3."),
    ])


def _V_columns(zeta):
    D = diagonal_metric()
    return [zeta] + [flatness.covariant_derivative(D, q(), zeta, i) for i in range(3)]


@exercise("non_flatness.det_V", CH, "The determinant that proves rank V = 3")
def _det() -> Spec:
    cols = _V_columns(normalized_annihilator())
    det = sp.factor(sp.cancel(sp.Matrix.hstack(cols[0], cols[2], cols[3]).det()))
    swapped = -det
    return Spec(det, symbols=symbols(), what="determinant", mistakes=[
        Mistake("column order", swapped,
                "columns in the order ζ, ∇_∂2 ζ, ∇_∂3 ζ: swapping two columns flips the sign."),
        Mistake("d1 column", sp.Integer(0),
                "∇_∂1 ζ = ∂ζ/∂q1 = 0 (ζ does not depend on the travel angle): use the columns "
                "ζ, ∇_∂2 ζ, ∇_∂3 ζ."),
    ])


@exercise("non_flatness.rank_V", CH, "The generic rank of V for the original forces", kind="integer")
def _rank() -> Spec:
    r = analysis(modified=False).rank
    return Spec(r, kind="integer", mistakes=[
        Mistake("modified", 2, "rank 2 is what the *modified* forces (25) give; with the "
                "original forces (20) V spans every direction."),
        Mistake("special point", 1, "that is the rank at a special point (e.g. q = 0); the "
                "theorem needs the rank at a generic point."),
    ])
