"""Exercises of chapter 11, the lab rig: encoder counts, safe voltages, DAC channels, a run log."""
from __future__ import annotations

import numpy as np

from .compare import Mistake, Spec
from .registry import exercise

CH = "11_lab_rig"

COUNTS = (-2048, 512, 100)
"""Encoder counts in model order (travel, elevation, pitch) for the conversion exercise."""
LAST_VOLTS = (23.95, 5.0)        # (V_b, V_f) applied in the previous sample
COMMAND_VOLTS = (30.0, -5.0)     # (V_b, V_f) the controller asks for now
SAMPLE_TIME = 1e-3
MOTOR_VOLTS = (33.0, -6.0)       # (V_b, V_f) for the DAC exercise: V_b is beyond the DAC range


def _config():
    from heli_lib.rig import RigConfig

    return RigConfig.example()


def log_rows() -> np.ndarray:
    """The rows of the short run log of the log exercise (columns ``BASE_COLUMNS``)."""
    t = np.arange(0.0, 0.5 + 1e-12, 0.01)
    q = np.stack([0.3 * t, 0.2 - 0.4 * t ** 2, 0.1 * np.sin(4 * t)])
    dq = np.stack([0.3 + 0 * t, -0.8 * t, 0.4 * np.cos(4 * t)])
    ref = np.stack([0.3 * t, 0 * t])
    F = np.stack([0.5 + 0.1 * t, 0.45 + 0 * t])
    V = F / 0.1188
    return np.vstack([t, q, dq, ref, F, V]).T


@exercise("lab_rig.counts_to_angles", CH, "From encoder counts to model angles", kind="numeric")
def _counts() -> Spec:
    cfg = _config()
    q = cfg.counts_to_angles(COUNTS)
    c = np.asarray(COUNTS, dtype=float)
    enc = cfg.encoders
    quanser_gain = np.array([e.quanser_sign * 2 * np.pi / e.counts_per_rev for e in enc])
    return Spec(q, kind="numeric", rtol=1e-12, what="angles", mistakes=[
        Mistake("no offset", q - cfg.rest_angles,
                "the encoders are zeroed at rest, where q2 = 27.5°: add the offset of each axis."),
        Mistake("Quanser angles", cfg.rest_angles + quanser_gain * c,
                "those are Quanser's angles; the model's are their negatives (sign = -1 in the "
                "rig file: q = -Quanser's travel, elevation, pitch)."),
    ])


@exercise("lab_rig.safe_voltages", CH, "What the safety layer lets through", kind="numeric")
def _safe() -> Spec:
    from heli_lib.rig.safety import Safety

    cfg = _config()
    s = Safety(cfg, SAMPLE_TIME)
    s.last_v = LAST_VOLTS
    out = np.array(s.limit(*COMMAND_VOLTS))
    lim, dv = cfg.motors.voltage_limit, cfg.safety.slew_rate * SAMPLE_TIME
    last, cmd = np.array(LAST_VOLTS), np.array(COMMAND_VOLTS)
    return Spec(out, kind="numeric", rtol=1e-12, what="voltages", mistakes=[
        Mistake("no voltage limit", np.clip(cmd, last - dv, last + dv),
                "clip to the voltage limit ±24 V as well as the slew rate."),
        Mistake("no slew", np.clip(cmd, -lim, lim),
                "the slew-rate limit lets a voltage change by at most slew_rate × dt per sample."),
    ])


@exercise("lab_rig.dac_command", CH, "The DAC outputs in channel order", kind="numeric")
def _dac() -> Spec:
    cfg = _config()
    dac = cfg.motor_to_dac(MOTOR_VOLTS)          # in the model's (back, front) order
    out = np.zeros(2)
    out[cfg.analog_channels] = dac
    unclipped = np.zeros(2)
    unclipped[cfg.analog_channels] = np.asarray(MOTOR_VOLTS) / cfg.motors.amplifier_gain
    return Spec(out, kind="numeric", rtol=1e-12, what="DAC volts", mistakes=[
        Mistake("model order", dac, "the front motor is on analog channel 0, the back motor on "
                "channel 1: order the outputs by channel, not as (V_b, V_f)."),
        Mistake("no amplifier", out * cfg.motors.amplifier_gain,
                "the DAC drives an amplifier of gain 3: divide the motor voltage by it."),
        Mistake("no DAC clip", unclipped, "the board's analog outputs cannot exceed "
                "±cfg.motors.dac_limit: clip each DAC voltage to that range."),
    ])


@exercise("lab_rig.energy_column", CH, "A derived column of a run log: the energy", kind="numeric")
def _energy() -> Spec:
    from heli_lib import HelicopterModel, Parameters

    m = HelicopterModel(Parameters.default())
    rows = log_rows()
    q, dq = rows[:, 1:4], rows[:, 4:7]
    E = np.array([m.energy(a, b) for a, b in zip(q, dq)])
    T = np.array([m.kinetic_energy(a, b) for a, b in zip(q, dq)])
    return Spec(E, kind="numeric", rtol=1e-9, what="energy column", mistakes=[
        Mistake("kinetic only", T, "the total energy is T + U: add the potential energy."),
        Mistake("no half", E + T, "T = ½ q'ᵀ D(q) q': keep the ½."),
    ])
