"""The docstring examples of the package run as tests (CI runs ``pytest test``, which
would not collect them from the package itself). A module whose examples were never
run drifts from the code: three in core/ had stale values when this was added."""
import doctest
import importlib
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[1] / "rotor_rub_sim"
MODULES = sorted(
    ".".join(p.relative_to(PKG.parent).with_suffix("").parts)
    for p in PKG.rglob("*.py") if ">>>" in p.read_text(encoding="utf-8"))


def test_the_core_examples_are_found():
    """The list is not silently empty (a moved package would make every test pass)."""
    for name in ("rotor_rub_sim.core.contact.hertz", "rotor_rub_sim.core.params",
                 "rotor_rub_sim.core.modal", "rotor_rub_sim.core.simulator"):
        assert name in MODULES


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS, report=True)
    assert result.attempted > 0
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples in {name} failed"
