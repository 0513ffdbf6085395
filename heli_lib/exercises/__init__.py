"""Exercises that check themselves: the student derives, heli_lib grades.

``check(exercise_id, answer)`` compares an answer with heli_lib's own result, at random
points (so that any equivalent form passes) and symbolically where the difference is small
enough to simplify. The feedback names the entry that is wrong, the point where it was
evaluated, the expected value against the given one, and a hint for the usual mistakes; it
never prints the whole solution. A placeholder answer (``None`` or ``...``) is "not yet
answered".

Examples
--------
>>> from heli_lib.exercises import check, ids
>>> "rigid_motions.twist_elevation" in ids()
True
>>> print(check("rigid_motions.twist_elevation", ...))
rigid_motions.twist_elevation: not yet answered.
  Replace the placeholder with your answer and run the cell again.
"""
from __future__ import annotations

from typing import Any

from .compare import Mistake, Spec
from .feedback import NOT_ANSWERED, Feedback
from .registry import REGISTRY, Exercise, load_all

__all__ = ["check", "ids", "get", "Feedback", "NOT_ANSWERED", "Spec", "Mistake", "Exercise"]


def ids(chapter: str | None = None) -> list[str]:
    """The exercise ids, in book order; only those of one chapter stem when given.

    >>> ids("02_rigid_motions")[:1]
    ['rigid_motions.twist_elevation']
    """
    reg = load_all()
    return [k for k, e in reg.items() if chapter is None or e.chapter == chapter]


def get(exercise_id: str) -> Exercise:
    """The :class:`Exercise` registered under ``exercise_id`` (KeyError names the known ids)."""
    if not isinstance(exercise_id, str):
        raise TypeError(f"exercise id must be a string such as 'rig.hover_thrust' (see ids()), "
                        f"got {type(exercise_id).__name__} {exercise_id!r}")
    reg = load_all()
    if exercise_id not in reg:
        close = [k for k in reg if k.split(".")[-1] == exercise_id.split(".")[-1]
                 or k.startswith(exercise_id.split(".")[0] + ".")]
        raise KeyError(f"unknown exercise {exercise_id!r}; "
                       f"{'did you mean ' + ', '.join(close[:5]) if close else 'see ids()'}")
    return reg[exercise_id]


def check(exercise_id: str, answer: Any) -> Feedback:
    """Grade ``answer`` for the exercise ``exercise_id``.

    Parameters
    ----------
    exercise_id : str
        One of :func:`ids`.
    answer : Any
        A SymPy expression or matrix, a list, a numpy array, a number, a bool; ``None`` or
        ``...`` (also as entries) mark a placeholder.

    Returns
    -------
    Feedback
        ``.ok`` and ``.message``; ``print`` it to read the message.
    """
    from .compare import compare, placeholder_entries

    ex = get(exercise_id)
    if placeholder_entries(answer) is not None:
        # A placeholder never triggers the (possibly slow) reference derivation.
        return compare(exercise_id, answer, Spec(expected=0))
    spec = ex.spec()
    return compare(exercise_id, answer, spec, ex.hints)
