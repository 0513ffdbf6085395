"""heli_lib: modeling and flatness-based control of the Quanser 3-DOF laboratory helicopter.

The numeric API (``Parameters``, ``HelicopterModel``) runs on generated code and never
imports SymPy; the symbolic derivation lives in :mod:`heli_lib.symbolic`.

>>> import heli_lib
>>> m = heli_lib.HelicopterModel(heli_lib.Parameters.default())
>>> m.mass_matrix([0.0, 0.0, 0.0]).shape
(3, 3)
"""
__version__ = "0.1.0"

from .params import ParameterError, Parameters  # noqa: E402


def __getattr__(name: str):
    # HelicopterModel loads the generated code; import it on first use only.
    if name == "HelicopterModel":
        from .model import HelicopterModel

        return HelicopterModel
    raise AttributeError(f"module 'heli_lib' has no attribute {name!r}")


__all__ = ["Parameters", "ParameterError", "HelicopterModel", "__version__"]
