"""The foundation is real: custom messages cross processes intact, bags round-trip, packages are installed
where ``ros2 run`` looks for them."""

from __future__ import annotations

import ast
import os
import time
from pathlib import Path

import pytest
from conftest import DEADLINE_S, python_script, ros_run_path, spin_for, stop, wait_until
from samples import CUSTOM_TYPES, as_plain, make_sample, topic_of

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
AMENT_PYTHON_PACKAGES = ("hydro_sim", "hydro_control", "hydro_estimation", "hydro_bringup")


def _spin(node) -> None:  # type: ignore[no-untyped-def]
    import rclpy

    rclpy.spin_once(node, timeout_sec=0.05)


def test_each_custom_message_crosses_processes_with_every_field_intact(node, processes) -> None:  # type: ignore[no-untyped-def]
    processes(*python_script("sample_publisher.py"))
    received: dict[str, object] = {}
    for name in CUSTOM_TYPES:
        node.create_subscription(
            type(make_sample(name)), topic_of(name), lambda msg, name=name: received.setdefault(name, msg), 10
        )
    assert wait_until(lambda: len(received) == len(CUSTOM_TYPES), DEADLINE_S, lambda: _spin(node)), (
        f"received only {sorted(received)}"
    )
    for name in CUSTOM_TYPES:
        assert as_plain(received[name]) == as_plain(make_sample(name)), name


def test_recorded_mcap_bag_reads_back_identically_with_the_type_hashes_ros_computes(
    node, processes, tmp_path: Path
) -> None:  # type: ignore[no-untyped-def]
    from hydro.bag import read_bag_decoded

    bag = tmp_path / "bag"
    topics = [topic_of(n) for n in CUSTOM_TYPES]
    recorder = processes(
        ros_run_path("hydro_bringup", "recorder"),
        "--ros-args",
        "-p",
        f"output:={bag}",
        "-p",
        f"topics:=[{','.join(topics)}]",
    )
    processes(*python_script("sample_publisher.py"))

    def ros_hashes() -> dict[str, str]:
        hashes = {}
        for topic in topics:
            infos = node.get_publishers_info_by_topic(topic)
            if infos:
                hashes[topic] = str(infos[0].topic_type_hash)
        return hashes

    assert wait_until(lambda: len(ros_hashes()) == len(topics), DEADLINE_S, lambda: _spin(node))
    expected_hashes = ros_hashes()

    def recorder_subscribed() -> bool:
        return all(
            any(i.node_name == "recorder" for i in node.get_subscriptions_info_by_topic(t)) for t in topics
        )

    assert wait_until(recorder_subscribed, DEADLINE_S, lambda: _spin(node)), "the recorder never subscribed"
    time.sleep(1.0)  # the publisher sends every 50 ms: at least a few messages per topic after matching
    rc = stop(recorder)
    assert rc == 0, (rc, recorder.stdout.read().decode() if recorder.stdout else "")

    seen: dict[str, int] = {}
    for topic, _stamp, msg in read_bag_decoded(bag):
        name = topic.rsplit("/", 1)[1]
        assert as_plain(msg) == as_plain(make_sample(name)), topic
        seen[topic] = seen.get(topic, 0) + 1
    assert sorted(seen) == sorted(topics)

    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        assert reader.storage.__class__.__name__.lower().startswith("mcap") or any(
            p.suffix == ".mcap" for p in bag.iterdir()
        )
        digests = {c.topic: c.digest for c in reader.connections}
    assert digests == expected_hashes


def test_recorder_subscribes_to_a_topic_once_its_publisher_decides_the_durability(
    node, processes, tmp_path: Path
) -> None:  # type: ignore[no-untyped-def]
    """The graph's topics first appear through a subscriber (the first node to start subscribes): a
    recorder that subscribed then would take volatile (no publisher offers more yet) and lose what the
    publisher sends before it matches — bags lacked the first ~70 task_reference samples, 1 run in 6. It
    waits for a publisher and asks for transient-local when that offers it, so a late match gets the
    history."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import UInt32

    from hydro.bag import read_bag_decoded

    topic, count = "/late_publisher_probe", 50
    node.create_subscription(UInt32, topic, lambda _msg: None, 10)  # the topic exists, no publisher yet
    bag = tmp_path / "bag"
    recorder = processes(
        ros_run_path("hydro_bringup", "recorder"), "--ros-args", "-p", f"output:={bag}", "-p",
        f"topics:=[{topic}]",
    )  # fmt: skip

    def recorder_readers() -> list[object]:
        return [i for i in node.get_subscriptions_info_by_topic(topic) if i.node_name == "recorder"]

    assert wait_until(lambda: "recorder" in node.get_node_names(), DEADLINE_S, lambda: _spin(node))
    spin_for(node, 1.0)  # five discovery rounds of the recorder, each seeing the subscriber-only topic
    assert recorder_readers() == []
    durable = QoSProfile(
        depth=count, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
    )
    publisher = node.create_publisher(UInt32, topic, durable)
    for i in range(count):
        publisher.publish(UInt32(data=i))
    assert wait_until(lambda: bool(recorder_readers()), DEADLINE_S, lambda: _spin(node))
    assert recorder_readers()[0].qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert wait_until(lambda: publisher.wait_for_all_acked(), DEADLINE_S, lambda: _spin(node))
    rc = stop(recorder)
    assert rc == 0, (rc, recorder.stdout.read().decode() if recorder.stdout else "")
    assert [msg.data for _topic, _t, msg in read_bag_decoded(bag)] == list(range(count))


def _console_scripts(package: str) -> list[str]:
    tree = ast.parse((ROOT / package / "setup.py").read_text())
    for call in ast.walk(tree):
        if isinstance(call, ast.Call) and getattr(call.func, "id", "") == "setup":
            for kw in call.keywords:
                if kw.arg == "entry_points":
                    scripts = ast.literal_eval(kw.value)["console_scripts"]
                    return [s.split("=")[0].strip() for s in scripts]
    raise AssertionError(f"{package}/setup.py declares no entry_points")


@pytest.mark.parametrize("package", AMENT_PYTHON_PACKAGES)
def test_package_resolves_through_the_ament_index_with_its_executables_where_ros2_run_looks(
    package: str,
) -> None:
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    prefix = Path(get_package_prefix(package))
    assert prefix == ROOT / "install" / package
    assert (Path(get_package_share_directory(package)) / "package.xml").is_file()
    for exe in _console_scripts(package):
        path = ros_run_path(package, exe)
        assert path.is_file() and os.access(path, os.X_OK), path


def test_interface_package_installs_every_definition() -> None:
    from ament_index_python.packages import get_package_share_directory

    share = Path(get_package_share_directory("hydro_msgs"))
    for name in CUSTOM_TYPES:
        assert (share / "msg" / f"{name}.msg").read_text() == (
            ROOT / "hydro_msgs" / "msg" / f"{name}.msg"
        ).read_text()
    assert (share / "srv" / "IdentifyEnvironment.srv").is_file()
