"""Record graph topics to a rosbag2 bag (MCAP by default) as the raw CDR bytes that crossed the middleware.

Parameters: ``output`` (bag directory, must not exist), ``topics`` (names to record; empty: every
topic the graph shows), ``storage`` (``mcap`` | ``sqlite3``), ``custom_data`` (JSON object of strings
stored in the bag's metadata: scenario, parameters, git commit). The bag is closed, and so readable,
on Ctrl-C / SIGTERM; other nodes dying does not affect it. A SIGKILLed (or crashed) recorder loses at most
the last ``hydro.bag.FLUSH_PERIOD_S`` of what it wrote: the writer hands a chunk to the OS and fsyncs it that
often (on the next message, or on this node's timer when messages stop), and ``hydro bag repair BAG`` makes
such a bag readable again. Each topic is stored with the QoS its publishers offer (as ``ros2 bag record``
does). Its absence is reported by the nodes that watch for it (``hydro_bringup.recorder_watch``).
"""

from __future__ import annotations

import contextlib
import importlib
import json
import os
import signal
import struct
import time
from collections import deque
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ament_index_python.packages import get_package_share_directory
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.topic_endpoint_info import TopicEndpointInfo
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from hydro import topics as hydro_topics
from hydro.bag import FLUSH_PERIOD_S, BagWriter, raw_stamp_ns, typestore_with
from hydro_bringup.diagnostics import OK, RECORDER_FIRST_SAMPLES, diagnostic, diagnostic_array
from hydro_bringup.qos import CHAIN_DEPTH, CHAIN_QOS
from hydro_bringup.spinning import process_threads, spin_node

IGNORED = frozenset({"/parameter_events"})
DISCOVERY_PERIOD_S = 0.2
#: How often the recorder asks its writer whether written messages waited a flush period (wall clock) [s].
FLUSH_CHECK_S = FLUSH_PERIOD_S / 5


