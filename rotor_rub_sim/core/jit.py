"""Compiled on demand: ``@njit`` records a function and leaves it plain Python.

Why: importing numba and loading the cached kernel costs ~0.9-1.4 s CPU per process,
while a short run (one revolution: ~100 steps) interpreted takes ~0.1 s. The kernel
modules (kernel.py, contact/*.py) therefore import no numba; their functions stay
ordinary Python, and :func:`compiled` builds numba's dispatchers for all of them the
first time a compiled kernel is asked for. One source, two ways to run it: the
interpreted run is the same arithmetic (the compiled kernel lets LLVM reassociate and
fuse multiply-adds, so the two agree to round-off, not bit for bit; tested).

At the first :func:`compiled` call every recorded function gets its dispatcher
(``numba.njit(**options)``; ``cache=True`` means numba's disk cache keyed on all the
jitted sources, :mod:`jit_cache`), and the names that refer to a recorded function in
the recorded functions' modules and closures are rebound to its dispatcher, because
numba resolves a jitted function's callees from its globals and closure cells when it
compiles. From then on a Python call of a recorded function calls compiled callees.
Under ``NUMBA_DISABLE_JIT=1`` numba returns the functions themselves: nothing changes.
"""
from __future__ import annotations

import sys
import threading
from typing import Callable

_OPTIONS: dict[Callable, dict] = {}          # recorded function -> its njit options
_DISPATCHERS: dict[Callable, Callable] = {}  # recorded function -> numba's dispatcher
_BUILDING = threading.Lock()                 # sweeps' threads may ask at the same time


def njit(fn: Callable | None = None, **options):
    """``numba.njit``'s signature, compiled later: ``@njit`` or ``@njit(cache=True, ...)``."""
    def record(f: Callable) -> Callable:
        _OPTIONS[f] = dict(options)
        return f
    return record(fn) if fn is not None else record


def loaded() -> bool:
    """True once the dispatchers exist (numba imported, the kernel compiled or loaded)."""
    return bool(_DISPATCHERS)


def compiled(fn: Callable) -> Callable:
    """numba's dispatcher of the recorded function ``fn`` (the first call makes them all;
    a dispatcher made here is returned as it is: module names refer to them once built)."""
    if fn not in _OPTIONS:
        if any(d is fn for d in _DISPATCHERS.values()):
            return fn
        raise ValueError(f"{getattr(fn, '__qualname__', fn)!r} is not an @njit function "
                         "of rotor_rub_sim.core.jit")
    if len(_DISPATCHERS) < len(_OPTIONS):
        with _BUILDING:
            if len(_DISPATCHERS) < len(_OPTIONS):   # not built by the thread before us
                _build()
    return _DISPATCHERS[fn]


def _build() -> None:
    import numba

    from .jit_cache import cache_enabled
    cache = cache_enabled()
    for f, options in _OPTIONS.items():
        if f not in _DISPATCHERS:
            opts = dict(options)
            if opts.get("cache"):
                opts["cache"] = cache
            _DISPATCHERS[f] = numba.njit(**opts)(f)
    swap = {id(f): d for f, d in _DISPATCHERS.items()}
    for module in {f.__module__ for f in _OPTIONS}:
        space = vars(sys.modules[module])
        for name, value in list(space.items()):
            if id(value) in swap:
                space[name] = swap[id(value)]
    for f in _OPTIONS:
        for cell in f.__closure__ or ():
            try:
                value = cell.cell_contents
            except ValueError:       # an empty cell
                continue
            if id(value) in swap:
                cell.cell_contents = swap[id(value)]
