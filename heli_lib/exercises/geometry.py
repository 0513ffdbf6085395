"""Exercises of chapter 6, differential-geometric preliminaries: connection and annihilator."""
from __future__ import annotations

from functools import cache

import sympy as sp

from heli_lib import flatness
from heli_lib.symbolic import model

from ._common import model_symbols, q
from .compare import Mistake, Spec
from .registry import exercise

CH = "06_geometry"


@cache
def polar_symbols() -> tuple[sp.Symbol, sp.Symbol]:
    """r and θ of the plane in polar coordinates (metric diag(1, r²))."""
    return sp.Symbol("r", positive=True), sp.Symbol("theta", real=True)


@cache
def travel_metric_symbols() -> tuple[sp.Symbol, ...]:
    """J0, J1, d22, d33 of the metric diag(J0 + J1 cos² q2, d22, d33)."""
    return sp.symbols("J0 J1 d22 d33", positive=True)


def travel_metric() -> sp.Matrix:
    """A metric whose travel inertia changes with the elevation, as the rig's D_11 does."""
    J0, J1, d22, d33 = travel_metric_symbols()
    return sp.diag(J0 + J1 * sp.cos(q()[1]) ** 2, d22, d33)


def normalized_annihilator(modified: bool = False) -> sp.Matrix:
    """ζ spanning the annihilator of the input codistribution, scaled so that ζ¹ = 1."""
    z = flatness.annihilator(model.input_codistribution(modified), q())
    return z.applyfunc(lambda e: sp.cancel(e / z[0]))


@exercise("geometry.covariant_polar", CH, "A covariant derivative in polar coordinates")
def _polar() -> Spec:
    r, th = polar_symbols()
    D = sp.diag(1, r ** 2)
    nabla = flatness.covariant_derivative(D, [r, th], [0, 1], 0)
    return Spec(nabla, symbols=[r, th], domains={"r": (0.3, 2.0)}, what="vector", mistakes=[
        Mistake("no Christoffel", sp.zeros(2, 1),
                "∇ is not the plain derivative: add the Christoffel term Γ^k_ij X^j (the "
                "components of ∂θ are constant, but its length r is not)."),
        Mistake("lowered", D * nabla,
                "that is D ∇X, the covector with the index lowered (first-kind symbols); "
                "raise it with D⁻¹."),
    ])


@exercise("geometry.christoffel_travel", CH, "A Christoffel symbol of the second kind")
def _chr2() -> Spec:
    D = travel_metric()
    G2 = flatness.christoffel_second_kind(D, q())
    G1 = flatness.christoffel_first_kind(D, q())
    return Spec(G2[0][0][1], symbols=[*model_symbols(), *travel_metric_symbols()],
                what="symbol", mistakes=[
        Mistake("first kind", G1[0][0][1],
                "that is the symbol of the first kind Γ_112; the second kind is "
                "Γ^1_12 = (D⁻¹)_1l Γ_l12 (here a division by D_11)."),
        Mistake("Γ^2_11", G2[1][0][0],
                "index convention: in Γ^k_ij the upper index k comes first; Γ^1_12 belongs "
                "to the travel equation (k = 1) and the rates q1', q2' (i, j = 1, 2)."),
    ])


@exercise("geometry.annihilator", CH, "The direction the thrusts cannot push",
          hints=("scale ζ so that its first component is 1 (ζ¹ = 1), as in (22).",))
def _ann() -> Spec:
    z = normalized_annihilator()
    zm = normalized_annihilator(modified=True)
    wrong3 = z.copy()
    wrong3[2] = -wrong3[2]
    return Spec(z, symbols=model_symbols(), what="vector field", mistakes=[
        Mistake("zeta3 sign", wrong3,
                "sign of ζ³: check that both thrust covectors annihilate ζ, Bᵀ ζ = 0, at a point."),
        Mistake("modified", zm,
                "that is the annihilator of the *modified* forces (25); use the original B(q) of (20)."),
    ])
