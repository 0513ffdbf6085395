"""The simulated rig: plant on its stand, quantizing encoders, pacing, and the fake's strictness."""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from rig_support import use_fake_quanser  # noqa: E402

from heli_lib.rig import RigError, connect  # noqa: E402
from heli_lib.rig.config import RigConfig  # noqa: E402
from heli_lib.rig.sim_rig import stand_plant  # noqa: E402
from heli_lib.sim.plant import EndStops  # noqa: E402

RES_ELEV = 2 * math.pi / 4096
REST = tuple(RigConfig.example().rest_angles)
STOPS = EndStops.quanser(REST[1])


def heavy_params(mass=5.0):
    """The default parameters with a helicopter body of ``mass`` kg (every part of body 3
    scaled alike, so its centre of mass stays)."""
    import heli_lib.params.parameters as pp

    return pp.Parameters.from_dict(heavy_data(mass), source="heavy.toml")


def heavy_data(mass=5.0):
    """The parameter file of :func:`heavy_params`, parsed."""
    import tomllib
    from importlib import resources

    data = tomllib.loads(resources.files("heli_lib.params").joinpath("default.toml").read_text())
    body = data["body3"]
    k = mass / sum(p["mass"] for p in body)
    for part in body:
        part["mass"] *= k
        if "inertia" in part:
            part["inertia"] = [x * k for x in part["inertia"]]
    return data


def test_body_rests_on_the_table_and_hits_the_stops():
    plant = stand_plant()
    for _ in range(500):
        plant.advance((0.0, 0.0), 1e-3)     # no thrust: gravity pushes it onto the table
    assert plant.q[1] == pytest.approx(REST[1], abs=1e-12) and plant.v[1] == 0.0
    for _ in range(3000):
        plant.advance((20.0, 20.0), 1e-3)   # full thrust: up to the upper elevation stop
    assert plant.q[1] == pytest.approx(STOPS.elevation[0]) and plant.v[1] == pytest.approx(0.0)
    plant.reset((0.0, 0.0, 0.0))
    for _ in range(3000):
        plant.advance((6.0, 0.0), 1e-3)     # back motor only: pitch onto its stop
    assert abs(plant.q[2]) == pytest.approx(STOPS.pitch[1])


def test_a_heavy_body_stays_on_the_table():
    # 5 kg: full voltage cannot lift it; the table holds it (a free model falls through it),
    # and the same stand stops the simulator's own plant
    from heli_lib.sim.plant import make_plant

    p = heavy_params(5.0)
    assert p.bodies[2].mass == pytest.approx(5.0)
    rig = connect("sim", speedup=math.inf, params=p, noise_counts=0.0)
    with rig:
        for _ in range(2000):
            rig.read()
            rig.write(24.0, 24.0)
        _, q = rig.read()
    assert q[1] == pytest.approx(REST[1]) and rig.plant.q[1] == pytest.approx(REST[1])
    free = make_plant("full", p, stops=None)
    held = make_plant("full", p)
    for plant in (free, held):
        plant.reset()
        plant.advance((24.0, 24.0), 2.0, n_sub=2000)
    assert free.q[1] > STOPS.elevation[1] + math.radians(1.0)      # through the table
    assert held.q[1] == pytest.approx(STOPS.elevation[1]) and held.v[1] == 0.0


def _with_sign(axis, sign):
    import tomllib
    from importlib import resources

    data = tomllib.loads(resources.files("heli_lib.rig").joinpath("q8_usb_example.toml").read_text())
    data["encoders"][axis]["sign"] = sign
    return RigConfig.from_dict(data, source=f"{axis}-sign.toml")


def test_the_sim_rig_applies_the_rig_files_signs():
    # the same true motion read through the example file and through one with the
    # elevation sign flipped: the flipped file reports the mirror image about the rest angle
    readings = {}
    for name, cfg in (("example", RigConfig.example()), ("flipped", _with_sign("elevation", 1))):
        rig = connect("sim", cfg, speedup=math.inf, noise_counts=0.0)
        with rig:
            rig.read()
            rig.plant.q[1] = REST[1] - math.radians(5.0)      # the body 5 deg up
            rig.plant.q[2] = math.radians(3.0)
            readings[name] = rig.read()[1]
    good, bad = readings["example"], readings["flipped"]
    assert math.degrees(good[1]) == pytest.approx(22.5, abs=0.05)
    assert math.degrees(bad[1]) == pytest.approx(32.5, abs=0.05)      # "below the table"
    assert good[2] == pytest.approx(bad[2])                           # pitch untouched