class Recorder(Node):
    """The ``recorder`` node: the graph's topics to a rosbag2 bag, as raw CDR bytes."""

    def __init__(self) -> None:
        super().__init__("recorder")
        self.declare_parameter("output", "", ParameterDescriptor(description="bag directory to create"))
        self.declare_parameter(
            "topics", [""], ParameterDescriptor(description="topics to record; empty: all")
        )
        self.declare_parameter("storage", "mcap", ParameterDescriptor(description="mcap or sqlite3"))
        self.declare_parameter(
            "expect",
            [""],
            ParameterDescriptor(
                description="'topic=pkg/msg/Type' entries read from the start, volatile, before any "
                "publisher is known (a driver not there yet: hydro run --driver external); empty: none"
            ),
        )
        self.declare_parameter(
            "namespace_only",
            False,
            ParameterDescriptor(description="record only the topics inside this node's namespace"),
        )
        self.declare_parameter(
            "custom_data", "{}", ParameterDescriptor(description="JSON object stored in metadata")
        )
        self.declare_parameter(
            "nice",
            10,
            ParameterDescriptor(
                description="CPU niceness increment of the recorder process (0-19): recording must never "
                "delay the control chain; the reliable deep-history QoS lets it catch up",
                read_only=True,
                integer_range=[IntegerRange(from_value=0, to_value=19, step=1)],
            ),
        )
        output = self.get_parameter("output").value
        if not output:
            raise ValueError("parameter 'output' (the bag directory) is required")
        custom = json.loads(self.get_parameter("custom_data").value)
        if not isinstance(custom, dict):
            raise ValueError("parameter 'custom_data' must be a JSON object")
        self._wanted = {t for t in self.get_parameter("topics").value if t}
        ns = self.get_namespace().rstrip("/")
        self._within = ns + "/" if self.get_parameter("namespace_only").value and ns else ""
        self.declare_parameter(
            "nice_middleware",
            True,
            ParameterDescriptor(
                description="nice the middleware's receive threads too (false: only the threads that write "
                "the bag): a shallow writer (a default-QoS driver keeps 10 samples) loses what a niced "
                "receive thread has not acknowledged in time; the chain's writers keep 10 000",
                read_only=True,
            ),
        )
        middleware = bool(self.get_parameter("nice_middleware").value)
        _renice(int(self.get_parameter("nice").value), middleware)
        msg_dir = Path(get_package_share_directory("hydro_msgs")) / "msg"
        self.writer = BagWriter(
            Path(output),
            typestore_with({"hydro_msgs": msg_dir}),
            storage=self.get_parameter("storage").value,
            custom_data={str(k): str(v) for k, v in custom.items()},
        )
        #: per recorded topic: its readers by durability ('' = not recorded), and the publishers known
        self._recorded: dict[str, dict[str, object]] = {}
        self._types: dict[str, str] = {}
        #: topics read by two readers (a transient-local and a volatile one): the hashes of recent messages,
        #: so a message that both bring is written once
        self._recent: dict[str, _Recent] = {}
        #: the expected topics' first recorded stamps [ns], published on diagnostics as they come
        self._first_stamps: dict[str, int] = {}
        self._pub_status = self.create_publisher(DiagnosticArray, hydro_topics.DIAGNOSTICS, CHAIN_QOS)
        for entry in self.get_parameter("expect").value:
            if entry:
                topic, _, msgtype = entry.partition("=")
                self._expect(self.resolve_topic_name(topic), msgtype)
        self.create_timer(DISCOVERY_PERIOD_S, self._discover)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(FLUSH_CHECK_S, self.writer.flush_if_due, clock=steady)
        self._discover()
        self.get_logger().info(f"recording to {output}")

    def progress(self) -> int:
        """Messages written so far (a stopping recorder spins until this stops moving)."""
        return self.writer.count

    def close(self) -> None:
        """Finish the bag (``spin_node`` calls this on the way out, after Ctrl-C / SIGTERM too)."""
        # a second Ctrl-C or a SIGTERM must not cut the bag's closing short (metadata.yaml comes last)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        self.writer.close()
        print(f"recorder: closed {self.writer.path} ({self.writer.count} messages)", flush=True)

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in IGNORED or (self._wanted and topic not in self._wanted):
                continue
            if not topic.startswith(self._within):  # another graph's, beside this one
                continue
            if topic in self._recorded:
                self._more_publishers(topic)
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                # only subscribers known so far (the graph's own topics show up with the first node that
                # subscribes): wait for a publisher, whose QoS decides the reader's (_qos_for) — a volatile
                # reader made now would never get what the publisher sent before it matched (bags lacked
                # the first ~70 samples of task_reference, 1 run in 6)
                continue
            msgtype = types[0]
            try:
                self.writer.add_topic(topic, msgtype, offered_qos(publishers))
            except ValueError as exc:
                self.get_logger().warning(f"not recording {topic}: {exc}", once=True)
                self._recorded[topic] = {}
                continue
            self._types[topic] = msgtype
            qos = _qos_for(publishers)
            self._recorded[topic] = {qos.durability.name: self._reader(topic, msgtype, qos)}

    def _expect(self, topic: str, msgtype: str) -> None:
        """Read ``topic`` volatile from now on.

        It joins the bag with its first message (then its publishers, whose QoS the bag stores, are known).
        """
        self._types[topic] = msgtype
        qos = QoSProfile(depth=CHAIN_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self._recorded[topic] = {qos.durability.name: self._reader(topic, msgtype, qos)}

    def _more_publishers(self, topic: str) -> None:
        """Give volatile publishers that appeared since the topic's reader was made a reader of their own.

        Publishers that appeared since the topic's reader was made: a volatile one, which a
        transient-local reader does not match (a default-QoS driver's ``diagnostics`` next to the nodes'
        transient-local ones), gets a volatile reader beside it. (The bag keeps the offered QoS known when
        the topic was added, as ``ros2 bag record`` does: the MCAP channel and ``metadata.yaml`` must name
        the same profiles, or a reader does not match the two.)
        """
        readers = self._recorded[topic]
        volatile = DurabilityPolicy.VOLATILE
        if not readers or volatile.name in readers:  # not recorded, or volatile already (matches all)
            return
        if any(i.qos_profile.durability == volatile for i in self.get_publishers_info_by_topic(topic)):
            qos = QoSProfile(depth=CHAIN_DEPTH, reliability=ReliabilityPolicy.RELIABLE, durability=volatile)
            self._recent[topic] = _Recent()
            readers[volatile.name] = self._reader(topic, self._types[topic], qos)
            self.get_logger().info(f"{topic}: a volatile publisher joined; reading it volatile too")

    def _reader(self, topic: str, msgtype: str, qos: QoSProfile) -> object:
        return self.create_subscription(
            self._message_class(msgtype), topic, self._writer_for(topic, msgtype), qos, raw=True
        )

    @staticmethod
    def _message_class(msgtype: str) -> type:
        package, _, name = msgtype.split("/")  # "pkg/msg/Name" (rosidl_runtime_py is not on PyPI)
        return getattr(importlib.import_module(f"{package}.msg"), name)  # type: ignore[no-any-return]

    def _writer_for(self, topic: str, msgtype: str):  # type: ignore[no-untyped-def]
        def write(raw: bytes) -> None:
            recent = self._recent.get(topic)
            if recent is not None and not recent.first(raw):
                return  # the same message through the topic's other reader
            if topic not in self.writer.topics():  # an expected topic's first message
                self.writer.add_topic(topic, msgtype, offered_qos(self.get_publishers_info_by_topic(topic)))
                self._first_recorded(topic, raw)
            self.writer.write(topic, msgtype, time.time_ns(), raw)  # receive time, the system clock

        return write

    def _first_recorded(self, topic: str, raw: bytes) -> None:
        """Say on ``diagnostics`` which stamp an expected (the driver's) topic is recorded from."""
        try:
            stamp = raw_stamp_ns(raw)
        except (struct.error, IndexError):  # not a stamped message: nothing to time a run by
            return
        self._first_stamps[topic] = stamp
        status = diagnostic(RECORDER_FIRST_SAMPLES, OK, "driver's topics recorded from", self._first_stamps)
        self._pub_status.publish(diagnostic_array([status], max(stamp, 0)))


class _Recent:
    """Hashes of a topic's last :data:`WINDOW` messages: which of two readers brought a message first."""

    WINDOW = 1024

    def __init__(self) -> None:
        self._order: deque[int] = deque()
        self._seen: set[int] = set()

    def first(self, raw: bytes) -> bool:
        key = hash(bytes(raw))
        if key in self._seen:
            return False
        self._seen.add(key)
        self._order.append(key)
        if len(self._order) > self.WINDOW:
            self._seen.discard(self._order.popleft())
        return True


def _qos_for(publishers: Sequence[TopicEndpointInfo]) -> QoSProfile:
    """Return the QoS to read a topic with: transient-local when every known publisher offers it.

    Transient-local when every known publisher offers it (the chain's do): the writers then hand over
    what they published before they matched this reader — discovery between the recorder and each
    publisher can finish after the graph's first samples. Volatile otherwise (a transient-local reader
    would not match a volatile writer at all), as ``ros2 bag record`` adapts to its publishers.
    """
    local = DurabilityPolicy.TRANSIENT_LOCAL
    durable = bool(publishers) and all(i.qos_profile.durability == local for i in publishers)
    durability = DurabilityPolicy.TRANSIENT_LOCAL if durable else DurabilityPolicy.VOLATILE
    return QoSProfile(depth=CHAIN_DEPTH, reliability=ReliabilityPolicy.RELIABLE, durability=durability)


def offered_qos(publishers: Sequence[TopicEndpointInfo]) -> list[Qos]:
    """The QoS each publisher offers, as rosbag2 stores it (``offered_qos_profiles``) for playback."""
    return [_bag_qos(info.qos_profile) for info in publishers]


def _bag_qos(profile: QoSProfile) -> Qos:
    def enum(kind: Any, policy: object) -> Any:  # a rosbags QoS enum (kind) member named as rclpy's policy
        return kind.__members__.get(getattr(policy, "name", ""), kind.UNKNOWN)

    def duration(value: object) -> QosTime:
        sec, nsec = divmod(int(getattr(value, "nanoseconds", 0)), 1_000_000_000)
        return QosTime(sec, nsec)

    return Qos(
        enum(QosHistory, profile.history), int(profile.depth), enum(QosReliability, profile.reliability),
        enum(QosDurability, profile.durability), duration(profile.deadline), duration(profile.lifespan),
        enum(QosLiveliness, profile.liveliness), duration(profile.liveliness_lease_duration),
        bool(profile.avoid_ros_namespace_conventions),
    )  # fmt: skip


def _renice(increment: int, middleware: bool = True) -> None:
    """Lower the CPU priority of this process's threads by ``increment``.

    Every thread of this process (the middleware's receive threads exist already; ``os.nice`` would reach
    only the calling thread) and the threads started later; with ``middleware`` false only the calling
    (the bag-writing) thread and those it starts.
    """
    if increment <= 0:
        return
    os.nice(increment)  # the main thread; threads created from now on inherit it
    if not middleware:
        return
    target = os.getpriority(os.PRIO_PROCESS, 0)
    for tid in process_threads():
        with contextlib.suppress(OSError):  # a thread that ended meanwhile
            current = os.getpriority(os.PRIO_PROCESS, tid)
            os.setpriority(os.PRIO_PROCESS, tid, max(target, current))


def main(args: list[str] | None = None) -> None:
    """Run the recorder node until shutdown, then close the bag."""
    spin_node(Recorder, args)


if __name__ == "__main__":
    main()
