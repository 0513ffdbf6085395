"""heli_lib on the lab rig: one interface, a simulated rig and the Quanser HIL rig.

:func:`connect` returns a rig that reads the encoder angles and writes the motor voltages on
a sample clock (:class:`~heli_lib.rig.base.Rig`). ``"sim"``, the default, is the full-plant
simulator with quantizing, noisy encoders, in real time or faster; ``"quanser"`` is the
helicopter on a Quanser HIL board, configured by a rig file. :class:`~heli_lib.rig.loop.Loop`
flies a controller along a :class:`~heli_lib.rig.plan.FlightPlan` under the checks of
:mod:`heli_lib.rig.safety` and logs every sample. :func:`heli_lib.rig.preflight.preflight`
(``heli rig check``) checks a lab rig before its first flight, with the amplifier disabled.

Nothing here imports SymPy; the Quanser SDK is imported only when a Quanser rig is made.

Examples
--------
>>> import math
>>> rig = connect("sim", speedup=math.inf)
>>> rig.kind, rig.sample_time
('sim', 0.001)
>>> connect("usb")
Traceback (most recent call last):
...
heli_lib.rig.base.RigError: unknown rig kind 'usb'; use 'sim' or 'quanser'
"""
from __future__ import annotations

from pathlib import Path

from .base import Rig, RigError
from .config import RigConfig, RigConfigError

__all__ = ["connect", "Rig", "RigError", "RigConfig", "RigConfigError", "KINDS"]

KINDS = ("sim", "quanser")


def connect(kind: str = "sim", config: RigConfig | str | Path | None = None, **kw) -> Rig:
    """A rig of ``kind`` ("sim" or "quanser"), configured by ``config`` (a rig file or object).

    Keyword arguments go to :class:`~heli_lib.rig.sim_rig.SimRig` (``params``, ``speedup``,
    ``noise_counts``, ``seed``, ``plant``) or :class:`~heli_lib.rig.quanser.QuanserRig`
    (``samples_in_buffer``). The configuration is validated here, before any board is touched.
    """
    if kind not in KINDS:
        raise RigError(f"unknown rig kind {kind!r}; use 'sim' or 'quanser'")
    if config is not None and not isinstance(config, RigConfig):
        config = RigConfig.from_toml(config)
    if kind == "sim":
        from .sim_rig import SimRig

        return SimRig(config, **kw)
    from .quanser import QuanserRig

    return QuanserRig(config, **kw)