def test_encoders_quantize_around_rest_and_noise_is_seeded():
    def readings(seed, noise):
        rig = connect("sim", speedup=math.inf, noise_counts=noise, seed=seed)
        with rig:
            rig.plant.q[1] = REST[1] - 0.3 * RES_ELEV     # between two counts
            out = []
            for _ in range(200):
                _, q = rig.read()
                rig.write(0.0, 0.0)
                out.append(q[1])
        return np.array(out)

    clean = readings(0, 0.0)
    steps = (clean - REST[1]) / RES_ELEV
    assert np.allclose(steps, np.round(steps), atol=1e-9)   # whole counts from the rest angle
    noisy_a, noisy_b, noisy_c = readings(1, 0.5), readings(1, 0.5), readings(2, 0.5)
    assert len(set(np.round((noisy_a - REST[1]) / RES_ELEV).tolist())) >= 2  # flickers
    assert np.array_equal(noisy_a, noisy_b) and not np.array_equal(noisy_a, noisy_c)


def test_speedup_paces_against_the_wall_clock():
    rig = connect("sim", speedup=10.0)
    with rig:
        t0 = time.perf_counter()
        for _ in range(201):
            t, _ = rig.read()
            rig.write(0.0, 0.0)
        wall = time.perf_counter() - t0
    assert t == pytest.approx(0.2)
    assert wall >= 0.2 / 10.0 * 0.99        # never faster than asked (a lower bound only)


def test_rig_state_errors():
    rig = connect("sim", speedup=math.inf)
    with pytest.raises(RigError, match="read\\(\\) before start\\(\\)"):
        rig.read()
    rig.close()
    with pytest.raises(RigError, match="already closed"):
        rig.start()
    with pytest.raises(ValueError, match="speedup"):
        connect("sim", speedup=0.0)


def test_fake_board_is_as_strict_as_the_sdk_buffers():
    fake = use_fake_quanser()
    import quanser.hardware as hw

    card = hw.HIL("q8_usb", "0")
    with pytest.raises(TypeError, match="uint32"):
        card.write_analog(np.array([0, 1]), 2, np.zeros(2))            # int64 channels
    with pytest.raises(TypeError, match="float64"):
        card.write_analog(np.array([0, 1], dtype=np.uint32), 2, np.zeros(2, dtype=np.float32))
    with pytest.raises(hw.HILError) as err:
        card.write_analog(np.array([9], dtype=np.uint32), 1, np.zeros(1))
    assert err.value.error_code == -133 and "not valid" in err.value.get_error_message()
    with pytest.raises(hw.HILError) as err:
        hw.HIL("q9_usb", "0")
    assert err.value.error_code == -179         # UNRECOGNIZED_BOARD_TYPE
    card.close()
    with pytest.raises(hw.HILError) as err:
        card.write_analog(np.array([0], dtype=np.uint32), 1, np.zeros(1))
    assert err.value.error_code == -88          # INVALID_CARD_HANDLE
    assert len(fake.cards) == 1


