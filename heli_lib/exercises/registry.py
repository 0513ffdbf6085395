"""The catalogue of exercises: each one names its chapter and builds its reference lazily.

A chapter module declares exercises with :func:`exercise`::

    @exercise("rigid_motions.twist_elevation", chapter="02_rigid_motions",
              title="The twist of the elevation joint")
    def _():
        xi = model.joint_twists()[1]                # heli_lib is the one source of truth
        return Spec(expected=xi, mistakes=[Mistake("sign", -xi, "...")])

The builder runs on the first answer that is not a placeholder, so importing the
catalogue (and running a notebook full of placeholders) stays fast.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Callable

from .compare import Spec

__all__ = ["Exercise", "exercise", "REGISTRY", "CHAPTER_MODULES", "load_all"]

CHAPTER_MODULES = (
    "rig", "rigid_motions", "kinematics", "dynamics", "simulation", "geometry",
    "non_flatness", "flat_modification", "trajectories", "controller", "lab_rig", "identify",
    "lqr_observer",
)
"""Modules of heli_lib.exercises that hold the exercises, one per chapter, in book order."""


@dataclass
class Exercise:
    """One exercise: its id, chapter stem, title, hints, answer kind and the lazy builder.

    ``kind`` is declared with the exercise (``"symbolic"``, ``"numeric"``, ``"integer"`` or
    ``"boolean"``) so that it is known without building the reference; the built spec must
    agree with it.
    """

    id: str
    chapter: str
    title: str
    build: Callable[[], Spec]
    hints: tuple[str, ...] = ()
    kind: str = "symbolic"
    _spec: Spec | None = field(default=None, repr=False)

    def spec(self) -> Spec:
        """The comparison spec, built once from heli_lib's functions."""
        if self._spec is None:
            spec = self.build()
            if spec.kind != self.kind:
                raise ValueError(f"exercise {self.id!r} is declared kind={self.kind!r} but its "
                                 f"reference is of kind {spec.kind!r}")
            self._spec = spec
        return self._spec


REGISTRY: dict[str, Exercise] = {}


def exercise(id: str, chapter: str, title: str, hints: tuple[str, ...] = (), kind: str = "symbolic"):
    """Decorator that registers a reference builder under ``id``."""
    def register(build: Callable[[], Spec]) -> Callable[[], Spec]:
        if id in REGISTRY:
            raise ValueError(f"exercise id {id!r} is registered twice")
        REGISTRY[id] = Exercise(id, chapter, title, build, tuple(hints), kind)
        return build
    return register


_loaded = False


def load_all() -> dict[str, Exercise]:
    """Import every chapter module (idempotent) and return the registry."""
    global _loaded
    if not _loaded:
        for name in CHAPTER_MODULES:
            try:
                importlib.import_module(f"heli_lib.exercises.{name}")
            except ModuleNotFoundError as exc:
                if exc.name != f"heli_lib.exercises.{name}":
                    raise
        _loaded = True
    return REGISTRY
