"""The regularity conditions (19) of Rathinam & Murray for candidate flat outputs y.

In the chart (y, z) with η ∝ ∂z, the unactuated equation ⟨ζ, ∇_q̇ q̇ + grad U⟩ = 0 reads

    a_j ÿ_j + b_jl ẏ_j ẏ_l + c = 0,  a_j = ⟨ζ, ∂_{y_j}⟩,  b_jl = ⟨ζ, ∇_{∂_{y_j}} ∂_{y_l}⟩,
    c = ⟨ζ, grad U⟩ = dU(ζ).

It determines z from y and its derivatives only if, after dividing by one a_l ≢ 0, some
coefficient depends on z: L_η(a_j/a_l), L_η(b_jl/a_l) or L_η(c/a_l) is not identically
zero. Each L_η is proven nonzero by its exact value at a random rational point.
"""
from __future__ import annotations

import random
from dataclasses import dataclass, field

import sympy as sp

from .connection import lowered_covariant_derivative_along
from .errors import FlatnessError
from .trigpoly import TrigAlgebra

__all__ = ["RegularityResult", "check_regularity"]


@dataclass
class RegularityResult:
    """Outcome of the check of (19).

    Attributes
    ----------
    holds : bool
        True when some L_η(ratio) is proven not identically zero.
    witness : str or None
        Which ratio, e.g. ``"<zeta,d/dy2>/<zeta,d/dy1>"``.
    ratio, derivative : Expr or None
        The ratio and its derivative L_η (simplified), for the witness.
    value, point
        Exact value of the derivative at the rational point that proves it nonzero.
    proof : str
    """

    holds: bool
    witness: str | None = None
    ratio: sp.Expr | None = None
    derivative: sp.Expr | None = None
    value: sp.Expr | None = None
    point: object = None
    proof: str = ""
    checked: list = field(default_factory=list)


def check_regularity(D, q, zeta, eta, outputs, k, U=None, *, G1=None, seed=0,
                     algebra: TrigAlgebra | None = None) -> RegularityResult:
    """Check (19) for the outputs y, completed by the coordinate z = q_k.

    Examples
    --------
    Modified helicopter-like system with D = diag(d1, d2, d3), ζ = ∂1 - tan q3 cos q2 ∂2:

    >>> import sympy as sp
    >>> q = sp.symbols("q1:4"); d = sp.symbols("d1:4")
    >>> zeta = [1, -sp.tan(q[2])*sp.cos(q[1]), 0]
    >>> r = check_regularity(sp.diag(*d), q, zeta, [0, 0, 1], [q[0], q[1]], 2)
    >>> r.holds, r.witness
    (True, '<zeta,d/dy2>/<zeta,d/dy1>')
    >>> r.derivative                      # -d2 cos q2 / (d1 cos² q3), cos² written 1 - sin²
    d2*cos(q2)/(d1*(sin(q3)**2 - 1))
    """
    q = tuple(q)
    n = len(q)
    A = algebra or TrigAlgebra(q)
    D = sp.Matrix(D)
    zeta, eta = sp.Matrix(zeta), sp.Matrix(eta)
    chart = list(outputs) + [q[k]]
    J = sp.Matrix(chart).jacobian(q)
    Jinv = J.inv(method="ADJ") if any(e.free_symbols for e in J) else J.inv()
    X = [Jinv[:, j].applyfunc(sp.cancel) for j in range(n - 1)]
    zD = zeta.T * D
    coeffs = {}
    a = [sp.expand((zD * X[j])[0]) for j in range(n - 1)]
    for j in range(n - 1):
        coeffs[f"<zeta,d/dy{j + 1}>"] = a[j]
    for j in range(n - 1):
        for l in range(j, n - 1):
            low = lowered_covariant_derivative_along(D, q, X[j], X[l], G1)
            coeffs[f"<zeta,nabla_(d/dy{j + 1}) d/dy{l + 1}>"] = (zeta.T * low)[0]
    if U is not None:
        coeffs["<zeta,grad U>"] = sum(zeta[i] * sp.diff(U, q[i]) for i in range(n))
    rng = random.Random(seed)
    try:
        P = {name: A.to_poly(e) for name, e in coeffs.items()}
        etap = [A.to_poly(e) for e in eta]
    except FlatnessError as exc:
        raise FlatnessError(f"(19) needs outputs rational in q, sin q, cos q: {exc}") from exc
    syms = set().union(*[sp.sympify(e).free_symbols for e in list(P.values()) + etap])
    for attempt in range(5):
        pt = A.random_point(syms, rng)
        try:
            avals = [A.evaluate(P[f"<zeta,d/dy{j + 1}>"], pt) for j in range(n - 1)]
        except ZeroDivisionError:
            continue
        nz = [j for j in range(n - 1) if avals[j] != 0]
        if not nz:
            continue
        l = nz[0]
        al = P[f"<zeta,d/dy{l + 1}>"]
        checked = []
        for name, num in P.items():
            if name == f"<zeta,d/dy{l + 1}>":
                continue
            ratio = num / al
            Lr = sum(etap[i] * A.diff_poly(ratio, q[i]) for i in range(n))
            label = f"{name}/<zeta,d/dy{l + 1}>"
            checked.append(label)
            try:
                v = A.evaluate(Lr, pt)
            except ZeroDivisionError:
                continue
            if v != 0:
                return RegularityResult(
                    True, label, A.from_poly(A.simplify_poly(ratio)),
                    A.from_poly(A.simplify_poly(Lr)), v, pt,
                    f"L_eta({label}) = {v} != 0 at the rational point {pt} (exact)", checked)
        # every derivative vanished at this point: decide symbolically
        if all(A.is_zero_poly(sum(etap[i] * A.diff_poly(P[nm] / al, q[i]) for i in range(n)))
               for nm in P if nm != f"<zeta,d/dy{l + 1}>"):
            return RegularityResult(
                False, proof="every L_eta of the ratios in (19) vanishes identically: the "
                "unactuated equation does not determine z", checked=checked)
    raise FlatnessError("could not find a regular rational point for the check of (19)")
