"""The rig configuration file: board, wiring, signs, offsets, limits.

A rig TOML file says which HIL board drives the helicopter, which encoder and analog channels
are wired to which axis and motor, how encoder counts become the model's angles, and which
limits the safety layer enforces. Everything is validated when the file is read, before
anything touches the board, and every error names the file, the key and the problem.

Examples
--------
>>> cfg = RigConfig.example()
>>> cfg.board.type, cfg.encoder("elevation").channel
('q8_usb', 2)
>>> round(float(cfg.counts_to_angles([0, 0, 0])[1]) * 180 / 3.141592653589793, 1)
27.5
>>> RigConfig.from_dict({"board": {"type": "q9_usb"}}, source="rig.toml")
Traceback (most recent call last):
...
heli_lib.rig.config.RigConfigError: rig.toml: board.type: unknown board 'q9_usb'; Quanser's board types: q2_usb, q4, q8, q8_usb, qpid, qpid_e
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..actuator import dac_volts, read_limits
from ..stand import ELEVATION_RANGE_DEG, PITCH_STOP_DEG
from ..tomlfile import finite_number, load_toml

__all__ = [
    "RigConfigError", "BoardType", "BoardConfig", "EncoderConfig", "MotorConfig", "SafetyConfig",
    "SupervisorConfig", "StandConfig", "RigConfig", "AXES", "BOARDS",
]

#: Model axes in the order of q = [q1, q2, q3].
AXES = ("travel", "elevation", "pitch")

@dataclass(frozen=True)
class BoardType:
    """Channels of one Quanser board type (its data sheet), and whether its analog output
    ranges are programmable (``set_analog_output_ranges``)."""

    encoder_inputs: int
    analog_outputs: int
    digital_outputs: int
    analog_output_ranges: bool = True


#: Quanser's card-type strings of the HIL boards heli_lib knows, with their channels. The
#: watchdog set-up needs every analog and digital output of the board, so a board whose
#: counts differ (another firmware, a new model) is described in the rig file with
#: ``board.encoder_inputs``, ``board.analog_outputs`` and ``board.digital_outputs``.
BOARDS = {
    "q2_usb": BoardType(2, 2, 8, analog_output_ranges=False),
    "q4": BoardType(4, 4, 16),
    "q8": BoardType(8, 8, 32),
    "q8_usb": BoardType(8, 8, 8),
    "qpid": BoardType(8, 8, 56),
    "qpid_e": BoardType(8, 8, 56),
}


class RigConfigError(ValueError):
    """A rig configuration is invalid; the message names the file, the key and the problem."""


@dataclass(frozen=True)
class BoardConfig:
    """The HIL board: Quanser card type and identifier, sample rate, watchdog timeout,
    the digital outputs that enable the amplifier, and the board's channel counts."""

    type: str
    identifier: str
    sample_rate: float
    watchdog_timeout: float
    #: digital outputs wired to the amplifier's enable input: driven high only while the
    #: rig flies; tristate (amplifier off) when the watchdog expires
    enable_lines: tuple[int, ...]
    encoder_inputs: int
    analog_outputs: int
    digital_outputs: int

    @property
    def spec(self) -> BoardType:
        """The board type's entry of :data:`BOARDS`."""
        return BOARDS[self.type]


@dataclass(frozen=True)
class EncoderConfig:
    """One encoder: channel and the map from counts to the model angle.

    ``angle = offset + sign * quanser_sign * 2 pi / counts_per_rev * counts`` (rad).
    """

    channel: int
    counts_per_rev: int
    quanser_sign: int
    sign: int
    offset: float  # rad

    @property
    def gain(self) -> float:
        """Model radians per count (sign included)."""
        return self.sign * self.quanser_sign * 2.0 * math.pi / self.counts_per_rev


@dataclass(frozen=True)
class MotorConfig:
    """Analog outputs of the two motors and the amplifier between DAC and motor.

    The limits have the names of :data:`heli_lib.actuator.LIMIT_KEYS` and are read by the
    same :func:`heli_lib.actuator.read_limits` as the parameter file's ``[actuator]``.
    """

    front_channel: int
    back_channel: int
    amplifier_gain: float
    dac_limit: float
    voltage_limit: float


@dataclass(frozen=True)
class SafetyConfig:
    """Limits the safety layer enforces (angles in rad, rates in rad/s, slew in V/s)."""

    elevation_min: float
    elevation_max: float
    pitch_limit: float
    max_rate: float
    slew_rate: float
    max_jump: float
    rest_tolerance: float
    max_overruns: int


