"""Batched Monte-Carlo simulation: every run equals the scalar closed loop on its own rig."""
import numpy as np
import pytest

import heli_lib
from heli_lib.control.controller import FlatnessController
from heli_lib.control.estimator import VelocityEstimator
from heli_lib.control.reference import elevation_preset
from heli_lib.params.names import GEOMETRY, PARAM_NAMES
from heli_lib.sim.batched import ParameterBatch, simulate_batch
from heli_lib.sim.closed_loop import simulate
from heli_lib.sim.plant import FullPlant

P = heli_lib.Parameters.default()


def test_each_batched_run_equals_the_scalar_simulation():
    ref = elevation_preset()
    batch = ParameterBatch.perturbed(P, 6, seed=4)
    T = 8.0                       # the manoeuvre starts at 5 s, elevation breaks away at 7 s
    res = simulate_batch(batch, ref, duration=T, record_every=1)
    assert not res.failed.any() and res.events > 0
    for i in (0, 3):              # the nominal rig and a perturbed one
        plant = FullPlant(batch.run_params(i))
        scalar = simulate(plant, FlatnessController(P, ref), ref, duration=T,
                          estimator=VelocityEstimator(1e-3))
        np.testing.assert_allclose(res.q[:, i, :], scalar.q, rtol=0, atol=1e-9)
        np.testing.assert_allclose(res.max_error_deg[:, i], scalar.max_errors_deg(), atol=1e-7)
    # the perturbations made a difference
    assert np.ptp(res.q[1, :, -1]) > 1e-5


def test_monte_carlo_errors_follow_the_hover_torque_mismatch():
    """100 perturbed rigs: the elevation error comes from the torque the nominal thrust leaves.

    Until the manoeuvre starts (5 s) each rig hovers on the controller's nominal thrust; the
    elevation error is what the integrator must remove: the elevation torque left at q = 0 by
    that thrust on the perturbed rig (its K_f, masses, centres). Rigs whose residual torque
    stays below the joint's breakaway torque do not move at all.
    """
    from scipy.stats import spearmanr

    ref = elevation_preset()
    batch = ParameterBatch.perturbed(P, 100, seed=0)
    res = simulate_batch(batch, ref, duration=6.0)
    print(f"\n100 runs x 6 s: throughput {res.throughput:.1f} simulated s per wall s, "
          f"elevation error median {np.median(res.max_error_deg[1]):.3f} deg, "
          f"max {res.max_error_deg[1].max():.3f} deg, failed {int(res.failed.sum())}")
    assert not res.failed.any() and np.isfinite(res.q).all()
    q0 = [0.0, 0.0, 0.0]
    nominal = heli_lib.HelicopterModel(P)
    F0 = np.linalg.lstsq(nominal.input_matrix(q0)[1:], nominal.gravity_vector(q0)[1:],
                         rcond=None)[0]                     # hover thrusts of the nominal rig
    residual, breakaway = [], []
    for i in range(batch.n):
        rp = batch.run_params(i)
        m = heli_lib.HelicopterModel(rp)
        tau = m.input_matrix(q0) @ (F0 * rp.actuator.K_f / P.actuator.K_f) - m.gravity_vector(q0)
        residual.append(abs(tau[1]))
        breakaway.append(float(np.asarray(rp.friction.static)[1]))
    rho = spearmanr(residual, res.max_error_deg[1]).statistic
    assert rho > 0.9, rho
    stuck = np.array(residual) < 0.5 * np.array(breakaway)   # well inside the stiction band
    assert stuck.any() and (res.max_error_deg[1][stuck] < 1e-3).all()
    assert res.max_error_deg[1, 0] == pytest.approx(
        simulate(FullPlant(P), FlatnessController(P, ref), ref, duration=6.0,
                 estimator=VelocityEstimator(1e-3)).max_errors_deg()[1], abs=1e-7)


def test_parameter_batch():
    a = ParameterBatch.perturbed(P, 5, seed=1)
    b = ParameterBatch.perturbed(P, 5, seed=1)
    assert np.array_equal(a.p, b.p) and np.array_equal(a.K_f, b.K_f)
    np.testing.assert_array_equal(a.p[:, 0], P.vector())      # run 0: the nominal rig
    assert a.K_f[0] == P.actuator.K_f
    nominal = P.vector()
    for j, name in enumerate(PARAM_NAMES):
        differs = bool((a.p[j, 1:] != nominal[j]).all())
        if name in GEOMETRY:            # axes and motor positions are known exactly
            assert not differs, name
        elif name[0] in "mxyz" or nominal[j] != 0:   # masses, centres, inertia entries
            assert differs, name
    rp = a.run_params(2)
    assert rp.vector().tolist() == a.p[:, 2].tolist() and rp.actuator.K_f == a.K_f[2]
    with pytest.raises(ValueError, match="at least one run"):
        ParameterBatch.perturbed(P, 0)
