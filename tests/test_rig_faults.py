"""Fault injection: whatever goes wrong, 0 V within one sample, watchdog stopped, log complete."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from rig_support import Faulty, flatness_run, use_fake_quanser  # noqa: E402

DT = 1e-3
T_FAULT = 5.5      # s after the start-up check: hovering, just after the 5 s take-off


@pytest.fixture
def fake():
    return use_fake_quanser()


def _raise(exc):
    def fault(t, F):
        raise exc
    return fault


class ComputeClock:
    """The loop's compute-time clock in tests: it advances only when a controller "works",
    so a loaded test machine cannot add deadline misses of its own."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def _work(clock, seconds):
    def fault(t, F):
        clock.now += seconds
        return F
    return fault


def _envelope(t, F):
    return 1.5, 0.0          # all thrust on the back motor: the body pitches over


def _nan(t, F):
    return math.nan, F[1]


def fly(tmp_path, wrap=None, **kw):
    from heli_lib.control.reference import elevation_preset

    return flatness_run(tmp_path, elevation_preset(), duration=2.0, takeoff_time=5.0,
                        wrap=wrap, **kw)


def check_shutdown(fake, result, cols, meta, status):
    """The common promises after a fault."""
    card = fake.last_card
    assert result.status == status, result.reason
    # The loop time of the failing sample is t_end; on the board that is t_end + the
    # start-up check. The last write is 0 V and happened at that very sample (no sample
    # passed with the motors on after the fault was seen).
    t_board = result.t_end + result.startup["samples"] * DT
    assert card.t == pytest.approx(t_board, abs=DT / 2)
    t_last, _, volts = card.analog_writes[-1]
    assert volts == (0.0, 0.0) and t_last == pytest.approx(card.t)
    zero_after = [w for w in card.analog_writes if w[0] >= card.t - 1e-9 and w[2] == (0.0, 0.0)]
    assert zero_after, "no 0 V write at the failing sample"
    assert card.motor_voltages == (0.0, 0.0)
    # the amplifier's enable lines written low, after the 0 V
    t_dig, _, levels = card.digital_writes[-1]
    assert not any(levels) and not card.amplifier_enabled and t_dig >= t_last
    # watchdog stopped, task stopped and deleted, board closed
    events = [e for _, e in card.events]
    assert "watchdog_stop" in events and not card.watchdog_running
    assert card.tasks == [] and not card.is_valid()
    # the log is complete: every flown sample plus the final 0 V row, readable, with reason
    assert meta["status"] == status and meta["result"]["reason"] == result.reason
    assert meta["rows"] == len(cols["t"]) == result.samples + 1
    assert cols["V_b"][-1] == 0.0 and cols["V_f"][-1] == 0.0
    assert cols["t"][-1] == pytest.approx(result.t_end)
    assert np.all(np.diff(cols["t"][:-1]) > 0) and cols["t"][-1] >= cols["t"][-2]
    return card


def test_exception_in_the_controller(fake, tmp_path):
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT,
                                                             _raise(RuntimeError("boom"))))
    check_shutdown(fake, result, cols, meta, "error")
    assert result.reason == "RuntimeError: boom" and result.t_end == pytest.approx(T_FAULT)


def test_nan_thrust(fake, tmp_path):
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _nan))
    check_shutdown(fake, result, cols, meta, "fault")
    assert result.fault_kind == "nonfinite" and "non-finite motor command" in result.reason
    assert result.t_end == pytest.approx(T_FAULT)
    # no NaN ever reached the board
    assert all(math.isfinite(v) for _, _, vs in fake.last_card.analog_writes for v in vs)


def test_encoder_jump(fake, tmp_path):
    import quanser.hardware.world as world

    # pitch encoder (channel 1) gains 300 counts (26 deg) at board time 6.0 s, which is
    # loop time 5.5 s (after the 0.5 s start-up check)
    fake.encoder_jumps.append(world.EncoderJump(t=6.0, channel=1, counts=300))
    result, cols, meta, rig = fly(tmp_path)
    check_shutdown(fake, result, cols, meta, "fault")
    assert result.fault_kind == "encoder_jump" and "pitch moved 26.37 deg" in result.reason
    assert result.t_end == pytest.approx(T_FAULT, abs=DT / 2)


def test_leaving_the_envelope(fake, tmp_path):
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _envelope, use_inner=False))
    check_shutdown(fake, result, cols, meta, "fault")
    assert result.fault_kind == "envelope" and "pitch q3" in result.reason
    # the last logged flight sample was still inside the envelope, the failing one outside
    assert abs(cols["q3"][-2]) <= math.radians(30.0) < abs(cols["q3"][-1])


