"""Plants: generated fast terms against the general model, the integrators against
solve_ivp and energy conservation, hover, saturation, the simplified plant against (27)."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import heli_lib
from heli_lib.generated import model_math, plant_math
from heli_lib.sim.plant import FullPlant, SimplifiedPlant, make_plant

P = heli_lib.Parameters.default()


def _random_params(rng):
    # every mechanical parameter perturbed: the identity C q' = D' q' - ½ ∂(q'ᵀDq') must
    # hold for any rig, not only the symmetric default one
    return tuple(np.asarray(P.vector()) * (1 + 0.3 * rng.normal(size=38)) + 0.01 * rng.normal(size=38))


def test_fast_terms_equal_the_general_model_code():
    rng = np.random.default_rng(0)
    for p in [tuple(P.vector())] + [_random_params(rng) for _ in range(3)]:
        k = plant_math.plant_constants(p)
        L = model_math.lumped_parameters(p)
        for _ in range(5):
            q, dq = tuple(rng.normal(size=3) * 2), tuple(rng.normal(size=3))
            t = plant_math.plant_terms(q, dq, k)
            D = np.array(model_math.mass_matrix(q, L))
            np.testing.assert_allclose([t[0], t[1], t[2], t[3], t[4], t[5]],
                                       [D[0, 0], D[0, 1], D[0, 2], D[1, 1], D[1, 2], D[2, 2]],
                                       rtol=1e-12, atol=1e-14)
            np.testing.assert_allclose(t[6:9], model_math.bias_forces(q, dq, L), rtol=1e-11,
                                       atol=1e-13)
            np.testing.assert_allclose(np.array(t[9:15]).reshape(3, 2),
                                       model_math.input_matrix(q, L), rtol=1e-12, atol=1e-14)


def test_generated_plant_code_is_current():
    from heli_lib.symbolic import plant_codegen as codegen
    from heli_lib.symbolic.codegen import GENERATED_DIR

    for name, src in codegen.generate().items():
        assert (GENERATED_DIR / name).read_text() == src, f"{name} is stale: run make generate"


def _free_swing(method, T=5.0):
    q0, v0 = (0.0, -0.3, 0.2), (0.5, 0.2, -0.3)
    plant = FullPlant(P, friction=False, method=method)
    plant.reset(q0, v0)
    E0 = plant.energy()
    drift = 0.0
    for k in range(int(T / 1e-3)):
        plant.advance((0.0, 0.0), 1e-3)
        if k % 50 == 0:
            drift = max(drift, abs(plant.energy() - E0))
    return np.r_[plant.q, plant.v], drift, q0, v0, T


@pytest.mark.parametrize("method,state_tol,energy_tol", [("bs3", 5e-8, 1e-8),
                                                         ("rk4", 1e-11, 1e-11)])
def test_integrator_against_solve_ivp_and_energy(method, state_tol, energy_tol):
    # No friction, no thrust: a conservative swing through large angles for 5 s.
    x, drift, q0, v0, T = _free_swing(method)
    model = heli_lib.HelicopterModel(P)

    def f(t, y):
        return np.concatenate([y[3:], model.forward_dynamics(y[:3], y[3:], [0.0, 0.0])])

    ref = solve_ivp(f, (0, T), np.r_[q0, v0], method="DOP853", rtol=1e-12, atol=1e-13)
    assert np.abs(x - ref.y[:, -1]).max() < state_tol
    assert drift < energy_tol        # total energy about 20 J (potential from the base)
    assert np.abs(x[:3] - np.array(q0)).max() > 0.5    # it really swung


def test_hover_holds_and_simplified_hover_matches_full():
    full, simp = FullPlant(P), SimplifiedPlant(P)
    Vf, Vs = full.hover_voltages(), simp.hover_voltages()
    np.testing.assert_allclose(Vf, Vs, rtol=1e-12)  # same gravity and elevation row at q = 0
    from heli_lib.control.coefficients import Coefficients

    np.testing.assert_allclose(sum(full.thrusts(Vf)),
                               Coefficients.from_parameters(P).hover_thrust(), rtol=1e-12)
    for plant, V in ((full, Vf), (simp, Vs)):
        plant.reset()
        plant.advance(V, 2.0, n_sub=2000)
        assert max(abs(x) for x in plant.q + plant.v) < 1e-12


def test_simplified_plant_is_model_27():
    from heli_lib.control.coefficients import Coefficients, SimplifiedModel

    model = SimplifiedModel(Coefficients.from_parameters(P))
    plant = SimplifiedPlant(P)
    rng = np.random.default_rng(1)
    for _ in range(10):
        q, v = tuple(rng.normal(size=3) * 0.5), tuple(rng.normal(size=3))
        F = tuple(rng.uniform(0, 2, size=2))
        a = plant.accel(q, v, F, [False] * 3, [1.0] * 3)
        u = (F[0] + F[1], F[0] - F[1])
        np.testing.assert_allclose(a, model.accelerations(q, u), rtol=1e-10, atol=1e-12)


def test_voltage_saturation_and_motor_constant():
    plant = FullPlant(P)
    vm, kf = P.actuator.voltage_limit, P.actuator.K_f
    assert plant.thrusts((30.0, -30.0)) == (kf * vm, -kf * vm)
    assert plant.thrusts((3.0, -2.0)) == (kf * 3.0, -kf * 2.0)
    assert plant.actuator.clip(float("nan"), 50.0) == (0.0, vm)
    # saturated and unsaturated voltages must give identical motion
    a, b = FullPlant(P), FullPlant(P)
    a.advance((24.0, 24.0), 0.05)
    b.advance((100.0, 1e6), 0.05)
    assert a.q == b.q


def test_make_plant_and_bad_input():
    assert make_plant("full", P).friction.active
    assert not make_plant("simplified", P).friction.active
    with pytest.raises(ValueError, match="unknown plant 'half'"):
        make_plant("half", P)
    with pytest.raises(ValueError, match="unknown integration method"):
        FullPlant(P, method="euler")
    with pytest.raises(ValueError, match="tau_ext"):
        FullPlant(P, tau_ext=(0.0, float("inf"), 0.0))


def test_simulator_runs_without_sympy():
    import subprocess
    import sys

    code = ("import sys\n"
            "from heli_lib.sim.scenarios import make_scenario\n"
            "from heli_lib.sim.batched import ParameterBatch, simulate_batch\n"
            "import heli_lib.plots, heli_lib.runlog\n"
            "make_scenario('travel').run(duration=0.05)\n"
            "print('sympy' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_batched_terms_equal_the_general_numpy_model():
    # the batched simulator's plant_numpy against the lead model's batched model_numpy,
    # for N perturbed rigs at N different states at once
    from heli_lib.generated import model_numpy, plant_numpy

    rng = np.random.default_rng(7)
    N = 50
    p = np.stack([_random_params(rng) for _ in range(N)], axis=1)      # (38, N)
    q, dq = rng.normal(size=(3, N)), rng.normal(size=(3, N))
    k = plant_numpy.plant_constants(p)
    t = [np.broadcast_to(x, (N,)) for x in plant_numpy.plant_terms(q, dq, k)]
    D = np.array([np.broadcast_arrays(*row, q[0])[:3] for row in model_numpy.mass_matrix(q, p)])
    h = np.array(np.broadcast_arrays(*model_numpy.bias_forces(q, dq, p), q[0])[:3])
    B = np.array([np.broadcast_arrays(*row, q[0])[:2] for row in model_numpy.input_matrix(q, p)])
    np.testing.assert_allclose(np.array(t[:6]), D[[0, 0, 0, 1, 1, 2], [0, 1, 2, 1, 2, 2]],
                               rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(np.array(t[6:9]), h, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(np.array(t[9:15]), B.reshape(6, N), rtol=1e-12, atol=1e-14)
