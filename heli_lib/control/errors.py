"""Errors of the control package: all are ``ValueError`` s whose message says what and where."""
from __future__ import annotations

__all__ = ["ControlError", "ModelStructureError", "InfeasibleReferenceError", "SingularityError",
           "NoPitchSolutionError"]


class ControlError(ValueError):
    """Base class: a reference, a configuration or a rig the controller cannot handle."""


class ModelStructureError(ControlError):
    """The rig's parameters violate an assumption of the simplified model (27)."""


class _Located(ControlError):
    """An error at a time ``t`` concerning ``quantity`` against ``limit``."""

    def __init__(self, t: float, quantity: str, value: float, limit: str, hint: str = ""):
        self.t, self.quantity, self.value, self.limit = float(t), quantity, float(value), limit
        msg = f"at t = {self.t:.4f} s: {quantity} = {self.value:.6g} violates {limit}"
        super().__init__(msg + (f" ({hint})" if hint else ""))


class InfeasibleReferenceError(_Located):
    """A reference needs voltages, pitch or elevation outside the rig's limits.

    >>> str(InfeasibleReferenceError(12.5, "V_b", 25.1, "|V| <= 24 V"))
    'at t = 12.5000 s: V_b = 25.1 violates |V| <= 24 V'
    """


class SingularityError(_Located):
    """The controller or the flat parametrization is near a singular configuration."""


class NoPitchSolutionError(_Located):
    """The implicit equation for the pitch q3 has no root in (-90°, 90°)."""
