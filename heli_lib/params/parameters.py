"""The rig's parameters: read from a parts-based TOML file, validated, composed into bodies."""
from __future__ import annotations

import dataclasses
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..actuator import LIMIT_KEYS, Actuator, read_limits
from ..tomlfile import finite_number, load_toml
from .names import GEOMETRY, PARAM_NAMES
from .parts import Part, RigidBody, compose, cylinder_x_inertia, sphere_inertia

__all__ = ["Parameters", "ParameterError", "Friction", "Actuator", "Lumped", "LUMPED_KEYS"]

_MOTOR_TOL = 1e-6  # m: a motor part must sit where the geometry says, to a micrometre


class ParameterError(ValueError):
    """A parameter file or value is invalid; the message names the file, the key and the problem."""


@dataclass(frozen=True)
class Friction:
    """Stick-slip friction per joint (travel, elevation, pitch)."""

    viscous: np.ndarray
    coulomb: np.ndarray
    static_ratio: float

    @property
    def static(self) -> np.ndarray:
        """Breakaway torques, N m."""
        return self.static_ratio * self.coulomb


#: Keys of a parameter file's optional ``[lumped]`` section: the coefficients of (27) (d in
#: kg m², a in N m, lengths in m), a4 = g m3 y3 of an off-axis body and a_dy = (a_y4 - a_y5)/2
#: of unequal motor arms, in the scale that the
#: file's K_f sets (identification determines them only up to a common factor).
LUMPED_KEYS = ("d11", "d22", "d33", "a1", "a2", "a3", "a4", "a_x", "a_y", "a_dy")


@dataclass(frozen=True)
class Lumped:
    """Identified coefficients of the simplified model (27), used by the controller as given.

    A parameter file from ``heli identify fit`` carries them in ``[lumped]``; the controller
    then takes (27) from them instead of composing it from the bodies, which stay the
    start file's (the full-plant simulator and the plots use those).

    >>> Lumped(1.0, 2.0, 0.05, -0.7, 0.3, 0.15, 0.0, 0.66, 0.178).d22
    2.0
    """

    d11: float
    d22: float
    d33: float
    a1: float
    a2: float
    a3: float
    a4: float
    a_x: float
    a_y: float
    a_dy: float = 0.0

    def to_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in LUMPED_KEYS}


