"""The parameter schema against what the docs promise, and its edge cases.

docs/sim_node.md carries the parameter table ``scripts/contract_table.py
--parameters`` derives from the schema (ranges, defaults, units): a range or default
changed in the code without the docs, or the reverse, fails here."""
import math
import runpy
from pathlib import Path

import pytest

from rotor_rub_sim.core.params import (ParamError, apply_overrides, load_params, ros_name,
                                       table1_params)

ROOT = Path(__file__).resolve().parents[1]


def test_sim_node_doc_carries_the_schema_table():
    table = runpy.run_path(str(ROOT / "scripts" / "contract_table.py"))["parameter_table"]()
    assert len(table.splitlines()) > 40
    assert table in (ROOT / "docs" / "sim_node.md").read_text()


@pytest.mark.parametrize("value,ok", [(-2 * math.pi, True), (2 * math.pi, True),
                                      (-2 * math.pi - 1e-9, False), (2 * math.pi + 1e-9, False),
                                      (-6.0, True), (6.0, True)])
def test_phase_range_is_plus_minus_two_pi(value, ok):
    if ok:
        apply_overrides(table1_params(), {"unbalance_phase_difference": value})
    else:
        with pytest.raises(ParamError, match="unbalance_phase_difference"):
            apply_overrides(table1_params(), {"unbalance_phase_difference": value})


def test_bore_must_be_smaller_than_the_shaft():
    p = table1_params()
    outer = p["shaft"]["outer_radius"]
    apply_overrides(p, {"shaft.inner_radius": outer * 0.999})
    with pytest.raises(ParamError, match="must be < shaft.outer_radius"):
        apply_overrides(p, {"shaft.inner_radius": outer})


def test_supports_list_must_have_two_entries():
    p = table1_params()
    p["supports"] = p["supports"] + [dict(p["supports"][0])]
    with pytest.raises(ParamError, match="supports"):
        apply_overrides(p, {})
    p["supports"] = p["supports"][:1]
    with pytest.raises(ParamError, match="supports"):
        apply_overrides(p, {})


def test_broken_yaml_is_one_param_error(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("shaft: [1, 2\n")
    with pytest.raises(ParamError, match="is not valid YAML"):
        load_params(f)


def test_ros_names_count_from_one():
    assert ros_name("supports.0.damping") == "supports.support1.damping"
    assert ros_name("contact.convex_points.1.clearance") == "contact.convex_points.point2.clearance"
    assert ros_name("shaft.density") == "shaft.density"