def test_deadline_overrun_stop_policy(fake, tmp_path):
    clock = ComputeClock()
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _work(clock, 2e-3)),
                                  overrun="stop", clock=clock)
    check_shutdown(fake, result, cols, meta, "fault")
    assert result.fault_kind == "overrun" and result.t_end == pytest.approx(T_FAULT)
    assert result.deadline_misses == 1 and cols["deadline_misses"][-1] == 1


def test_deadline_misses_logged_under_log_policy(fake, tmp_path):
    clock, calls = ComputeClock(), []

    def slow_three(t, F):
        if len(calls) < 3:
            calls.append(t)
            clock.now += 1.5e-3
        return F

    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, slow_three),
                                  overrun="log", clock=clock)
    assert result.status == "complete", result.reason
    assert result.deadline_misses == 3 and cols["deadline_misses"][-1] == 3
    missed = cols["t"][cols["compute_us"] > 1000.0]
    assert missed == pytest.approx([T_FAULT, T_FAULT + DT, T_FAULT + 2 * DT])
    assert meta["result"]["deadline_misses"] == 3


def test_deadline_overruns_in_a_row_fault_under_log_policy(fake, tmp_path):
    from heli_lib.rig import RigConfig

    # max_overruns = 10 in the example file: the 11th miss in a row is a fault
    clock = ComputeClock()
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _work(clock, 1.2e-3)),
                                  overrun="log", clock=clock)
    check_shutdown(fake, result, cols, meta, "fault")
    assert RigConfig.example().safety.max_overruns == 10
    assert result.deadline_misses == 11 and "11 in a row" in result.reason
    assert result.t_end == pytest.approx(T_FAULT + 10 * DT)


def test_keyboard_interrupt(fake, tmp_path):
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT,
                                                             _raise(KeyboardInterrupt())))
    check_shutdown(fake, result, cols, meta, "interrupted")
    assert "Ctrl-C" in result.reason


def test_faults_on_the_sim_rig_too(tmp_path):
    import heli_lib.rig.sim_rig as sim_rig

    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _nan), kind="sim",
                                  speedup=math.inf)
    assert isinstance(rig, sim_rig.SimRig) and result.status == "fault", result.reason
    assert rig.last_voltages == (0.0, 0.0) and rig._v == (0.0, 0.0)
    assert meta["rows"] == len(cols["t"]) == result.samples + 1 and cols["V_b"][-1] == 0.0


def test_start_up_refuses_a_body_that_is_not_at_rest(fake, tmp_path):
    import quanser.hardware.world as world

    # someone holds the body 5 deg up while the rig starts: the encoders are zeroed there
    # (so the reading is the rest angle), but it falls back when let go during the check
    def held_plant():
        p = world.default_plant()
        p.q[1] = math.radians(22.5)
        return p

    fake.plant_factory = held_plant
    result, cols, meta, rig = fly(tmp_path)
    card = fake.last_card
    assert result.status == "fault" and result.fault_kind == "startup"
    assert "elevation moved" in result.reason and "lie still" in result.reason
    assert result.samples == 0 and meta["rows"] == len(cols["t"]) == 0
    assert all(set(v) == {0.0} for _, _, v in card.analog_writes)   # motors never ran
    # the check failed, so the amplifier was never enabled
    assert all(set(v) == {0} for _, _, v in card.digital_writes) and card.digital_writes
    assert not card.watchdog_running and not card.is_valid()


# -- board faults on the Quanser backend (issue: the lab rig for real) -----------------------
def check_board_safe(fake, result, cols, meta, status="error"):
    """After a board fault: motors at 0 V, amplifier off, watchdog stopped, log complete."""
    card = fake.last_card
    assert result.status == status, result.reason
    assert card.motor_voltages == (0.0, 0.0) and not card.amplifier_enabled
    # the enable lines are low (written at shutdown) or tristate (watchdog expiry)
    assert all(card.digital_level(c) in (0, None) for c in range(4))
    assert not card.watchdog_running and card.tasks == [] and not card.is_valid()
    assert meta["status"] == status and meta["result"]["reason"] == result.reason
    assert meta["rows"] == len(cols["t"]) == result.samples + 1
    assert cols["V_b"][-1] == 0.0 and cols["V_f"][-1] == 0.0
    assert cols["t"][-1] == pytest.approx(result.t_end)
    return card


