"""Numba decoration with an on-disk cache that is never stale and always writable.

Numba caches a compiled function beside its source (``__pycache__``), or in a per-user
directory when the package directory is read-only (an installed package), or in
``NUMBA_CACHE_DIR`` when set. Its cache index only looks at the file that defines a
function, not at the files of the functions it calls: a changed generated module would
leave a stale compiled loop behind. So every function here is cached in a directory named
for a fingerprint of all the sources the kernels are compiled from (the generated model
and controller code, the kernels themselves) and of the Numba version:

- ``$NUMBA_CACHE_DIR/heli_lib-<fingerprint>`` when ``NUMBA_CACHE_DIR`` is set,
- else ``<user cache dir>/heli_lib/numba-<fingerprint>`` (``~/.cache`` on Linux,
  ``~/Library/Caches`` on macOS, ``%LOCALAPPDATA%`` on Windows),
- and, if neither can be written, no disk cache (every process compiles again, with a
  warning that says how to fix it).

(:mod:`heli_lib._cache`: the same roots hold the other things computed once.)
"""
from __future__ import annotations

import hashlib
import warnings
from pathlib import Path

import numba

from .._cache import candidates, writable

__all__ = ["jit", "cache_dir", "fingerprint"]

_HERE = Path(__file__).resolve().parent
# the sources the compiled code is made of; a change in any of them is a new cache
_SOURCES = (
    _HERE / "_jit.py",          # the compile options below
    _HERE / "_kernels.py",
    _HERE / "_plant_kernels.py",
    _HERE.parent / "generated" / "plant_math.py",
    _HERE.parent / "generated" / "model_math.py",
    _HERE.parent / "generated" / "controller_math.py",
)


def fingerprint() -> str:
    """Short hash of the kernel sources and the Numba version."""
    h = hashlib.sha256(numba.__version__.encode())
    for p in _SOURCES:
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def _choose_cache_dir() -> Path | None:
    fp = fingerprint()
    tried = candidates(fp, user_name=f"numba-{fp}")
    for d in tried:
        if writable(d):
            return d
    warnings.warn(f"heli_lib: no writable cache directory for the compiled simulator "
                  f"(tried {', '.join(str(c) for c in tried)}); it is compiled again in "
                  f"every process. Set NUMBA_CACHE_DIR to a writable directory.",
                  RuntimeWarning, stacklevel=3)
    return None


_CACHE_DIR = _choose_cache_dir()


def cache_dir() -> Path | None:
    """The directory the compiled kernels are cached in (None: no disk cache)."""
    return _CACHE_DIR


#: The compiled functions that Python calls: the sampled loops and the log writer's loops.
#: Every other function here is only called by compiled code, and is compiled without the
#: wrapper that converts Python objects to machine types and back (Numba builds one for
#: every function it compiles: about a quarter of the first run's compile time). A new
#: loop that Python calls belongs here; left out, it still runs, through the uncached twin
#: of :class:`_Helper`, compiled again in every process.
ENTRY_POINTS = frozenset({"run_single", "run_batch", "classify", "write", "read_back"})


class _Helper(numba.core.registry.CPUDispatcher):
    """A compiled helper without its Python wrapper (see :data:`ENTRY_POINTS`).

    Compiled code calls it as any compiled function. Called from Python (a test, a look at
    one helper), it runs a twin compiled with the wrapper, in this process only: the
    machine code without the wrapper must never be entered from Python.
    """

    def __call__(self, *args, **kwargs):
        twin = self.__dict__.get("_twin")
        if twin is None:
            opts = {k: v for k, v in self.targetoptions.items()
                    if k not in ("no_cpython_wrapper", "no_cfunc_wrapper", "nopython")}
            twin = self.__dict__["_twin"] = numba.njit(**opts)(self.py_func)
        return twin(*args, **kwargs)


def jit(fn=None, *, parallel: bool = False, inline: str = "never"):
    """``numba.njit`` with the cache directory above; float division by zero gives inf or
    NaN as in NumPy (the callers test for it) instead of raising. ``inline="always"``
    inlines a small helper into its callers at Numba's level (no call, no reference
    counting of its array arguments). A function not named in :data:`ENTRY_POINTS` is
    compiled without its Python wrapper (:class:`_Helper`)."""
    def deco(f):
        opts = dict(error_model="numpy", parallel=parallel, nogil=True, inline=inline)
        helper = f.__name__ not in ENTRY_POINTS
        if helper:
            opts.update(no_cpython_wrapper=True, no_cfunc_wrapper=True)
        cache = _CACHE_DIR is not None
        # numba reads its cache location when a function is decorated: point it here for
        # this function only, and leave the setting as it was for anyone else's code
        old = numba.config.CACHE_DIR
        if cache:
            numba.config.CACHE_DIR = str(_CACHE_DIR)
        try:
            disp = numba.njit(cache=cache, **opts)(f)
        finally:
            numba.config.CACHE_DIR = old
        if helper:
            disp.__class__ = _Helper        # the same dispatcher, safe to call from Python
        return disp
    return deco if fn is None else deco(fn)
