"""Compiled dispatch from a law id (position in ``registry.LAWS``) to the law's
``normal_force``, built from the registry.

Why an id and not a function argument: numba cannot cache a kernel that takes a
jitted function as an argument (the dispatcher type differs in every process), and
recompiling the hot loop costs ~3 s per process. The branch on a constant id is
free next to the law itself. The chain is ``if law_id == 0: law 0; elif ...; else:
the last law``, one small jitted step per law (the ids and callees are compile-time
constants of each step, so LLVM inlines them into the kernel as before).

The steps are closures and so are NOT disk-cached on their own: numba keys a
closure's cache entry on its pickled cell contents, which for captured dispatchers
differ in every process, so each process added entries to one shared index and an
entry of another closure of the same name could be loaded (a law-0 call returned
the last law's force). They compile only when a caller is compiled; the cached
kernel that inlines them is keyed on their sources (``core/jit_cache.py``).
"""
import importlib

from ..jit import njit

from .registry import LAWS

_FORCES = tuple(importlib.import_module(f"{__package__}.{law.name}").normal_force
                for law in LAWS)


def _chain(first: int):
    """The dispatch over laws ``first`` .. last (the last one takes every other id)."""
    force = _FORCES[first]
    if first == len(_FORCES) - 1:
        @njit  # closures are never disk-cached: see the module docstring
        def last(law_id, delta, delta_dot, y, v_impact, k_h, c_e, k_lin):
            return force(delta, delta_dot, y, v_impact, k_h, c_e, k_lin)
        return last
    rest = _chain(first + 1)

    @njit
    def step(law_id, delta, delta_dot, y, v_impact, k_h, c_e, k_lin):
        if law_id == first:
            return force(delta, delta_dot, y, v_impact, k_h, c_e, k_lin)
        return rest(law_id, delta, delta_dot, y, v_impact, k_h, c_e, k_lin)
    return step


normal_force = _chain(0)
