"""Identifiability: the regressor form of the model, its base parameters, the controller's needs."""
from __future__ import annotations

import numpy as np
import sympy as sp

from heli_lib import Parameters
from heli_lib.control.coefficients import Coefficients
from heli_lib.generated import identify_numpy as G
from heli_lib.generated import model_numpy as MN
from heli_lib.symbolic import identify as S

P = Parameters.default()


def _theta(p: Parameters) -> np.ndarray:
    fr = list(p.friction.viscous) + list(p.friction.coulomb)
    return np.array(G.base_parameters(p.vector(), [p.actuator.K_f], fr), float)


def _skewed() -> Parameters:
    # an asymmetric rig: every product of inertia, the lateral offsets and a_y4 != a_y5 on
    import tomllib
    from importlib import resources
    text = resources.files("heli_lib.params").joinpath("default.toml").read_text()
    text = (text.replace("position = [0.47, 0.005, 0.0]", "position = [0.47, 0.007, 0.012]")
            .replace("position = [-0.64, 0.0, -0.10]", "position = [-0.64, 0.006, -0.10]")
            .replace("inertia = [3e-4, 1.5e-3, 1.5e-3]",
                     "inertia = [[3e-4, 1e-5, 2e-5], [1e-5, 1.5e-3, 3e-5], [2e-5, 3e-5, 1.5e-3]]")
            .replace("a_y5 = 0.178", "a_y5 = 0.181")
            .replace("position = [-0.66, 0.178, 0.0]", "position = [-0.66, 0.181, 0.0]"))
    return Parameters.from_dict(tomllib.loads(text), "skewed")


def test_model_is_linear_in_the_base_parameters_along_simulated_motions():
    """E = Y_b θ vanishes where q'' comes from the (independently generated) plant model."""
    p = _skewed()
    th = _theta(p)
    rng = np.random.default_rng(3)
    N = 200
    q = rng.uniform(-0.6, 0.6, (3, N))
    dq = rng.uniform(-2, 2, (3, N))
    V = rng.uniform(-5, 10, (2, N))
    sgn = np.sign(rng.uniform(-1, 1, (3, N)))
    pv = p.vector()
    D = np.array([np.broadcast_arrays(*r, q[0]) for r in MN.mass_matrix(q, pv)])[:, :3]
    h = np.array(np.broadcast_arrays(*MN.bias_forces(q, dq, pv), q[0]))[:3]
    B = np.array([np.broadcast_arrays(*r, q[0]) for r in MN.input_matrix(q, pv)])[:, :2]
    fr = (p.friction.viscous[:, None] * dq + p.friction.coulomb[:, None] * sgn)
    rhs = np.einsum("ijn,jn->in", B, p.actuator.K_f * V) - h - fr
    ddq = np.linalg.solve(D.transpose(2, 0, 1), rhs.T[..., None])[..., 0].T
    Y = np.array([np.broadcast_arrays(*r, q[0])[:-1] for r in G.regressor(q, dq, ddq, V, sgn)])
    E = np.einsum("ikn,k->in", Y, th)
    scale = np.abs(np.einsum("ikn,k->ikn", Y, th)).max()
    assert np.abs(E).max() < 1e-12 * scale * 100
    # and the model in θ is the model
    Dt = np.array([np.broadcast_arrays(*r, q[0]) for r in G.mass_matrix(q, th)])[:, :3]
    assert np.allclose(Dt, D, rtol=1e-12, atol=1e-14)


def test_base_parameters_are_independent_and_the_rank_does_not_depend_on_the_samples():
    base = S.base_parameters()
    assert base.rank == G.N_BASE == 27 and len(base.standard) == 47
    Y, pi = S.standard_regressor()
    other = S.sampled_regressor(Y, samples=25, seed=99)
    assert S.exact_rank(other) == base.rank
    assert S.exact_rank(other[:, list(base.independent)]) == base.rank
    # I3yz and m3 y3 z3 never appear apart: one base parameter, not two
    assert "I3yz - m3*y3*z3" in base.names
    P_ = {str(s): s for s in pi}
    assert "I3yz" in P_ and "I3yz" not in base.names
    # the yoke is seen only through the travel inertia
    assert not any("I1xx" in n or "I1yy" in n for n in base.names)


def test_controller_combinations_give_the_coefficients_of_27():
    p = _skewed().replace(a_y5=0.178)  # weights are exact for any rig
    th = _theta(P)
    c = Coefficients.from_parameters(P)
    w = {k: float(np.dot(v, th)) for k, v in G.CONTROLLER_WEIGHTS.items()}
    for name in ("d11", "d22", "d33", "a1", "a2", "a3"):
        assert np.isclose(w[name], getattr(c, name), rtol=1e-12, atol=1e-15), name
    assert np.isclose(w["Kf_ax"], P.actuator.K_f * c.a_x)
    assert np.isclose(w["Kf_ay"], P.actuator.K_f * c.a_y)
    assert w["a4"] == 0.0
    # the off-axis rig: a4 = g m3 y3
    sk = _skewed()
    ths = _theta(sk)
    a4 = float(np.dot(G.CONTROLLER_WEIGHTS["a4"], ths))
    b3 = sk.bodies[2]
    assert np.isclose(a4, sk.g * b3.mass * b3.com[1]) and a4 > 0
    del p


def test_a_quantity_outside_the_base_parameters_is_refused():
    base = S.base_parameters()
    I1xx = sp.Symbol("I1xx", real=True)
    try:
        S._as_combination(I1xx, base)
    except ValueError as exc:
        assert "not identifiable" in str(exc)
    else:  # pragma: no cover
        raise AssertionError("I1xx should not be identifiable")


def test_controller_ratios_are_scale_free():
    r = S.controller_ratios()
    lam = sp.Symbol("lam", positive=True)
    syms = {s: lam * s for e in r.values() for s in e.free_symbols}
    for name, e in r.items():
        assert sp.simplify(e.xreplace(syms) - e) == 0, name


def test_generated_identification_module_is_not_stale():
    from heli_lib.symbolic.identify_codegen import generate
    from heli_lib.symbolic.codegen import stale_files
    assert stale_files(generate()) == []
