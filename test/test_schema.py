"""The generic parameter schema (core/schema.py) on rows made here: kinds, list rows,
missing values and immutable rows. The model's own table is tested in test_params.py
and against the docs in test_param_docs.py."""
from __future__ import annotations

import dataclasses

import pytest

from rotor_rub_sim.core.schema import REQUIRED, ParamError, Spec, describe, validate_value


@pytest.mark.parametrize("value", [2.5, 3.0, "3", None, [3]])
def test_an_int_row_takes_integers_only(value):
    spec = Spec("solver.iterations", "int", 10, "", 1, 100)
    assert validate_value(spec, 7) == 7
    with pytest.raises(ParamError, match=r"solver.iterations = .*: must be an integer$"):
        validate_value(spec, value)


def test_a_list_row_takes_a_list_of_its_length():
    spec = Spec("support.offsets", "floats", [0.0, 0.0], "m", -1.0, 1.0, length=2)
    assert validate_value(spec, [0.5, -0.25]) == [0.5, -0.25]
    assert validate_value(spec, (1, 0)) == [1.0, 0.0]
    for bad in ([0.5], [0.5, 0.5, 0.5], 0.5, "ab"):
        with pytest.raises(ParamError, match=r"must be a list of 2 entries$"):
            validate_value(spec, bad)
    with pytest.raises(ParamError, match=r"support.offsets.1 = 2.0: must be in \[-1, 1\] m"):
        validate_value(spec, [0.5, 2.0])
    free = Spec("support.loads", "floats", [], "N")
    assert validate_value(free, [1, 2, 3]) == [1.0, 2.0, 3.0]
    with pytest.raises(ParamError, match=r"must be a list of numbers$"):
        validate_value(free, 4.0)


def test_a_missing_value_names_what_is_required():
    with pytest.raises(ParamError, match=r"^support.offsets: missing \(required: a list of "
                                         r"2\)$"):
        validate_value(Spec("support.offsets", "floats", length=2), REQUIRED)
    with pytest.raises(ParamError, match=r"^support.loads: missing \(required\)$"):
        validate_value(Spec("support.loads", "floats"), REQUIRED)
    with pytest.raises(ParamError, match=r"^disc.mass: missing \(required\)$"):
        validate_value(Spec("disc.mass", "float", unit="kg"), REQUIRED)
    assert validate_value(Spec("disc.mass", "float", 2.0, "kg"), REQUIRED) == 2.0


def test_rows_are_immutable_values():
    """A table's rows are shared by every reader (validation, ROS descriptors, --set
    help): none can change a row in place, and equal rows are one value."""
    spec = Spec("disc.mass", "float", 2.0, "kg", 0.0, low_open=True)
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.low = -1.0
    assert spec == Spec("disc.mass", "float", 2.0, "kg", 0.0, low_open=True)
    assert len({spec, Spec("disc.mass", "float", 2.0, "kg", 0.0, low_open=True)}) == 1


def test_a_bad_value_is_quoted_to_80_characters():
    """docs/security.md and docs/toolkit.md: an error quotes at most 80 characters of a
    bad value (a whole file is not echoed back), and says how long it was."""
    value = "/etc/" + "x" * 995
    with pytest.raises(ParamError) as err:
        validate_value(Spec("rotor_params_file", "float", 1.0), value)
    text = str(err.value)
    assert text == f"rotor_params_file = {repr(value)[:80]}... (1002 characters): must be a number"
    short = "y" * 78                   # its repr (quotes included) is exactly 80 characters
    with pytest.raises(ParamError) as err:
        validate_value(Spec("name", "int", 1), short)
    assert str(err.value) == f"name = {short!r}: must be an integer"


def test_describe_says_doc_unit_range_and_default():
    spec = Spec("contact.restitution", "float", 0.8, "1", 0.0, 1.0, low_open=True,
                doc="coefficient of restitution")
    assert describe(spec) == "coefficient of restitution, in (0, 1], default 0.8"
    mass = Spec("disc.mass", "float", REQUIRED, "kg", 0.0, low_open=True, doc="disc mass")
    assert describe(mass) == "disc mass [kg], in (0, inf)"
    law = Spec("contact.law", "str", "flores", choices=("flores", "hertz"), doc="law")
    assert describe(law) == "law, one of flores, hertz, default flores"