def test_rig_log_says_what_was_commanded_and_what_applied(tmp_path):
    from heli_lib.actuator import RAMP, SLEW
    from heli_lib.control.reference import elevation_preset
    from heli_lib.rig.plan import PHASES

    sys.path.insert(0, str(Path(__file__).parent))
    from rig_support import flatness_run

    result, cols, meta, rig = flatness_run(tmp_path, elevation_preset(), kind="sim",
                                           duration=1.0, takeoff_time=4.0, speedup=math.inf)
    assert result.status == "complete", result.reason
    K_f = 0.1188
    np.testing.assert_allclose(cols["F_b"], K_f * cols["V_b"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(cols["F_b_cmd"], K_f * cols["V_b_cmd"], rtol=1e-9, atol=1e-12)
    bits = cols["limited"].astype(int)
    # the first take-off samples: the slew limit holds the applied voltage below the command
    assert cols["V_b"][0] == pytest.approx(0.1) and cols["V_b_cmd"][0] > 2.0
    assert bits[0] & SLEW and not bits[0] & RAMP
    # the plan's ramp-down: applied = share of the command, marked RAMP
    ramp = cols["phase"] == PHASES.index("rampdown")
    assert ramp.any() and np.all(bits[ramp][1:] & RAMP)       # the first is at scale 1
    scale = np.clip(1.0 - (cols["t"] - meta["plan"]["duration"] + 1.5) / 1.5, 0.0, 1.0)
    free = ramp & ~(bits & SLEW).astype(bool)        # where the slew limit did not hold it
    assert free.sum() > 1000
    np.testing.assert_allclose(cols["V_b"][free], scale[free] * cols["V_b_cmd"][free],
                               rtol=1e-9, atol=1e-9)
    # in flight only the slew limit, now and then on the encoder noise; where nothing
    # limits, applied = commanded, exactly
    flight = (cols["phase"] == PHASES.index("flight")) & (bits == 0)
    assert flight.sum() > 500 and not (bits[cols["phase"] == PHASES.index("flight")] & ~SLEW).any()
    assert np.array_equal(cols["V_b"][flight], cols["V_b_cmd"][flight])


def test_sim_log_says_what_was_commanded_and_what_applied():
    from heli_lib.actuator import VOLTAGE
    from heli_lib.sim.scenarios import make_scenario

    scn = make_scenario("elevation")
    res = scn.run(duration=1.0)
    assert np.array_equal(res.V, res.V_cmd) and not res.limited.any()
    np.testing.assert_array_equal(res.F, res.F_cmd)
    cols = res.columns()
    assert {"V_b_cmd", "F_f_cmd", "limited", "q1_meas"} <= set(cols)
    # a plant 30 % heavier in its motors' eyes: the same command, and the log shows the
    # plant's own thrusts for the voltages applied
    from dataclasses import replace

    from heli_lib import Parameters
    from heli_lib.control.controller import FlatnessController
    from heli_lib.control.reference import elevation_preset
    from heli_lib.sim.closed_loop import simulate
    from heli_lib.sim.plant import FullPlant

    P = Parameters.default()
    strong = P.replace(actuator=replace(P.actuator, K_f=1.3 * P.actuator.K_f))
    ref = elevation_preset()
    r = simulate(FullPlant(strong), FlatnessController(P, ref), ref, duration=0.5)
    np.testing.assert_allclose(r.F, 1.3 * r.F_cmd, rtol=1e-12)
    # saturation is marked
    ctl = FlatnessController(P, ref)
    hard = simulate(FullPlant(P), ctl, ref, duration=0.05, q0=(0.0, 0.6, 0.0))
    assert hard.limited[0] & VOLTAGE and abs(hard.V[:, 0]).max() == 24.0


def test_the_sim_rig_stands_on_the_rig_files_stops():
    import tomllib
    from importlib import resources

    from heli_lib.rig import RigConfigError

    data = tomllib.loads(resources.files("heli_lib.rig").joinpath("q8_usb_example.toml").read_text())
    data["stand"] = {"elevation_range_deg": 50.0, "pitch_stop_deg": 31.0}
    data["encoders"]["elevation"]["offset_deg"] = 25.0      # a lower table
    cfg = RigConfig.from_dict(data, source="rig.toml")
    rig = connect("sim", cfg, speedup=math.inf, noise_counts=0.0)
    assert rig.plant.stops.elevation == pytest.approx((math.radians(-25.0), math.radians(25.0)))
    with rig:
        for _ in range(2000):                    # back motor only: the pitch onto its stop
            rig.read()
            rig.write(8.0, 0.0)
        _, q = rig.read()
    assert abs(math.degrees(rig.plant.q[2])) == pytest.approx(31.0)
    assert abs(math.degrees(q[2])) == pytest.approx(31.0, abs=0.1)      # as the encoders say
    data["stand"] = {"pitch_stop_deg": 29.0}
    with pytest.raises(RigConfigError, match=r"stand.pitch_stop_deg: must lie between "
                                             r"safety.pitch_limit_deg \(30\) and 90"):
        RigConfig.from_dict(data, source="rig.toml")
