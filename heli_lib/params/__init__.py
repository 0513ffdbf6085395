"""Rig parameters: the shipped defaults, a rig's own TOML file, validation, composition."""
from .names import PARAM_NAMES
from .parameters import LUMPED_KEYS, Actuator, Friction, Lumped, ParameterError, Parameters
from .parts import Part, RigidBody, compose

__all__ = ["PARAM_NAMES", "Parameters", "ParameterError", "Friction", "Actuator", "Part",
           "RigidBody", "compose", "Lumped", "LUMPED_KEYS"]