@dataclass(frozen=True)
class Parameters:
    """All parameters of a rig.

    Attributes hold the geometry of book/notation.md (``a_h``, ``a_z3``, ``a_x3``, ``a_y4``, ``a_y5``,
    ``z_m4``, ``z_m5``), gravity ``g``, the three composed ``bodies``, ``friction``,
    ``actuator`` and the ``parts`` they were made of.

    Examples
    --------
    >>> p = Parameters.default()
    >>> round(p.bodies[2].mass, 3)          # helicopter body: Quanser's m_h
    1.15
    >>> p.vector().shape
    (38,)
    """

    a_h: float
    a_z3: float
    a_x3: float
    a_y4: float
    a_y5: float
    z_m4: float
    z_m5: float
    g: float
    bodies: tuple[RigidBody, RigidBody, RigidBody]
    friction: Friction
    actuator: Actuator
    parts: tuple[tuple[Part, ...], ...] = field(repr=False, default=())
    source: str = "default"
    lumped: Lumped | None = None

    # -- construction -------------------------------------------------------------------
    @classmethod
    def default(cls) -> "Parameters":
        """The Quanser-like defaults shipped with heli_lib (``params/default.toml``)."""
        text = resources.files("heli_lib.params").joinpath("default.toml").read_text()
        return cls.from_dict(tomllib.loads(text), source="heli_lib default.toml")

    @classmethod
    def from_toml(cls, path: str | Path) -> "Parameters":
        """Read a rig's parameter file (same layout as the shipped ``default.toml``)."""
        data = load_toml(path, ParameterError)
        return cls.from_dict(data, source=str(path))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<dict>") -> "Parameters":
        """Validate a parsed parameter file and compose the bodies."""
        return _Reader(source).read(data)

    # -- numeric views -------------------------------------------------------------------
    def values(self) -> dict[str, float]:
        """Every mechanical parameter by its model name (``PARAM_NAMES``)."""
        v = {k: float(getattr(self, k)) for k in GEOMETRY}
        for i, b in enumerate(self.bodies, start=1):
            v[f"m{i}"] = b.mass
            v[f"x{i}"], v[f"y{i}"], v[f"z{i}"] = (float(c) for c in b.com)
            I = b.inertia
            for key, (r, c) in zip(("xx", "xy", "xz", "yy", "yz", "zz"),
                                   ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
                v[f"I{i}{key}"] = float(I[r, c])
        return v

    def vector(self) -> np.ndarray:
        """The parameter vector, in ``PARAM_NAMES`` order, that generated code takes."""
        v = self.values()
        return np.array([v[k] for k in PARAM_NAMES])

    def replace(self, **changes: Any) -> "Parameters":
        """A copy with some fields changed (e.g. for parameter studies)."""
        return dataclasses.replace(self, **changes)


_TOP = {"geometry", "environment", "actuator", "friction", "body1", "body2", "body3", "lumped"}
_SECTIONS = {
    "geometry": GEOMETRY[:-1],
    "environment": ("g",),
    "actuator": ("K_f",) + LIMIT_KEYS,
    "friction": ("viscous", "coulomb", "static_ratio"),
}
_POSITIVE = {"a_h", "a_x3", "a_y4", "a_y5", "g", "K_f"}
#: Keys of earlier parameter files, and what they are called now (one schema with the rig file).
_RENAMED = {"actuator": {"v_max": "voltage_limit", "amp_gain": "amplifier_gain"}}
_NONNEG = {"a_z3"}
_PART_KEYS = {"name", "mass", "position", "inertia", "shape", "role"}


class _Reader:
    def __init__(self, source: str):
        self.source = source

    def fail(self, key: str, problem: str):
        raise ParameterError(f"{self.source}: {key}: {problem}")

    def number(self, key: str, value: Any) -> float:
        return finite_number(value, key, self.fail)

    def vector(self, key: str, value: Any, n: int = 3) -> np.ndarray:
        if not isinstance(value, list) or len(value) != n:
            self.fail(key, f"expected a list of {n} numbers, got {value!r}")
        return np.array([self.number(f"{key}[{i}]", v) for i, v in enumerate(value)])

    def table(self, data: Mapping, name: str) -> Mapping:
        if name not in data:
            self.fail(name, "missing section")
        t = data[name]
        if not isinstance(t, dict):
            self.fail(name, f"expected a table, got {type(t).__name__}")
        want = set(_SECTIONS[name])
        for k in t:
            if k in _RENAMED.get(name, {}):
                self.fail(f"{name}.{k}", f"renamed to {_RENAMED[name][k]!r} (the rig file's "
                          "[motors] uses the same names)")
            if k not in want:
                self.fail(f"{name}.{k}", f"unknown key (expected one of {sorted(want)})")
        for k in _SECTIONS[name]:
            if k not in t:
                self.fail(f"{name}.{k}", "missing key")
        return t

    def spd(self, key: str, inertia: np.ndarray) -> None:
        if not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12):
            self.fail(key, f"inertia not symmetric: {inertia.tolist()}")
        if np.linalg.eigvalsh(inertia).min() <= 0:
            self.fail(key, f"inertia not positive definite (eigenvalues "
                           f"{np.linalg.eigvalsh(inertia).round(9).tolist()})")

    def part(self, key: str, d: Any) -> Part:
        if not isinstance(d, dict):
            self.fail(key, "expected a table [[bodyN]] with name, mass, position, inertia or shape")
        for k in d:
            if k not in _PART_KEYS:
                self.fail(f"{key}.{k}", f"unknown key (expected one of {sorted(_PART_KEYS)})")
        for k in ("name", "mass", "position"):
            if k not in d:
                self.fail(f"{key}.{k}", "missing key")
        name = d["name"]
        if not isinstance(name, str):
            self.fail(f"{key}.name", f"expected a string, got {name!r}")
        key = f"{key} ({name})"
        m = self.number(f"{key}.mass", d["mass"])
        if m <= 0:
            self.fail(f"{key}.mass", f"mass must be positive, got {m}")
        pos = self.vector(f"{key}.position", d["position"])
        if ("inertia" in d) == ("shape" in d):
            self.fail(key, "give exactly one of 'inertia' and 'shape'")
        if "inertia" in d:
            I = d["inertia"]
            if isinstance(I, list) and len(I) == 3 and all(isinstance(r, list) for r in I):
                I = np.array([self.vector(f"{key}.inertia[{i}]", r) for i, r in enumerate(I)])
            else:
                I = np.diag(self.vector(f"{key}.inertia", I))
        else:
            I = self.shape(f"{key}.shape", d["shape"], m)
        self.spd(f"{key}.inertia", I)
        role = d.get("role")
        if role not in (None, "back_motor", "front_motor"):
            self.fail(f"{key}.role", f"unknown role {role!r} (back_motor or front_motor)")
        return Part(name, m, pos, I, role)

    def shape(self, key: str, s: Any, m: float) -> np.ndarray:
        if not isinstance(s, dict) or "kind" not in s:
            self.fail(key, "expected a table with 'kind' = 'cylinder_x' or 'sphere'")
        kind = s["kind"]
        need = {"cylinder_x": ("radius", "length"), "sphere": ("radius",)}
        if kind not in need:
            self.fail(f"{key}.kind", f"unknown shape {kind!r} (cylinder_x or sphere)")
        for k in s:
            if k != "kind" and k not in need[kind]:
                self.fail(f"{key}.{k}", f"unknown key for {kind}")
        dims = []
        for k in need[kind]:
            if k not in s:
                self.fail(f"{key}.{k}", "missing key")
            v = self.number(f"{key}.{k}", s[k])
            if v <= 0:
                self.fail(f"{key}.{k}", f"length must be positive, got {v}")
            dims.append(v)
        return cylinder_x_inertia(m, *dims) if kind == "cylinder_x" else sphere_inertia(m, *dims)

    def read(self, data: Mapping) -> Parameters:
        for k in data:
            if k not in _TOP:
                self.fail(k, f"unknown section (expected one of {sorted(_TOP)})")
        vals: dict[str, Any] = {}
        for sec in ("geometry", "environment"):
            t = self.table(data, sec)
            for k in _SECTIONS[sec]:
                v = self.number(f"{sec}.{k}", t[k])
                if k in _POSITIVE and v <= 0:
                    self.fail(f"{sec}.{k}", f"must be positive, got {v}")
                if k in _NONNEG and v < 0:
                    self.fail(f"{sec}.{k}", f"length must not be negative, got {v}")
                vals[k] = v
        act = self.table(data, "actuator")
        K_f = self.number("actuator.K_f", act["K_f"])
        if K_f <= 0:
            self.fail("actuator.K_f", f"must be positive, got {K_f}")
        limits = read_limits(act, "actuator", lambda v, key: self.number(key, v), self.fail)
        fr = self.table(data, "friction")
        visc = self.vector("friction.viscous", fr["viscous"])
        coul = self.vector("friction.coulomb", fr["coulomb"])
        ratio = self.number("friction.static_ratio", fr["static_ratio"])
        for k, v in (("viscous", visc), ("coulomb", coul)):
            if (v < 0).any():
                self.fail(f"friction.{k}", f"must not be negative, got {v.tolist()}")
        if ratio < 1:
            self.fail("friction.static_ratio", f"breakaway must be at least Coulomb (>= 1), got {ratio}")
        parts = []
        for i in (1, 2, 3):
            name = f"body{i}"
            lst = data.get(name)
            if not lst:
                self.fail(name, "missing: give at least one [[%s]] part" % name)
            if not isinstance(lst, list):
                self.fail(name, "expected an array of tables [[%s]]" % name)
            parts.append(tuple(self.part(f"{name}[{j}]", d) for j, d in enumerate(lst)))
        self.motors(parts, vals)
        bodies = tuple(compose(list(ps)) for ps in parts)
        for i, b in enumerate(bodies, start=1):
            self.spd(f"body{i}", b.inertia)
        lumped = self.lumped(data["lumped"]) if "lumped" in data else None
        return Parameters(
            **{k: vals[k] for k in GEOMETRY},
            bodies=bodies,
            friction=Friction(visc, coul, ratio),
            actuator=Actuator(K_f, **limits),
            parts=tuple(parts),
            source=self.source,
            lumped=lumped,
        )

    def lumped(self, t: Any) -> Lumped:
        """``[lumped]``: every key of :data:`LUMPED_KEYS` (a4 and a_dy may be left out: 0)."""
        if not isinstance(t, dict):
            self.fail("lumped", f"expected a table, got {type(t).__name__}")
        for k in t:
            if k not in LUMPED_KEYS:
                self.fail(f"lumped.{k}", f"unknown key (expected one of {list(LUMPED_KEYS)})")
        vals = {}
        for k in LUMPED_KEYS:
            if k not in t:
                if k in ("a4", "a_dy"):
                    vals[k] = 0.0
                    continue
                self.fail(f"lumped.{k}", "missing key")
            vals[k] = self.number(f"lumped.{k}", t[k])
        for k in ("d11", "d22", "d33", "a_x", "a_y"):
            if vals[k] <= 0:
                self.fail(f"lumped.{k}", f"must be positive, got {vals[k]}")
        return Lumped(**vals)

    def motors(self, parts, vals) -> None:
        """Motor parts must be in body 3, one of each, where the geometry puts them."""
        where = {"back_motor": np.array([-vals["a_x3"], -vals["a_y4"], vals["z_m4"]]),
                 "front_motor": np.array([-vals["a_x3"], vals["a_y5"], vals["z_m5"]])}
        for i, ps in enumerate(parts, start=1):
            for p in ps:
                if p.role and i != 3:
                    self.fail(f"body{i} ({p.name}).role", f"{p.role} must be a part of body3")
        for role, expect in where.items():
            found = [p for p in parts[2] if p.role == role]
            if len(found) != 1:
                self.fail("body3", f"expected exactly one part with role = {role!r}, found {len(found)}")
            if np.abs(found[0].position - expect).max() > _MOTOR_TOL:
                self.fail(f"body3 ({found[0].name}).position",
                          f"motor positions inconsistent: {found[0].position.tolist()} but geometry "
                          f"(a_x3, a_y4/a_y5, z_m4/z_m5) puts the {role.replace('_', ' ')} at "
                          f"{expect.tolist()}")
