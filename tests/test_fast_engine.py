"""The compiled engine against the readable loop: same numbers, same errors, same objects.

The readable loop (engine="python") is the reference. The compiled kernels are cached on
disk, so only the first run of this file after a change of the kernels compiles.
"""
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import heli_lib
from heli_lib.control.controller import FlatnessController
from heli_lib.control.errors import SingularityError
from heli_lib.control.estimator import VelocityEstimator
from heli_lib.control.reference import elevation_preset, travel_preset
from heli_lib.fast import engine as fast_engine
from heli_lib.sim import batched, scenarios
from heli_lib.sim.batched import ParameterBatch
from heli_lib.sim.closed_loop import simulate
from heli_lib.sim.plant import FullPlant
from heli_lib.sim.sensors import Encoders

P = heli_lib.Parameters.default()


# Most tests here check the kernels' branches with the filtered differentiator; the
# default estimator, the model observer, has its own tests.
def make_scenario(*args, **kw):
    kw.setdefault("estimator", "differentiator")
    return scenarios.make_scenario(*args, **kw)


def simulate_batch(*args, **kw):
    kw.setdefault("estimator", "differentiator")
    return batched.simulate_batch(*args, **kw)



def _columns_equal(a, b, atol):
    ca, cb = a.columns(), b.columns()
    assert list(ca) == list(cb)
    for name in ca:
        np.testing.assert_allclose(ca[name], cb[name], rtol=0, atol=atol, err_msg=name)


@pytest.mark.parametrize("name, duration", [("travel", None), ("elevation", 12.0)])
def test_preset_errors_equal_the_readable_loop(name, duration):
    py = make_scenario(name).run(duration=duration, engine="python")
    scn = make_scenario(name)
    fast = scn.run(duration=duration)            # the default engine
    assert fast.meta["engine"] == "compiled" and py.meta["engine"] == "python"
    np.testing.assert_allclose(fast.errors, py.errors, rtol=0, atol=1e-9)
    assert fast.max_errors_deg() == pytest.approx(py.max_errors_deg(), abs=1e-7)
    _columns_equal(fast, py, atol=1e-9)
    # the scenario's objects are left where the readable loop leaves them
    ref = make_scenario(name)
    ref.run(duration=duration, engine="python")
    np.testing.assert_allclose(scn.plant.q, ref.plant.q, atol=1e-9)
    assert scn.plant.stuck == ref.plant.stuck
    np.testing.assert_allclose(scn.controller.xi, ref.controller.xi, atol=1e-9)


@pytest.mark.parametrize("name, duration", [("travel", None), ("elevation", 12.0)])
def test_the_default_observer_runs_compiled_as_the_readable_loop(name, duration):
    # the default scenario (model observer, predicting with the applied voltages) runs on
    # the compiled engine and gives the readable loop's numbers
    py = scenarios.make_scenario(name).run(duration=duration, engine="python")
    scn = scenarios.make_scenario(name)
    assert type(scn.estimator).__name__ == "ModelObserver"
    fast = scn.run(duration=duration)
    assert fast.meta["engine"] == "compiled" and "engine_fallback" not in fast.meta
    np.testing.assert_allclose(fast.errors, py.errors, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.V, py.V, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.V_cmd, py.V_cmd, rtol=0, atol=1e-9)
    _columns_equal(fast, py, atol=1e-9)
    assert np.ptp(py.q[0 if name == "travel" else 1]) > 0.1      # the manoeuvre happened
    # the observer is left where the readable loop leaves it (estimate and disturbances)
    ref = scenarios.make_scenario(name)
    ref.run(duration=duration, engine="python")
    np.testing.assert_allclose(scn.estimator.x, ref.estimator.x, rtol=0, atol=1e-9)
    assert scn.estimator._start == ref.estimator._start == 2
    np.testing.assert_allclose(scn.controller.xi, ref.controller.xi, rtol=0, atol=1e-9)


def test_observer_with_noise_and_a_saturating_start_as_in_the_readable_loop():
    # encoder noise enters the observer's innovation; a 5 kg body saturates the voltages,
    # so the observer's own clip and the applied (clipped) voltages are both exercised
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from test_rig_sim import heavy_params

    for kw in ({"noise_counts": 1.0, "seed": 4}, {"params": heavy_params(5.0)}):
        a = scenarios.make_scenario("elevation", **kw).run(duration=3.0, engine="python")
        b = scenarios.make_scenario("elevation", **kw).run(duration=3.0, engine="compiled")
        _columns_equal(a, b, atol=1e-9)


