"""Write a :class:`~heli_lib.params.Parameters` back as a parameter file (the reader's layout).

Each body is written part by part (name, role, mass, position, full inertia matrix), so a
file read back composes into the same bodies; an identified ``[lumped]`` section is kept.

>>> import tempfile, pathlib
>>> from heli_lib.params import Parameters
>>> path = pathlib.Path(tempfile.mkdtemp()) / "copy.toml"
>>> write_toml(Parameters.default(), path, header="a copy of the defaults")
>>> q = Parameters.from_toml(path)
>>> bool((q.vector() == Parameters.default().vector()).all())
True
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ..actuator import LIMIT_KEYS
from .names import GEOMETRY

__all__ = ["to_dict", "write_toml"]


def _floats(a) -> list:
    return np.asarray(a, float).tolist()


def to_dict(p) -> dict[str, Any]:
    """The parameter file's tables for ``p`` (plain Python values)."""
    out: dict[str, Any] = {
        "geometry": {k: float(getattr(p, k)) for k in GEOMETRY[:-1]},
        "environment": {"g": float(p.g)},
        "actuator": {"K_f": float(p.actuator.K_f)}
        | {k: float(getattr(p.actuator, k)) for k in LIMIT_KEYS},
        "friction": {"viscous": _floats(p.friction.viscous), "coulomb": _floats(p.friction.coulomb),
                     "static_ratio": float(p.friction.static_ratio)},
    }
    if not p.parts:
        raise ValueError("write_toml: these parameters carry no parts to write")
    for i, parts in enumerate(p.parts, start=1):
        rows = []
        for part in parts:
            d: dict[str, Any] = {"name": part.name}
            if part.role:
                d["role"] = part.role
            d.update(mass=float(part.mass), position=_floats(part.position),
                     inertia=_floats(part.inertia))
            rows.append(d)
        out[f"body{i}"] = rows
    if getattr(p, "lumped", None) is not None:
        out["lumped"] = p.lumped.to_dict()
    return out


def write_toml(p, path: str | Path, header: str = "") -> None:
    """Write ``p`` to ``path`` (atomically: a reader never sees half a file)."""
    import tomli_w

    path = Path(path)
    text = "".join(f"# {ln}\n" for ln in header.splitlines()) + tomli_w.dumps(to_dict(p))
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
