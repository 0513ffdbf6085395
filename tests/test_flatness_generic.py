"""Configuration-flatness analysis on systems from the literature (not the helicopter).

Expected answers are derived here by hand from the literature, never from heli_lib:

* planar ducted fan / PVTOL (Martin, Devasia & Paden 1996; Rathinam & Murray 1998):
  configuration flat, flat outputs the centre of oscillation
  (x - ε sin θ, y + ε cos θ), ε = J / (m r);
* overhead crane with hoisting (Fliess, Lévine, Martin & Rouchon 1995): configuration flat,
  flat outputs the load position (x + l sin θ, -l cos θ); its metric depends on q;
* acrobot (Spong 1995) and cart-pole: rank V = n, not configuration flat; the proving
  minor is recomputed by hand from the first-kind Christoffel symbols.
"""
from __future__ import annotations

import random

import numpy as np
import pytest
import sympy as sp

from heli_lib import flatness
from heli_lib.flatness import FlatnessError, OutputsNotFound, generic_rank
from heli_lib.flatness.numeric import numeric_V

# --------------------------------------------------------------------------- systems
x, y, th, l = sp.symbols("x y theta l", real=True)
m, J, r, g, M_c = sp.symbols("m J r g M_c", positive=True)


def pvtol():
    """Planar ducted fan: m x'' = f1 c - f2 s, m y'' = f1 s + f2 c - m g, J θ'' = r f1."""
    q = (x, y, th)
    D = sp.diag(m, m, J)
    P = sp.Matrix([[sp.cos(th), sp.sin(th), r], [-sp.sin(th), sp.cos(th), 0]])
    return D, P, q, m * g * y


def crane():
    """Cart x (force), cable length l (winch force), swing angle θ; load at
    (x + l sin θ, -l cos θ)."""
    q = (x, l, th)
    dq = sp.symbols("dx dl dth")
    load = sp.Matrix([x + l * sp.sin(th), -l * sp.cos(th)])
    v = load.jacobian(q) * sp.Matrix(dq)
    T = sp.Rational(1, 2) * M_c * dq[0] ** 2 + sp.Rational(1, 2) * m * (v.T * v)[0]
    D = sp.hessian(sp.expand(T), dq).applyfunc(sp.simplify)
    P = sp.Matrix([[1, 0, 0], [0, 1, 0]])
    return D, P, q, m * g * load[1]


a1, a2 = sp.symbols("q1 q2", real=True)
m1, m2, l1, lc1, lc2, I1, I2 = sp.symbols("m1 m2 l1 lc1 lc2 I1 I2", positive=True)


def acrobot():
    """Spong's acrobot: torque at the elbow only (P = dq2)."""
    c2 = sp.cos(a2)
    D = sp.Matrix([[m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2,
                    m2 * (lc2**2 + l1 * lc2 * c2) + I2],
                   [m2 * (lc2**2 + l1 * lc2 * c2) + I2, m2 * lc2**2 + I2]])
    return D, sp.Matrix([[0, 1]]), (a1, a2)


def cart_pole():
    """Cart x pushed by a force, pendulum θ unactuated."""
    D = sp.Matrix([[M_c + m, m * l * sp.cos(th)], [m * l * sp.cos(th), m * l**2]])
    return D, sp.Matrix([[1, 0]]), (x, th)


def _kernel_is_eta(rep, q, point) -> bool:
    """ker T y = span{eta}: eta annihilates every output and the Jacobian has rank n - 1."""
    ann = all(_zero(sum(rep.eta[i] * sp.diff(yv, q[i]) for i in range(len(q))))
              for yv in rep.flat_outputs)
    Jy = np.array(sp.Matrix(rep.flat_outputs).jacobian(q).subs(point).evalf(), float)
    return ann and np.linalg.matrix_rank(Jy, tol=1e-9) == len(q) - 1


def _zero(expr) -> bool:
    """Identically zero: exact when cancel decides it, else at 4 random real points."""
    expr = sp.sympify(expr)
    if sp.cancel(sp.expand(expr)) == 0:
        return True
    rng = random.Random(7)
    syms = sorted(expr.free_symbols, key=str)
    f = sp.lambdify(syms, expr, "math")
    return all(abs(f(*[rng.uniform(0.3, 1.3) for _ in syms])) < 1e-10 for _ in range(4))


