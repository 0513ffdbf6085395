"""The pre-flight check of the lab rig (``heli rig check``), with the amplifier disabled.

Before the first flight on a rig (and after any change of wiring or rig file), lab staff run
:func:`preflight`. It never drives the amplifier's enable lines high, so the motors cannot
turn, and checks, item by item:

1. **start-up**: the board opens and takes the start-up of :class:`~heli_lib.rig.quanser.QuanserRig`
   (watchdog cleared, outputs 0 V, enable lines low, expiration state of every output,
   encoders zeroed, encoder task running);
2. **channel counts**: the board reports the encoder inputs, analog and digital outputs
   the rig file says (the watchdog set-up depends on them);
3. **live angles**: for ``seconds`` the angles are shown while a person moves each axis by
   hand; every ``expect`` (axis, motion) is checked with :func:`~heli_lib.rig.calibrate.check_move`;
4. **watchdog**: armed, left to expire, reported expired, cleared
   (:meth:`~heli_lib.rig.quanser.QuanserRig.prove_watchdog`);
5. **shutdown**: every shutdown step succeeded.

The rig may fly when every item passed.

Examples
--------
>>> CheckItem("channel counts", True, "8 encoder inputs").line()
'PASS  channel counts: 8 encoder inputs'
>>> all_passed([CheckItem("a", True, ""), CheckItem("b", None, "not reported")])
True
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Iterable

import numpy as np

from .base import RigError
from .calibrate import CalibrationError, check_move, record
from .config import AXES, RigConfig

__all__ = ["CheckItem", "preflight", "all_passed"]


@dataclass(frozen=True)
class CheckItem:
    """One item of the check: ``passed`` is True, False, or None (not applicable)."""

    name: str
    passed: bool | None
    detail: str

    def line(self) -> str:
        word = {True: "PASS", False: "FAIL", None: "SKIP"}[self.passed]
        return f"{word}  {self.name}: {self.detail}"


def all_passed(items: Iterable[CheckItem]) -> bool:
    """True when no item failed (the rig may fly)."""
    return all(it.passed is not False for it in items)


def preflight(config: RigConfig, seconds: float = 10.0,
              expect: Iterable[tuple[str, str]] = (),
              report: Callable[[CheckItem], None] | None = None,
              show: Callable[[float, np.ndarray], None] | None = None,
              **rig_kw) -> list[CheckItem]:
    """Run the pre-flight check on the Quanser rig of ``config``; returns the items.

    ``report(item)`` is called as each item is decided; ``show(t, q)`` sees every sample of
    the live-angle phase (model angles, rad).
    """
    from .quanser import QuanserRig

    items: list[CheckItem] = []

    def add(name, passed, detail):
        item = CheckItem(name, passed, detail)
        items.append(item)
        if report is not None:
            report(item)

    try:
        rig = QuanserRig(config, **rig_kw)
    except RigError as exc:
        add("Quanser SDK", False, str(exc))
        return items
    b = config.board
    try:
        rig.start()
    except RigError as exc:
        add("start-up", False, str(exc))
        rig.close()
        _shutdown_item(rig, add)
        return items
    try:
        was = {True: "; it had been left expired and was cleared", False: ""}.get(
            rig.board_was_expired, "")
        lines = ", ".join(map(str, b.enable_lines)) or "none"
        add("start-up", True, f"{b.type} {b.identifier!r} open{was}; all outputs 0 V, "
            f"enable lines ({lines}) low, watchdog armed ({b.watchdog_timeout * 1e3:.0f} ms) "
            f"with every output's expiration state, encoders zeroed")
        _channel_counts(rig, add)
        if seconds > 0:
            _live_angles(rig, seconds, list(expect), add, show)
        for name, passed, detail in rig.prove_watchdog():
            add(name, passed, detail)
    except RigError as exc:
        add("check", False, str(exc))
    finally:
        rig.close()
    _shutdown_item(rig, add)
    return items


def _shutdown_item(rig, add) -> None:
    if rig.shutdown_errors:
        add("shutdown", False, "; ".join(rig.shutdown_errors))
    else:
        add("shutdown", True, "0 V, enable lines low, task and watchdog stopped, board closed")


def _channel_counts(rig, add) -> None:
    b = rig.config.board
    want = {"encoder_inputs": b.encoder_inputs, "analog_outputs": b.analog_outputs,
            "digital_outputs": b.digital_outputs}
    try:
        got = rig.board_channels()
    except RigError as exc:
        add("channel counts", None, f"the board does not report them ({exc}); the rig file "
            f"says {_counts_text(want)}")
        return
    wrong = [k for k in want if got[k] != want[k]]
    if wrong:
        add("channel counts", False, f"the board has {_counts_text(got)}, the rig file says "
            f"{_counts_text(want)}: fix board.{wrong[0]}")
    else:
        add("channel counts", True, _counts_text(got) + ", as the rig file says")


def _counts_text(c: dict) -> str:
    return (f"{c['encoder_inputs']} encoder inputs, {c['analog_outputs']} analog outputs, "
            f"{c['digital_outputs']} digital outputs")


def _live_angles(rig, seconds, expect, add, show) -> None:
    n = max(2, int(round(seconds / rig.sample_time)))
    on_sample = None if show is None else (lambda k, q: show(k * rig.sample_time, q))
    samples = record(rig, n, on_sample=on_sample)
    span = np.degrees(samples.max(axis=0) - samples.min(axis=0))
    moved = ", ".join(f"{a} {math.degrees(lo):+.2f}..{math.degrees(hi):+.2f} deg (span {s:.2f})"
                      for a, lo, hi, s in zip(AXES, samples.min(axis=0), samples.max(axis=0),
                                              span))
    add("live angles", True, f"{n} samples: {moved}")
    for axis, motion in expect:
        try:
            add(f"sign of {axis}", True, check_move(samples, axis, motion))
        except CalibrationError as exc:
            add(f"sign of {axis}", False, str(exc))
