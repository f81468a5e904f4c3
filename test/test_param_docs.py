"""The parameter schema against what the docs promise, and its edge cases.

docs/sim_node.md carries the parameter table ``scripts/contract_table.py
--parameters`` derives from the schema (ranges, defaults, units): a range or default
changed in the code without the docs, or the reverse, fails here."""
import math
import runpy
from pathlib import Path

import numpy as np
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


# --- every documented range and default, at the bound itself -----------------------
# The table prints numbers with 6 significant digits, so a bound or default changed in
# its 7th+ digit (1e10 -> 9999999999) reads the same there; at the bound itself it
# does not. A number printed with fewer than 6 significant digits ('1e+10', '2e+06',
# '0.367') is exactly that number; one with 6 may be rounded and is skipped.

def _doc_table():
    lines = (ROOT / "docs" / "sim_node.md").read_text().splitlines()
    start = next(i for i, ln in enumerate(lines)
                 if ln.startswith("| parameter | unit | range | default |"))
    rows = []
    for ln in lines[start + 2:]:
        if not ln.startswith("| `"):
            break
        cells = [c.strip() for c in ln.strip("|").split("|")]
        rows.append((cells[0].strip("`"), cells[2], cells[3]))
    return rows


def _exact(text: str) -> float | None:
    """The number a table cell states exactly, or None if it may be rounded."""
    text = text.strip()
    if "pi" in text:
        sign = -1.0 if text.startswith("-") else 1.0
        k = text.lstrip("-").replace("pi", "").rstrip("*") or "1"
        return sign * float(k) * math.pi
    mantissa = text.lstrip("-").split("e")[0].replace(".", "").lstrip("0")
    return float(text) if len(mantissa) < 6 else None


def _spec_rows():
    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.nodes.sim_node import parameter_rows
    out = {}
    for name, spec, default in parameter_rows(default_params()):
        key = name
        if spec.path.startswith("transducers.") and "*" in spec.path:
            key = spec.path.replace("stations.*", "stations.<station>").replace(
                "probes.*", "probes.<probe>")
        out.setdefault(key, (spec, default))
    return out


def _as_value(spec, x):
    if spec.kind == "int":
        return int(x)
    return [x] * (spec.length or 1) if spec.kind == "floats" else x


def test_documented_bounds_hold_at_the_bound():
    from rotor_rub_sim.core.schema import validate_value
    specs = _spec_rows()
    checked = 0
    for name, rng, _ in _doc_table():
        spec, _default = specs[name]
        if not spec.numeric or not rng:
            continue
        left, lo, hi, right = rng[0], *rng[1:-1].split(", "), rng[-1]
        for text, closed, outward in ((lo, left == "[", -1), (hi, right == "]", +1)):
            bound = _exact(text)
            if bound is None:
                continue
            # one step outward: the next integer, or the next float (a bound moved in its
            # last digits, 1e10 -> 10000000001, fails here)
            outside = bound + outward if spec.kind == "int" else float(
                np.nextafter(bound, outward * np.inf))
            if closed:
                validate_value(spec, _as_value(spec, bound))
            else:
                with pytest.raises(ParamError):
                    validate_value(spec, _as_value(spec, bound))
            with pytest.raises(ParamError):
                validate_value(spec, _as_value(spec, outside))
            checked += 1
    assert checked > 100


def test_documented_defaults_are_exact():
    specs = _spec_rows()
    checked = 0
    for name, _, text in _doc_table():
        spec, default = specs[name]
        if not spec.numeric or text.startswith("["):
            values = [(t, d) for t, d in zip(text.strip("[]").split(", "), default)] \
                if text.startswith("[") else []
        else:
            values = [(text, default)]
        for t, d in values:
            want = _exact(t)
            if want is not None:
                assert d == want, (name, t, d)
                checked += 1
    assert checked > 60
