"""The fake HIL class: Quanser's method names, signatures and rules over a simulated helicopter.

Every rule below comes from the docstrings of Quanser's ``quanser/hardware/hil.py`` and the
``ErrorCode`` enumeration of ``quanser.common``; each is enforced, because a fake that
accepts what the board refuses proves nothing:

- Calls on a card that is not open fail with INVALID_CARD_HANDLE (88), on a deleted task
  with INVALID_TASK_HANDLE (105); ``close()`` of a closed card returns silently.
- ``open`` knows only Quanser's board types (UNRECOGNIZED_BOARD_TYPE, 179) and each board's
  channel counts (invalid channels: 124, 133, 139, 127).
- Watchdog expiration states: the Q8 series accepts 0 V only (601) and tristate only (602),
  and ``watchdog_start`` fails with Q8_SERIES_EXPIRATIONS_NOT_CONFIGURED (614) unless every
  analog and every digital output has one, once any has; other boards fail with 604/605.
  If none is configured, a Q8 keeps its outputs when the watchdog expires.
- On expiry the analog outputs go to their expiration state and the digital outputs
  tristate (they stop driving, so the amplifier's enable inputs fall). The board then
  "prevents further access to the hardware" until ``watchdog_clear``: output writes do not
  reach the outputs (the SDK names no error code for this; the fake records them in
  ``refused_writes``), ``watchdog_reload`` returns False. ``watchdog_stop`` does not clear
  the expiry, and a board left expired is still expired when it is opened again.
  ``watchdog_clear`` restores the digital directions (the lines drive their last written
  values again).
- Digital lines drive only after ``set_digital_directions`` made them outputs.
- ``HIL.INFINITE`` is 0x7fffffff; ``task_start``'s ``num_samples`` is a ``t_uint32``, so a
  negative count fails as it does in cffi (OverflowError).
- ``task_read_encoder`` may not ask for more samples than the task buffers (159); it blocks
  until the samples exist, returns how many it read, and 0 when the task has stopped.
  When the reader falls behind by more than the buffer (:meth:`HIL.stall`), the next read
  fails with BUFFER_OVERFLOW (111).

Board time advances with the task's clock: a read that has to wait for its sample advances
the plant by one period; :meth:`HIL.stall` lets board time pass without a reader.
"""
from __future__ import annotations

import array
from collections import deque

import numpy as np

from quanser.common import ErrorCode as E

from . import world as W
from .enumerations import Clock, DigitalState, EncoderQuadratureMode, IntegerProperty
from .exceptions import HILError

_INFINITE = 0x7fffffff   # what the C library treats as "until stopped"
_TYPECODES = {np.uint32: "IL", np.int32: "il", np.float64: "d", np.int8: "bB"}


def _fail(code: int):
    raise HILError(-code)


def _buffer(buf, dtype, n: int, name: str, missing: int) -> np.ndarray:
    """View ``buf`` as a 1-d array of ``dtype`` with at least ``n`` elements.

    The SDK hands buffers to C through cffi without checking their element type, so a
    wrong dtype would silently read garbage on a real board; the fake refuses it.
    """
    if buf is None:
        if n:
            _fail(missing)
        return np.zeros(0, dtype=dtype)
    if isinstance(buf, np.ndarray):
        ok = buf.dtype == dtype or (dtype is np.int8 and buf.dtype in (np.uint8, np.bool_))
        if not ok:
            raise TypeError(f"{name}: expected a numpy array of {np.dtype(dtype).name}, "
                            f"got {buf.dtype.name}")
        arr = buf
    elif isinstance(buf, array.array):
        if buf.typecode not in _TYPECODES[dtype] or buf.itemsize != np.dtype(dtype).itemsize:
            raise TypeError(f"{name}: array('{buf.typecode}') does not hold "
                            f"{np.dtype(dtype).name}")
        arr = np.frombuffer(buf, dtype=dtype)
    else:
        raise TypeError(f"{name}: expected a numpy array or array.array, got {type(buf).__name__}")
    if arr.ndim != 1 or arr.size < n:
        _fail(missing)
    return arr


class _Task:
    def __init__(self, channels: np.ndarray, samples_in_buffer: int):
        self.channels = channels.copy()
        self.samples_in_buffer = samples_in_buffer
        self.running = False
        self.deleted = False
        self.frequency = 0.0
        self.num_samples = 0
        self.clock = None
        self.produced = 0
        self.samples_read = 0
        self.buffer: deque = deque()
        self.overflowed = False


