"""The actuator: thrust per volt, the voltage limit, the amplifier and the DAC, in one place.

The motors are driven through a DAC (``±dac_limit`` V) and an amplifier of gain
``amplifier_gain``; the motor voltage is never allowed beyond ``±voltage_limit`` and each
motor turns a voltage into a thrust ``F = K_f V`` (motor dynamics neglected). These four
numbers are one schema, :data:`LIMIT_KEYS` plus ``K_f``: the parameter file's
``[actuator]`` table holds all four (the model of the drive), the rig file's ``[motors]``
table the three of the hardware, under the same names and checked by the same reader
(:func:`read_limits`). On a rig the rig file's hardware numbers replace the parameter
file's (:meth:`Actuator.on_rig`).

Everything that turns thrusts into voltages or clips a voltage asks an :class:`Actuator`:
controllers (:meth:`Actuator.command` returns a :class:`Command`), the plants
(:meth:`Actuator.thrusts`), the safety layer (its limit) and the Quanser backend
(:meth:`Actuator.to_dac`).

Examples
--------
>>> act = Actuator(K_f=0.1188, voltage_limit=24.0, amplifier_gain=3.0, dac_limit=10.0)
>>> cmd = act.command(0.5, 0.5)
>>> round(cmd.V_b, 6), cmd.F_b, cmd.limited
(4.208754, 0.5, 0)
>>> cmd = act.command(3.0, 0.5)                  # 25.25 V asked of the back motor
>>> cmd.V_b, round(cmd.F_b, 4), limits_text(cmd.limited)
(24.0, 2.8512, 'voltage')
>>> act.to_dac(24.0, -3.0)
(8.0, -1.0)
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Callable, Mapping, NamedTuple, NoReturn

__all__ = ["Actuator", "Command", "dac_volts", "LIMIT_KEYS", "VOLTAGE", "SLEW", "RAMP", "LIMIT_NAMES",
           "limits_text", "read_limits"]

#: The hardware keys shared by the parameter file's ``[actuator]`` and the rig file's ``[motors]``.
LIMIT_KEYS = ("voltage_limit", "amplifier_gain", "dac_limit")

#: Bits of :attr:`Command.limited` and of the run log's ``limited`` column: what limited a
#: sample's voltages. ``VOLTAGE``: the actuator's voltage limit (the controller asked for
#: more); ``SLEW``: the safety layer's slew-rate limit; ``RAMP``: a ramp of the output (the
#: plan's ramp-down or a soft landing).
VOLTAGE, SLEW, RAMP = 1, 2, 4
LIMIT_NAMES = {VOLTAGE: "voltage", SLEW: "slew", RAMP: "ramp"}


def limits_text(bits: int) -> str:
    """The names of the limits in ``bits``, joined by ``+`` (empty for none).

    >>> limits_text(VOLTAGE | RAMP), limits_text(0)
    ('voltage+ramp', '')
    """
    return "+".join(name for bit, name in LIMIT_NAMES.items() if int(bits) & bit)


class Command(NamedTuple):
    """What a controller commands for one sample.

    ``V_b``, ``V_f`` are the motor voltages (V), already within the actuator's voltage
    limit; ``F_b``, ``F_f`` the thrusts they give, ``K_f V`` (N); ``limited`` the bits of
    what limited them (:data:`VOLTAGE` when the law asked for more than the limit).
    """

    F_b: float
    F_f: float
    V_b: float
    V_f: float
    limited: int = 0


@dataclass(frozen=True)
class Actuator:
    """Thrust constant and limits of the two motors and their amplifier.

    Parameters
    ----------
    K_f : float
        Thrust per motor volt, N/V.
    voltage_limit : float
        Largest motor voltage magnitude ever applied, V.
    amplifier_gain : float
        Motor volts per DAC volt.
    dac_limit : float
        The DAC's output range, ±V.
    """

    K_f: float
    voltage_limit: float
    amplifier_gain: float
    dac_limit: float

    def __post_init__(self):
        for k in ("K_f",) + LIMIT_KEYS:
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"Actuator: {k} must be a positive number, got {v!r}")
        if self.voltage_limit > self.amplifier_gain * self.dac_limit + 1e-12:
            raise ValueError(f"Actuator: voltage_limit {self.voltage_limit} V exceeds what the "
                             f"amplifier can give (amplifier_gain * dac_limit = "
                             f"{self.amplifier_gain * self.dac_limit} V)")

    # -- thrusts to voltages (controllers) --------------------------------------------------
    def command(self, F_b: float, F_f: float) -> Command:
        """The command for thrusts ``F_b``, ``F_f`` (N): voltages ``F / K_f`` within the limit.

        A NaN thrust stays NaN (the safety layer refuses it by name).
        """
        kf, vm = self.K_f, self.voltage_limit
        V_b = F_b / kf
        V_f = F_f / kf
        if abs(V_b) > vm or abs(V_f) > vm:
            V_b = vm if V_b > vm else (-vm if V_b < -vm else V_b)
            V_f = vm if V_f > vm else (-vm if V_f < -vm else V_f)
            return Command(kf * V_b, kf * V_f, V_b, V_f, VOLTAGE)
        return Command(kf * V_b, kf * V_f, V_b, V_f, 0)

    def command_array(self, F_b, F_f) -> Command:
        """:meth:`command` elementwise on arrays of thrusts (N runs at once)."""
        import numpy as np

        kf, vm = self.K_f, self.voltage_limit
        V = np.stack([np.asarray(F_b, float), np.asarray(F_f, float)]) / kf
        limited = np.where((np.abs(V) > vm).any(axis=0), VOLTAGE, 0)
        V = np.clip(V, -vm, vm)
        return Command(kf * V[0], kf * V[1], V[0], V[1], limited)

    def clip_array(self, V):
        """:meth:`clip` elementwise on an array of voltages (NaN becomes 0 V)."""
        import numpy as np

        vm = self.voltage_limit
        return np.clip(np.nan_to_num(np.asarray(V, float), nan=0.0), -vm, vm)

    # -- voltages to thrusts (plants) -------------------------------------------------------
    def clip(self, V_b: float, V_f: float) -> tuple[float, float]:
        """Voltages within ``±voltage_limit``; NaN becomes 0 V (the motor is off)."""
        vm = self.voltage_limit
        a, b = float(V_b), float(V_f)   # numpy scalars would slow every operation down
        a = 0.0 if a != a else (vm if a > vm else (-vm if a < -vm else a))
        b = 0.0 if b != b else (vm if b > vm else (-vm if b < -vm else b))
        return a, b

    def thrusts(self, V_b: float, V_f: float) -> tuple[float, float]:
        """Thrusts (N) of motor voltages after :meth:`clip`."""
        a, b = self.clip(V_b, V_f)
        return self.K_f * a, self.K_f * b

    # -- voltages to the board (Quanser backend) --------------------------------------------
    def to_dac(self, V_b: float, V_f: float) -> tuple[float, float]:
        """DAC volts for motor volts (:func:`dac_volts`)."""
        g, d = self.amplifier_gain, self.dac_limit
        return dac_volts(V_b, g, d), dac_volts(V_f, g, d)

    # -- the rig's hardware -----------------------------------------------------------------
    def on_rig(self, motors) -> "Actuator":
        """This actuator's K_f with the hardware limits of a rig file's ``motors`` table
        (:class:`heli_lib.rig.config.MotorConfig`), which govern on that rig."""
        return Actuator(self.K_f, *(float(getattr(motors, k)) for k in LIMIT_KEYS))

    def hover_voltage(self, thrust: float) -> float:
        """Voltage per motor that gives ``thrust`` (N) shared by both motors."""
        return 0.5 * thrust / self.K_f

    def to_dict(self) -> dict:
        return asdict(self)


def dac_volts(V: float, amplifier_gain: float, dac_limit: float) -> float:
    """The DAC voltage for a motor voltage ``V``: divided by the amplifier gain, within
    ``±dac_limit`` (the one place of this conversion: the Quanser backend and the rig
    file's :meth:`~heli_lib.rig.config.RigConfig.motor_to_dac` use it).

    >>> dac_volts(24.0, 3.0, 10.0), dac_volts(-40.0, 3.0, 10.0)
    (8.0, -10.0)
    """
    v = V / amplifier_gain
    return dac_limit if v > dac_limit else (-dac_limit if v < -dac_limit else v)


def read_limits(table: Mapping[str, Any], section: str,
                number: Callable[[Any, str], float],
                fail: Callable[[str, str], NoReturn]) -> dict[str, float]:
    """The hardware limits :data:`LIMIT_KEYS` of ``table`` (a parsed TOML table), checked.

    ``number(value, key)`` turns a value into a finite float (or fails), ``fail(key,
    problem)`` raises the caller's error; keys are reported as ``section.key``. Each limit
    must be positive and ``voltage_limit`` within ``amplifier_gain * dac_limit``.
    """
    out = {}
    for k in LIMIT_KEYS:
        key = f"{section}.{k}"
        if k not in table:
            fail(key, "missing key")
        v = number(table[k], key)
        if v <= 0:
            fail(key, f"must be positive, got {v!r}")
        out[k] = v
    if out["voltage_limit"] > out["amplifier_gain"] * out["dac_limit"] + 1e-12:
        fail(f"{section}.voltage_limit", f"{out['voltage_limit']} V exceeds what the amplifier "
             f"can give (amplifier_gain * dac_limit = "
             f"{out['amplifier_gain'] * out['dac_limit']} V)")
    return out
