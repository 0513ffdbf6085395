"""What a checker tells the student: right or wrong, and if wrong, where and why."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Feedback", "NOT_ANSWERED"]

NOT_ANSWERED = "not yet answered"
"""The phrase every placeholder answer (``None`` or ``...``) gets back."""


@dataclass(frozen=True)
class Feedback:
    """The verdict on one answer.

    Attributes
    ----------
    exercise : str
        The exercise id, e.g. ``"rigid_motions.twist_elevation"``.
    ok : bool
        True when the answer equals heli_lib's result.
    message : str
        What is right or wrong: the entry, the point, expected against given, a hint.
    status : str
        ``"correct"``, ``"wrong"`` or ``"not answered"``.

    Examples
    --------
    >>> f = Feedback("demo.x", False, "demo.x: not yet answered", "not answered")
    >>> print(f)
    demo.x: not yet answered
    >>> bool(f)
    False
    """

    exercise: str
    ok: bool
    message: str
    status: str = "wrong"

    def __str__(self) -> str:
        return self.message

    def __bool__(self) -> bool:
        return self.ok

    @property
    def answered(self) -> bool:
        """False for a placeholder answer."""
        return self.status != "not answered"