def _stall(seconds):
    def wrap(ctl):
        def fault(t, F):
            card = __import__("quanser.hardware", fromlist=["FAKE"]).FAKE.last_card
            if not getattr(card, "_stalled", False):
                card._stalled = True
                card.stall(seconds)
            return F
        return Faulty(ctl, T_FAULT, fault)
    return wrap


@pytest.mark.parametrize("buffer, stall, expired", [(20, 0.03, False), (None, 0.15, True)])
def test_a_stall_longer_than_the_buffer(fake, tmp_path, buffer, stall, expired):
    kw = {} if buffer is None else {"samples_in_buffer": buffer}
    result, cols, meta, rig = fly(tmp_path, _stall(stall), **kw)
    card = check_board_safe(fake, result, cols, meta)
    ms = 1000 * (buffer or 100) * DT
    assert f"the loop stalled for more than {ms:.0f} ms" in result.reason
    assert "Quanser error 111" in result.reason
    assert result.t_end == pytest.approx(T_FAULT)    # the sample before the failed read
    # a stall shorter than the watchdog timeout: the loop's own 0 V reached the board;
    # a longer one: the watchdog had already set the outputs to 0 V and tristate
    assert card.watchdog_expired == expired
    if not expired:
        assert card.analog_writes[-1][2] == (0.0, 0.0)
        assert card.analog_writes[-1][0] == pytest.approx(card.t)
        assert card.digital_writes[-1][2] == (0, 0, 0, 0)


def test_a_read_returning_zero_samples(fake, tmp_path):
    # the board's task stops by itself at board time 6.0 s (loop time 5.5 s)
    fake.task_stops_at = 6.0
    result, cols, meta, rig = fly(tmp_path)
    card = check_board_safe(fake, result, cols, meta)
    assert "task_read_encoder read 0 samples" in result.reason
    assert result.t_end == pytest.approx(T_FAULT - DT)     # the last sample that was read
    assert card.analog_writes[-1][2] == (0.0, 0.0) and card.digital_writes[-1][2] == (0,) * 4


def test_a_board_left_expired_by_a_stalled_run_flies_the_next_run(fake, tmp_path):
    # run 1 stalls past the watchdog: the board is left expired
    result, cols, meta, rig = fly(tmp_path, _stall(0.07))
    check_board_safe(fake, result, cols, meta)
    assert "watchdog expired" in result.reason and fake.board_state("q8_usb").expired
    # run 2: cleared at start-up, flies to the end
    result, cols, meta, rig = fly(tmp_path / "..")
    assert result.status == "complete", result.reason
    assert rig.board_was_expired and not fake.board_state("q8_usb").expired


def test_an_error_during_cleanup_fails_the_run(fake, tmp_path):
    fake.failures["task_stop"] = 105
    result, cols, meta, rig = fly(tmp_path)
    card = fake.last_card
    assert result.status == "error" and result.fault_kind == "shutdown"
    assert result.reason.startswith("shutdown failed: task_stop: ")
    assert "(Quanser error 105)" in result.reason
    # the other steps were still taken
    assert [e for _, e in card.events][-4:] == ["task_stop failed", "task_delete",
                                                  "watchdog_stop", "close"]
    assert card.motor_voltages == (0.0, 0.0) and card.digital_writes[-1][2] == (0,) * 4
    assert meta["status"] == "error" and meta["result"]["reason"] == result.reason
    assert meta["rig"]["shutdown_errors"] == [result.reason[len("shutdown failed: "):]]
    assert meta["rows"] == len(cols["t"]) == result.samples + 1


def test_an_error_during_cleanup_never_hides_the_fault(fake, tmp_path):
    fake.failures["watchdog_stop"] = 596
    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, _nan))
    assert result.status == "fault" and result.fault_kind == "nonfinite"
    assert result.reason.startswith("non-finite motor command")
    assert "(then during shutdown: watchdog_stop: " in result.reason
    card = fake.last_card
    assert card.motor_voltages == (0.0, 0.0) and not card.is_valid()
    assert meta["result"]["reason"] == result.reason


