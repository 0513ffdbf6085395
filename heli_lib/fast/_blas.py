"""Numba's start-up without all of ``scipy.linalg``, for a command that only runs kernels.

When Numba first compiles or loads a function it imports its array functions, which check
that SciPy's BLAS is there by ``import scipy.linalg.cython_blas``. That runs
``scipy.linalg``'s ``__init__`` first, and with it most of SciPy's linear algebra and its
array-API layer (about 0.16 s of CPU, a tenth of ``heli sim``); the kernels call no BLAS.
:func:`preload_cython_blas` loads that one extension module by itself, under its own name,
so the check finds it in ``sys.modules``. It is the real module: Numba code that does call
BLAS works as before, and ``import scipy.linalg`` later works too. What differs is that the
package ``scipy.linalg``, imported later, has no attribute ``cython_blas`` (``from
scipy.linalg import cython_blas`` still finds it), which is why only the ``heli`` command
does this, in its own process, and the library never does.
"""
from __future__ import annotations

import sys

__all__ = ["preload_cython_blas"]

_NAME = "scipy.linalg.cython_blas"


def preload_cython_blas() -> bool:
    """Load ``scipy.linalg.cython_blas`` without ``scipy.linalg``; True if it is loaded now.

    Does nothing (False) when ``scipy.linalg`` is loaded already or the module is not found
    where SciPy keeps it; Numba then imports it its own way.
    """
    if _NAME in sys.modules:
        return True
    if "scipy.linalg" in sys.modules:
        return False
    try:
        import importlib.machinery
        import importlib.util
        import os

        import scipy

        found = importlib.machinery.PathFinder.find_spec(
            "cython_blas", [os.path.join(p, "linalg") for p in scipy.__path__])
        if found is None or not isinstance(found.loader,
                                           importlib.machinery.ExtensionFileLoader):
            return False
        spec = importlib.util.spec_from_file_location(_NAME, found.origin)
        module = importlib.util.module_from_spec(spec)
        sys.modules[_NAME] = module
        try:
            spec.loader.exec_module(module)
        except BaseException:
            del sys.modules[_NAME]
            raise
    except Exception:        # any surprise: leave it to Numba, which imports it as usual
        return False
    return True