def test_simplified_plant_rk4_noise_and_exact_state():
    # encoder noise must be drawn in the readable loop's order; rk4 and the simplified plant
    # take the other branches of the kernels
    for kw, exact in (({"plant": "simplified", "noise_counts": 1.5, "seed": 3}, False),
                      ({"method": "rk4", "noise_counts": 0.7, "seed": 5}, False),
                      ({}, True)):
        a = make_scenario("elevation", **kw).run(duration=8.0, engine="python", exact_state=exact)
        b = make_scenario("elevation", **kw).run(duration=8.0, engine="compiled",
                                                 exact_state=exact)
        _columns_equal(a, b, atol=1e-9)
        assert np.ptp(a.q[1]) > 1e-3            # the manoeuvre happened


def test_singular_start_raises_the_controllers_error():
    ref = travel_preset()
    q0 = (0.0, 0.0, np.pi / 2 - 1e-4)          # pitch at 90°: no vertical thrust
    errs = []
    for run in (lambda pl, ctl: simulate(pl, ctl, ref, duration=1.0, q0=q0,
                                         estimator=VelocityEstimator(1e-3)),
                lambda pl, ctl: fast_engine.simulate_scenario(pl, ctl, ref, 1.0, 1e-3, Encoders(),
                                                              VelocityEstimator(1e-3), q0=q0)):
        with pytest.raises(SingularityError) as exc:
            run(FullPlant(P), FlatnessController(P, ref))
        errs.append(str(exc.value))
    assert errs[0] == errs[1] and "cos q3" in errs[0]


@pytest.mark.parametrize("estimator", ["observer", "differentiator"])
def test_batch_engines_agree_with_noise(estimator):
    batch = ParameterBatch.perturbed(P, 5, seed=2)
    kw = dict(duration=8.0, noise_counts=1.0, seed=7, record_every=5, estimator=estimator)
    py = simulate_batch(batch, elevation_preset(), engine="python", **kw)
    fast = simulate_batch(batch, elevation_preset(), **kw)
    np.testing.assert_allclose(fast.q, py.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.max_error_deg, py.max_error_deg, rtol=0, atol=1e-7)
    np.testing.assert_allclose(fast.max_voltage, py.max_voltage, rtol=0, atol=1e-9)
    assert np.array_equal(fast.failed, py.failed) and fast.events > 0
    assert fast.t.tolist() == py.t.tolist() and fast.q_ref.tolist() == py.q_ref.tolist()


def test_parts_the_compiled_loop_does_not_mirror_fall_back_or_refuse():
    class TunedController(FlatnessController):      # a subclass may change the law
        pass

    scn = make_scenario("elevation")
    scn.controller = TunedController(P, scn.reference)
    res = scn.run(duration=0.05)
    assert res.meta["engine"] == "python" and "TunedController" in res.meta["engine_fallback"]
    with pytest.raises(ValueError, match="TunedController"):
        scn.run(duration=0.05, engine="compiled")
    with pytest.raises(ValueError, match="unknown engine"):
        scn.run(duration=0.05, engine="fortran")
    with pytest.raises(ValueError, match="unknown engine"):
        simulate_batch(ParameterBatch.perturbed(P, 2), elevation_preset(), duration=0.01,
                       engine="cuda")


def test_cache_directory_choice(tmp_path, monkeypatch):
    from heli_lib.fast import _jit

    fp = _jit.fingerprint()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    assert _jit._choose_cache_dir() == tmp_path / "numba" / f"heli_lib-{fp}"
    # neither NUMBA_CACHE_DIR nor the user cache can be written (a file is in the way)
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(blocker / "a"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker / "b"))
    monkeypatch.setattr(sys, "platform", "linux")
    with pytest.warns(RuntimeWarning, match="NUMBA_CACHE_DIR"):
        assert _jit._choose_cache_dir() is None
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert _jit._choose_cache_dir() == tmp_path / "xdg" / "heli_lib" / f"numba-{fp}"


