"""Fake ``quanser.hardware``: the HIL class of the Quanser SDK over a simulated helicopter.

Same class, method names, signatures, buffer conventions, error codes and rules as
Quanser's published Python API (channel arrays ``np.uint32``, counts ``np.int32``, volts
``np.float64``, digital values ``np.int8``); see :mod:`quanser.hardware.hil` for the rules it
enforces. Instead of a board it runs the full-plant simulator: the voltages written to the
analog outputs, times the amplifier gain, drive the motors while the amplifier is enabled,
and the encoder counts come from the simulated angles in Quanser's sign conventions and
usual wiring (encoders 0, 1, 2 = travel, pitch, elevation; analog outputs 0, 1 = front,
back motor).

``FAKE`` (a :class:`FakeWorld`) holds what the fake adds for tests: the plant factory, fault
injection, the boards' remembered state and a record of every card opened.
"""
from .enumerations import Clock, DigitalState, EncoderQuadratureMode, IntegerProperty
from .exceptions import HILError
from .world import BOARDS, FAKE, FakeWorld
from .hil import HIL

__all__ = ["HIL", "HILError", "Clock", "DigitalState", "EncoderQuadratureMode",
           "IntegerProperty", "FAKE", "FakeWorld", "BOARDS"]