def test_without_watchdog_clear_a_board_left_expired_aborts_the_start_up(fake, tmp_path):
    # Why the start-up clears: a board that cannot clear (599, ignored as QUARC does) and
    # was left expired refuses every output, and the first reload reports the expiry.
    fake.board_state("q8_usb", "0").expired = True
    fake.failures["watchdog_clear"] = 599
    result, cols, meta, rig = fly(tmp_path)
    card = fake.last_card
    assert result.status == "error" and "watchdog expired" in result.reason
    assert result.samples == 0 and meta["rows"] == len(cols["t"]) == 0
    assert card.analog_writes == [] and card.digital_writes == [] and card.refused_writes
    assert card.motor_voltages == (0.0, 0.0) and not card.is_valid()


# -- the supervisor's faults (heli_lib.rig.supervisor) ---------------------------------------
def _weak_motors(factor):
    """The default parameters with motors ``factor`` times weaker (K_f / factor)."""
    import dataclasses

    from heli_lib import Parameters

    p = Parameters.default()
    return p.replace(actuator=dataclasses.replace(p.actuator, K_f=p.actuator.K_f / factor))


def _config(**supervisor):
    import tomllib
    from importlib import resources

    from heli_lib.rig import RigConfig

    text = resources.files("heli_lib.rig").joinpath("q8_usb_example.toml").read_text()
    data = tomllib.loads(text)
    data["supervisor"].update(supervisor)
    return RigConfig.from_dict(data, source="rig.toml")


def check_soft_landing(cols, result, fault_kind):
    """After a supervisor's soft-landing fault: the landing path was flown from where the
    body was down to just above the table, then the voltages ramped to 0 V."""
    from heli_lib.actuator import RAMP, SLEW
    from heli_lib.rig import RigConfig
    from heli_lib.rig.plan import LAND_MARGIN, LAND_RAMPDOWN, PHASES

    T = RigConfig.example().supervisor.soft_landing_time
    soft = cols["phase"] == PHASES.index("soft_landing")
    n = int(soft.sum())
    assert n == pytest.approx((T + LAND_RAMPDOWN) / DT, abs=1), n
    k0 = int(np.argmax(soft))                 # first sample of the landing
    t0 = cols["t"][k0 - 1]                    # the sample that saw the fault
    assert result.fault_kind == fault_kind
    assert result.t_end == pytest.approx(t0 + T + LAND_RAMPDOWN, abs=DT)
    # the reference: from the elevation at the fault down to 2 deg above the table
    rest = math.radians(27.5)
    assert cols["q2_ref"][k0] == pytest.approx(cols["q2"][k0 - 1], abs=math.radians(0.5))
    descent = soft & (cols["t"] <= t0 + T)
    assert cols["q2_ref"][descent][-1] == pytest.approx(rest - LAND_MARGIN, abs=1e-9)
    assert cols["q2_ref"][-1] == pytest.approx(rest - LAND_MARGIN, abs=1e-9)   # the 0 V row
    assert np.all(cols["q1_ref"][soft] == cols["q1"][k0 - 1])         # travel held
    # then the ramp: the ramp's share of the command where the slew limit left it alone,
    # and the RAMP bit on every ramp sample
    bits = cols["limited"].astype(int)
    ramp = soft & (cols["t"] > t0 + T)
    assert not np.any(bits[descent] & RAMP) and np.all(bits[ramp][1:] & RAMP)   # 1st: scale 1
    free = ramp & ~(bits & SLEW).astype(bool)
    share = np.clip((t0 + T + LAND_RAMPDOWN - cols["t"][free]) / LAND_RAMPDOWN, 0.0, 1.0)
    assert free.sum() > 0.5 * ramp.sum()
    for V in ("V_b", "V_f"):
        np.testing.assert_allclose(cols[V][free], share * cols[V + "_cmd"][free], rtol=1e-7,
                                   atol=1e-9)
    return t0


def test_a_rig_that_cannot_lift_did_not_take_off(fake, tmp_path):
    # the true plant's motors are 12 times weaker than the controller believes: even 24 V
    # cannot lift the body off the table
    from heli_lib.rig import RigConfig
    from heli_lib.rig.sim_rig import stand_plant

    weak = _weak_motors(12.0)
    fake.plant_factory = lambda: stand_plant(weak)
    result, cols, meta, rig = fly(tmp_path)
    check_shutdown(fake, result, cols, meta, "fault")
    sup = RigConfig.example().supervisor
    assert result.fault_kind == "takeoff" and result.reason.startswith("did not take off")
    assert "V_b = 24.00 V" in result.reason and "elevation is 27.50 deg" in result.reason
    # 0 V at once: liftoff_time after the plan's elevation left the rest by liftoff_deg
    rest = math.radians(27.5)
    left = cols["t"][np.argmax(np.abs(cols["q2_ref"] - rest) > sup.liftoff_angle)]
    assert result.t_end == pytest.approx(left + sup.liftoff_time, abs=1.5 * DT)
    assert result.t_end < 5.0                                   # within the take-off ramp
    assert np.all(np.abs(cols["q2"] - rest) < sup.liftoff_angle)  # it never left the table


