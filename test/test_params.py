"""Parameter loading and validation: one error naming key, value and allowed range."""
import math

import pytest
import yaml

from rotor_rub_sim.core.params import (ParamError, apply_overrides, default_params, flatten,
                                       get_param, load_params, table1_params)


def _write(tmp_path, data):
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_table1_file_is_the_reconstruction():
    """data/table1.yaml equals ../shared/spec/table1.yaml (copied into the package)."""
    p = table1_params()
    assert p["shaft"]["youngs_modulus"] == 2.06e11
    assert p["contact"]["convex_points"][0]["clearance"] == 2.0e-5
    assert p["contact"]["law"] == "lankarani_nikravesh"
    assert p["contact"]["convex_points"][1]["enabled"] is True  # default filled in


@pytest.mark.parametrize("path,value,fragment", [
    ("discs.compressor.mass", -1.0, "must be in (0, 1000] kg"),
    ("discs.compressor.mass", 1e6, "must be in (0, 1000] kg"),
    ("supports.0.stiffness", -5.0, "must be in (0, 1e+10] N/m"),
    ("shaft.inner_radius", 0.03, "must be < shaft.outer_radius"),
    ("contact.convex_points.0.clearance", 0.0, "must be in (0, 0.01] m"),
    ("contact.convex_points.1.clearance", -1e-5, "must be in (0, 0.01] m"),
    ("contact.restitution", 0.0, "must be in (0, 1]"),
    ("contact.restitution", 2.0, "must be in (0, 1]"),
    ("contact.friction", -0.1, "must be in [0, 2]"),
    ("contact.friction", float("inf"), "must be finite"),
    ("discs.turbine.eccentricity", float("nan"), "must be finite"),
    ("speed_range", [200.0, 1e6], "must be in [0, 2000] rad/s"),
    ("contact.law", "hertz", "must be one of"),
    ("discs.turbine.radius", "big", "must be a number"),
    ("contact.convex_points.0.enabled", 1, "must be a boolean"),
])
def test_bad_value_names_key_value_and_range(path, value, fragment):
    with pytest.raises(ParamError) as err:
        apply_overrides(table1_params(), {path: value})
    assert err.value.key.startswith(path)
    assert fragment in str(err.value)
    assert path in str(err.value) and "\n" not in str(err.value)


def test_missing_key_is_named(tmp_path):
    p = table1_params()
    del p["discs"]["turbine"]["polar_inertia"]
    with pytest.raises(ParamError, match=r"discs\.turbine\.polar_inertia: missing"):
        load_params(_write(tmp_path, p))


def test_wrong_type_list(tmp_path):
    p = table1_params()
    p["supports"] = [p["supports"][0]]
    with pytest.raises(ParamError, match="supports"):
        load_params(_write(tmp_path, p))


def test_unknown_override_path_rejected():
    with pytest.raises(ParamError, match="unknown parameter path"):
        apply_overrides(table1_params(), {"contact.frcition": 0.2})


def test_override_strings_and_lists():
    p = apply_overrides(table1_params(), ["contact.coating.youngs_modulus=1e11",
                                           "supports.1.damping=900"])
    assert get_param(p, "contact.coating.youngs_modulus") == 1e11
    assert get_param(p, "supports.1.damping") == 900.0


def test_flatten_gives_dotted_leaves():
    flat = flatten(table1_params())
    assert flat["contact.convex_points.0.curvature_radius"] == 1.27e-4
    assert flat["shaft.segment_lengths"] == [0.12, 0.40, 0.12]


def test_default_params_validate():
    """Whatever file is the package default loads and validates."""
    p = default_params()
    assert p["contact"]["law"] in ("lankarani_nikravesh", "lankarani_nikravesh_printed")


def test_every_number_has_a_finite_range():
    """Issue 15: no numeric model parameter is unbounded (an inf or 1e30 that the
    integrator cannot take is refused by validation)."""
    from rotor_rub_sim.core.params import MODEL_SCHEMA
    for spec in MODEL_SCHEMA:
        if spec.numeric:
            assert spec.low is not None and spec.high is not None, spec.path
            assert math.isfinite(spec.low) and math.isfinite(spec.high), spec.path


def test_validate_section_gives_that_sections_defaults_only():
    """One optional section validated alone: its defaults (docs/sim_node.md table), no
    key of another section; a value given is kept, a bad one named."""
    from rotor_rub_sim.core.params import validate_section
    faults = validate_section("faults", {})
    assert sorted(faults) == ["crack", "cross_coupling", "misalignment", "unbalance_step"]
    assert all(f["enabled"] is False for f in faults.values())
    assert faults["crack"]["depth_ratio"] == 0.2 and faults["crack"]["model"] == "mayes"
    assert faults["unbalance_step"]["onset_time"] == 1.0
    assert faults["misalignment"]["radial_stiffness"] == 4.0e4
    t = validate_section("transducers", {"scale_factor": 7000.0})
    assert t["scale_factor"] == 7000.0 and t["quantisation_step"] == 0.0 and t["seed"] == 0
    assert "shaft" not in t and "contact" not in t
    assert validate_section("transducers", {})["scale_factor"] == 7870.0
    with pytest.raises(ParamError, match="faults.crack.depth_ratio"):
        validate_section("faults", {"crack": {"depth_ratio": 0.9}})


def test_unreadable_params_file_is_a_param_error(tmp_path):
    """A missing file, a directory and a file that is not UTF-8 text: a ParamError naming
    --params, the path and why (the OS's reason, or the decoding error), not a traceback."""
    missing = tmp_path / "nope.yaml"
    with pytest.raises(ParamError, match=r"cannot be read as a YAML file \(No such file") as e:
        load_params(missing)
    assert e.value.key == "--params" and e.value.value == str(missing)
    with pytest.raises(ParamError, match=r"cannot be read as a YAML file \(Is a directory\)"):
        load_params(tmp_path)
    binary = tmp_path / "b.yaml"
    binary.write_bytes(b"shaft: \xff\xfe\x00")
    with pytest.raises(ParamError, match=r"cannot be read as a YAML file \(UnicodeDecodeError\)"):
        load_params(binary)
