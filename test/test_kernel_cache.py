"""The compiled kernel follows edits of the sources it inlines.

numba's ``cache=True`` keys a function's cache on its own file only: the cached
``run_segment`` used to keep an edited contact law inlined, bit-identical to
before. The cache is now keyed on all the jitted sources together
(:mod:`rotor_rub_sim.core.jit_cache`). Checked in a temporary copy of the package,
in fresh processes: unchanged sources load from the cache (no compilation), an
edited law is compiled into the kernel and changes the result.
"""
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rotor_rub_sim.core import jit_cache

PKG = Path(__file__).resolve().parents[1] / "rotor_rub_sim"

PROBE = r"""
import json
from rotor_rub_sim.core.contact.dispatch import normal_force
from rotor_rub_sim.core.jit import compiled
from rotor_rub_sim.core.kernel import run_segment
from rotor_rub_sim.core.params import table1_params
from rotor_rub_sim.core.simulator import Simulator
sim = Simulator(table1_params(), 250.0)      # the compressor disc rubs from the start
blk = sim.advance(400)
print(json.dumps({
    "peak": float(blk.normal[:, 0].max()),
    "law": normal_force(0, 1e-6, 0.02, 4e-6, 0.04, 1e9, 0.5, 2e6),
    "misses": sum(compiled(run_segment).stats.cache_misses.values()),
    "hits": sum(compiled(run_segment).stats.cache_hits.values())}))
"""


def _probe(root: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["PYTHONPATH"] = str(root)
    out = subprocess.run([sys.executable, "-c", PROBE], cwd=root, env=env, check=True,
                         capture_output=True, text=True, timeout=600)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_every_jitted_module_is_in_the_keyed_set():
    """A jitted module left out of the set would bring the hazard back."""
    decorator = re.compile(r"^\s*@(numba\.)?(njit|jit|vectorize|guvectorize|cfunc)\b", re.M)
    jitted = {p.resolve() for p in PKG.rglob("*.py")
              if decorator.search(p.read_text(encoding="utf-8"))}
    keyed = set(jit_cache.jit_sources())
    assert jitted and jitted <= keyed
    # what they import from the package is compiled in too (constants, callees)
    for path in jitted:
        for dots, name in re.findall(r"^from (\.+)([\w.]*) import", path.read_text(), re.M):
            base = path.parent
            for _ in range(len(dots) - 1):
                base = base.parent
            target = base.joinpath(*name.split(".")) if name else base
            module = target.with_suffix(".py") if target.with_suffix(".py").exists() \
                else target / "__init__.py"
            if module.name not in ("jit_cache.py", "jit.py"):   # njit and the cache flag only
                assert module.resolve() in keyed, f"{path.name} imports {module}"
    assert jit_cache.CACHE   # the keyed locator is installed on this numba


def test_stamp_follows_content_only(tmp_path):
    a = tmp_path / "a"
    shutil.copytree(PKG, a / "rotor_rub_sim")
    law = a / "rotor_rub_sim/core/contact/flores.py"
    files = jit_cache.jit_sources(a / "rotor_rub_sim")
    s0 = jit_cache.sources_stamp(files)
    assert s0 == jit_cache.sources_stamp(jit_cache.jit_sources())   # same text, other place
    os.utime(law, (1, 1))
    assert jit_cache.sources_stamp(files) == s0                     # a touch is no edit
    law.write_text(law.read_text() + "\n")
    assert jit_cache.sources_stamp(files) != s0


def test_installing_again_adds_no_second_locator():
    """A second install (a reload of the module, another import path) keeps numba's
    locator list as it is: one source-set locator, first."""
    from numba.core import caching
    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl")
    before = list(impl._locator_classes)
    assert jit_cache._install() is True
    assert impl._locator_classes == before
    ours = [c for c in before if c.__name__ == "SourceSetLocator"]
    assert len(ours) == 1 and before[0] is ours[0]


@pytest.mark.timeout(1200)
def test_edited_law_reaches_the_cached_kernel(tmp_path):
    root = tmp_path / "copy"
    shutil.copytree(PKG, root / "rotor_rub_sim")     # with this checkout's numba cache
    _probe(root)                                      # compiles here if the cache is cold
    before = _probe(root)
    assert before["misses"] == 0 and before["hits"] > 0    # unchanged: loaded, not compiled
    assert before["law"] == pytest.approx(1.28125, rel=1e-12)
    law = root / "rotor_rub_sim/core/contact/lankarani_nikravesh.py"
    text = law.read_text()
    assert "return f if f > 0.0 else 0.0" in text
    law.write_text(text.replace("return f if f > 0.0 else 0.0",
                                "return 2.0 * f if f > 0.0 else 0.0"))
    after = _probe(root)
    assert after["law"] == pytest.approx(2 * 1.28125, rel=1e-12)
    assert after["misses"] > 0                        # the kernel was compiled again
    assert after["peak"] > 1.1 * before["peak"]       # ... with the new law in it

