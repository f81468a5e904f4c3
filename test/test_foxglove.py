"""rotor_foxglove: a WebSocket client (as the Foxglove app) sees every contract topic
advertised with its ros2msg schema, subscribes, and decodes the CDR of a probe block, a
diagnostics message and /tf_static relayed from DDS."""
import json
import re
import struct
import time

import numpy as np
import pytest

from recording_support import NodeProcess, RosSession, contract_publishers, wait_matched

websockets_sync = pytest.importorskip("websockets.sync.client")
pytest.importorskip("foxglove")

from rotor_rub_sim.wire import messages as m  # noqa: E402
from rotor_rub_sim.wire.contract import load_contract  # noqa: E402

CONTRACT = load_contract()
SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01   # binary opcode: subscription id (u32), log time (u64), payload


def _probe_block(t0_ns: int) -> dict:
    n = 100
    cols = {"t": t0_ns * 1e-9 + np.arange(n) * 1e-4}
    for i, name in enumerate(CONTRACT["probes"].field_names[1:]):
        cols[name] = np.sin(np.arange(n) * 0.1 + i) * 1e-5
    return cols


def test_websocket_client_decodes_relayed_probes_diagnostics_and_tf():
    node = NodeProcess("foxglove_node", port=0)
    session = None
    try:
        node.wait_for("Foxglove WebSocket server on", timeout=60)
        port = int(re.search(r"ws://127\.0\.0\.1:(\d+)", node.output).group(1))
        session = RosSession("test_foxglove_publisher")
        pubs = contract_publishers(session.node, ["probes", "diagnostics"])
        wait_matched(pubs.values())
        with websockets_sync.connect(f"ws://127.0.0.1:{port}", subprotocols=[SUBPROTOCOL],
                                     open_timeout=10) as ws:
            assert json.loads(ws.recv(timeout=10))["op"] == "serverInfo"
            channels = {}
            while set(channels) != {t.name for t in CONTRACT}:
                msg = json.loads(ws.recv(timeout=10))
                assert msg["op"] == "advertise"
                channels.update({c["topic"]: c for c in msg["channels"]})
            for t in CONTRACT:
                c = channels[t.name]
                assert (c["encoding"], c["schemaEncoding"], c["schemaName"]) == \
                    ("cdr", "ros2msg", t.type)
                assert c["schema"] == m.message_definition(t.type)
            wanted = {1: "/rotor/probes", 2: "/diagnostics", 3: "/tf_static"}
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": i, "channelId": channels[name]["id"]} for i, name in wanted.items()]}))
            time.sleep(0.5)
            block = _probe_block(2_000_000_000)
            status = [{"name": "rotor_diagnosis: compressor", "hardware_id": "rotor_rig",
                       "level": 1, "message": "rub", "values": {"amp_1x_y_um": "12.5"}}]
            got = {}
            deadline = time.monotonic() + 20
            while len(got) < 3 and time.monotonic() < deadline:
                pubs["probes"].publish(m.encode_block("probes", 2_000_000_000, block))
                pubs["diagnostics"].publish(m.encode_diagnostics(2_000_000_000, status))
                try:
                    frame = ws.recv(timeout=0.5)
                except TimeoutError:
                    continue
                while True:
                    if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                        sub, _log_time = struct.unpack_from("<IQ", frame, 1)
                        got.setdefault(wanted[sub], frame[13:])
                    try:
                        frame = ws.recv(timeout=0.05)
                    except TimeoutError:
                        break
        assert set(got) == set(wanted.values()), (sorted(got), node.output)
        stamp, cols = m.decode_block("probes", got["/rotor/probes"])
        assert stamp == 2_000_000_000
        for name, values in block.items():
            np.testing.assert_array_equal(cols[name], values)
        diag = m.decode("diagnostics", got["/diagnostics"])
        assert diag.status[0].name == "rotor_diagnosis: compressor"
        assert {kv.key: kv.value for kv in diag.status[0].values} == {"amp_1x_y_um": "12.5"}
        tf = m.deserialize(got["/tf_static"], "tf2_msgs/msg/TFMessage").transforms[0]
        assert (tf.header.frame_id, tf.child_frame_id) == ("world", "rotor")
        q = tf.transform.rotation
        assert (q.x, q.y, q.z, q.w) == m.ROTOR_IN_WORLD
    finally:
        if session is not None:
            session.close()
        rc = node.signal()
        assert rc == 0, node.output
