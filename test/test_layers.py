"""The dependency rule of docs/ARCHITECTURE.md: every import points down the layers.

Parses every module under rotor_rub_sim/ (module-level and function-level imports,
relative ones resolved) and fails on an import of a higher layer, and on any rclpy
import below the nodes.
"""
from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "rotor_rub_sim"

#: bottom up; a module may import its own layer and the ones before it
LAYERS = ("core", "signals", "diagnosis", "wire", "bag", "plots", "studies", "scenario",
          "nodes", "rig", "cli_input", "cli_common", "cli_bag", "cli_studies", "cli")
#: layers that must run without ROS
NO_ROS = ("core", "signals", "diagnosis", "wire", "bag", "plots", "studies", "scenario")
ROS_CLIENT = ("rclpy",)


def layer_of(module: str) -> str | None:
    """``rotor_rub_sim.core.params`` -> 'core'; None for the package root itself."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "rotor_rub_sim" else None


def module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports(path: Path) -> list[tuple[int, str]]:
    """(line, absolute module name) of every import in ``path``."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            out.append((node.lineno, target))
            # "from . import x" / "from rotor_rub_sim import core": the names are modules
            out += [(node.lineno, f"{target}.{a.name}") for a in node.names
                    if layer_of(target) is None and target.startswith("rotor_rub_sim")]
    return out


def violations() -> list[str]:
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        here = layer_of(module_name(path))
        if here is None:
            continue
        assert here in LAYERS, f"{path}: folder/module {here!r} is in no layer (LAYERS)"
        for line, target in imports(path):
            where = f"{path.relative_to(PACKAGE.parent)}:{line}"
            if here in NO_ROS and target.split(".")[0] in ROS_CLIENT:
                found.append(f"{where}: {here} imports {target} (no ROS below the nodes)")
            there = layer_of(target)
            if there is None or there not in LAYERS:
                continue
            if LAYERS.index(there) > LAYERS.index(here):
                found.append(f"{where}: {here} imports {target}, a higher layer ({there})")
    return found


def test_every_import_points_down_the_layers():
    assert violations() == []


def test_the_rule_catches_an_upward_import(tmp_path):
    """The parser sees relative, absolute and function-level imports."""
    src = PACKAGE / "core" / "params.py"
    got = dict(imports(src))
    assert any(t == "rotor_rub_sim.core.schema" for t in got.values())
    fake = tmp_path / "rotor_rub_sim" / "core" / "bad.py"
    fake.parent.mkdir(parents=True)
    fake.write_text("def f():\n    from ..nodes import sim_node\n    import rclpy\n")
    rel = [t for _, t in imports_at(fake, tmp_path)]
    assert "rotor_rub_sim.nodes" in rel and "rclpy" in rel


def imports_at(path: Path, root: Path):
    """imports() for a file under another root (the self-test above)."""
    global PACKAGE
    saved, PACKAGE = PACKAGE, root / "rotor_rub_sim"
    try:
        return imports(path)
    finally:
        PACKAGE = saved


def test_architecture_law_table_is_the_registry():
    """docs/ARCHITECTURE.md carries the table scripts/contract_table.py --laws prints
    from core/contact/registry.py (a new law shows up in the docs, or this fails)."""
    import runpy
    root = PACKAGE.parent
    table = runpy.run_path(str(root / "scripts" / "contract_table.py"))["law_table"]()
    assert table in (root / "docs" / "ARCHITECTURE.md").read_text()