def test_a_too_heavy_true_plant_on_the_sim_rig(tmp_path):
    # the simulated rig's true body is 5 kg, the controller's the default 1.15 kg: the
    # plan check (on the controller's parameters) passes, the take-off fails
    from test_rig_sim import heavy_params

    from heli_lib.rig import connect
    from heli_lib.rig.experiment import run_experiment
    from heli_lib.runlog import read_run

    rig = connect("sim", speedup=math.inf, params=heavy_params(5.0))
    result, path = run_experiment(rig, "elevation", duration=2.0, out=tmp_path / "run.csv",
                                  takeoff_time=5.0)
    cols, meta = read_run(path)
    assert result.status == "fault" and "did not take off" in result.reason
    assert result.t_end < 4.0 and rig.last_voltages == (0.0, 0.0) and rig.closed
    assert meta["status"] == "fault" and meta["rows"] == len(cols["t"]) == result.samples + 1
    # the sidecar keeps both: the true plant's parameters and the controller's
    assert meta["rig"]["plant_parameters"]["values"]["m3"] == pytest.approx(5.0)
    assert meta["parameters"]["values"]["m3"] == pytest.approx(1.15)
    # the plan check saw the controller's parameters: hover near q2 = 0 needs 4.07 V
    from heli_lib import Parameters
    from heli_lib.sim.plant import FullPlant

    pf = meta["plan_check"]
    assert abs(pf["hover_elevation_deg"]) < 0.01
    hover = FullPlant(Parameters.default()).hover_voltages(
        (0.0, math.radians(pf["hover_elevation_deg"]), 0.0))
    assert pf["hover_voltage"] == pytest.approx(max(hover), rel=1e-9)
    assert pf["hover_voltage"] == pytest.approx(4.072, abs=1e-3)


def test_prolonged_saturation_lands_softly(fake, tmp_path):
    # motors 6.2 times weaker than believed: the body lifts off but cannot climb to hover,
    # the voltage limit holds; with a wide tracking envelope the saturation check ends it
    from heli_lib.rig.plan import PHASES
    from heli_lib.rig.sim_rig import stand_plant

    fake.plant_factory = lambda: stand_plant(_weak_motors(6.2))
    cfg = _config(elevation_error_deg=60.0)
    result, cols, meta, rig = fly(tmp_path, config=cfg)
    check_shutdown(fake, result, cols, meta, "fault")
    t0 = check_soft_landing(cols, result, "saturation")
    assert "voltage limit held for more than 1 s" in result.reason
    # the command was at the limit for the whole second before the fault
    held = (cols["t"] > t0 - cfg.supervisor.saturation_time) & (cols["t"] <= t0)
    assert np.all(np.abs(cols["V_b_cmd"][held]) == 24.0)
    assert meta["result"]["fault_kind"] == "saturation"
    # soft: from about 23 deg above the table down onto it at at most 15 deg/s (a fall from
    # there would hit it at several times that), the motors never reversed
    soft = cols["phase"] == PHASES.index("soft_landing")
    assert cols["q2"][np.argmax(soft) - 1] < math.radians(10.0)
    near = soft & (cols["q2"] > math.radians(26.5))
    assert near.any() and np.degrees(np.abs(cols["dq2"][near])).max() < 15.0
    assert cols["V_b"][soft].min() >= 0.0 and cols["V_f"][soft].min() >= 0.0


def test_a_tracking_error_beyond_the_envelope_lands_softly(fake, tmp_path):
    # from T_FAULT the controller is cut off and each motor gives a constant 0.34 N, 70 % of
    # hover: the body sinks below its path
    from heli_lib.rig import RigConfig

    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, lambda t, F: (0.34, 0.34),
                                                             use_inner=False))
    check_shutdown(fake, result, cols, meta, "fault")
    t0 = check_soft_landing(cols, result, "tracking")
    assert "elevation tracking error" in result.reason
    lim = RigConfig.example().supervisor.elevation_error
    k = int(np.argmax(cols["t"] >= t0))
    assert abs(cols["q2"][k] - cols["q2_ref"][k]) > lim            # the sample that saw it
    assert np.all(np.abs(cols["q2"][:k] - cols["q2_ref"][:k]) <= lim)
    assert cols["q2"][-1] > math.radians(20.0)                      # down near the table


