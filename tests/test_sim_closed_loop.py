"""Closed loop on the full plant: stick-slip friction, encoder quantization, velocity
estimation and the flatness controller sampled at 1 ms with zero-order hold, through both
of the paper's 70 s manoeuvres."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from figure_check import assert_png_is_figure  # noqa: E402

from heli_lib.plots import plot_log  # noqa: E402
from heli_lib.runlog import read_run  # noqa: E402
from heli_lib.sim.scenarios import make_scenario, run_scenario  # noqa: E402

LIMITS_DEG = {"travel": 2.0, "elevation": 0.5}


@pytest.fixture(scope="module", params=["travel", "elevation"])
def preset_run(request):
    scn = make_scenario(request.param, plant="full")
    assert scn.plant.friction.active and scn.Ts == 1e-3
    return request.param, scn, scn.run()


def test_presets_track_within_the_limits(preset_run):
    name, scn, res = preset_run
    assert res.t[-1] == pytest.approx(scn.reference.duration - 1e-3)
    e_travel, e_elev = res.max_errors_deg()
    print(f"\n{name}: max tracking error travel {e_travel:.3f} deg, elevation {e_elev:.3f} deg")
    assert e_travel < LIMITS_DEG["travel"]
    assert e_elev < LIMITS_DEG["elevation"]
    # the manoeuvre really happened: the commanded output moved by its full amplitude
    moved = np.ptp(res.q_ref, axis=1)
    assert moved.max() > math.radians(14.9)
    # and ends where it should, at rest near the final reference
    assert np.abs(res.errors[:, -1]).max() < math.radians(0.5)
    assert np.all(np.abs(res.V) <= 24.0)


def test_encoders_quantized_what_the_controller_saw(preset_run):
    _, scn, res = preset_run
    res_rad = scn.encoders.resolution[:, None]
    err = res.q_meas - res.q
    assert np.all(np.abs(err) <= res_rad / 2 * (1 + 1e-9))
    assert np.abs(err).max() > 0.3 * res_rad.min()      # quantization was there
    counts = res.q_meas / res_rad
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)


def test_friction_held_the_unmoved_output(preset_run):
    # The output whose reference holds still stays exactly stuck: the controller's small
    # corrections never exceed the breakaway torque of that joint.
    name, _, res = preset_run
    held = 1 if name == "travel" else 0
    assert np.all(res.dq[held] == 0.0) and np.all(res.q[held] == 0.0)
    # the moving output started from rest and broke away only after its reference had
    # started (at 5 s), before the error grew to the limit (the integrators push through)
    moving = 1 - held
    k = int(np.argmax(res.dq[moving] != 0.0))
    assert res.t[k] > 5.0 and res.q_ref[moving, k] != 0.0
    limit = LIMITS_DEG["travel" if moving == 0 else "elevation"]
    assert abs(math.degrees(res.errors[moving, k])) < limit
    print(f"{name}: breakaway at t = {res.t[k]:.3f} s, error then "
          f"{math.degrees(res.errors[moving, k]):.3f} deg")


def test_run_writes_log_sidecar_and_figure(tmp_path):
    out = tmp_path / "run.csv"
    res, files = run_scenario("elevation", out=out, duration=2.0)
    assert set(files) == {"csv", "json", "png"}
    assert_png_is_figure(files["png"], plot_log(out))
    cols, meta = read_run(out)
    for i in (1, 2, 3):
        np.testing.assert_allclose(cols[f"q{i}"], res.q[i - 1], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(cols[f"q{i}_meas"], res.q_meas[i - 1], rtol=1e-9, atol=1e-12)
    assert len(cols["t"]) == 2000
    assert meta["kind"] == "simulation" and meta["scenario"] == "elevation"
    assert meta["plant"] == "full" and meta["status"] == "complete"
    assert meta["trajectory"]["name"] == "elevation"
    assert meta["gains"]["k2"] == pytest.approx([15.625, 18.75, 7.5])
    assert meta["parameters"]["actuator"]["K_f"] == 0.1188
    assert "heli_lib" in meta["software"]


def test_noisy_encoders_still_track():
    scn = make_scenario("travel", noise_counts=0.5, seed=1)
    res = scn.run(duration=30.0)
    e_travel, e_elev = res.max_errors_deg()
    assert e_travel < LIMITS_DEG["travel"] and e_elev < LIMITS_DEG["elevation"]


def test_unknown_scenario_and_bad_duration():
    with pytest.raises(ValueError, match="unknown scenario 'hover'"):
        make_scenario("hover")
    with pytest.raises(ValueError, match="duration"):
        run_scenario("travel", duration=-1.0)
