"""Reading and checking the project's TOML files (rig parameters, rig wiring).

Both readers report a problem as ``<file>: <key>: <problem>`` in their own error type;
the file handling and the scalar checks they share live here.
"""
from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any, Callable, NoReturn


def load_toml(path: str | Path, error: type[Exception], what: str = "file") -> dict[str, Any]:
    """Parse ``path``; a missing file or bad TOML raises ``error`` naming the file.

    >>> load_toml("no/such.toml", ValueError, "rig file")
    Traceback (most recent call last):
    ...
    ValueError: no/such.toml: rig file not found
    """
    path = Path(path)
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise error(f"{path}: {what} not found") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None


def finite_number(value: Any, key: str, fail: Callable[[str, str], NoReturn]) -> float:
    """``value`` as a float, or ``fail(key, problem)`` for a non-number, a bool or inf/nan.

    >>> finite_number(2, "a", lambda k, p: None)
    2.0
    """
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        fail(key, f"expected a number, got {type(value).__name__} {value!r}")
    if not math.isfinite(value):
        fail(key, f"must be finite, got {value!r}")
    return float(value)
