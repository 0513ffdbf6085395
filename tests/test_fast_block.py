"""The compiled batch steps its rigs in lockstep blocks, with branch-free variants of the
plant's step so that a block runs in vector instructions: each rig's run is still the
compiled single run bit for bit (the single run is compared with the readable loop in
test_fast_engine.py)."""
import itertools

import numba
import numpy as np

import heli_lib
from heli_lib.control.controller import FlatnessController
from heli_lib.control.reference import travel_preset
from heli_lib.control.select import make_estimator
from heli_lib.fast import _kernels as kn
from heli_lib.fast import engine as fast_engine
from heli_lib.sim.batched import ParameterBatch, simulate_batch
from heli_lib.sim.friction import StickSlip
from heli_lib.sim.plant import FullPlant
from heli_lib.sim.sensors import Encoders


@numba.njit
def _accelerations(t, v, F, s, d, fp):
    a = kn.acc(t, v[0], v[1], v[2], F[0], F[1], s[0], s[1], s[2], d[0], d[1], d[2], fp)
    b = kn.acc_lockstep(t, v[0], v[1], v[2], F[0], F[1], s[0], s[1], s[2], d[0], d[1],
                        d[2], fp)
    return a, b


def test_the_branch_free_accelerations_are_the_branching_ones_bit_for_bit():
    rng = np.random.default_rng(4)
    fp = tuple(rng.uniform(0.0, 0.3, kn.NF).tolist())
    for s in itertools.product((False, True), repeat=3):
        for _ in range(50):
            t = tuple(rng.normal(size=15).tolist())
            v, F, d = (tuple(rng.normal(size=3).tolist()), tuple(rng.normal(size=2).tolist()),
                       tuple(rng.choice([-1.0, 1.0], 3).tolist()))
            a, b = _accelerations(t, v, F, s, d, fp)
            assert a == b, s          # float equality: the same bits


def test_each_rig_of_the_compiled_batch_is_its_compiled_single_run_bit_for_bit():
    P = heli_lib.Parameters.default()
    n = kn.BLOCK + 3                  # a full block and a partial one
    batch = ParameterBatch.perturbed(P, n, seed=3)
    ref, T = travel_preset(), 16.0         # hover, then the travel manoeuvre starts
    res = simulate_batch(batch, ref, duration=T, record_every=1, engine="compiled")
    assert res.events > 0
    for i in (0, 5, kn.BLOCK, n - 1):
        rp = batch.run_params(i)
        plant = FullPlant(rp, friction=StickSlip.from_params(rp))
        est = make_estimator("observer", batch.nominal, 1e-3, 0.0, 10.0,
                             Encoders().counts_per_rev)
        one = fast_engine.simulate_scenario(plant, FlatnessController(batch.nominal, ref), ref,
                                            T, 1e-3, Encoders(), est)
        assert np.array_equal(one.q, res.q[:, i, :]), i
    assert np.ptp(res.q[0]) > 0.03             # the rigs travelled
