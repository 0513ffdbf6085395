"""Configuration flatness of the helicopter: the four cases of Section 4 of the paper.

The symbolic model supplies D and P only; the analysis is the generic one. Expected values
are the paper's printed expressions (as reconstructed in the design notes), typed here as
the independent check of the computation.
"""
from __future__ import annotations

import random
from functools import cache

import numpy as np
import pytest
import sympy as sp

import heli_lib
from heli_lib import flatness
from heli_lib.flatness.helicopter import analyze_helicopter, diagonal_metric
from heli_lib.flatness.numeric import numeric_V
from heli_lib.symbolic import model

q, _ = model.coordinates()
q1, q2, q3 = q
s2, c2, s3, c3 = sp.sin(q2), sp.cos(q2), sp.sin(q3), sp.cos(q3)
S = model.parameter_symbols()
a_x3, a_z3 = S["a_x3"], S["a_z3"]
d11, d22, d33 = diagonal_metric().diagonal()


@cache
def case(modified: bool, full: bool):
    return analyze_helicopter(modified, full)


def _zero(expr) -> bool:
    """Identically zero: exact when cancel decides it, else at 4 random real points."""
    expr = sp.sympify(expr)
    if sp.cancel(sp.expand(expr)) == 0:
        return True
    rng = random.Random(3)
    syms = sorted(expr.free_symbols, key=str)
    f = sp.lambdify(syms, expr, "math")
    return all(abs(f(*[rng.uniform(0.2, 1.1) for _ in syms])) < 1e-10 for _ in range(4))


def _parallel(u, v) -> bool:
    return all(_zero(e) for e in sp.Matrix(u).cross(sp.Matrix(v)))


# --------------------------------------------------------------------------- original forces
def test_original_forces_diagonal_D_rank_3_with_the_papers_determinant():
    rep = case(False, False)
    assert rep.rank == 3 and rep.configuration_flat is False
    assert rep.eta is None and rep.flat_outputs is None
    # (22): ζ = ∂1 - (a_x3 c2 - a_z3 s2) s3 / (a_x3 c3) ∂2 + s2 ∂3
    zeta22 = [1, -(a_x3 * c2 - a_z3 * s2) * s3 / (a_x3 * c3), s2]
    assert all(_zero(a - b) for a, b in zip(rep.annihilator, zeta22))
    # Christoffel symbols vanish for constant D, so ∇_{∂i}ζ = ∂ζ/∂q_i ...
    assert all(_zero(a - b) for a, b in zip(rep.V[:, 2], sp.Matrix(zeta22).diff(q2)))
    # ... and det[ζ, ∂2ζ, ∂3ζ] = c2 (a_x3 c2 - a_z3 s2) / (a_x3 c3²) as printed.
    assert rep.minor.columns == ("zeta", "nabla_(d/dq2) zeta", "nabla_(d/dq3) zeta")
    assert _zero(rep.minor.expression() - c2 * (a_x3 * c2 - a_z3 * s2) / (a_x3 * c3**2))
    assert "rational point" in rep.rank_result.lower_proof


def test_original_forces_full_D_rank_3():
    rep = case(False, True)
    assert rep.rank == 3 and rep.configuration_flat is False
    # rank = n: the nonzero minor at a rational point is the whole proof.
    assert rep.rank_result.upper_proof == "rank cannot exceed min(3, 4) = 3"
    assert rep.minor.value != 0 and isinstance(rep.minor.value, sp.Rational)


# --------------------------------------------------------------------------- modified forces
def test_modified_forces_diagonal_D_is_flat_with_outputs_q1_q2():
    rep = case(True, False)
    assert rep.rank == 2 and rep.configuration_flat is True
    # (26): annihilator span{∂1 - tan q3 c2 ∂2}
    assert _parallel(rep.annihilator, [1, -sp.tan(q3) * c2, 0])
    assert _parallel(rep.eta, [0, 0, 1])
    assert list(rep.flat_outputs) == [q1, q2] and rep.complement == q3
    assert "vanish identically" in rep.rank_result.upper_proof
    # (19): L_η(⟨ζ,∂2⟩/⟨ζ,∂1⟩) = -d22 c2/(d11 c3²) ≠ 0
    reg = rep.regularity
    assert reg.holds and reg.witness == "<zeta,d/dy2>/<zeta,d/dy1>"
    assert _zero(reg.derivative + d22 * c2 / (d11 * c3**2))


