"""What the fake adds to the HIL API: the boards, the simulated helicopter, fault injection.

``BOARDS`` lists the board types the fake can open (Quanser's card-type strings) with their
channel counts and the features whose rules differ between boards: the Q8 series (q8,
q8_usb) wants every output's expiration state or none (error 614), other boards every
analog one (604) and every digital one (605) once any is set; not every board has
programmable analog output ranges (461).

A board keeps its state between opens, as a real one does between processes: a board whose
watchdog expired and was not cleared is still expired when the next program opens it
(``FAKE.board_state(type, identifier).expired``).

The helicopter is made by ``FAKE.plant_factory()`` when a card opens; it must offer ``q``
(model angles, rad) and ``advance((v_b, v_f), dt)`` (motor voltages, V). The default is the
full plant on its stand (:func:`heli_lib.rig.sim_rig.stand_plant`) starting at rest. The motors see the
DAC volts times the amplifier gain, and only while every amplifier enable input
(``FAKE.enable_lines``, digital outputs 0-3 as in Quanser's heli model) is driven high.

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
DAC_LIMIT = 10.0         # V at the board's analog outputs (default range)


@dataclass(frozen=True)
class BoardSpec:
    """Channel counts and rule set of one board type."""

    encoders: int
    analog_outputs: int
    digital_lines: int
    q8_series: bool
    analog_output_ranges: bool


#: Board types the fake opens (Quanser's names), with their channels.
BOARDS = {
    "q8_usb": BoardSpec(encoders=8, analog_outputs=8, digital_lines=8, q8_series=True,
                        analog_output_ranges=True),
    "q8": BoardSpec(8, 8, 32, True, True),
    "q4": BoardSpec(4, 4, 16, False, True),
    "q2_usb": BoardSpec(2, 2, 8, False, False),
    "qpid": BoardSpec(8, 8, 56, False, True),
    "qpid_e": BoardSpec(8, 8, 56, False, True),
}


def default_plant():
    from heli_lib.rig.sim_rig import stand_plant

    return stand_plant()


@dataclass
class EncoderJump:
    """From simulated time ``t`` on, encoder ``channel`` reads ``counts`` more (a glitch)."""

    t: float
    channel: int
    counts: int


@dataclass
class BoardState:
    """What a board remembers between opens."""

    expired: bool = False


@dataclass
class FakeWorld:
    """Settings and records of the fake HIL boards (one instance: ``FAKE``)."""

    plant_factory: Callable[[], object] = default_plant
    encoder_jumps: list[EncoderJump] = field(default_factory=list)
    cards: list = field(default_factory=list)
    #: digital outputs wired to the amplifier's enable inputs (empty: always enabled)
    enable_lines: tuple[int, ...] = (0, 1, 2, 3)
    #: method name -> positive Quanser error code that every call of it raises
    failures: dict[str, int] = field(default_factory=dict)
    #: board time (s) at which a running task stops by itself (e.g. the USB link drops)
    task_stops_at: float | None = None
    boards: dict[tuple[str, str], BoardState] = field(default_factory=dict)

    def reset(self) -> None:
        """Back to defaults (call at the start of every test)."""
        self.plant_factory = default_plant
        self.encoder_jumps = []
        self.cards = []
        self.enable_lines = (0, 1, 2, 3)
        self.failures = {}
        self.task_stops_at = None
        self.boards = {}

    def board_state(self, card_type: str, identifier: str = "0") -> BoardState:
        """The remembered state of board ``card_type`` ``identifier``."""
        return self.boards.setdefault((card_type, str(identifier)), BoardState())

    @property
    def last_card(self):
        """The card opened last (tests inspect its records)."""
        if not self.cards:
            raise LookupError("no fake HIL card has been opened")
        return self.cards[-1]


FAKE = FakeWorld()
