"""What the fake adds to the HIL API: the simulated helicopter and fault injection.

The plant is made by ``FAKE.plant_factory()`` when a card opens; it must offer ``q`` (model
angles, rad), ``t`` and ``step(v_b, v_f, dt)`` (motor voltages, V). The default is the
full-plant simulator of :mod:`heli_lib.rig.sim_rig` starting at rest.

The angles reach the encoders in Quanser's conventions (book/notation.md): travel, elevation and
pitch are -q1, -q2, -q3, with gains K_EC_T = 2 pi/8192, K_EC_P = 2 pi/4096 and
K_EC_E = -2 pi/4096 rad/count. These are written here independently of any rig file, so
that a test run through the backend checks the signs of the example configuration.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

#: Usual wiring: encoder channel -> (model joint index, Quanser gain rad/count).
ENCODER_WIRING = {0: (0, 2 * math.pi / 8192),    # travel
                  1: (2, 2 * math.pi / 4096),    # pitch
                  2: (1, -2 * math.pi / 4096)}   # elevation
#: Analog output channel of each motor.
FRONT_CHANNEL, BACK_CHANNEL = 0, 1
AMPLIFIER_GAIN = 3.0
AMPLIFIER_LIMIT = 24.0   # V at the motor
DAC_LIMIT = 10.0         # V at the board's analog outputs
NUM_ENCODERS = NUM_ANALOG_OUTPUTS = NUM_DIGITAL = 8


def default_plant():
    from heli_lib.rig.sim_rig import Plant

    return Plant()


@dataclass
class EncoderJump:
    """From simulated time ``t`` on, encoder ``channel`` reads ``counts`` more (a glitch)."""

    t: float
    channel: int
    counts: int


@dataclass
class FakeWorld:
    """Settings and records of the fake HIL boards (one instance: ``FAKE``)."""

    plant_factory: Callable[[], object] = default_plant
    encoder_jumps: list[EncoderJump] = field(default_factory=list)
    cards: list = field(default_factory=list)
    #: card types the fake can open
    card_types: tuple[str, ...] = ("q8_usb", "q8", "q8_series", "q4", "qpid", "qpid_e")

    def reset(self) -> None:
        """Back to defaults (call at the start of every test)."""
        self.plant_factory = default_plant
        self.encoder_jumps = []
        self.cards = []

    @property
    def last_card(self):
        """The card opened last (tests inspect its records)."""
        if not self.cards:
            raise LookupError("no fake HIL card has been opened")
        return self.cards[-1]


FAKE = FakeWorld()
