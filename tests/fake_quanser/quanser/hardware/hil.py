"""The fake HIL class: Quanser's method names and signatures over a simulated helicopter."""
from __future__ import annotations

import array

import numpy as np

from . import world as W
from .enumerations import Clock, DigitalState, EncoderQuadratureMode
from .exceptions import (QERR_BUFFER_TOO_SMALL, QERR_CHANNEL_OUT_OF_RANGE,
                         QERR_INVALID_CARD_HANDLE, QERR_INVALID_CARD_TYPE,
                         QERR_INVALID_TASK_HANDLE, QERR_TASK_NOT_STARTED,
                         QERR_WATCHDOG_EXPIRED, HILError)

_TYPECODES = {np.uint32: "I", np.int32: "i", np.float64: "d"}


def _buffer(buf, dtype, n: int, name: str) -> np.ndarray:
    """View ``buf`` as an array of ``dtype`` with at least ``n`` elements.

    The SDK hands buffers to C through cffi without checking their element type, so a
    wrong dtype would silently read garbage on a real board; the fake refuses it.
    """
    if isinstance(buf, np.ndarray):
        if buf.dtype != dtype:
            raise TypeError(f"{name}: expected a numpy array of {np.dtype(dtype).name}, "
                            f"got {buf.dtype.name}")
        arr = buf
    elif isinstance(buf, array.array):
        if buf.typecode != _TYPECODES[dtype]:
            raise TypeError(f"{name}: expected array('{_TYPECODES[dtype]}'), got "
                            f"array('{buf.typecode}')")
        arr = np.frombuffer(buf, dtype=dtype)
    else:
        raise TypeError(f"{name}: expected a numpy array or array.array, got {type(buf).__name__}")
    if arr.ndim != 1 or arr.size < n:
        raise HILError(QERR_BUFFER_TOO_SMALL)
    return arr


class _Task:
    def __init__(self, channels: np.ndarray, samples_in_buffer: int):
        self.channels = channels.copy()
        self.samples_in_buffer = samples_in_buffer
        self.running = False
        self.deleted = False
        self.frequency = 0.0
        self.num_samples = 0
        self.samples_read = 0