def test_a_wrong_sign_in_the_rig_file_on_the_sim_rig(tmp_path, capsys):
    # the elevation encoder's sign flipped: the body rises, the rig file makes it read as
    # sinking below the table; the envelope cuts the motors at once
    from heli_lib.cli import main
    from heli_lib.rig.config import RigConfig
    from heli_lib.runlog import read_run

    example = (Path(__file__).resolve().parents[1] / "heli_lib" / "rig" / "q8_usb_example.toml")
    text = example.read_text()
    line = "sign = -1                  # q2 = -elevation"
    assert text.count(line) == 1
    bad = tmp_path / "flipped.toml"
    bad.write_text(text.replace(line, "sign = 1"))
    assert RigConfig.from_toml(bad).encoder("elevation").sign == 1
    out = tmp_path / "run.csv"
    rc = main(["run", "--rig", "sim", "--config", str(bad), "--scenario", "elevation",
               "--duration", "2", "--speedup", "inf", "--quiet", "--out", str(out)])
    printed = capsys.readouterr().out
    assert rc == 1 and "fault" in printed
    cols, meta = read_run(out)
    assert meta["status"] == "fault" and meta["result"]["fault_kind"] == "envelope"
    assert "elevation q2" in meta["result"]["reason"]
    assert meta["rows"] == len(cols["t"]) == meta["result"]["samples"] + 1
    # 0 V at once: the failing sample is the last one flown, answered by 0 V
    assert cols["V_b"][-1] == cols["V_f"][-1] == 0.0 and cols["V_b"][-2] > 0.0
    # what the controller saw: the body "below the table" (q2 beyond 30 deg) while it rose
    assert cols["q2"][-1] > math.radians(30.0)
    assert cols["t"][-1] < 3.0                                  # early in the take-off


@pytest.mark.parametrize("kind", ["sim", "quanser"])
def test_a_too_heavy_parameter_file_is_refused_before_flight(fake, tmp_path, capsys, kind):
    import tomli_w
    from test_rig_sim import heavy_data, heavy_params

    from heli_lib.cli import main
    from heli_lib.sim.plant import FullPlant

    params = tmp_path / "heavy.toml"
    params.write_text(tomli_w.dumps(heavy_data(5.0)))
    out = tmp_path / "run.csv"
    example = Path(__file__).resolve().parents[1] / "heli_lib" / "rig" / "q8_usb_example.toml"
    rc = main(["run", "--rig", kind, "--config", str(example), "--params", str(params),
               "--scenario", "elevation", "--speedup", "inf", "--yes", "--quiet",
               "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 2, err
    # the hover voltage it would need, at the elevation where the plan needs the most
    import re

    m = re.search(r"plan check: the plan needs ([0-9.]+) V per motor to hover at elevation "
                  r"(-?[0-9.]+) deg", err)
    assert m, err
    volts, elev = float(m.group(1)), math.radians(float(m.group(2)))
    plant = FullPlant(heavy_params(5.0))
    assert volts == pytest.approx(max(plant.hover_voltages((0.0, elev, 0.0))), abs=0.05)
    for q2 in (27.5, 0.0, -15.0):       # rest, hover, the preset's top: none needs more
        assert max(plant.hover_voltages((0.0, math.radians(q2), 0.0))) <= volts + 0.05
    assert volts > 100.0 and "voltage limit 24 V" in err and str(params) in err
    assert not out.exists() and fake.cards == []          # no log, no board opened


def test_an_exception_during_a_soft_landing_cuts_at_once_and_keeps_both_reasons(fake, tmp_path):
    def sink_then_fail(t, F):
        if t >= T_FAULT + 2.5:                  # inside the soft landing (from 6.84 s)
            raise RuntimeError("boom")
        return 0.34, 0.34

    result, cols, meta, rig = fly(tmp_path, lambda c: Faulty(c, T_FAULT, sink_then_fail,
                                                             use_inner=False))
    check_shutdown(fake, result, cols, meta, "error")
    assert result.t_end == pytest.approx(T_FAULT + 2.5)
    assert "elevation tracking error" in result.reason
    assert result.reason.endswith("during the soft landing: RuntimeError: boom")
    from heli_lib.rig.plan import PHASES

    assert (cols["phase"] == PHASES.index("soft_landing")).sum() > 100