@dataclass(frozen=True)
class StandConfig:
    """The mechanical stops of the stand: the optional ``[stand]`` table of a rig file.

    The table under the body is at the rest elevation (``encoders.elevation.offset_deg``);
    the elevation travels ``elevation_range`` from it up to its upper stop, the pitch is
    stopped at ``±pitch_stop`` (rad). The defaults are Quanser's 3-DOF helicopter
    (:mod:`heli_lib.stand`). The
    simulated rig stands on these stops (:meth:`RigConfig.end_stops`).
    """

    elevation_range: float = math.radians(ELEVATION_RANGE_DEG)
    pitch_stop: float = math.radians(PITCH_STOP_DEG)


@dataclass(frozen=True)
class SupervisorConfig:
    """What the flight supervisor (:mod:`heli_lib.rig.supervisor`) tolerates.

    The optional ``[supervisor]`` table of a rig file; angles in rad, times in s.
    """

    #: the body has left the table once its elevation is this far from the rest angle ...
    liftoff_angle: float = math.radians(2.0)
    #: ... which must happen within this time after the plan's elevation has left it so far
    liftoff_time: float = 2.0
    #: the voltage limit may hold this long without a break
    saturation_time: float = 1.0
    #: tracking errors of travel and elevation allowed once airborne
    travel_error: float = math.radians(15.0)
    elevation_error: float = math.radians(8.0)
    #: a soft landing descends from where the body is to just above the table in this time
    #: (then the voltages ramp to 0 V in 1.5 s)
    soft_landing_time: float = 3.0
    #: plan check before flight: the hover voltage along the plan may use at most this share of the limit
    hover_margin: float = 0.8


@dataclass(frozen=True)
class RigConfig:
    """A validated rig configuration (read it with :meth:`from_toml`)."""

    board: BoardConfig
    encoders: tuple[EncoderConfig, EncoderConfig, EncoderConfig]  # travel, elevation, pitch
    motors: MotorConfig
    safety: SafetyConfig
    source: str = "<dict>"
    supervisor: SupervisorConfig = SupervisorConfig()
    stand: StandConfig = StandConfig()

    def end_stops(self):
        """The stand's stops as a plant takes them (:class:`heli_lib.sim.plant.EndStops`):
        the table at the rest elevation, the upper elevation stop, the pitch stops.

        >>> s = RigConfig.example().end_stops()
        >>> [round(math.degrees(x), 1) for x in s.elevation + s.pitch]
        [-36.0, 27.5, -32.0, 32.0]
        """
        from ..sim.plant import EndStops

        rest = float(self.encoders[1].offset)
        p = self.stand.pitch_stop
        return EndStops((rest - self.stand.elevation_range, rest), (-p, p))

    @classmethod
    def from_toml(cls, path: str | Path) -> "RigConfig":
        """Read and validate a rig file; raises :class:`RigConfigError` naming file and key."""
        data = load_toml(path, RigConfigError, "rig file")
        return cls.from_dict(data, source=str(path))

    @classmethod
    def example(cls) -> "RigConfig":
        """The shipped example: a Q8-USB wired as in the model description."""
        text = resources.files("heli_lib.rig").joinpath("q8_usb_example.toml").read_text()
        return cls.from_dict(tomllib.loads(text), source="heli_lib/rig/q8_usb_example.toml")

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<dict>") -> "RigConfig":
        """Validate parsed TOML (see ``q8_usb_example.toml`` for the layout)."""
        return _Reader(source).read(data)

    def encoder(self, axis: str) -> EncoderConfig:
        """The encoder of ``axis`` (one of :data:`AXES`)."""
        return self.encoders[AXES.index(axis)]

    @property
    def encoder_channels(self) -> np.ndarray:
        """Encoder channels in model order (travel, elevation, pitch), as HIL wants them."""
        return np.array([e.channel for e in self.encoders], dtype=np.uint32)

    @property
    def analog_channels(self) -> np.ndarray:
        """Analog output channels in the order (back, front) of the model's (F_b, F_f)."""
        return np.array([self.motors.back_channel, self.motors.front_channel], dtype=np.uint32)

    @property
    def rest_angles(self) -> np.ndarray:
        """Model angles where the encoders are zeroed (the body at rest)."""
        return np.array([e.offset for e in self.encoders])

    def counts_to_angles(self, counts) -> np.ndarray:
        """Encoder counts (model order) to model angles in rad.

        >>> cfg = RigConfig.example()
        >>> np.round(np.degrees(cfg.counts_to_angles([-2048, 512, 0])), 3).tolist()
        [90.0, 72.5, 0.0]
        """
        c = np.asarray(counts, dtype=float)
        gains = np.array([e.gain for e in self.encoders])
        return self.rest_angles + gains * c

    def angles_to_counts(self, q) -> np.ndarray:
        """Model angles to the (rounded) counts the encoders would show."""
        gains = np.array([e.gain for e in self.encoders])
        return np.rint((np.asarray(q, dtype=float) - self.rest_angles) / gains).astype(np.int64)

    def motor_to_dac(self, volts) -> np.ndarray:
        """Motor voltages to DAC volts (divide by the amplifier gain, clip to the DAC range;
        :func:`heli_lib.actuator.dac_volts`)."""
        m = self.motors
        v = np.asarray(volts, dtype=float)
        return np.array([dac_volts(float(x), m.amplifier_gain, m.dac_limit)
                         for x in v.ravel()]).reshape(v.shape)