# --------------------------------------------------------------------------- flat systems
def test_pvtol_is_configuration_flat_with_the_centre_of_oscillation():
    D, P, q, U = pvtol()
    rep = flatness.analyze(D, P, q, U)
    assert rep.rank == 2 and rep.configuration_flat is True
    eps = J / (m * r)
    y_lit = [x - eps * sp.sin(th), y + eps * sp.cos(th)]
    # The literature's outputs are annihilated by eta ...
    for yl in y_lit:
        assert _zero(sum(rep.eta[i] * sp.diff(yl, q[i]) for i in range(3)))
    # ... and the computed outputs are functions of them: the stacked Jacobian has rank 2.
    Jstack = sp.Matrix(list(rep.flat_outputs) + y_lit).jacobian(q)
    vals = {m: 2, J: sp.Rational(1, 3), r: sp.Rational(1, 5), th: sp.Rational(7, 10)}
    assert np.linalg.matrix_rank(np.array(Jstack.subs(vals).evalf(), float), tol=1e-9) == 2
    assert _kernel_is_eta(rep, q, vals)
    # eta is parallel to the hand-computed kernel (eps cos θ, eps sin θ, 1) of dy_lit.
    eta_lit = sp.Matrix([eps * sp.cos(th), eps * sp.sin(th), 1])
    assert all(_zero(e) for e in rep.eta.cross(eta_lit))
    assert rep.regularity.holds and rep.complement == th


def test_pvtol_report_names_both_proofs_and_renders():
    rep = flatness.analyze(*pvtol())
    text = str(rep)
    assert "rational point" in rep.rank_result.lower_proof
    assert "vanish identically" in rep.rank_result.upper_proof
    assert rep.rank_result.vanishing_minors == 2  # (3-2)(4-2) bordering 3x3 minors
    assert "configuration flat" in text and "eta" in text
    tex = rep.latex()
    assert tex.startswith(r"\begin{align*}") and r"\eta" in tex and r"\operatorname{rank} V" in tex


def test_pvtol_eta_is_metric_orthogonal_to_V():
    D, P, q, U = pvtol()
    rep = flatness.analyze(D, P, q, U)
    for j in range(4):
        assert _zero((rep.eta.T * D * rep.V[:, j])[0])


def test_crane_is_configuration_flat_with_the_load_position():
    D, P, q, U = crane()
    assert not D.is_diagonal()  # non-constant metric: the connection matters
    rep = flatness.analyze(D, P, q, U)
    assert rep.rank == 2 and rep.configuration_flat is True
    y_lit = [x + l * sp.sin(th), -l * sp.cos(th)]
    for yl in y_lit:
        assert _zero(sum(rep.eta[i] * sp.diff(yl, q[i]) for i in range(3)))
    Jstack = sp.Matrix(list(rep.flat_outputs) + y_lit).jacobian(q)
    pt = {x: 0.3, l: 1.7, th: 0.4, m: 1.1, M_c: 2.3}
    assert np.linalg.matrix_rank(np.array(Jstack.subs(pt).evalf(), float), tol=1e-9) == 2
    assert _kernel_is_eta(rep, q, pt)


# --------------------------------------------------------------------------- non-flat systems
def test_acrobot_is_not_configuration_flat_with_hand_derived_minor():
    D, P, q = acrobot()
    rep = flatness.analyze(D, P, q)
    assert rep.rank == 2 and rep.configuration_flat is False
    assert rep.eta is None and rep.flat_outputs is None
    assert rep.rank_result.upper_proof.startswith("rank cannot exceed")
    # zeta = d/dq1; first kind Γ_{1,11} = ½ ∂1 D11 = 0, Γ_{2,11} = ∂1 D21 - ½ ∂2 D11
    # = m2 l1 lc2 sin q2, so ∇_{∂1}ζ = D⁻¹ (0, h) and det[ζ, ∇_{∂1}ζ] = D11 h / det D.
    assert list(rep.annihilator) == [1, 0]
    h = m2 * l1 * lc2 * sp.sin(a2)
    assert rep.minor.columns == ("zeta", "nabla_(d/dq1) zeta")
    assert _zero(rep.minor.expression() - D[0, 0] * h / D.det())


