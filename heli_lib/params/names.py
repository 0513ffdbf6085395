"""The order of the mechanical parameters in the vector that generated code takes.

Kept free of SymPy: the symbolic model makes its symbols from these names, the numeric
runtime packs :class:`~heli_lib.params.Parameters` into a float vector in this order.
"""
from __future__ import annotations

GEOMETRY = ("a_h", "a_z3", "a_x3", "a_y4", "a_y5", "z_m4", "z_m5", "g")
INERTIA_KEYS = ("xx", "xy", "xz", "yy", "yz", "zz")


def body_names(i: int) -> tuple[str, ...]:
    """Parameter names of body ``i``: mass, centre-of-mass offset, inertia entries.

    >>> body_names(2)[:4]
    ('m2', 'x2', 'y2', 'z2')
    """
    return (f"m{i}", f"x{i}", f"y{i}", f"z{i}") + tuple(f"I{i}{k}" for k in INERTIA_KEYS)


PARAM_NAMES: tuple[str, ...] = GEOMETRY + body_names(1) + body_names(2) + body_names(3)
