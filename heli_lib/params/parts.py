"""Rigid parts and their composition into bodies by the parallel-axis theorem."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def cylinder_x_inertia(m: float, r: float, l: float) -> np.ndarray:
    """Inertia of a solid cylinder of mass m, radius r, length l along x, about its centre.

    >>> cylinder_x_inertia(12.0, 1.0, 2.0).diagonal().tolist()
    [6.0, 7.0, 7.0]
    """
    side = m * (3 * r**2 + l**2) / 12
    return np.diag([m * r**2 / 2, side, side])


def sphere_inertia(m: float, r: float) -> np.ndarray:
    """Inertia 2/5 m r² I of a solid sphere about its centre.

    >>> sphere_inertia(5.0, 1.0).diagonal().tolist()
    [2.0, 2.0, 2.0]
    """
    return 0.4 * m * r**2 * np.eye(3)


@dataclass(frozen=True)
class Part:
    """A rigid part: mass, position of its centre of mass, inertia about that centre."""

    name: str
    mass: float
    position: np.ndarray
    inertia: np.ndarray
    role: str | None = None


@dataclass(frozen=True)
class RigidBody:
    """A body of the model: mass, centre-of-mass offset (book/notation.md convention), inertia about it."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray


def compose(parts: list[Part]) -> RigidBody:
    """Combine parts into one body: total mass, mass-weighted centre, parallel-axis inertia.

    >>> a = Part("a", 1.0, np.array([1.0, 0, 0]), np.zeros((3, 3)))
    >>> b = Part("b", 1.0, np.array([-1.0, 0, 0]), np.zeros((3, 3)))
    >>> body = compose([a, b])
    >>> body.com.tolist(), body.inertia.diagonal().tolist()
    ([0.0, 0.0, 0.0], [0.0, 2.0, 2.0])
    """
    m = sum(p.mass for p in parts)
    com = sum(p.mass * p.position for p in parts) / m
    inertia = np.zeros((3, 3))
    for p in parts:
        r = p.position - com
        inertia += p.inertia + p.mass * (r @ r * np.eye(3) - np.outer(r, r))
    return RigidBody(m, com, inertia)
