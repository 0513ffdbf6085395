"""The ``quanser`` rig: the lab helicopter on a Quanser HIL board (Q8-USB and relatives).

It talks to the board through the Quanser SDK's Python package ``quanser.hardware``, which
is imported only when a Quanser rig is created (it is not on PyPI; without it the error
says how to install it). Start-up follows the SDK's rules and what QUARC's own model of the
3-DOF helicopter does on a Q8-USB:

1. open the board named in the rig file and call ``watchdog_clear`` at once, ignoring
   only error 599 (the card has no ``watchdog_clear``): a board left expired by a crashed
   run refuses every output until it is cleared;
2. set the analog output ranges to +-10 V where the board supports it, and write 0 V to
   every analog output;
3. make the amplifier's enable lines digital outputs (``set_digital_directions``) and
   write 0 to them: the amplifier stays off;
4. set the three encoders to 4X quadrature and zero them (the body must lie at rest);
5. configure the watchdog's expiration state of *every* analog output (0 V) and *every*
   digital output (tristate): the Q8 series accepts all or none (error 614 otherwise),
   and the board's channel counts come from the rig file;
6. create the encoder reader task, start the watchdog, and start the task on hardware
   clock 0 at the rig's sample rate, for ``HIL.INFINITE`` samples (0x7fffffff; older SDKs
   lack the constant, so the literal is the fallback).

:meth:`~heli_lib.rig.base.Rig.enable_motors` then drives the enable lines high; the loop
calls it only after the start-up check at 0 V has passed. If the loop stalls longer than
the watchdog timeout, the board itself sets every analog output to 0 V and every digital
output tristate, which also cuts the amplifier: a second, hardware stop.

Each :meth:`read` blocks in ``task_read_encoder`` until the board's clock delivers the next
sample, checks that one sample was read (0 means the task stopped: a fault, never a reuse
of the last counts), reloads the watchdog, and converts counts to model angles with the
rig file's signs and offsets. A stall longer than the task buffer makes the next read fail
with BUFFER_OVERFLOW (111), reported as "the loop stalled for more than N ms".
:meth:`write` sends ``motor voltage / amplifier gain`` to the DACs.

Shutdown: 0 V to the motors, 0 to the enable lines, stop and delete the task, stop the
watchdog, close. Every step is attempted even if one fails; failures are collected in
``shutdown_errors`` (and the run log), never raised over the error that caused the stop.
There is no ``watchdog_clear`` at shutdown: a board that expired stays in its safe
expiration state until the next start-up clears it.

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

__all__ = ["QuanserRig", "INSTALL_HINT", "INFINITE", "DAC_RANGE", "import_hardware"]

INSTALL_HINT = (
    "The Quanser backend needs the Quanser SDK's Python package `quanser` (module "
    "quanser.hardware), which is not on PyPI. Install the Quanser SDK for your system "
    "(https://github.com/quanser/quanser_sdk_linux or Quanser's installer for Windows), then "
    "install its Python wheels into this environment, e.g. `python -m pip install --upgrade "
    "--find-links \"$QSDK_DIR/python\" \"$QSDK_DIR\"/python/quanser_*.whl` (QSDK_DIR is the "
    "SDK's folder). Use `--rig sim` to run on the simulated rig instead."
)

#: ``HIL.INFINITE`` of the SDK: ``task_start``'s ``num_samples`` is a t_uint32, so "run
#: until stopped" is 0x7fffffff (never -1). Used when an older SDK lacks the constant.
INFINITE = 0x7FFFFFFF
#: Analog output range set at start-up (V), as QUARC does.
DAC_RANGE = 10.0
#: Quanser error codes (``quanser.common.ErrorCode``) the backend tells apart.
ERR_BUFFER_OVERFLOW = 111
ERR_HIL_SET_ANALOG_OUTPUT_RANGES_NOT_SUPPORTED = 461
ERR_HIL_WATCHDOG_IS_EXPIRED = 598
ERR_HIL_WATCHDOG_CLEAR = 599


def import_hardware(module: str = "quanser.hardware"):
    """Import ``quanser.hardware`` now, or raise :class:`RigError` with :data:`INSTALL_HINT`."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise RigError(f"{INSTALL_HINT} (import failed: {exc})") from None