def test_cart_pole_is_not_configuration_flat_with_hand_derived_minor():
    D, P, q = cart_pole()
    rep = flatness.analyze(D, P, q)
    assert rep.rank == 2 and rep.configuration_flat is False
    # zeta = d/dθ; ∇_{∂x}ζ = 0 (D depends on θ only, Γ_{·xθ} = 0); Γ_{x,θθ} = ∂θ D_xθ
    # = -m l sin θ and Γ_{θ,θθ} = ½ ∂θ D_θθ = 0, so w = ∇_{∂θ}ζ = D⁻¹(-m l sin θ, 0) and
    # det[ζ, w] = det[[0, w_x], [1, w_θ]] = -w_x.
    w = D.inv() * sp.Matrix([-m * l * sp.sin(th), 0])
    assert rep.minor.columns == ("zeta", "nabla_(d/dtheta) zeta")
    assert _zero(rep.minor.expression() - (-w[0]))
    assert _zero(rep.V[:, 1].norm())  # ∇_{∂x}ζ = 0


def test_rank_n_minus_1_but_19_fails_is_not_flat():
    # A free particle pushed along q2 only: V = span{d/dq1}, eta = d/dq2, y = q1, but
    # q1'' = 0 does not involve q2, so the unactuated equation cannot determine z = q2.
    p1, p2 = sp.symbols("p1 p2")
    rep = flatness.analyze(sp.eye(2), sp.Matrix([[0, 1]]), [p1, p2], U=0)
    assert rep.rank == 1 and list(rep.eta) == [0, 1] and list(rep.flat_outputs) == [p1]
    assert rep.regularity.holds is False and rep.configuration_flat is False
    undecided = flatness.analyze(sp.eye(2), sp.Matrix([[0, 1]]), [p1, p2])  # no U
    assert undecided.configuration_flat is None
    assert any("no potential" in nt for nt in undecided.notes)


def test_rank_below_n_minus_1_is_reported_undecided():
    p = sp.symbols("p1:4")
    rep = flatness.analyze(sp.eye(3), sp.Matrix([[0, 1, 0], [0, 0, 1]]), p)
    assert rep.rank == 1 and rep.configuration_flat is None and rep.eta is None
    assert any("not unique" in nt for nt in rep.notes)


def test_latex_of_a_flat_and_a_non_flat_system():
    flat = flatness.analyze(*pvtol()).latex()
    assert r"\partial_{\theta}" in flat and "y &=" in flat and r"L_\eta" in flat
    nonflat = flatness.analyze(*cart_pole()).latex(minor_expression=True)
    assert r"\det[\zeta, \nabla_{\partial_{\theta}}\zeta] &=" in nonflat


# --------------------------------------------------------------------------- symbolic vs numeric
@pytest.mark.parametrize("system", [pvtol, crane, acrobot, cart_pole])
def test_symbolic_V_agrees_with_finite_differences_at_random_points(system):
    D, P, q, *_ = system()
    rep = flatness.analyze(D, P, q)
    params = sorted((D.free_symbols | P.free_symbols) - set(q), key=str)
    rng = random.Random(1)
    k = [i for i, z in enumerate(rep.annihilator) if z == 1][0]
    Vf = sp.lambdify(list(q) + params, rep.V, "numpy")
    Df = sp.lambdify(list(q) + params, D, "numpy")
    Pf = sp.lambdify(list(q) + params, P, "numpy")
    for _ in range(3):
        pv = [rng.uniform(0.5, 2.0) for _ in params]
        qv = np.array([rng.uniform(0.2, 1.2) for _ in q])
        Vn = numeric_V(lambda qq: Df(*qq, *pv), lambda qq: Pf(*qq, *pv), qv, k)
        np.testing.assert_allclose(np.array(Vf(*qv, *pv), float), Vn, rtol=1e-6, atol=1e-7)
        assert np.linalg.matrix_rank(Vn, tol=1e-6) == rep.rank


# --------------------------------------------------------------------------- generic rank
s, c = sp.sin(x), sp.cos(x)


def test_generic_rank_needs_the_circle_identity_for_the_upper_bound():
    M = sp.Matrix([[s, c], [s**3 + s * c**2, c]])  # second row = first row on the circle
    res = generic_rank(M, [x])
    assert res.rank == 1 and res.vanishing_minors == 1
    assert generic_rank(sp.Matrix([[s, c], [s**3, c]]), [x]).rank == 2


def test_generic_rank_with_bare_coordinates_and_parameters():
    a = sp.Symbol("a")
    assert generic_rank(sp.Matrix([[x, s], [a * x**2, a * x * s]]), [x]).rank == 1
    assert generic_rank(sp.Matrix([[x, s], [s, x]]), [x]).rank == 2
    assert generic_rank(sp.zeros(2, 3), [x]).rank == 0


