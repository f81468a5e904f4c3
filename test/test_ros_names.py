"""Diagnostic status names follow the node's own (remapped / namespaced) name, the
hardware_id is the rig's, and msg_configs/diagnostic_analyzers.yaml puts every status
the nodes publish into exactly one diagnostic_aggregator group."""
from pathlib import Path

import pytest
import yaml

from recording_support import DOMAIN_ID

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture()
def context():
    import rclpy
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=DOMAIN_ID)
    yield ctx
    ctx.try_shutdown()


def _matches(analyzer: dict, name: str) -> bool:
    """GenericAnalyzer's match (diagnostic_aggregator): name, startswith, contains."""
    return (name in analyzer.get("name", []) or
            any(name.startswith(p) for p in analyzer.get("startswith", [])) or
            any(c in name for c in analyzer.get("contains", [])))


@pytest.mark.parametrize("namespace, remap, prefix", [
    ("", None, "rotor_sim"), ("rig2", None, "rig2/rotor_sim"), ("", "sim_b", "sim_b")])
def test_status_names_follow_the_node_name(context, namespace, remap, prefix):
    from rotor_rub_sim.diagnosis.engine import DiagnosisConfig, DiagnosisEngine
    from rotor_rub_sim.nodes.diagnosis_node import DiagnosisNode
    from rotor_rub_sim.nodes.identity import RIG_ID, status_prefix
    from rotor_rub_sim.nodes.sim_node import SimNode
    cli = ["--ros-args", "-r", f"__node:={remap}"] if remap else None
    sim = SimNode(context=context, namespace=namespace, cli_args=cli)
    try:
        assert sim._status_name == f"{prefix}: simulator" and sim._hardware_id == RIG_ID
    finally:
        sim.destroy_node()
    diag = DiagnosisNode(context=context, namespace=namespace)
    try:
        names = [s["name"] for s in DiagnosisEngine(DiagnosisConfig()).result().statuses(
            RIG_ID, name_prefix=f"{status_prefix(diag)}: ")]
        want = f"{namespace}/rotor_diagnosis" if namespace else "rotor_diagnosis"
        assert names == [f"{want}: compressor", f"{want}: turbine"]
    finally:
        diag.destroy_node()


def test_analyzers_group_every_status_once():
    analyzers = yaml.safe_load((ROOT / "msg_configs" / "diagnostic_analyzers.yaml").read_text())
    groups = {k: v for k, v in analyzers["analyzers"]["ros__parameters"].items()
              if isinstance(v, dict)}
    assert all(g["type"] == "diagnostic_aggregator/GenericAnalyzer" for g in groups.values())
    for name, group in [("rotor_sim: simulator", "simulator"),
                        ("rig2/rotor_sim: simulator", "simulator"),
                        ("rotor_diagnosis: compressor", "diagnosis"),
                        ("rotor_diagnosis: turbine", "diagnosis")]:
        assert [k for k, g in groups.items() if _matches(g, name)] == [group], name