def _code(exc) -> int | None:
    """The positive Quanser error code of a HILError (the SDK stores it negative)."""
    code = getattr(exc, "error_code", None)
    return abs(int(code)) if code is not None else None


class QuanserRig(Rig):
    """The lab rig on a Quanser HIL board.

    Parameters
    ----------
    config : RigConfig or path
        The rig file (board, wiring, signs, offsets, limits); validated before the board is
        opened.
    samples_in_buffer : int, optional
        Size of the task buffer (default: 0.1 s of samples). A loop that falls behind reads
        buffered samples late (the loop counts deadline misses); one that falls behind by
        more than the buffer gets a buffer-overflow fault.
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
        cfg, b = self.config, self.config.board
        self.samples_in_buffer = int(samples_in_buffer or max(2, round(0.1 * b.sample_rate)))
        self.card = None
        self.task = None
        self.shutdown_errors: list[str] = []
        #: whether the board was found expired at start-up (and cleared); None: unknown
        self.board_was_expired: bool | None = None
        self.amplifier_enabled = False
        self._enc = cfg.encoder_channels                      # np.uint32, model order
        self._ao = cfg.analog_channels                        # np.uint32, (back, front)
        self._ao_all = np.arange(b.analog_outputs, dtype=np.uint32)
        self._do_all = np.arange(b.digital_outputs, dtype=np.uint32)
        self._enable = np.array(b.enable_lines, dtype=np.uint32)
        self._counts = np.zeros(3, dtype=np.int32)
        self._volts = np.zeros(2, dtype=np.float64)
        self._zeros = np.zeros(2, dtype=np.float64)
        self._gains = np.array([e.gain for e in cfg.encoders])
        self._offsets = cfg.rest_angles
        self._amp = cfg.motors.amplifier_gain
        self._dac = cfg.motors.dac_limit
        self._k = -1

    # -- errors ----------------------------------------------------------------------------
    def _describe(self, exc) -> str:
        if hasattr(exc, "get_error_message"):
            return f"{exc.get_error_message()} (Quanser error {_code(exc)})"
        return f"{type(exc).__name__}: {exc}"

    def _hil_error(self, what: str, exc) -> RigError:
        b = self.config.board
        return RigError(f"{b.type} board {b.identifier!r}: {what} failed: {self._describe(exc)}")

    # -- start-up --------------------------------------------------------------------------
    def _start(self) -> None:
        hw, b = self.hw, self.config.board
        card = hw.HIL()
        try:
            card.open(b.type, b.identifier)
        except hw.HILError as exc:
            raise self._hil_error("open", exc) from None
        self.card = card
        self.shutdown_errors = []
        step = "start-up"
        try:
            for step, action in self._startup_steps(card):
                action()
        except Exception as exc:  # noqa: BLE001 - whatever failed, the board is left safe
            err = self._hil_error(step, exc)
            self._shutdown()
            self._close()
            raise err from None
        self._k = -1

    def _startup_steps(self, card):
        hw, b, spec = self.hw, self.config.board, self.config.board.spec
        n_ao, n_do, n_en = len(self._ao_all), len(self._do_all), len(self._enable)

        def clear():
            try:
                self.board_was_expired = bool(card.watchdog_is_expired())
            except hw.HILError as exc:
                if _code(exc) != ERR_HIL_WATCHDOG_IS_EXPIRED:
                    raise
            try:
                card.watchdog_clear()
            except hw.HILError as exc:
                if _code(exc) != ERR_HIL_WATCHDOG_CLEAR:   # "not supported by this card"
                    raise

        def ranges():
            if not spec.analog_output_ranges:
                return
            lo, hi = np.full(n_ao, -DAC_RANGE), np.full(n_ao, DAC_RANGE)
            try:
                card.set_analog_output_ranges(self._ao_all, n_ao, lo, hi)
            except hw.HILError as exc:
                if _code(exc) != ERR_HIL_SET_ANALOG_OUTPUT_RANGES_NOT_SUPPORTED:
                    raise

        def directions():
            if n_en:
                card.set_digital_directions(None, 0, self._enable, n_en)
                card.write_digital(self._enable, n_en, np.zeros(n_en, dtype=np.int8))

        def encoders():
            modes = np.full(3, hw.EncoderQuadratureMode.X4, dtype=np.int32)
            card.set_encoder_quadrature_mode(self._enc, 3, modes)
            card.set_encoder_counts(self._enc, 3, np.zeros(3, dtype=np.int32))

        def expiration():
            card.watchdog_set_analog_expiration_state(self._ao_all, n_ao, np.zeros(n_ao))
            states = np.full(n_do, hw.DigitalState.TRISTATE, dtype=np.int32)
            card.watchdog_set_digital_expiration_state(self._do_all, n_do, states)

        def task():
            self.task = card.task_create_encoder_reader(self.samples_in_buffer, self._enc, 3)

        def start():
            infinite = getattr(hw.HIL, "INFINITE", INFINITE)
            card.task_start(self.task, hw.Clock.HARDWARE_CLOCK_0, b.sample_rate, infinite)

        return [
            ("watchdog_clear", clear),
            ("set_analog_output_ranges", ranges),
            ("write_analog 0 V", lambda: card.write_analog(self._ao_all, n_ao, np.zeros(n_ao))),
            ("set_digital_directions (enable lines)", directions),
            ("encoder set-up", encoders),
            ("watchdog expiration states", expiration),
            ("task_create_encoder_reader", task),
            ("watchdog_start", lambda: card.watchdog_start(b.watchdog_timeout)),
            ("task_start", start),
        ]

    def _enable_motors(self) -> None:
        n = len(self._enable)
        if self.card is None or self.task is None:
            raise RigError("quanser rig: enable_motors() before the board was started")
        if n:
            try:
                self.card.write_digital(self._enable, n, np.ones(n, dtype=np.int8))
            except self.hw.HILError as exc:
                raise self._hil_error("write_digital (enable lines high)", exc) from None
        self.amplifier_enabled = True

    # -- samples ---------------------------------------------------------------------------
    def _read(self):
        hw, card = self.hw, self.card
        try:
            n = card.task_read_encoder(self.task, 1, self._counts)
        except hw.HILError as exc:
            if _code(exc) == ERR_BUFFER_OVERFLOW:
                ms = 1e3 * self.samples_in_buffer * self.sample_time
                raise RigError(f"the loop stalled for more than {ms:.0f} ms: the board's "
                               f"encoder buffer ({self.samples_in_buffer} samples) overflowed "
                               f"(task_read_encoder: {self._describe(exc)})") from None
            raise self._hil_error("task_read_encoder", exc) from None
        if n != 1:
            try:
                expired = bool(card.watchdog_is_expired())
            except hw.HILError:
                expired = False
            why = (" after the HIL watchdog expired (every analog output 0 V, every digital "
                   "output tristate)" if expired else " (board disconnected or stopped?)")
            raise RigError(f"task_read_encoder read {n} samples instead of 1: the board's "
                           f"encoder task has stopped{why}; the last counts are not reused")
        try:
            alive = card.watchdog_reload()
        except hw.HILError as exc:
            raise self._hil_error("watchdog_reload", exc) from None
        if not alive:
            raise RigError("the HIL watchdog expired: the board has set every analog output "
                           "to 0 V and every digital output tristate (amplifier off)")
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

    # -- shutdown --------------------------------------------------------------------------
    def _shutdown(self) -> None:
        # Every step runs even if an earlier one fails: 0 V first, then the amplifier off.
        card, n = self.card, len(self._enable)
        if card is None:
            return
        steps = [("write_analog 0 V", lambda: card.write_analog(self._ao, 2, self._zeros))]
        if n:
            steps.append(("write_digital (enable lines low)",
                          lambda: card.write_digital(self._enable, n, np.zeros(n, dtype=np.int8))))
        if self.task is not None:
            task = self.task
            steps += [("task_stop", lambda: card.task_stop(task)),
                      ("task_delete", lambda: card.task_delete(task))]
        steps.append(("watchdog_stop", card.watchdog_stop))
        for name, step in steps:
            try:
                step()
            except Exception as exc:  # noqa: BLE001 - record and go on to the next step
                self.shutdown_errors.append(f"{name}: {self._describe(exc)}")
        self.task = None
        self.amplifier_enabled = False

    def zero_outputs(self) -> None:
        # On shutdown 0 V must be attempted even when the board refuses; the refusal is
        # recorded, not raised (after an expiry the board holds 0 V by itself).
        if self.started and self.card is not None:
            try:
                self._write(0.0, 0.0)
            except RigError as exc:
                self.shutdown_errors.append(str(exc))
            self.last_voltages = (0.0, 0.0)

    def _stop(self) -> None:
        self._shutdown()

    def _close(self) -> None:
        if self.card is not None:
            try:
                self.card.close()
            except Exception as exc:  # noqa: BLE001
                self.shutdown_errors.append(f"close: {self._describe(exc)}")
            self.card = None

    # -- pre-flight checks (heli rig check) ------------------------------------------------
    def board_channels(self) -> dict[str, int]:
        """Channel counts the open board reports (``get_integer_property``)."""
        hw = self.hw
        P = hw.IntegerProperty
        keys = {"encoder_inputs": P.NUMBER_OF_ENCODER_INPUTS,
                "analog_outputs": P.NUMBER_OF_ANALOG_OUTPUTS,
                "digital_outputs": P.NUMBER_OF_DIGITAL_OUTPUTS}
        props = np.array(list(keys.values()), dtype=np.int32)
        out = np.zeros(len(props), dtype=np.int32)
        try:
            self.card.get_integer_property(props, len(props), out)
        except hw.HILError as exc:
            raise self._hil_error("get_integer_property", exc) from None
        return dict(zip(keys, (int(x) for x in out)))

    def prove_watchdog(self, wait_factor: float = 3.0) -> list[tuple[str, bool, str]]:
        """Arm, let expire, see expired, clear: with the amplifier off, before any flight.

        Reads samples without reloading the watchdog (each read waits one sample period on
        the board's clock) until the board reports the expiry, for at most ``wait_factor``
        timeouts. Returns ``(item, passed, detail)`` for each step.
        """
        if not self.started or self.task is None:
            raise RigError("quanser rig: prove_watchdog() needs a started rig")
        if self.amplifier_enabled:
            raise RigError("quanser rig: the watchdog check runs with the amplifier disabled")
        card, hw = self.card, self.hw
        timeout = self.config.board.watchdog_timeout
        out: list[tuple[str, bool, str]] = []
        try:
            armed = bool(card.watchdog_reload()) and not card.watchdog_is_expired()
            out.append(("watchdog armed", armed,
                        f"timeout {timeout * 1e3:.0f} ms" if armed else "already expired"))
            if not armed:
                return out
            limit = int(np.ceil(wait_factor * timeout / self.sample_time - 1e-9))
            waited, expired = 0, False
            while waited < limit and not expired:
                if card.task_read_encoder(self.task, 1, self._counts) != 1:
                    out.append(("watchdog left to expire", False, "the encoder task stopped"))
                    return out
                waited += 1
                expired = bool(card.watchdog_is_expired())
            ms = waited * self.sample_time * 1e3
            out.append(("watchdog left to expire", expired,
                        f"expired after {ms:.0f} ms without reload" if expired else
                        f"still not expired after {ms:.0f} ms (timeout {timeout * 1e3:.0f} ms)"))
            if not expired:
                return out
            refused = not card.watchdog_reload()
            out.append(("watchdog reported expired", refused,
                        "watchdog_reload refused" if refused else
                        "watchdog_reload succeeded on an expired watchdog"))
            card.watchdog_clear()
            card.watchdog_reload()
            cleared = not card.watchdog_is_expired()
            if cleared and len(self._enable):
                n = len(self._enable)
                card.write_digital(self._enable, n, np.zeros(n, dtype=np.int8))
            out.append(("watchdog cleared", cleared,
                        "watchdog_clear restored access; the amplifier stays disabled"
                        if cleared else "still expired after watchdog_clear"))
        except hw.HILError as exc:
            out.append(("watchdog check", False, str(self._hil_error("watchdog check", exc))))
        return out

    def info(self) -> dict:
        b = self.config.board
        return super().info() | {"board": b.type, "identifier": b.identifier,
                                 "config": self.config.source,
                                 "watchdog_timeout": b.watchdog_timeout,
                                 "enable_lines": list(b.enable_lines),
                                 "board_was_expired": self.board_was_expired,
                                 "shutdown_errors": list(self.shutdown_errors)}
