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

from ..tomlfile import finite_number, load_toml

__all__ = [
    "RigConfigError", "BoardType", "BoardConfig", "EncoderConfig", "MotorConfig", "SafetyConfig",
    "RigConfig", "AXES", "BOARDS",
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
    """Analog outputs of the two motors and the amplifier between DAC and motor."""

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
class RigConfig:
    """A validated rig configuration (read it with :meth:`from_toml`)."""

    board: BoardConfig
    encoders: tuple[EncoderConfig, EncoderConfig, EncoderConfig]  # travel, elevation, pitch
    motors: MotorConfig
    safety: SafetyConfig
    source: str = "<dict>"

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
        """Motor voltages to DAC volts (divide by the amplifier gain, clip to the DAC range)."""
        v = np.asarray(volts, dtype=float) / self.motors.amplifier_gain
        return np.clip(v, -self.motors.dac_limit, self.motors.dac_limit)


# -- validation ------------------------------------------------------------------------------
_SECTIONS = {
    "board": {"type", "identifier", "sample_rate", "watchdog_timeout", "enable_lines",
              "encoder_inputs", "analog_outputs", "digital_outputs"},
    "encoders": set(AXES),
    "motors": {"front_channel", "back_channel", "amplifier_gain", "dac_limit", "voltage_limit"},
    "safety": {"elevation_min_deg", "elevation_max_deg", "pitch_limit_deg", "max_rate_deg_s",
               "slew_rate", "max_jump_deg", "rest_tolerance_deg", "max_overruns"},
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
        return RigConfig(board, encoders, motors, safety, self.source)  # type: ignore[arg-type]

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
        gain = self.number(t, "motors", "amplifier_gain", positive=True)
        dac = self.number(t, "motors", "dac_limit", positive=True)
        vlim = self.number(t, "motors", "voltage_limit", positive=True)
        if vlim > gain * dac + 1e-12:
            self.fail("motors.voltage_limit", f"{vlim} V exceeds what the amplifier can give "
                      f"(amplifier_gain * dac_limit = {gain * dac} V)")
        return MotorConfig(chans[0], chans[1], gain, dac, vlim)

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
