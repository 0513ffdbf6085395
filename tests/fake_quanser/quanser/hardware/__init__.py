"""Fake ``quanser.hardware``: the HIL class of the Quanser SDK over a simulated helicopter.

Same class, method names, signatures and buffer conventions as Quanser's published Python
API (channel arrays ``np.uint32``, counts ``np.int32``, volts ``np.float64``). Instead of a
board it runs the full-plant simulator: the voltages written to the analog outputs, times the
amplifier gain, drive the motors, and the encoder counts come from the simulated angles in
Quanser's sign conventions and usual wiring (encoders 0, 1, 2 = travel, pitch, elevation;
analog outputs 0, 1 = front, back motor). ``task_read_encoder`` returns at once and
advances simulated time by one sample.

``FAKE`` (a :class:`FakeWorld`) holds what the fake adds for tests: the plant factory, fault
injection and a record of every card opened.
"""
from .enumerations import Clock, DigitalState, EncoderQuadratureMode
from .exceptions import HILError
from .world import FAKE, FakeWorld
from .hil import HIL

__all__ = ["HIL", "HILError", "Clock", "DigitalState", "EncoderQuadratureMode", "FAKE",
           "FakeWorld"]
