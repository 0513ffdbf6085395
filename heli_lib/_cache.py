"""Where heli_lib keeps what it computes once and reuses (compiled kernels, observer designs).

Everything lives in one folder per kind under a root that can be written:

- ``$NUMBA_CACHE_DIR/heli_lib-<kind>`` when ``NUMBA_CACHE_DIR`` is set (one variable moves
  all of it, the compiled code and what goes with it),
- else ``<user cache dir>/heli_lib/<kind>`` (``~/.cache`` or ``$XDG_CACHE_HOME`` on Linux,
  ``~/Library/Caches`` on macOS, ``%LOCALAPPDATA%`` on Windows),
- and, if neither can be written, nowhere: the work is done again in every process.

A cached item is named for a hash of everything it is computed from (the sources and the
library versions among them), so a changed input is a new name and never a stale result.

Examples
--------
>>> import os, tempfile, numpy as np
>>> os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp()
>>> calls = []
>>> def compute():
...     calls.append(1)
...     return np.arange(6.0).reshape(2, 3) / 7
>>> a = cached_array("example", ("inputs", 1.5), compute)
>>> b = cached_array("example", ("inputs", 1.5), compute)     # read back, not computed
>>> len(calls), np.array_equal(a, b)
(1, True)
>>> del os.environ["NUMBA_CACHE_DIR"]
"""
from __future__ import annotations

import hashlib
import os
import sys
import tempfile
from pathlib import Path
from typing import Callable, Iterable

__all__ = ["user_cache_root", "writable", "candidates", "cache_folder", "cached_array"]


def user_cache_root() -> Path:
    """``heli_lib`` in the operating system's per-user cache folder."""
    if sys.platform == "win32":
        base = Path(os.environ.get("LOCALAPPDATA", Path.home() / "AppData" / "Local"))
    elif sys.platform == "darwin":
        base = Path.home() / "Library" / "Caches"
    else:
        base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "heli_lib"


def writable(d: Path) -> bool:
    """True if ``d`` exists or can be made and a file can be created in it."""
    try:
        d.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=d):
            pass
        return True
    except OSError:
        return False


def candidates(kind: str, user_name: str | None = None) -> list[Path]:
    """The folders tried for ``kind``, in order (``user_name``: its name under the user
    cache, default ``kind``)."""
    env = os.environ.get("NUMBA_CACHE_DIR")
    return ([Path(env) / f"heli_lib-{kind}"] if env else []) + \
        [user_cache_root() / (user_name or kind)]


def cache_folder(kind: str) -> Path | None:
    """The first writable folder of :func:`candidates`, or None."""
    for d in candidates(kind):
        if writable(d):
            return d
    return None


def _key(kind: str, inputs, sources: Iterable[str | Path]) -> str:
    import sysconfig

    import numpy as np

    # the platform too: a cache folder shared by machines of another kind (a home folder
    # on a network) never hands one the other's numbers
    h = hashlib.sha256(f"{kind}\n{sysconfig.get_platform()}\n{np.__version__}\n"
                       f"{inputs!r}".encode())
    for p in sources:
        h.update(Path(p).read_bytes())
    return h.hexdigest()[:24]


def cached_array(kind: str, inputs, compute: Callable[[], "np.ndarray"],
                 sources: Iterable[str | Path] = ()):
    """``compute()``, a float array, read from the cache when it was computed before.

    The name is a hash of ``kind``, the platform, NumPy's version, ``repr(inputs)`` (give
    exact values: ``repr`` of a float is exact) and the bytes of the ``sources`` files, so
    put in ``inputs`` the versions of whatever else the result depends on. The array is stored in
    NumPy's ``.npy`` format, so it is read back bit for bit. A cache that cannot be read or
    written is passed over: the array is computed.
    """
    import numpy as np

    try:
        name = f"{kind}-{_key(kind, inputs, sources)}.npy"
    except OSError:                 # a source cannot be read: no cache for it
        return np.asarray(compute(), dtype=float)
    d = cache_folder(kind)
    if d is not None:
        try:
            return np.load(d / name, allow_pickle=False)
        except (OSError, ValueError, EOFError):      # absent, or damaged: computed again
            pass
    out = np.asarray(compute(), dtype=float)
    if d is not None:
        tmp = None
        try:        # under a temporary name first: a reader never sees half a file
            fd, tmp = tempfile.mkstemp(prefix=f".{name}.", dir=d)
            with os.fdopen(fd, "wb") as f:
                np.save(f, out, allow_pickle=False)
            os.replace(tmp, d / name)
        except OSError:
            if tmp is not None and os.path.exists(tmp):
                os.unlink(tmp)
    return out
