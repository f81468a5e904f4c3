#!/usr/bin/env python3
"""Print Markdown tables for the docs from the sources of truth.

    python scripts/contract_table.py               # topic contract (msg_configs/topics.yaml)
    python scripts/contract_table.py --keys probes,clock
    python scripts/contract_table.py --parameters  # rotor_sim node parameters (needs rclpy)
    python scripts/contract_table.py --laws        # contact laws (core/contact/registry.py)
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from rotor_rub_sim.wire.contract import load_contract  # noqa: E402


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|")


def topic_table(keys: list[str] | None = None) -> str:
    """One row per contract topic: name, type, rate, QoS, fields with units or description."""
    contract = load_contract()
    topics = [contract[k] for k in keys] if keys else list(contract)
    lines = ["| key | topic | type | rate | QoS | content |", "|---|---|---|---|---|---|"]
    for t in topics:
        qos = f"{t.qos['reliability']}, {t.qos['durability']}, depth {t.qos['depth']}"
        content = (", ".join(f"`{name}` [{unit}]" for name, unit in t.fields) if t.fields
                   else t.description)
        lines.append(f"| {t.key} | `{t.name}` | `{t.type}` | {_cell(t.rate)} | {qos} | "
                     f"{_cell(content)} |")
    return "\n".join(lines)


def _value(v) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return str(v)


def parameter_table() -> str:
    """One row per rotor_sim parameter: name, unit, range, default, runtime-changeable."""
    from rotor_rub_sim.core.params import default_params
    from rotor_rub_sim.nodes.sim_node import parameter_rows

    lines = ["| parameter | unit | range | default | changeable at run time | description |",
             "|---|---|---|---|---|---|"]
    seen = set()
    for name, spec, default in parameter_rows(default_params()):
        if spec.path.startswith("transducers.") and "*" in spec.path:
            # one row per schema row: the same for each of the 4 stations / 8 probes
            if spec.path in seen:
                continue
            seen.add(spec.path)
            name = spec.path.replace("stations.*", "stations.<station>").replace(
                "probes.*", "probes.<probe>")
        rng = spec.range_text() if spec.numeric else ""
        if spec.choices:
            rng = ", ".join(spec.choices)
        lines.append(f"| `{name}` | {spec.unit} | {rng} | {_value(default)} | "
                     f"{'yes' if spec.runtime else 'no'} | {_cell(spec.doc)} |")
    return "\n".join(lines)


def law_table() -> str:
    """One row per contact law of core/contact/registry.py (id, name, parameters, doc)."""
    from rotor_rub_sim.core.contact.registry import HERTZ, LAWS

    lines = ["| id | `contact.law` | parameters read (besides the clearance) | law |",
             "|---|---|---|---|"]
    for i, law in enumerate(LAWS):
        reads = [f"`{p}`" for p in law.parameters if p not in HERTZ]
        if set(HERTZ) <= set(law.parameters):
            reads.insert(0, "Hertz stiffness (coating, disc and point radii)")
        lines.append(f"| {i} | `{law.name}` | {', '.join(reads)} | {_cell(law.doc)} |")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--keys", help="comma-separated contract keys (default: all)")
    ap.add_argument("--parameters", action="store_true",
                    help="the rotor_sim parameter table instead of the topics")
    ap.add_argument("--laws", action="store_true",
                    help="the contact-law table (core/contact/registry.py) instead")
    args = ap.parse_args()
    if args.laws:
        print(law_table())
    elif args.parameters:
        print(parameter_table())
    else:
        print(topic_table(args.keys.split(",") if args.keys else None))
    return 0


if __name__ == "__main__":
    sys.exit(main())
