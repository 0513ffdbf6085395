"""The ``quanser`` rig: the lab helicopter on a Quanser HIL board (Q8-USB and relatives).

It talks to the board through the Quanser SDK's Python package ``quanser.hardware``, which
is imported only when a Quanser rig is created (it is not on PyPI; without it the error
says how to install it). Start-up follows Quanser's recommended sequence:

1. open the board named in the rig file and write 0 V to both motor outputs;
2. set the three encoders to 4X quadrature and zero them (the body must lie at rest);
3. set the watchdog's analog expiration state to 0 V (and, for the Q8 series, the digital
   lines of the rig file to tristate, without which the board keeps its analog outputs);
4. create an encoder reader task on the three channels, start the watchdog, and start the
   task on hardware clock 0 at the rig's sample rate (1 kHz).

Each :meth:`read` blocks in ``task_read_encoder`` until the board's clock delivers the next
sample, reloads the watchdog, and converts counts to model angles with the rig file's signs
and offsets. :meth:`write` sends ``motor voltage / amplifier gain`` to the DACs. If the loop
stalls longer than the watchdog timeout, the board itself sets the motors to 0 V.

Examples
--------
Without the SDK the rig explains what is missing (here a module name that surely is absent):

>>> try:
...     import_hardware("quanser_sdk_not_installed.hardware")
... except RigError as exc:
...     print(str(exc)[:68])
The Quanser backend needs the Quanser SDK's Python package `quanser`
"""
from __future__ import annotations

import importlib
from pathlib import Path

import numpy as np

from ..actuator import dac_volts
from .base import Rig, RigError
from .config import RigConfig, RigConfigError

__all__ = ["QuanserRig", "INSTALL_HINT", "import_hardware"]

INSTALL_HINT = (
    "The Quanser backend needs the Quanser SDK's Python package `quanser` (module "
    "quanser.hardware), which is not on PyPI. Install the Quanser SDK for your system "
    "(https://github.com/quanser/quanser_sdk_linux or Quanser's installer for Windows), then "
    "install its Python wheels into this environment, e.g. `python -m pip install --upgrade "
    "--find-links \"$QSDK_DIR/python\" \"$QSDK_DIR\"/python/quanser_*.whl` (QSDK_DIR is the "
    "SDK's folder). Use `--rig sim` to run on the simulated rig instead."
)


