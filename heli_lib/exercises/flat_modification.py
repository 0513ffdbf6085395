"""Exercises of chapter 8, a flat modification: the forces (25), the new annihilator, (19)."""
from __future__ import annotations

import sympy as sp

from heli_lib.symbolic import model

from ._common import P, model_symbols, q
from .compare import Mistake, Spec
from .geometry import normalized_annihilator
from .non_flatness import analysis, symbols
from .registry import exercise

CH = "08_flat_modification"


@exercise("flat_modification.gamma_modified", CH, "The modified travel torque (25)")
def _gamma() -> Spec:
    g = model.input_matrix(modified=True)[0, 0]
    return Spec(g, symbols=model_symbols(), what="coefficient", mistakes=[
        Mistake("OCR a_z3", g.subs(P()["a_x3"], P()["a_z3"]),
                "the printed (25) shows a_z3, but the lever arm is the arm length a_x3."),
        Mistake("original", model.input_matrix()[0, 0],
                "that is the original γ1 of (21); the modification drops the a_y4 and a_z3 terms."),
    ])


@exercise("flat_modification.annihilator_modified", CH, "The annihilator after the modification")
def _ann() -> Spec:
    z = normalized_annihilator(modified=True)
    flipped = z.copy()
    flipped[1] = -flipped[1]
    return Spec(z, symbols=model_symbols(), what="vector field", mistakes=[
        Mistake("sign", flipped, "sign of ζ²: check Bᵀ ζ = 0 with the modified B at a point."),
        Mistake("original", normalized_annihilator(),
                "that is the annihilator (22) of the original forces; use input_matrix(modified=True)."),
    ])


@exercise("flat_modification.regularity", CH, "The regularity condition (19)")
def _reg() -> Spec:
    reg = analysis(modified=True).regularity
    ratio, deriv = reg.ratio, reg.derivative
    z = normalized_annihilator(modified=True)
    return Spec(deriv, symbols=symbols(), what="derivative", mistakes=[
        Mistake("euclidean", sp.diff(z[1] / z[0], q()[2]),
                "⟨·,·⟩ is the metric D, not the dot product: ⟨ζ, ∂2⟩ = d22 ζ², ⟨ζ, ∂1⟩ = d11 ζ¹."),
        Mistake("not differentiated", ratio,
                "that is the ratio itself; (19) asks for its Lie derivative along η = ∂3."),
    ])


@exercise("flat_modification.rank_full_D", CH, "Modified forces with the full mass matrix", kind="integer")
def _rank_full() -> Spec:
    r = analysis(modified=True, full=True).rank
    return Spec(r, kind="integer", mistakes=[
        Mistake("2", 2, "the modified forces alone are not enough: with the full D(q) the "
                "Christoffel terms in ∇ζ restore a third direction. Flatness needs the modified "
                "forces *and* the diagonal D."),
        Mistake("1", 1, "that is the rank at a special point; take a generic configuration."),
    ])
