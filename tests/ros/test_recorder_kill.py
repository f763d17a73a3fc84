"""A recorder SIGKILLed in a running graph: the driver reports it gone on diagnostics, and `hydro bag
repair` turns what it left into a bag that hydro's reader and the independent mcap reader read alike,
gap-free up to at most 1 s before the kill."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import pytest
import yaml
from conftest import release
from driver_probe import DriverProbe, stamp_ns

from hydro.bag import FLUSH_PERIOD_S, bag_custom_data, raw_stamp_ns, read_bag, repair_bag
from hydro.bench.graph import REALTIME_PERIOD_S
from hydro.graph.processes import Graph
from hydro.graph.run import graph_nodes

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
STARTUP_TIMEOUT = 120.0  # wall s: six processes load their numba caches on two shared cores
#: The driver hears of the dead recorder when the middleware drops it (2 s after its last announcement,
#: hydro_bringup/config/fastdds.xml) plus one check period; generous for a loaded machine.
REPORT_TIMEOUT = 30.0
STATUS = "hydro_sim: recorder"
OK, ERROR = b"\x00", b"\x02"
#: The issue's bound on what a SIGKILL may take of the recording [s] (the writer flushes every 0.5 s).
MAX_LOST_S = 1.0


def _flushed(bag: Path) -> bool:
    files = list(bag.glob("*.mcap")) if bag.is_dir() else []
    return bool(files) and files[0].stat().st_size > 65_536


def test_a_sigkilled_recorder_is_reported_and_its_bag_repairs_to_everything_but_the_last_second(
    rclpy_session: None, tmp_path: Path
) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.node import Node
    from rosbags.interfaces import QosDurability, QosReliability
    from rosbags.rosbag2 import Reader

    data = yaml.safe_load((ROOT / "scenarios" / "benchmark.yaml").read_text())
    data["duration"] = 600.0
    # at the realtime bench's period: at 2 ms, under the stress script's busy loops, the chain with its
    # middleware threads reached the kernel's real-time budget (docs/graph.md) and the graph livelocked —
    # driver and task at 90 % CPU, their dds.asyn threads at 86 %, commands 60-190 ms old, nothing else ran
    data["control_period"] = REALTIME_PERIOD_S
    scenario_path = tmp_path / "benchmark.yaml"
    scenario_path.write_text(yaml.safe_dump(data))
    period_ns = round(data["control_period"] * 1e9)
    bag = tmp_path / "bag"
    # composed as `hydro run --graph` composes it: the driver's clock starts once the recorder hears every
    # topic (graph_for alone started it on the chain's subscriptions; a recorder matching the driver's
    # transient-local joint_states while it published then lacked samples 1-4 in a fresh-clone CI run at
    # load 20)
    recorder, nodes = graph_nodes(scenario_path, "realtime", bag)
    custom = json.loads(str(recorder.parameters["custom_data"]))
    graph = Graph([recorder, *nodes], tmp_path / "logs")
    with graph:
        node = Node("recorder_kill_probe")
        probe = DriverProbe(node)
        try:
            probe.wait_for(
                lambda: (s := probe.status(STATUS)) is not None and s.level == OK,
                STARTUP_TIMEOUT,
                "the driver seeing the recorder",
            )
            probe.wait_for(
                lambda: _flushed(bag) and bool(probe.joint) and stamp_ns(probe.joint[-1]) >= 2_000_000_000,
                STARTUP_TIMEOUT,
                "2 s of the graph recorded",
            )
            killed_ns = time.time_ns()  # the clock of the bag's receive times
            os.killpg(graph.processes["recorder"].pid, signal.SIGKILL)
            assert graph.processes["recorder"].wait(10.0) == -signal.SIGKILL
            probe.wait_for(
                lambda: (s := probe.status(STATUS)) is not None and s.level == ERROR,
                REPORT_TIMEOUT,
                "the driver reporting the recorder gone",
            )
            reported_s = (time.time_ns() - killed_ns) / 1e9
        finally:
            release(node)
        graph.stop()
    assert "left the graph" in probe.status(STATUS).message, reported_s

    # what the kill left: no metadata.yaml, no summary — unreadable until repaired
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(FileNotFoundError, match="metadata"):
        Reader(bag)
    result = repair_bag(bag)
    assert result.action == "rewritten" and result.damaged is not None and result.damaged.exists()

    ours = [(m.topic, m.timestamp_ns, m.raw) for m in read_bag(bag)]
    with (bag / "bag.mcap").open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True, decoder_factories=[DecoderFactory()])
        theirs = [
            (c.topic, m.log_time, bytes(m.data)) for _s, c, m in reader.iter_messages(log_time_order=True)
        ]
        stream.seek(0)
        decoded = [
            stamp_ns(msg)
            for _s, c, _m, msg in make_reader(
                stream, decoder_factories=[DecoderFactory()]
            ).iter_decoded_messages()
            if c.topic == "/joint_states"
        ]

    def ordered(messages: list[tuple[str, int, bytes]]) -> list[tuple[str, int, bytes]]:
        return sorted(messages, key=lambda m: (m[1], m[0], m[2]))  # equal receive times: any order

    assert ordered(ours) == ordered(theirs)
    joint = [raw_stamp_ns(raw) for topic, _t, raw in ours if topic == "/joint_states"]
    assert sorted(set(decoded)) == sorted(set(joint))
    # gap-free: every sample from the first to the newest the bag holds (the driver publishes each k)
    samples = sorted({s // period_ns for s in joint})
    assert samples == list(range(samples[0], samples[-1] + 1)) and samples[0] == 0
    # and the bag runs up to at most a second before the kill (the writer flushes every FLUSH_PERIOD_S)
    lost_s = (killed_ns - max(t for _topic, t, _raw in ours)) / 1e9
    assert 0.0 <= lost_s <= MAX_LOST_S, (lost_s, FLUSH_PERIOD_S)
    print(f"recorder absence reported {reported_s:.2f} s after the kill; bag lost {lost_s:.3f} s")
    assert bag_custom_data(bag) == custom
    with Reader(bag) as rosbag:
        connections = {c.topic: c for c in rosbag.connections}
    offered = connections["/joint_states"].ext.offered_qos_profiles
    assert offered and offered[0].reliability == QosReliability.RELIABLE
    assert offered[0].durability == QosDurability.TRANSIENT_LOCAL
    assert connections["/joint_states"].msgcount == len(joint)
