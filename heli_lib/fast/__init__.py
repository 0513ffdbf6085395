"""The compiled engine: the closed loop and the Monte-Carlo batch on Numba.

The readable simulator (:mod:`heli_lib.sim`) is the reference and what the book shows;
this package runs the same loop, statement for statement, as machine code:

- the generated model and controller functions (``heli_lib/generated/*_math.py``) are
  compiled as they are, so there is one source of truth for every formula;
- ``_plant_kernels`` mirrors the plant's step with located stick/slip events and end
  stops; ``_kernels`` the encoders, the velocity filter, the model observer, the
  controller and the sampled loop;
- :mod:`.engine` reads the constants off the readable objects, runs the kernels and
  returns the same result types;
- batches spread their runs over the cores (``numba.prange``);
- compiled code is cached on disk (:mod:`._jit`), so only the first run after an
  installation or an update compiles.

Numba installs from wheels on Linux, macOS and Windows and needs no C compiler. Nothing
here imports SymPy.

Which engine runs is chosen by ``engine=`` in :meth:`heli_lib.sim.scenarios.Scenario.run`,
:func:`heli_lib.sim.batched.simulate_batch` and ``heli sim --engine``:

- ``"auto"`` (default): compiled when it supports the parts (:func:`why_not`), else the
  readable loop (the result's ``meta["engine"]`` says which ran);
- ``"compiled"``: compiled, or a ``ValueError`` naming the part it does not support;
- ``"python"``: the readable loop.
"""
from __future__ import annotations

__all__ = ["ENGINES", "available", "resolve", "why_not"]

ENGINES = ("auto", "compiled", "python")


def available() -> str | None:
    """None when Numba can be imported, else why not."""
    try:
        import numba  # noqa: F401
    except ImportError as exc:      # pragma: no cover - numba is a pinned dependency
        return f"numba is not installed ({exc})"
    return None


def why_not(plant, controller, estimator, encoders) -> str | None:
    """None when the compiled loop handles these parts, else the reason it does not."""
    from .engine import supports

    return available() or supports(plant, controller, estimator, encoders)


def resolve(engine: str, plant, controller, estimator, encoders) -> tuple[str, str | None]:
    """The engine that runs (``"compiled"`` or ``"python"``) and why compiled did not."""
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}: expected one of {ENGINES}")
    if engine == "python":
        return "python", None
    why = why_not(plant, controller, estimator, encoders)
    if why is None:
        return "compiled", None
    if engine == "compiled":
        raise ValueError(f"engine='compiled' cannot simulate {why}; use engine='python' or "
                         f"'auto'")
    return "python", why