# -- validation ------------------------------------------------------------------------------
_SECTIONS = {
    "board": {"type", "identifier", "sample_rate", "watchdog_timeout", "enable_lines",
              "encoder_inputs", "analog_outputs", "digital_outputs"},
    "encoders": set(AXES),
    "motors": {"front_channel", "back_channel", "amplifier_gain", "dac_limit", "voltage_limit"},
    "safety": {"elevation_min_deg", "elevation_max_deg", "pitch_limit_deg", "max_rate_deg_s",
               "slew_rate", "max_jump_deg", "rest_tolerance_deg", "max_overruns"},
    "supervisor": {"liftoff_deg", "liftoff_time_s", "saturation_time_s", "travel_error_deg",
                   "elevation_error_deg", "soft_landing_time_s", "hover_margin"},
    "stand": {"elevation_range_deg", "pitch_stop_deg"},
}
_ENCODER_KEYS = {"channel", "counts_per_rev", "quanser_sign", "sign", "offset_deg"}


class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, problem: str):
        raise RigConfigError(f"{self.source}: {key}: {problem}")

    def table(self, data: Mapping, key: str, allowed: set[str]) -> Mapping:
        value = data.get(key.rsplit(".", 1)[-1])
        if value is None:
            self.fail(key, "missing section")
        if not isinstance(value, Mapping):
            self.fail(key, f"expected a table, got {type(value).__name__}")
        unknown = sorted(set(value) - allowed)
        if unknown:
            self.fail(f"{key}.{unknown[0]}", f"unknown key; allowed: {', '.join(sorted(allowed))}")
        return value

    def get(self, table: Mapping, section: str, key: str):
        if key not in table:
            self.fail(f"{section}.{key}", "missing")
        return table[key]

    def number(self, table, section, key, positive=False) -> float:
        value = finite_number(self.get(table, section, key), f"{section}.{key}", self.fail)
        if positive and value <= 0:
            self.fail(f"{section}.{key}", f"must be positive, got {value!r}")
        return float(value)

    def integer(self, table, section, key, minimum=None) -> int:
        value = self.get(table, section, key)
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(f"{section}.{key}", f"expected an integer, got {value!r}")
        if minimum is not None and value < minimum:
            self.fail(f"{section}.{key}", f"must be at least {minimum}, got {value}")
        return value

    def sign(self, table, section, key) -> int:
        value = self.get(table, section, key)
        if isinstance(value, bool) or value not in (1, -1):
            self.fail(f"{section}.{key}", f"must be +1 or -1, got {value!r}")
        return int(value)

    def read(self, data: Mapping[str, Any]) -> RigConfig:
        if not isinstance(data, Mapping):
            self.fail("<top>", "expected a table")
        unknown = sorted(set(data) - set(_SECTIONS))
        if unknown:
            self.fail(unknown[0], f"unknown section; allowed: {', '.join(sorted(_SECTIONS))}")
        if isinstance(data.get("board"), Mapping) and "watchdog_digital_channels" in data["board"]:
            self.fail("board.watchdog_digital_channels", "no longer used: every digital output "
                      "goes tristate on watchdog expiry (the Q8 series accepts all or none); "
                      "list the amplifier's enable lines in board.enable_lines instead")
        board = self.read_board(self.table(data, "board", _SECTIONS["board"]))
        n_enc, n_ao = board.encoder_inputs, board.analog_outputs
        enc_table = self.table(data, "encoders", _SECTIONS["encoders"])
        encoders = tuple(self.read_encoder(enc_table, axis, n_enc) for axis in AXES)
        seen: dict[int, str] = {}
        for axis, e in zip(AXES, encoders):
            if e.channel in seen:
                self.fail(f"encoders.{axis}.channel", f"channel {e.channel} is used by two axes "
                          f"({seen[e.channel]} and {axis})")
            seen[e.channel] = axis
        motors = self.read_motors(self.table(data, "motors", _SECTIONS["motors"]), n_ao)
        safety = self.read_safety(self.table(data, "safety", _SECTIONS["safety"]), encoders,
                                  board.sample_rate)
        sup = self.read_supervisor(self.table(data, "supervisor", _SECTIONS["supervisor"])
                                   if "supervisor" in data else {})
        stand = self.read_stand(self.table(data, "stand", _SECTIONS["stand"])
                                if "stand" in data else {}, safety)
        return RigConfig(board, encoders, motors, safety, self.source, sup,  # type: ignore[arg-type]
                         stand)

    def read_stand(self, t, safety: SafetyConfig) -> StandConfig:
        d = StandConfig()
        rng = math.radians(self.number(t, "stand", "elevation_range_deg", positive=True)) \
            if "elevation_range_deg" in t else d.elevation_range
        pitch = math.radians(self.number(t, "stand", "pitch_stop_deg", positive=True)) \
            if "pitch_stop_deg" in t else d.pitch_stop
        if not rng < math.pi:
            self.fail("stand.elevation_range_deg", f"must be below 180, got {math.degrees(rng)}")
        if not safety.pitch_limit < pitch < math.pi / 2:
            self.fail("stand.pitch_stop_deg", f"must lie between safety.pitch_limit_deg "
                      f"({math.degrees(safety.pitch_limit):g}) and 90, got {math.degrees(pitch)}")
        return StandConfig(rng, pitch)

    def read_supervisor(self, t) -> SupervisorConfig:
        d = SupervisorConfig()
        s = "supervisor"

        def get(key, default, convert=lambda x: x, hi=None):
            if key not in t:
                return default
            v = self.number(t, s, key, positive=True)
            if hi is not None and v > hi:
                self.fail(f"{s}.{key}", f"must be at most {hi}, got {v}")
            return convert(v)

        return SupervisorConfig(
            liftoff_angle=get("liftoff_deg", d.liftoff_angle, math.radians, 20.0),
            liftoff_time=get("liftoff_time_s", d.liftoff_time, hi=30.0),
            saturation_time=get("saturation_time_s", d.saturation_time, hi=30.0),
            travel_error=get("travel_error_deg", d.travel_error, math.radians, 180.0),
            elevation_error=get("elevation_error_deg", d.elevation_error, math.radians, 60.0),
            soft_landing_time=get("soft_landing_time_s", d.soft_landing_time, hi=30.0),
            hover_margin=get("hover_margin", d.hover_margin, hi=1.0))

    def read_board(self, t) -> BoardConfig:
        kind = self.get(t, "board", "type")
        if kind not in BOARDS:
            self.fail("board.type", f"unknown board {kind!r}; Quanser's board types: "
                      f"{', '.join(sorted(BOARDS))}")
        ident = self.get(t, "board", "identifier")
        if not isinstance(ident, (str, int)) or isinstance(ident, bool):
            self.fail("board.identifier", f"expected a string like \"0\", got {ident!r}")
        rate = self.number(t, "board", "sample_rate", positive=True)
        timeout = self.number(t, "board", "watchdog_timeout", positive=True)
        if timeout < 2.0 / rate:
            self.fail("board.watchdog_timeout",
                      f"{timeout} s is shorter than two sample periods ({2.0 / rate} s)")
        if timeout > 1.0:
            self.fail("board.watchdog_timeout",
                      f"{timeout} s is too long to protect the rig (max 1 s)")
        spec = BOARDS[kind]
        counts = {}
        for key in ("encoder_inputs", "analog_outputs", "digital_outputs"):
            counts[key] = (self.integer(t, "board", key, minimum=1) if key in t
                           else getattr(spec, key))
        if "enable_lines" not in t:
            self.fail("board.enable_lines", "missing: list the digital outputs wired to the "
                      "amplifier's enable input ([0, 1, 2, 3] for Quanser's amplifier on a "
                      "Q8-USB), or [] for an amplifier without one")
        lines = t["enable_lines"]
        n_do = counts["digital_outputs"]
        if not isinstance(lines, list) or not all(
                isinstance(c, int) and not isinstance(c, bool) for c in lines):
            self.fail("board.enable_lines",
                      f"expected a list of digital output numbers, got {lines!r}")
        bad = [c for c in lines if not 0 <= c < n_do]
        if bad:
            self.fail("board.enable_lines", f"digital output {bad[0]} does not exist on this "
                      f"board (outputs 0..{n_do - 1})")
        if len(set(lines)) != len(lines):
            self.fail("board.enable_lines", f"repeated line in {lines!r}")
        return BoardConfig(kind, str(ident), rate, timeout, tuple(lines), **counts)

    def read_encoder(self, enc_table, axis: str, n_channels: int) -> EncoderConfig:
        section = f"encoders.{axis}"
        t = self.table(enc_table, section, _ENCODER_KEYS)
        channel = self.integer(t, section, "channel", minimum=0)
        if channel >= n_channels:
            self.fail(f"{section}.channel", f"channel {channel} does not exist on this board "
                      f"(encoder channels 0..{n_channels - 1})")
        cpr = self.integer(t, section, "counts_per_rev", minimum=4)
        qs = self.sign(t, section, "quanser_sign")
        s = self.sign(t, section, "sign")
        offset = self.number(t, section, "offset_deg")
        if abs(offset) > 180:
            self.fail(f"{section}.offset_deg", f"must lie in [-180, 180], got {offset}")
        return EncoderConfig(channel, cpr, qs, s, math.radians(offset))

    def read_motors(self, t, n_channels: int) -> MotorConfig:
        chans = []
        for key in ("front_channel", "back_channel"):
            c = self.integer(t, "motors", key, minimum=0)
            if c >= n_channels:
                self.fail(f"motors.{key}", f"analog output {c} does not exist on this board "
                          f"(outputs 0..{n_channels - 1})")
            chans.append(c)
        if chans[0] == chans[1]:
            self.fail("motors.back_channel", f"front and back motor share analog output {chans[0]}")
        lim = read_limits(t, "motors", lambda v, key: finite_number(v, key, self.fail), self.fail)
        return MotorConfig(chans[0], chans[1], lim["amplifier_gain"], lim["dac_limit"],
                           lim["voltage_limit"])

    def read_safety(self, t, encoders, rate: float) -> SafetyConfig:
        s = "safety"
        lo = self.number(t, s, "elevation_min_deg")
        hi = self.number(t, s, "elevation_max_deg")
        if not -90 < lo < hi < 90:
            self.fail(f"{s}.elevation_min_deg",
                      f"need -90 < elevation_min_deg < elevation_max_deg < 90, got {lo}, {hi}")
        rest = [math.degrees(e.offset) for e in encoders]
        if not lo < rest[1] < hi:
            self.fail(f"{s}.elevation_max_deg", f"the rest elevation {rest[1]} deg "
                      f"(encoders.elevation.offset_deg) lies outside [{lo}, {hi}]")
        pitch = self.number(t, s, "pitch_limit_deg", positive=True)
        if pitch >= 90:
            self.fail(f"{s}.pitch_limit_deg",
                      f"must be below 90 (cos q3 = 0 is singular), got {pitch}")
        if abs(rest[2]) >= pitch:
            self.fail(f"{s}.pitch_limit_deg",
                      f"the rest pitch {rest[2]} deg lies outside +-{pitch} deg")
        rate_lim = self.number(t, s, "max_rate_deg_s", positive=True)
        slew = self.number(t, s, "slew_rate", positive=True)
        jump = self.number(t, s, "max_jump_deg", positive=True)
        # A jump threshold below the encoder resolution would flag every count.
        resolution = max(360.0 / e.counts_per_rev for e in encoders)
        if jump <= 2 * resolution:
            self.fail(f"{s}.max_jump_deg", f"{jump} deg is within two counts ({resolution:.3f} deg "
                      "each); encoder noise would trip it")
        if jump > 45:
            self.fail(f"{s}.max_jump_deg", f"{jump} deg is too large to catch encoder faults")
        tol = self.number(t, s, "rest_tolerance_deg", positive=True)
        overruns = self.integer(t, s, "max_overruns", minimum=1)
        return SafetyConfig(math.radians(lo), math.radians(hi), math.radians(pitch),
                            math.radians(rate_lim), slew, math.radians(jump),
                            math.radians(tol), overruns)
