"""numba's on-disk cache keyed on all the jitted sources, not on each file alone.

Why: numba stamps a cached function with its own source file only. ``run_segment``
(kernel.py) inlines the contact laws through ``contact/dispatch.py``; after an edit
of a law the cached kernel kept the old law, bit-identical to before, while the
Python reference used the new one. Here every jitted function of the package is
stamped with one hash over the text of all the jitted modules (kernel.py,
contact/*.py) and of slots.py, whose constants they compile in: any edit there
recompiles them all once (~10 s), and unchanged sources load as before (hashing
these ten small files costs well under 1 ms). The
stamp depends on the text only, so a touched file or a copied tree keeps its cache.

The stamp is supplied by a cache locator put first in numba's list (numba's
``CacheImpl._locator_classes``, private). Where that hook does not exist,
:data:`CACHE` is False and the jitted modules compile without a disk cache
(``@njit(cache=CACHE)``): slower start, never stale. ``NUMBA_CACHE_LOCATOR_CLASSES``
set by the user bypasses the locator list; then caching is off too.
"""
from __future__ import annotations

import hashlib
import os
from functools import lru_cache
from pathlib import Path

_CORE = Path(__file__).resolve().parent


def jit_sources(core_package: Path | None = None) -> tuple[Path, ...]:
    """The sources whose text keys the cache: the jitted modules (kernel.py,
    contact/*.py) and what they take constants from at compile time (slots.py)."""
    core = _CORE if core_package is None else Path(core_package).resolve() / "core"
    return tuple([core / "kernel.py", core / "slots.py"]
                 + sorted((core / "contact").glob("*.py")))


def sources_stamp(files=None) -> str:
    """sha256 over (name relative to core/, text) of ``files`` (default: jit_sources())."""
    files = jit_sources() if files is None else tuple(files)
    return _stamp(tuple((str(f), os.stat(f).st_mtime_ns, os.stat(f).st_size) for f in files))


@lru_cache(maxsize=8)
def _stamp(keyed: tuple) -> str:
    # keyed on (path, mtime, size): a file edited while the process runs is hashed again
    h = hashlib.sha256()
    for path, _, _ in keyed:
        p = Path(path)
        h.update(f"{p.parent.name}/{p.name}\0".encode())
        h.update(p.read_bytes())
        h.update(b"\0")
    return h.hexdigest()


def _install() -> bool:
    """Put the source-set locator first in numba's list; False if numba has no such hook."""
    try:
        from numba.core import caching, config
    except ImportError:
        return False
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    base = getattr(caching, "_CacheLocator", None)
    if impl is None or base is None or not isinstance(getattr(impl, "_locator_classes", None),
                                                      list):
        return False
    if getattr(config, "CACHE_LOCATOR_CLASSES", ""):
        return False
    if any(getattr(c, "_rotor_rub_sim", False) for c in impl._locator_classes):
        return True
    others = list(impl._locator_classes)
    keyed = {str(p) for p in jit_sources()}

    class SourceSetLocator(base):
        """numba's own locator for the file (same directory, same names), stamped
        with the hash of all the jitted sources."""

        _rotor_rub_sim = True

        def __init__(self, inner):
            self._inner = inner

        def ensure_cache_path(self):
            self._inner.ensure_cache_path()

        def get_cache_path(self):
            return self._inner.get_cache_path()

        def get_source_stamp(self):
            return ("rotor_rub_sim jitted sources", sources_stamp())

        def get_disambiguator(self):
            return self._inner.get_disambiguator()

        @classmethod
        def from_function(cls, py_func, py_file):
            if str(Path(py_file).resolve()) not in keyed:
                return None
            for other in others:
                inner = other.from_function(py_func, py_file)
                if inner is not None:
                    return cls(inner)
            return None

    impl._locator_classes.insert(0, SourceSetLocator)
    return True


@lru_cache(maxsize=1)
def cache_enabled() -> bool:
    """Install the locator (once); True if numba's disk cache is keyed on the sources."""
    return _install()


def __getattr__(name: str):
    # CACHE: whether the keyed cache is on (imports numba, so only when asked for)
    if name == "CACHE":
        return cache_enabled()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
