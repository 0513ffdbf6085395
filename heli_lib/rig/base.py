"""The interface every rig implements: read angles, write voltages, on a sample clock.

A rig is used in three phases::

    rig.start()                  # configure the board, zero the encoders, start clock and watchdog
    rig.enable_motors()          # amplifier on (after the start-up check at 0 V)
    t, q = rig.read()            # blocks until the next sample; q in model angles (rad)
    rig.write(V_b, V_f)          # motor voltages (V), back and front motor
    rig.stop()                   # 0 V at once, stop clock and watchdog (idempotent)
    rig.close()                  # release the board (idempotent; calls stop first)

``with rig:`` starts the rig and always stops and closes it, whatever happens inside.

Examples
--------
>>> class Still(Rig):
...     kind = "still"
...     def _start(self): self.t = 0.0
...     def _read(self):
...         self.t += self.sample_time
...         return self.t, np.zeros(3)
...     def _write(self, v_b, v_f): pass
>>> with Still(sample_time=0.001) as rig:
...     t, q = rig.read()
...     rig.write(1.0, 2.0)
...     last = rig.last_voltages
>>> t, last, rig.last_voltages
(0.001, (1.0, 2.0), (0.0, 0.0))
"""
from __future__ import annotations

import abc

import numpy as np

__all__ = ["Rig", "RigError"]


class RigError(RuntimeError):
    """The rig cannot be used: missing driver, board not found, used in the wrong state."""


class Rig(abc.ABC):
    """Base class of the rigs; subclasses implement ``_start``, ``_read``, ``_write``.

    Parameters
    ----------
    sample_time : float
        Sample period in s (1 ms on the lab rig, as in the paper).
    """

    kind = "abstract"
    #: True when the rig drives real motors (the CLI asks before it starts such a rig).
    real_motors = False

    def __init__(self, sample_time: float = 1e-3):
        if not sample_time > 0:
            raise RigError(f"sample_time must be positive, got {sample_time!r}")
        self.sample_time = float(sample_time)
        self.started = False
        self.closed = False
        self.last_voltages: tuple[float, float] = (0.0, 0.0)
        self.samples = 0

    # -- what subclasses implement ---------------------------------------------------------
    @abc.abstractmethod
    def _start(self) -> None:
        """Configure hardware or simulation; the rig is at rest with 0 V afterwards."""

    @abc.abstractmethod
    def _read(self) -> tuple[float, np.ndarray]:
        """Block until the next sample; return (time in s, model angles in rad)."""

    @abc.abstractmethod
    def _write(self, v_b: float, v_f: float) -> None:
        """Apply motor voltages (already limited by the caller)."""

    def _enable_motors(self) -> None:
        """Switch the amplifier on (rigs without an enable input: nothing to do)."""

    def _stop(self) -> None:
        """Stop clock and watchdog (after 0 V has been written)."""

    def _close(self) -> None:
        """Release the hardware."""

    # -- public API ------------------------------------------------------------------------
    def start(self) -> "Rig":
        """Start the sample clock (and the watchdog); returns the rig."""
        if self.closed:
            raise RigError(f"{self.kind} rig: already closed")
        if not self.started:
            self._start()
            self.started = True
        return self

    def enable_motors(self) -> None:
        """Let voltages reach the motors (the lab rig: drive the amplifier's enable lines).

        Call it after :meth:`start` and the start-up check; :meth:`stop` disables again.
        """
        if not self.started:
            raise RigError(f"{self.kind} rig: enable_motors() before start()")
        self._enable_motors()

    def read(self) -> tuple[float, np.ndarray]:
        """Wait for the next sample; return ``(t, q)`` with q = [q1, q2, q3] in rad."""
        if not self.started:
            raise RigError(f"{self.kind} rig: read() before start()")
        t, q = self._read()
        self.samples += 1
        return t, q

    def write(self, v_b: float, v_f: float) -> None:
        """Apply motor voltages V_b (back) and V_f (front), in V at the motor."""
        if not self.started:
            raise RigError(f"{self.kind} rig: write() before start()")
        self._write(float(v_b), float(v_f))
        self.last_voltages = (float(v_b), float(v_f))

    def zero_outputs(self) -> None:
        """Write 0 V to both motors now (safe to call in any state after start)."""
        if self.started:
            self._write(0.0, 0.0)
            self.last_voltages = (0.0, 0.0)

    def stop(self) -> None:
        """0 V at once, then stop the clock and the watchdog. Safe to call twice."""
        if not self.started:
            return
        try:
            self.zero_outputs()
        finally:
            self.started = False
            self._stop()

    def close(self) -> None:
        """Stop and release the rig. Safe to call twice."""
        if self.closed:
            return
        try:
            self.stop()
        finally:
            self.closed = True
            self._close()

    def info(self) -> dict:
        """What the run log records about this rig."""
        return {"kind": self.kind, "sample_time": self.sample_time}

    def __enter__(self) -> "Rig":
        return self.start()

    def __exit__(self, *exc) -> None:
        self.close()