def test_modified_forces_full_D_is_not_flat():
    rep = case(True, True)
    assert rep.rank == 3 and rep.configuration_flat is False
    assert _parallel(rep.annihilator, [1, -sp.tan(q3) * c2, 0])  # same forces as above


def test_eta_is_metric_orthogonal_to_V_in_the_flat_case():
    rep = case(True, False)
    D = diagonal_metric()
    for j in range(4):
        assert _zero((rep.eta.T * D * rep.V[:, j])[0])


# --------------------------------------------------------------------------- (24)
def test_pde_condition_24_separates_original_and_modified_forces():
    D = diagonal_metric()
    zeta_orig, zeta_mod = case(False, False).annihilator, case(True, False).annihilator
    conds = flatness.rank_conditions(D, q, zeta_orig)
    assert len(conds) == 1
    # (24) with ζ¹ = 1: ∂2ζ2 ∂3ζ3 - ∂3ζ2 ∂2ζ3, here the determinant of the first test
    z = zeta_orig
    hand = z[1].diff(q2) * z[2].diff(q3) - z[1].diff(q3) * z[2].diff(q2)
    assert _zero(conds[0] - hand) or _zero(conds[0] + hand)
    assert flatness.rank_conditions(D, q, zeta_mod) == []


# --------------------------------------------------------------------------- numeric agreement
@pytest.mark.parametrize("modified", [False, True])
def test_full_D_symbolic_V_agrees_with_the_numeric_model(modified):
    rep = case(modified, True)
    p = heli_lib.Parameters.default()
    hm = heli_lib.HelicopterModel(p)
    vals = {S[k]: v for k, v in p.values().items() if k in S}
    args = list(q) + sorted(vals, key=str)
    Vlow = sp.lambdify(args, rep.V_lowered, "numpy")
    P = model.input_codistribution(modified)
    Pf = sp.lambdify(args, P, "numpy")
    pv = [vals[k] for k in sorted(vals, key=str)]
    rng = np.random.default_rng(11)
    for _ in range(3):
        qv = rng.uniform(-0.8, 0.8, 3)
        Vn = numeric_V(hm.mass_matrix, lambda qq: Pf(*qq, *pv), qv, 0)
        Vs = np.linalg.solve(hm.mass_matrix(qv), np.array(Vlow(*qv, *pv), float))
        np.testing.assert_allclose(Vs, Vn, rtol=1e-5, atol=1e-6)
        # rank 3 at the default rig too (smallest singular value well away from 0)
        assert np.linalg.svd(Vn, compute_uv=False)[-1] > 1e-3
    np.testing.assert_allclose(rep.V_at({**dict(zip(q, qv)), **vals}), Vn, rtol=1e-5, atol=1e-6)


def test_modified_forces_at_default_rig_have_numeric_rank_2_only_with_diagonal_D():
    p = heli_lib.Parameters.default()
    hm = heli_lib.HelicopterModel(p)
    vals = {S[k]: v for k, v in p.values().items() if k in S}
    P = model.input_codistribution(True).subs(vals)
    Pl = sp.lambdify(q, P, "numpy")
    Pf = lambda qq: Pl(*qq)  # noqa: E731
    qv = np.array([0.1, 0.3, -0.2])
    Dd = np.diag(np.diag(hm.mass_matrix(np.zeros(3))))
    sv_diag = np.linalg.svd(numeric_V(lambda qq: Dd, Pf, qv, 0), compute_uv=False)
    sv_full = np.linalg.svd(numeric_V(hm.mass_matrix, Pf, qv, 0), compute_uv=False)
    assert sv_diag[-1] < 1e-8 < 1e-4 < sv_full[-1]


# --------------------------------------------------------------------------- report
def test_reports_render_for_the_book():
    flat, nonflat = case(True, False), case(False, False)
    assert "configuration flat" in str(flat) and "q1, q2" in str(flat)
    assert "not configuration flat" in str(nonflat) and "proving minor" in str(nonflat)
    assert r"\eta" in flat.latex() and r"\det[" in nonflat.latex()


def test_upper_bound_with_all_minors_agrees_with_the_bordering_minors():
    V = case(True, False).V_lowered
    full = flatness.generic_rank(V, q, bordering=False)
    assert full.rank == 2 and full.vanishing_minors == 4  # all 3x3 minors of a 3x4 matrix
    assert flatness.generic_rank(V, q).vanishing_minors == 2