class HIL:
    """Fake of ``quanser.hardware.HIL`` (see the package docstring).

    Besides the SDK's methods it keeps records for tests: ``analog_writes`` (simulated time,
    channels, DAC volts of every ``write_analog``), ``events`` (time, call) and ``plant``.
    """

    INFINITE = -1

    def __init__(self, card_type=None, card_identifier=None):
        self._card = None
        self.plant = None
        self.t = 0.0
        self._ticks = 0
        self.analog_writes: list[tuple[float, tuple[int, ...], tuple[float, ...]]] = []
        self.events: list[tuple[float, str]] = []
        self.analog = np.zeros(W.NUM_ANALOG_OUTPUTS)
        self.counter_offset = np.zeros(W.NUM_ENCODERS)
        self.quadrature = np.zeros(W.NUM_ENCODERS, dtype=int)
        self.watchdog_expiration: dict[int, float] = {}
        self.watchdog_digital_expiration: dict[int, int] = {}
        self.watchdog_timeout = 0.0
        self.watchdog_running = False
        self.watchdog_expired = False
        self.watchdog_last_reload = 0.0
        self.tasks: list[_Task] = []
        if card_type is not None or card_identifier is not None:
            self.open(card_type, card_identifier)

    # -- life cycle ------------------------------------------------------------------------
    def open(self, card_type, card_identifier="0"):
        if card_type not in W.FAKE.card_types:
            raise HILError(QERR_INVALID_CARD_TYPE)
        self._card = (card_type, str(card_identifier))
        self.plant = W.FAKE.plant_factory()
        self.t = 0.0
        self._ticks = 0
        W.FAKE.cards.append(self)
        self._event("open")

    def is_valid(self):
        return self._card is not None

    def close(self):
        self._need_card()
        for task in self.tasks:
            task.running = False
        self.watchdog_running = False
        self._card = None
        self._event("close")

    # -- configuration ---------------------------------------------------------------------
    def set_encoder_quadrature_mode(self, channels, num_channels, modes):
        self._need_card()
        ch = self._channels(channels, num_channels, W.NUM_ENCODERS)
        m = _buffer(modes, np.int32, num_channels, "modes")
        for c, mode in zip(ch, m[:num_channels]):
            if mode not in (EncoderQuadratureMode.NONE, EncoderQuadratureMode.X1,
                            EncoderQuadratureMode.X2, EncoderQuadratureMode.X4):
                raise ValueError(f"unknown quadrature mode {mode}")
            self.quadrature[c] = mode
        self._event("set_encoder_quadrature_mode")

    def set_encoder_counts(self, channels, num_channels, counts):
        self._need_card()
        ch = self._channels(channels, num_channels, W.NUM_ENCODERS)
        c = _buffer(counts, np.int32, num_channels, "counts")
        for channel, value in zip(ch, c[:num_channels]):
            self.counter_offset[channel] = value - self._raw_counts(channel)
        self._event("set_encoder_counts")

    # -- immediate I/O ---------------------------------------------------------------------
    def read_encoder(self, channels, num_channels, buffer):
        self._need_card()
        ch = self._channels(channels, num_channels, W.NUM_ENCODERS)
        out = _buffer(buffer, np.int32, num_channels, "buffer")
        out[:num_channels] = [self._counts(c) for c in ch]

    def write_analog(self, channels, num_channels, buffer):
        self._need_card()
        ch = self._channels(channels, num_channels, W.NUM_ANALOG_OUTPUTS)
        v = _buffer(buffer, np.float64, num_channels, "buffer")
        if self.watchdog_expired:
            raise HILError(QERR_WATCHDOG_EXPIRED)
        volts = np.clip(v[:num_channels], -W.DAC_LIMIT, W.DAC_LIMIT)
        self.analog[ch] = volts
        self.analog_writes.append((self.t, tuple(int(c) for c in ch),
                                   tuple(float(x) for x in v[:num_channels])))

    # -- tasks -----------------------------------------------------------------------------
    def task_create_encoder_reader(self, samples_in_buffer, channels, num_channels):
        self._need_card()
        ch = self._channels(channels, num_channels, W.NUM_ENCODERS)
        if samples_in_buffer < 1:
            raise HILError(QERR_BUFFER_TOO_SMALL)
        task = _Task(ch, int(samples_in_buffer))
        self.tasks.append(task)
        self._event("task_create_encoder_reader")
        return task

    def task_start(self, task, clock, frequency, num_samples):
        self._need_task(task)
        if clock not in (Clock.HARDWARE_CLOCK_0, Clock.HARDWARE_CLOCK_1, Clock.HARDWARE_CLOCK_2,
                         Clock.HARDWARE_CLOCK_3, Clock.SYSTEM_CLOCK_1, Clock.SYSTEM_CLOCK_2):
            raise ValueError(f"unknown clock {clock}")
        if not frequency > 0:
            raise ValueError("frequency must be positive")
        task.frequency = float(frequency)
        task.num_samples = int(num_samples)
        task.clock = clock
        task.running = True
        self._event("task_start")

    def task_read_encoder(self, task, num_samples, buffer):
        """Return the next ``num_samples`` samples, advancing the plant one period per sample."""
        self._need_task(task)
        if not task.running:
            raise HILError(QERR_TASK_NOT_STARTED)
        n = len(task.channels)
        out = _buffer(buffer, np.int32, n * num_samples, "buffer")
        if task.num_samples != self.INFINITE and task.samples_read >= task.num_samples:
            return 0
        dt = 1.0 / task.frequency
        for k in range(num_samples):
            if task.samples_read > 0:  # the first sample is taken when the clock starts
                self._advance(dt)
            out[k * n:(k + 1) * n] = [self._counts(c) for c in task.channels]
            task.samples_read += 1
        return num_samples

    def task_stop(self, task):
        self._need_task(task)
        task.running = False
        self._event("task_stop")

    def task_delete(self, task):
        self._need_task(task)
        task.running = False
        task.deleted = True
        self.tasks.remove(task)
        self._event("task_delete")

    # -- watchdog --------------------------------------------------------------------------
    def watchdog_set_analog_expiration_state(self, channels, num_channels, voltages):
        self._need_card()
        ch = self._channels(channels, num_channels, W.NUM_ANALOG_OUTPUTS)
        v = _buffer(voltages, np.float64, num_channels, "voltages")
        self.watchdog_expiration.update({int(c): float(x) for c, x in zip(ch, v[:num_channels])})
        self._event("watchdog_set_analog_expiration_state")

    def watchdog_set_digital_expiration_state(self, channels, num_channels, states):
        self._need_card()
        ch = self._channels(channels, num_channels, W.NUM_DIGITAL)
        s = _buffer(states, np.int32, num_channels, "states")
        for c, state in zip(ch, s[:num_channels]):
            if state not in (DigitalState.LOW, DigitalState.HIGH, DigitalState.TRISTATE,
                             DigitalState.NO_CHANGE):
                raise ValueError(f"unknown digital state {state}")
            self.watchdog_digital_expiration[int(c)] = int(state)
        self._event("watchdog_set_digital_expiration_state")

    def watchdog_start(self, timeout):
        self._need_card()
        self.watchdog_timeout = float(timeout)
        self.watchdog_running = True
        self.watchdog_last_reload = self.t
        self._event("watchdog_start")

    def watchdog_reload(self):
        self._need_card()
        if self.watchdog_expired:
            return False
        self.watchdog_last_reload = self.t
        return True

    def watchdog_stop(self):
        self._need_card()
        self.watchdog_running = False
        self._event("watchdog_stop")

    def watchdog_clear(self):
        self._need_card()
        self.watchdog_expired = False
        self._event("watchdog_clear")

    def watchdog_is_expired(self):
        self._need_card()
        return self.watchdog_expired

    # -- the simulation behind it ----------------------------------------------------------
    @property
    def motor_voltages(self) -> tuple[float, float]:
        """(V_b, V_f) at the motors: DAC volts times the amplifier gain, saturated."""
        lim = W.AMPLIFIER_LIMIT
        v_b = float(np.clip(W.AMPLIFIER_GAIN * self.analog[W.BACK_CHANNEL], -lim, lim))
        v_f = float(np.clip(W.AMPLIFIER_GAIN * self.analog[W.FRONT_CHANNEL], -lim, lim))
        return v_b, v_f

    def _advance(self, dt: float) -> None:
        v_b, v_f = self.motor_voltages
        self.plant.advance((v_b, v_f), dt)
        # time as a count of clock ticks: no drift from adding up periods
        self._ticks += 1
        self.t = self._ticks * dt
        if (self.watchdog_running and not self.watchdog_expired
                and self.t - self.watchdog_last_reload > self.watchdog_timeout + 1e-12):
            self.watchdog_expired = True
            # Like the Q8 series: the analog expiration state applies only when the digital
            # outputs are configured as well.
            if self.watchdog_digital_expiration:
                for c, v in self.watchdog_expiration.items():
                    self.analog[c] = v
            self._event("watchdog_expired")

    def _raw_counts(self, channel: int) -> float:
        if channel not in W.ENCODER_WIRING:
            return 0.0  # nothing connected
        joint, gain = W.ENCODER_WIRING[channel]
        quanser_angle = -float(self.plant.q[joint])  # Quanser's angles are -q of the model
        return quanser_angle / gain

    def _counts(self, channel: int) -> int:
        c = self._raw_counts(channel) + self.counter_offset[channel]
        c += sum(j.counts for j in W.FAKE.encoder_jumps if j.channel == channel and self.t >= j.t)
        # The decoder counts edges: fewer with 1X/2X quadrature than with 4X.
        scale = {EncoderQuadratureMode.X4: 1.0, EncoderQuadratureMode.X2: 0.5,
                 EncoderQuadratureMode.X1: 0.25, EncoderQuadratureMode.NONE: 0.25}
        return int(np.floor(c * scale[int(self.quadrature[channel])] + 0.5))

    # -- checks ----------------------------------------------------------------------------
    def _need_card(self):
        if self._card is None:
            raise HILError(QERR_INVALID_CARD_HANDLE)

    def _need_task(self, task):
        self._need_card()
        if not isinstance(task, _Task) or task.deleted or task not in self.tasks:
            raise HILError(QERR_INVALID_TASK_HANDLE)

    def _channels(self, channels, num_channels, available) -> np.ndarray:
        ch = _buffer(channels, np.uint32, num_channels, "channels")[:num_channels]
        if (ch >= available).any():
            raise HILError(QERR_CHANNEL_OUT_OF_RANGE)
        return ch.astype(int)

    def _event(self, name: str) -> None:
        self.events.append((self.t, name))