def test_generic_rank_lower_bound_is_exact_and_seeded():
    M = sp.Matrix([[s, c, 1], [c, -s, x]])
    r1, r2 = generic_rank(M, [x], seed=5), generic_rank(M, [x], seed=5)
    assert r1.rank == 2 and str(r1.point) == str(r2.point)
    # The reported minor value is the exact determinant at the reported point.
    sub = M.extract(list(r1.rows), list(r1.cols)).xreplace(r1.point.display)
    assert sub.det() == r1.minor_value != 0
    assert isinstance(r1.minor_value, sp.Rational)


def test_trig_algebra_rejects_non_trig_functions():
    with pytest.raises(FlatnessError, match="exp"):
        generic_rank(sp.Matrix([[sp.exp(x)]]), [x])


# --------------------------------------------------------------------------- connection
def test_christoffel_symbols_of_the_sphere():
    ph = sp.Symbol("phi")
    G = flatness.christoffel_second_kind(sp.diag(1, sp.sin(th) ** 2), [th, ph])
    assert _zero(G[0][1][1] + sp.sin(th) * sp.cos(th))        # Γ^θ_φφ = -sin θ cos θ
    assert _zero(G[1][0][1] - sp.cos(th) / sp.sin(th))        # Γ^φ_θφ = cot θ
    assert G[0][0][0] == 0 and G[1][1][1] == 0


def test_lowered_covariant_derivative_is_D_times_covariant_derivative():
    D, _, q, _ = crane()
    X = sp.Matrix([sp.sin(th), l, x * l])
    for i in range(3):
        low = flatness.lowered_covariant_derivative(D, q, X, i)
        assert all(_zero(e) for e in D * flatness.covariant_derivative(D, q, X, i) - low)


# --------------------------------------------------------------------------- (24) and outputs
def test_pde_condition_24_and_the_insufficient_reading():
    q = sp.symbols("q1:4")
    d = sp.symbols("d11 d22 d33", positive=True)
    zeta, conds = flatness.modified_annihilator_condition(sp.diag(*d), q)
    z2, z3 = zeta[1], zeta[2]
    hand = z2.diff(q[1]) * z3.diff(q[2]) - z2.diff(q[2]) * z3.diff(q[1])
    assert len(conds) == 1 and sp.expand(conds[0] - hand) == 0
    # ζ3 a function of q3 alone is not enough (ζ2 still depends on q2):
    f, gg = sp.Function("f")(q[1], q[2]), sp.Function("g")(q[2])
    assert flatness.rank_conditions(sp.diag(*d), q, [1, f, gg]) != []
    # ζ3 ≡ 0 is enough:
    assert flatness.rank_conditions(sp.diag(*d), q, [1, f, 0]) == []


def test_first_integrals_cases_and_the_uncovered_case():
    q = sp.symbols("q1:4")
    ys, k = flatness.first_integrals([1, 2, 0], q)          # constant η
    assert k == 0 and ys == [q[1] - 2 * q[0], q[2]]
    with pytest.raises(OutputsNotFound):
        flatness.first_integrals([q[1], q[2], q[0]], q)    # does not decouple


# --------------------------------------------------------------------------- errors
def test_errors_for_inputs_the_theory_does_not_cover():
    D, P, q, _ = pvtol()
    with pytest.raises(FlatnessError, match="2 unactuated directions"):
        flatness.analyze(D, P[:1, :], q)
    with pytest.raises(FlatnessError, match="fully actuated"):
        flatness.analyze(D, sp.eye(3), q)
    with pytest.raises(FlatnessError, match="unactuated directions"):
        flatness.analyze(D, sp.Matrix([[1, 0, 0], [2, 0, 0]]), q)   # dependent rows
    with pytest.raises(FlatnessError, match="singular"):
        flatness.analyze(sp.Matrix([[1, 1, 0], [1, 1, 0], [0, 0, 1]]), P, q)
    with pytest.raises(FlatnessError, match="symmetric"):
        flatness.analyze(sp.Matrix([[1, 1, 0], [0, 1, 0], [0, 0, 1]]), P, q)
    with pytest.raises(FlatnessError, match="columns"):
        flatness.analyze(D, P.T, q)
    with pytest.raises(FlatnessError, match="3x3"):
        flatness.analyze(sp.eye(2), P, q)
    assert issubclass(FlatnessError, ValueError)