class HIL:
    """Fake of ``quanser.hardware.HIL`` (see the module docstring).

    Besides the SDK's methods it keeps records for tests: ``analog_writes`` (board time,
    channels, DAC volts of every accepted ``write_analog``), ``digital_writes``,
    ``refused_writes``, ``events`` (time, call) and ``plant``.
    """

    INFINITE = 0x7fffffff
    """Number of samples meaning "run until stopped" in ``task_start``."""

    def __init__(self, card_type=None, card_identifier="0"):
        self._card = None
        self.spec: W.BoardSpec | None = None
        self.plant = None
        self.t = 0.0
        self._ticks = 0
        self._dt = 1e-3
        self.analog_writes: list[tuple[float, tuple[int, ...], tuple[float, ...]]] = []
        self.digital_writes: list[tuple[float, tuple[int, ...], tuple[int, ...]]] = []
        self.refused_writes: list[tuple[float, str]] = []
        self.events: list[tuple[float, str]] = []
        self.tasks: list[_Task] = []
        if card_type is not None:
            self.open(card_type, card_identifier)

    # -- life cycle ------------------------------------------------------------------------
    def open(self, card_type, card_identifier="0"):
        self.close()
        self._check("open")
        if card_type not in W.BOARDS:
            _fail(E.UNRECOGNIZED_BOARD_TYPE)
        spec = W.BOARDS[card_type]
        self._card = (card_type, str(card_identifier))
        self.spec = spec
        self.state = W.FAKE.board_state(card_type, card_identifier)
        self.plant = W.FAKE.plant_factory()
        self.t, self._ticks = 0.0, 0
        self.analog = np.zeros(spec.analog_outputs)
        self.ao_range = np.full((spec.analog_outputs, 2), [-W.DAC_LIMIT, W.DAC_LIMIT])
        self.counter_offset = np.zeros(spec.encoders)
        self.quadrature = np.zeros(spec.encoders, dtype=int)
        self.outputs: set[int] = set()          # digital lines configured as outputs
        self.dout: dict[int, int] = {}          # last value written to each digital line
        self._outputs_before_expiry: set[int] = set()
        self.watchdog_expiration: dict[int, float] = {}
        self.watchdog_digital_expiration: dict[int, int] = {}
        self.watchdog_timeout = 0.0
        self.watchdog_running = False
        self.watchdog_last_reload = 0.0
        W.FAKE.cards.append(self)
        self._event("open")

    @property
    def watchdog_expired(self) -> bool:
        return self.state.expired

    def is_valid(self):
        return self._card is not None

    def close(self):
        if self._card is None:
            return
        self._check("close")
        for task in self.tasks:
            task.running = False
        self.watchdog_running = False
        self._card = None
        self._event("close")

    # -- configuration ---------------------------------------------------------------------
    def set_analog_output_ranges(self, channels, num_channels, minima, maxima):
        self._need_card("set_analog_output_ranges")
        if not self.spec.analog_output_ranges:
            _fail(E.HIL_SET_ANALOG_OUTPUT_RANGES_NOT_SUPPORTED)
        ch = self._channels(channels, num_channels, self.spec.analog_outputs,
                            E.INVALID_ANALOG_OUTPUT_CHANNEL)
        lo = _buffer(minima, np.float64, num_channels, "minima", E.MISSING_ANALOG_OUTPUT_BUFFER)
        hi = _buffer(maxima, np.float64, num_channels, "maxima", E.MISSING_ANALOG_OUTPUT_BUFFER)
        self.ao_range[ch, 0] = lo[:num_channels]
        self.ao_range[ch, 1] = hi[:num_channels]
        self._event("set_analog_output_ranges")

    def set_digital_directions(self, input_channels, num_input_channels, output_channels,
                               num_output_channels):
        self._need_card("set_digital_directions")
        n = self.spec.digital_lines
        ins = set(self._channels(input_channels, num_input_channels, n,
                                 E.INVALID_DIGITAL_INPUT_CHANNEL).tolist())
        outs = set(self._channels(output_channels, num_output_channels, n,
                                  E.INVALID_DIGITAL_OUTPUT_CHANNEL).tolist())
        if ins & outs:
            _fail(E.CONFLICTING_DIGITAL_DIRECTIONS)
        if not self.watchdog_expired:
            self.outputs = (self.outputs - ins) | outs
        self._event("set_digital_directions")

    def set_encoder_quadrature_mode(self, channels, num_channels, modes):
        self._need_card("set_encoder_quadrature_mode")
        ch = self._channels(channels, num_channels, self.spec.encoders,
                            E.INVALID_ENCODER_INPUT_CHANNEL)
        m = _buffer(modes, np.int32, num_channels, "modes", E.MISSING_ENCODER_INPUT_BUFFER)
        for c, mode in zip(ch, m[:num_channels]):
            if mode not in (EncoderQuadratureMode.NONE, EncoderQuadratureMode.X1,
                            EncoderQuadratureMode.X2, EncoderQuadratureMode.X4):
                raise ValueError(f"unknown quadrature mode {mode}")
            self.quadrature[c] = mode
        self._event("set_encoder_quadrature_mode")

    def set_encoder_counts(self, channels, num_channels, counts):
        self._need_card("set_encoder_counts")
        ch = self._channels(channels, num_channels, self.spec.encoders,
                            E.INVALID_ENCODER_INPUT_CHANNEL)
        c = _buffer(counts, np.int32, num_channels, "counts", E.MISSING_ENCODER_INPUT_BUFFER)
        for channel, value in zip(ch, c[:num_channels]):
            self.counter_offset[channel] = value - self._raw_counts(channel)
        self._event("set_encoder_counts")

    def get_integer_property(self, properties, num_properties, buffer):
        self._need_card("get_integer_property")
        props = _buffer(properties, np.int32, num_properties, "properties",
                        E.PROPERTY_NOT_RECOGNIZED)
        out = _buffer(buffer, np.int32, num_properties, "buffer", E.PROPERTY_NOT_RECOGNIZED)
        known = {IntegerProperty.NUMBER_OF_ENCODER_INPUTS: self.spec.encoders,
                 IntegerProperty.NUMBER_OF_ANALOG_OUTPUTS: self.spec.analog_outputs,
                 IntegerProperty.NUMBER_OF_DIGITAL_OUTPUTS: self.spec.digital_lines,
                 IntegerProperty.NUMBER_OF_DIGITAL_INPUTS: self.spec.digital_lines}
        for k, p in enumerate(props[:num_properties]):
            if int(p) not in known:
                _fail(E.PROPERTY_NOT_RECOGNIZED)
            out[k] = known[int(p)]

    # -- immediate I/O ---------------------------------------------------------------------
    def read_encoder(self, channels, num_channels, buffer):
        self._need_card("read_encoder")
        ch = self._channels(channels, num_channels, self.spec.encoders,
                            E.INVALID_ENCODER_INPUT_CHANNEL)
        out = _buffer(buffer, np.int32, num_channels, "buffer", E.MISSING_ENCODER_INPUT_BUFFER)
        out[:num_channels] = [self._counts(c) for c in ch]

    def write_analog(self, channels, num_channels, buffer):
        self._need_card("write_analog")
        ch = self._channels(channels, num_channels, self.spec.analog_outputs,
                            E.INVALID_ANALOG_OUTPUT_CHANNEL)
        v = _buffer(buffer, np.float64, num_channels, "buffer", E.MISSING_ANALOG_OUTPUT_BUFFER)
        v = np.array(v[:num_channels], dtype=float)
        if self.watchdog_expired:
            self.refused_writes.append((self.t, "write_analog"))
            return
        self.analog[ch] = np.clip(v, self.ao_range[ch, 0], self.ao_range[ch, 1])
        self.analog_writes.append((self.t, tuple(int(c) for c in ch), tuple(float(x) for x in v)))

    def write_digital(self, channels, num_channels, buffer):
        self._need_card("write_digital")
        ch = self._channels(channels, num_channels, self.spec.digital_lines,
                            E.INVALID_DIGITAL_OUTPUT_CHANNEL)
        b = _buffer(buffer, np.int8, num_channels, "buffer", E.INVALID_DIGITAL_OUTPUT_CHANNEL)
        values = tuple(1 if x else 0 for x in b[:num_channels])
        if self.watchdog_expired:
            self.refused_writes.append((self.t, "write_digital"))
            return
        for c, x in zip(ch, values):
            self.dout[int(c)] = x
        self.digital_writes.append((self.t, tuple(int(c) for c in ch), values))

    def digital_level(self, line: int):
        """1 or 0 while the line drives, None while it is an input or tristate."""
        return self.dout.get(line, 0) if line in self.outputs else None

    @property
    def amplifier_enabled(self) -> bool:
        """Every enable input of the amplifier is driven high."""
        return all(self.digital_level(c) == 1 for c in W.FAKE.enable_lines)

    # -- tasks -----------------------------------------------------------------------------
    def task_create_encoder_reader(self, samples_in_buffer, channels, num_channels):
        self._need_card("task_create_encoder_reader")
        ch = self._channels(channels, num_channels, self.spec.encoders,
                            E.INVALID_ENCODER_INPUT_CHANNEL)
        if int(samples_in_buffer) < 1:
            _fail(E.TOO_MANY_SAMPLES_FOR_BUFFER)
        task = _Task(ch, int(samples_in_buffer))
        self.tasks.append(task)
        self._event("task_create_encoder_reader")
        return task

    def task_start(self, task, clock, frequency, num_samples):
        self._need_task(task, "task_start")
        if not 0 <= int(num_samples) <= 0xFFFFFFFF:
            # what cffi does with a t_uint32 argument out of range
            raise OverflowError("can't convert negative number to unsigned"
                                if num_samples < 0 else "integer out of range for t_uint32")
        if clock not in (Clock.HARDWARE_CLOCK_0, Clock.HARDWARE_CLOCK_1, Clock.HARDWARE_CLOCK_2,
                         Clock.HARDWARE_CLOCK_3, Clock.SYSTEM_CLOCK_1, Clock.SYSTEM_CLOCK_2):
            _fail(E.CLOCK_NOT_SUPPORTED)
        if not frequency > 0:
            _fail(E.CLOCK_FREQUENCY_NOT_POSITIVE)
        task.frequency = float(frequency)
        task.num_samples = int(num_samples)
        task.clock = clock
        task.running = True
        self._dt = 1.0 / task.frequency
        self._event("task_start")
        self._sample(task)        # the first sample is taken when the clock starts

    def task_read_encoder(self, task, num_samples, buffer):
        """Block until ``num_samples`` samples exist; return how many were read."""
        self._need_task(task, "task_read_encoder")
        if num_samples > task.samples_in_buffer:
            _fail(E.TOO_MANY_SAMPLES_FOR_BUFFER)
        n = len(task.channels)
        out = _buffer(buffer, np.int32, n * num_samples, "buffer", E.MISSING_ENCODER_INPUT_BUFFER)
        if task.overflowed:
            _fail(E.BUFFER_OVERFLOW)
        while len(task.buffer) < num_samples and task.running:
            self._tick()
        got = min(num_samples, len(task.buffer))
        for k in range(got):
            out[k * n:(k + 1) * n] = task.buffer.popleft()
        task.samples_read += got
        return got

    def task_stop(self, task):
        self._need_task(task, "task_stop")
        task.running = False
        self._event("task_stop")

    def task_delete(self, task):
        self._need_task(task, "task_delete")
        task.running = False
        task.deleted = True
        self.tasks.remove(task)
        self._event("task_delete")

    # -- watchdog --------------------------------------------------------------------------
    def watchdog_set_analog_expiration_state(self, channels, num_channels, voltages):
        self._need_card("watchdog_set_analog_expiration_state")
        ch = self._channels(channels, num_channels, self.spec.analog_outputs,
                            E.INVALID_ANALOG_OUTPUT_CHANNEL)
        v = _buffer(voltages, np.float64, num_channels, "voltages", E.MISSING_ANALOG_OUTPUT_BUFFER)
        if self.spec.q8_series and np.any(v[:num_channels] != 0.0):
            _fail(E.ANALOG_EXPIRATION_STATE_NOT_ZERO)
        self.watchdog_expiration.update({int(c): float(x) for c, x in zip(ch, v[:num_channels])})
        self._event("watchdog_set_analog_expiration_state")

    def watchdog_set_digital_expiration_state(self, channels, num_channels, states):
        self._need_card("watchdog_set_digital_expiration_state")
        ch = self._channels(channels, num_channels, self.spec.digital_lines,
                            E.INVALID_DIGITAL_OUTPUT_CHANNEL)
        s = _buffer(states, np.int32, num_channels, "states", E.HIL_INVALID_DIGITAL_STATE)
        for state in s[:num_channels]:
            if state not in (DigitalState.LOW, DigitalState.HIGH, DigitalState.TRISTATE,
                             DigitalState.NO_CHANGE):
                _fail(E.HIL_INVALID_DIGITAL_STATE)
            if self.spec.q8_series and state != DigitalState.TRISTATE:
                _fail(E.DIGITAL_EXPIRATION_STATE_NOT_TRISTATE)
        self.watchdog_digital_expiration.update(
            {int(c): int(x) for c, x in zip(ch, s[:num_channels])})
        self._event("watchdog_set_digital_expiration_state")

    def watchdog_start(self, timeout):
        self._need_card("watchdog_start")
        ao = set(range(self.spec.analog_outputs))
        do = set(range(self.spec.digital_lines))
        a, d = set(self.watchdog_expiration), set(self.watchdog_digital_expiration)
        if a or d:
            if self.spec.q8_series and (a != ao or d != do):
                _fail(E.Q8_SERIES_EXPIRATIONS_NOT_CONFIGURED)
            if a and a != ao:
                _fail(E.ANALOG_EXPIRATIONS_NOT_CONFIGURED)
            if d and d != do:
                _fail(E.DIGITAL_EXPIRATIONS_NOT_CONFIGURED)
        self.watchdog_timeout = float(timeout)
        self.watchdog_running = True
        self.watchdog_last_reload = self.t
        self._event("watchdog_start")

    def watchdog_reload(self):
        self._need_card("watchdog_reload")
        if self.watchdog_expired:
            return False
        self.watchdog_last_reload = self.t
        return True

    def watchdog_stop(self):
        self._need_card("watchdog_stop")
        self.watchdog_running = False      # an expiry stays until watchdog_clear
        self._event("watchdog_stop")

    def watchdog_clear(self):
        self._need_card("watchdog_clear")
        if self.state.expired:
            self.outputs = set(self._outputs_before_expiry)
        self.state.expired = False
        self._event("watchdog_clear")

    def watchdog_is_expired(self):
        self._need_card("watchdog_is_expired")
        return self.watchdog_expired

    # -- the simulation behind it ----------------------------------------------------------
    @property
    def motor_voltages(self) -> tuple[float, float]:
        """(V_b, V_f) at the motors: DAC volts times the amplifier gain, saturated, and
        0 V while the amplifier is not enabled."""
        if not self.amplifier_enabled:
            return 0.0, 0.0
        lim = W.AMPLIFIER_LIMIT
        v_b = float(np.clip(W.AMPLIFIER_GAIN * self.analog[W.BACK_CHANNEL], -lim, lim))
        v_f = float(np.clip(W.AMPLIFIER_GAIN * self.analog[W.FRONT_CHANNEL], -lim, lim))
        return v_b, v_f

    def stall(self, seconds: float) -> None:
        """Let ``seconds`` of board time pass while nobody reads (a stalled control loop)."""
        for _ in range(int(round(seconds / self._dt))):
            self._tick()

    def _sample(self, task: _Task) -> None:
        task.buffer.append([self._counts(c) for c in task.channels])
        task.produced += 1
        if len(task.buffer) > task.samples_in_buffer:
            task.overflowed = True
            task.buffer.popleft()
        if task.num_samples != _INFINITE and task.produced >= task.num_samples:
            task.running = False

    def _tick(self) -> None:
        v_b, v_f = self.motor_voltages
        self.plant.advance((v_b, v_f), self._dt)
        # time as a count of clock ticks: no drift from adding up periods
        self._ticks += 1
        self.t = self._ticks * self._dt
        if (self.watchdog_running and not self.watchdog_expired
                and self.t - self.watchdog_last_reload > self.watchdog_timeout + 1e-12):
            self._expire()
        stop_at = W.FAKE.task_stops_at
        for task in self.tasks:
            if task.running and stop_at is not None and self.t >= stop_at - 1e-12:
                task.running = False
                self._event("task_stopped_by_board")
            if task.running:
                self._sample(task)

    def _expire(self) -> None:
        self.state.expired = True
        self._outputs_before_expiry = set(self.outputs)
        # Outputs are reset only if expiration states were configured (hil.py docstring).
        for c, v in self.watchdog_expiration.items():
            self.analog[c] = v
        for c, s in self.watchdog_digital_expiration.items():
            if s == DigitalState.TRISTATE:
                self.outputs.discard(c)
            elif s in (DigitalState.LOW, DigitalState.HIGH):
                self.dout[c] = s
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
    def _check(self, name: str) -> None:
        code = W.FAKE.failures.get(name)
        if code is not None:
            self._event(f"{name} failed")
            _fail(code)

    def _need_card(self, name: str):
        if self._card is None:
            _fail(E.INVALID_CARD_HANDLE)
        self._check(name)

    def _need_task(self, task, name: str):
        self._need_card(name)
        if not isinstance(task, _Task) or task.deleted or task not in self.tasks:
            _fail(E.INVALID_TASK_HANDLE)

    def _channels(self, channels, num_channels, available, invalid) -> np.ndarray:
        ch = _buffer(channels, np.uint32, num_channels, "channels", invalid)[:num_channels]
        if (ch >= available).any():
            _fail(invalid)
        return ch.astype(int)

    def _event(self, name: str) -> None:
        self.events.append((self.t, name))