def test_kernels_are_cached_on_disk_and_runtime_never_imports_sympy():
    code = textwrap.dedent("""
        import sys
        from heli_lib.sim.scenarios import make_scenario
        from heli_lib.sim.batched import ParameterBatch, simulate_batch
        from heli_lib.control.reference import elevation_preset
        from heli_lib.fast._jit import cache_dir
        import heli_lib
        res = make_scenario("travel").run(duration=0.1)          # the default: observer
        b = simulate_batch(ParameterBatch.perturbed(heli_lib.Parameters.default(), 3),
                           elevation_preset(), duration=0.1)          # observer too
        assert res.meta["engine"] == "compiled"
        print(sorted(m for m in sys.modules if m.split(".")[0] == "sympy"))
        print(cache_dir())
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert out[0] == "[]"
    from pathlib import Path

    index = {p.name.split("-")[0] for p in Path(out[1]).rglob("*.nbi")}
    # the loops, the batch's block evaluations, the generated functions (by their files)
    for fn in ("_kernels.run_single", "_kernels.run_batch", "_kernels.block_law",
               "_kernels.block_stage3", "_kernels.block_end", "plant_math.plant_terms",
               "controller_math.control_law_fast"):
        assert fn in index, (fn, sorted(index))


def test_cli_engine_option_is_recorded_in_the_sidecar(tmp_path):
    import json

    from heli_lib.cli import main

    for engine in ("python", "auto"):
        out = tmp_path / f"{engine}.csv"
        assert main(["sim", "--scenario", "elevation", "--duration", "0.05", "--engine", engine,
                     "--no-plot", "--quiet", "--out", str(out)]) == 0
        meta = json.loads(out.with_suffix(".json").read_text())
        assert meta["engine"] == ("python" if engine == "python" else "compiled")


def test_a_filter_decaying_into_subnormals_is_flushed_and_changes_nothing():
    # rig 1 of this batch comes to rest in elevation at encoder count 0 after about 13 s;
    # the readable filter's rate decays into subnormal floats (slow on every CPU), the
    # compiled one flushes its state to 0 there; the runs agree all the same
    batch = ParameterBatch.perturbed(P, 20, seed=0)
    ref = travel_preset()
    runs = []
    for run in (lambda pl, ctl: simulate(pl, ctl, ref, duration=24.0,
                                         estimator=VelocityEstimator(1e-3)),
                lambda pl, ctl: fast_engine.simulate_scenario(pl, ctl, ref, 24.0, 1e-3,
                                                              Encoders(),
                                                              VelocityEstimator(1e-3))):
        runs.append(run(FullPlant(batch.run_params(1)), FlatnessController(P, ref)))
    py, fast = runs
    tiny = np.finfo(float).tiny
    sub = (py.dq_est != 0) & (np.abs(py.dq_est) < tiny)
    assert sub.sum() > 1000                          # the case is exercised
    assert not ((fast.dq_est != 0) & (np.abs(fast.dq_est) < tiny)).any()
    _columns_equal(fast, py, atol=1e-9)
    np.testing.assert_array_equal(fast.q, py.q)      # not even a rounding apart


def test_saturation_and_the_stops_as_in_the_readable_loop():
    # a 5 kg body: the voltages saturate (anti-windup holds the integrators) and the body
    # falls onto the table, where the plant's stops hold it
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    from test_rig_sim import heavy_params

    heavy = heavy_params(5.0)
    py = make_scenario("elevation", params=heavy).run(duration=3.0, engine="python")
    fast = make_scenario("elevation", params=heavy).run(duration=3.0, engine="compiled")
    assert py.limited.any() and np.degrees(py.q[1]).max() == pytest.approx(27.5, abs=1e-9)
    _columns_equal(fast, py, atol=1e-9)
    assert np.array_equal(fast.limited, py.limited)


def test_the_extended_law_runs_on_the_readable_loop():
    # friction compensation (or an asymmetric rig) uses the extended law of (27), which the
    # compiled loop does not mirror: auto falls back and says why, compiled refuses
    scn = make_scenario("elevation", friction_compensation=True)
    res = scn.run(duration=0.05)
    assert res.meta["engine"] == "python" and "extended law" in res.meta["engine_fallback"]
    with pytest.raises(ValueError, match="extended law"):
        scn.run(duration=0.05, engine="compiled")


def test_helpers_have_no_python_wrapper_yet_python_may_call_them():
    """Only the entry points carry Numba's Python wrapper (a quarter of the compile time);
    a helper called from Python runs a wrapped twin, with the helper's own numbers."""
    from heli_lib.fast import _jit
    from heli_lib.fast import _kernels as kn

    assert "run_single" in _jit.ENTRY_POINTS and "run_batch" in _jit.ENTRY_POINTS
    assert not kn.run_single.targetoptions.get("no_cpython_wrapper")
    assert kn.acc.targetoptions.get("no_cpython_wrapper") is True
    assert isinstance(kn.acc, _jit._Helper)
    t = tuple(1.0 + 0.1 * i for i in range(15))
    fp = np.zeros(kn.NF)
    args = (t, 0.1, -0.2, 0.3, 1.5, 1.2, False, True, False, 1.0, -1.0, 1.0, fp)
    assert kn.acc(*args) == tuple(float(a) for a in kn.acc.py_func(*args))