def import_hardware(module: str = "quanser.hardware"):
    """Import ``quanser.hardware`` now, or raise :class:`RigError` with :data:`INSTALL_HINT`."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise RigError(f"{INSTALL_HINT} (import failed: {exc})") from None


class QuanserRig(Rig):
    """The lab rig on a Quanser HIL board.

    Parameters
    ----------
    config : RigConfig or path
        The rig file (board, wiring, signs, offsets, limits); validated before the board is
        opened.
    samples_in_buffer : int, optional
        Size of the task buffer (default: 0.1 s of samples); a loop that falls behind reads
        buffered samples late, which the loop counts as deadline misses.
    """

    kind = "quanser"
    real_motors = True

    def __init__(self, config: RigConfig | str | Path | None, samples_in_buffer: int | None = None):
        if config is None:
            raise RigConfigError("the quanser rig needs a rig file (--config rig.toml); "
                                 "start from heli_lib/rig/q8_usb_example.toml")
        self.config = config if isinstance(config, RigConfig) else RigConfig.from_toml(config)
        super().__init__(1.0 / self.config.board.sample_rate)
        self.hw = import_hardware()  # before anything else: fail early and clearly
        rate = self.config.board.sample_rate
        self.samples_in_buffer = int(samples_in_buffer or max(2, round(0.1 * rate)))
        self.card = None
        self.task = None
        self.shutdown_errors: list[str] = []
        cfg = self.config
        self._enc = cfg.encoder_channels                      # np.uint32, model order
        self._ao = cfg.analog_channels                        # np.uint32, (back, front)
        self._counts = np.zeros(3, dtype=np.int32)
        self._volts = np.zeros(2, dtype=np.float64)
        self._zeros = np.zeros(2, dtype=np.float64)
        self._gains = np.array([e.gain for e in cfg.encoders])
        self._offsets = cfg.rest_angles
        self._amp = cfg.motors.amplifier_gain
        self._dac = cfg.motors.dac_limit
        self._k = -1

    def _hil_error(self, what: str, exc) -> RigError:
        msg = exc.get_error_message() if hasattr(exc, "get_error_message") else str(exc)
        b = self.config.board
        return RigError(f"{b.type} board {b.identifier!r}: {what} failed: {msg}")

    def _start(self) -> None:
        hw, b = self.hw, self.config.board
        card = hw.HIL()
        try:
            card.open(b.type, b.identifier)
        except hw.HILError as exc:
            raise self._hil_error("open", exc) from None
        self.card = card
        try:
            card.write_analog(self._ao, 2, self._zeros)
            modes = np.full(3, hw.EncoderQuadratureMode.X4, dtype=np.int32)
            card.set_encoder_quadrature_mode(self._enc, 3, modes)
            card.set_encoder_counts(self._enc, 3, np.zeros(3, dtype=np.int32))
            card.watchdog_set_analog_expiration_state(self._ao, 2, self._zeros)
            dig = np.array(b.watchdog_digital_channels, dtype=np.uint32)
            if dig.size:
                states = np.full(dig.size, hw.DigitalState.TRISTATE, dtype=np.int32)
                card.watchdog_set_digital_expiration_state(dig, dig.size, states)
            self.task = card.task_create_encoder_reader(self.samples_in_buffer, self._enc, 3)
            card.watchdog_start(b.watchdog_timeout)
            card.task_start(self.task, hw.Clock.HARDWARE_CLOCK_0, b.sample_rate, hw.HIL.INFINITE)
        except hw.HILError as exc:
            err = self._hil_error("start-up", exc)
            self._teardown()
            card.close()
            self.card = None
            raise err from None
        self._k = -1

    def _read(self):
        hw = self.hw
        try:
            self.card.task_read_encoder(self.task, 1, self._counts)
            alive = self.card.watchdog_reload()
        except hw.HILError as exc:
            raise self._hil_error("task_read_encoder", exc) from None
        if not alive:
            raise RigError("the HIL watchdog expired: the board has set the motors to 0 V")
        self._k += 1
        return self._k * self.sample_time, self._offsets + self._gains * self._counts

    @property
    def counts(self) -> np.ndarray:
        """Counts of the last sample (model order: travel, elevation, pitch)."""
        return self._counts.copy()

    def _write(self, v_b: float, v_f: float) -> None:
        amp, d = self._amp, self._dac
        self._volts[0] = dac_volts(v_b, amp, d)
        self._volts[1] = dac_volts(v_f, amp, d)
        try:
            self.card.write_analog(self._ao, 2, self._volts)
        except self.hw.HILError as exc:
            raise self._hil_error("write_analog", exc) from None

    def _teardown(self) -> None:
        # Every step runs even if an earlier one fails: the motors must end at 0 V.
        card, hw = self.card, self.hw
        steps = []
        if self.task is not None:
            steps += [("task_stop", lambda: card.task_stop(self.task)),
                      ("task_delete", lambda: card.task_delete(self.task))]
        steps += [("watchdog_stop", card.watchdog_stop),
                  ("watchdog_clear", card.watchdog_clear),
                  ("write_analog 0 V", lambda: card.write_analog(self._ao, 2, self._zeros))]
        for name, step in steps:
            try:
                step()
            except hw.HILError as exc:
                self.shutdown_errors.append(f"{name}: {exc.get_error_message()}")
        self.task = None

    def zero_outputs(self) -> None:
        # On shutdown 0 V must be attempted even when the board refuses (expired watchdog:
        # then the board already holds 0 V); the refusal is recorded, not raised.
        if self.started and self.card is not None:
            try:
                self._write(0.0, 0.0)
            except RigError as exc:
                self.shutdown_errors.append(str(exc))
            self.last_voltages = (0.0, 0.0)

    def _stop(self) -> None:
        if self.card is not None:
            self._teardown()

    def _close(self) -> None:
        if self.card is not None:
            try:
                self.card.close()
            except self.hw.HILError as exc:
                self.shutdown_errors.append(f"close: {exc.get_error_message()}")
            self.card = None

    def info(self) -> dict:
        b = self.config.board
        return super().info() | {"board": b.type, "identifier": b.identifier,
                                 "config": self.config.source,
                                 "watchdog_timeout": b.watchdog_timeout,
                                 "shutdown_errors": list(self.shutdown_errors)}
