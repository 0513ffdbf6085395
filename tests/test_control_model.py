"""The simplified model (27) and the generated controller code against independent checks."""
import subprocess
import sys

import numpy as np
import pytest
import sympy as sp

import heli_lib
from heli_lib.symbolic import simplified as S
from heli_lib.control.coefficients import Coefficients, SimplifiedModel
from heli_lib.symbolic import model as M


def test_simplified_equals_direct_derivation_when_structure_holds():
    # (27) in named coefficients, coefficients substituted, equals diag(D(0))^-1 (B F - dU/dq)
    # computed straight from the model, once y3 = 0 and a_y4 = a_y5
    P = M.parameter_symbols()
    a = S.coefficient_symbols()
    defs = S.coefficient_definitions()
    sub = {a[n]: defs[n] for n in S.COEFFICIENT_NAMES}
    cond = {P["y3"]: 0, P["a_y5"]: P["a_y4"]}
    for named, direct in zip(S.simplified_dynamics(), S.simplified_dynamics_in_parameters()):
        diff = named.xreplace(sub).subs(cond) - direct.subs(cond)
        assert sp.simplify(M.reduce(sp.expand(sp.together(diff)))) == 0


def test_structure_residual_is_what_breaks_27():
    res = S.structure_residual()
    assert res["potential"] != 0 and res["motor offsets"] != 0
    P = M.parameter_symbols()
    assert res["potential"].subs(P["y3"], 0) == 0


def test_coefficients_match_numeric_full_model():
    # independent: the lead's numeric model (generated from the full D(q), g(q))
    p = heli_lib.Parameters.default()
    c = Coefficients.from_parameters(p)
    m = heli_lib.HelicopterModel(p)
    D0 = m.mass_matrix([0.0, 0.0, 0.0])
    np.testing.assert_allclose([c.d11, c.d22, c.d33], np.diag(D0), rtol=1e-13)
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(-1, 1, 3)
        g = m.gravity_vector(q)
        s2, c2, s3, c3 = np.sin(q[1]), np.cos(q[1]), np.sin(q[2]), np.cos(q[2])
        # gradient of U = a1 s2 + a2 c2 - a3 c2 c3 (EQUATIONS.md)
        want = [0.0, c.a1 * c2 - c.a2 * s2 + c.a3 * s2 * c3, c.a3 * c2 * s3]
        np.testing.assert_allclose(g, want, atol=1e-12)
        # the simplified plant with the modified forces (25) and D = diag D(0)
        F = rng.uniform(0, 1, 2)
        mm = heli_lib.HelicopterModel(p, modified_forces=True)
        Q = mm.input_matrix(q) @ F - g
        ddq = SimplifiedModel(c).accelerations(q.tolist(), [F[0] + F[1], F[0] - F[1]])
        np.testing.assert_allclose(ddq, Q / np.diag(D0), rtol=1e-12, atol=1e-13)


def test_equations_md_form_of_27():
    q, _ = M.coordinates()
    a = S.coefficient_symbols()
    u1, u2 = S.input_symbols()
    s2, c2, s3, c3 = sp.sin(q[1]), sp.cos(q[1]), sp.sin(q[2]), sp.cos(q[2])
    want = [-(a["a_x"] / a["d11"]) * c2 * s3 * u1,
            (-a["a1"] * c2 + a["a2"] * s2 - a["a3"] * s2 * c3 - a["a_x"] * c3 * u1) / a["d22"],
            -(a["a3"] / a["d33"]) * c2 * s3 + (a["a_y"] / a["d33"]) * u2]
    for got, w in zip(S.simplified_dynamics(), want):
        assert sp.expand(got - w) == 0


def test_structure_violations_are_carried_unless_approximated():
    # unequal motor offsets break the paper's (27); the extended (27) carries them as a_dy
    p = heli_lib.Parameters.default()
    asym = p.replace(a_y5=0.17)
    exact = Coefficients.from_parameters(asym)
    assert not exact.is_symmetric and exact.a_dy == pytest.approx((0.178 - 0.17) / 2)
    c = Coefficients.from_parameters(asym, approximate=True)
    assert c.is_symmetric and c.a_y == pytest.approx((0.178 + 0.17) / 2)
    assert exact.as_tuple() == c.as_tuple()


def test_generated_controller_code_is_fresh():
    from heli_lib.symbolic.controller_codegen import generate
    from heli_lib.symbolic.codegen import stale_files
    assert stale_files(generate()) == []


def test_runtime_does_not_import_sympy():
    code = ("import sys, heli_lib\n"
            "from heli_lib.control.controller import FlatnessController\n"
            "from heli_lib.control.reference import travel_preset\n"
            "from heli_lib.control.feasibility import check_reference\n"
            "from heli_lib.control.estimator import VelocityEstimator\n"
            "c = FlatnessController(heli_lib.Parameters.default(), travel_preset())\n"
            "c.step(0.0, [0, 0, 0], [0, 0, 0])\n"
            "print('sympy' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_fast_law_with_hoisted_constants_equals_plain_law():
    from heli_lib.control.controller import Gains
    from heli_lib.generated import controller_math
    c = Coefficients.from_parameters(heli_lib.Parameters.default()).as_tuple()
    k = Gains.default().as_tuple()
    kc = controller_math.control_constants(c, k)
    rng = np.random.default_rng(7)
    for _ in range(20):
        x = rng.uniform(-0.5, 0.5, 18).tolist()
        args = (x[0:3], x[3:6], x[6:8], x[8:13], x[13:18])
        np.testing.assert_allclose(controller_math.control_law_fast(*args, kc), controller_math.control_law(*args, c, k),
                                   rtol=1e-11, atol=1e-13)
