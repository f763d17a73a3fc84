"""The live view: the graph's topics over the Foxglove WebSocket protocol, and a page any browser can open.

See docs/live.md.

A Foxglove server (``foxglove-sdk``'s, on ``host``:``port``) advertises every topic of the graph as a
channel of the topic's name with its ROS 2 schema — ``cdr`` messages, ``ros2msg`` schemas generated as the
bags' are (``hydro.bag.typestore_with``), so a Foxglove layout works on a bag and on a live graph alike —
and forwards the raw CDR bytes that crossed the middleware. ``page_port`` (default ``port`` + 1) serves one
page that plots the force against its set-point and shows the safety state, drawn by the page itself; it
connects to the same server and offers nothing but reading.

What it changes in the graph: nothing while no client is subscribed — a topic gets a reader only while a
client subscribes to its channel, and loses it with the last one (a dead client's connection closes). The
readers are best effort (no writer ever waits for them; lockstep's acknowledgement window counts reliable
readers only) and the node runs at the normal scheduler (its ``realtime_priority``, ``middleware_priority``
stay 0). The chain's per-sample topics are forwarded at ``rate`` per second of sample time (by stamp: the
first sample at or after each 1/``rate``), every other topic (``tf``, ``contact_force``, ``safety_state``,
``diagnostics``, ``robot_description``, logs) whole. A slow client loses the oldest of its ``backlog``
queued messages, never holds up the others or this node (the SDK's per-client queue).

The server speaks ``foxglove.sdk.v1`` (foxglove-sdk 0.30: the successor of ``foxglove.websocket.v1``, the
same messages), and refuses a client that offers only ``foxglove.websocket.v1`` (HTTP 400); Foxglove's app
offers both. Read-only: the server advertises no capability (no client publishing, parameters, services).
"""

from __future__ import annotations

import http.server
import threading
from collections import Counter
from pathlib import Path
from typing import Any

import foxglove
from ament_index_python.packages import get_package_share_directory
from foxglove import Channel, Schema
from foxglove.websocket import ServerListener
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from hydro import topics
from hydro.bag import raw_stamp_ns, typestore_with
from hydro_bringup.parameters import Param, Parameters
from hydro_bringup.robot_state import VIEW_READER_QOS, due
from hydro_bringup.spinning import spin_node

IGNORED = frozenset({"/parameter_events"})
#: the chain's per-sample topics (relative names): forwarded at ``rate`` by stamp
PER_SAMPLE = (
    topics.JOINT_STATES, topics.WRENCH, topics.ACTUATOR_STATES, topics.TASK_REFERENCE,
    topics.POSITION_REFERENCE, topics.JOINT_SETPOINT, topics.VALVE_COMMAND, topics.CONTROLLER_DIAGNOSTICS,
    topics.ENVIRONMENT_ESTIMATE, topics.CLOCK,
)  # fmt: skip
#: topics whose newest message stays in force (sent on change or once): read reliable, transient-local,
#: and handed again to every client that subscribes
LATCHED = (topics.SAFETY_STATE, topics.ROBOT_DESCRIPTION)
LATCHED_QOS = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
#: the per-sample readers: best effort, deep enough for a node at normal priority that waits for a CPU
SAMPLE_READER_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
DISCOVERY_PERIOD_S = 0.5
RECONCILE_PERIOD_S = 0.05
SUBPROTOCOL = "foxglove.sdk.v1"


def page_file() -> Path:
    """The page the server beside it serves (installed with the package)."""
    return Path(get_package_share_directory("hydro_bringup")) / "live" / "index.html"


class _Page(http.server.ThreadingHTTPServer):
    daemon_threads = True

    def __init__(self, address: tuple[str, int], body: bytes) -> None:
        self.body = body
        super().__init__(address, _PageHandler)


class _PageHandler(http.server.BaseHTTPRequestHandler):
    server: _Page

    def do_GET(self) -> None:
        if self.path.split("?")[0] not in ("/", "/index.html"):
            self.send_error(404)
            return
        self.send_response(200)
        self.send_header("Content-Type", "text/html; charset=utf-8")
        self.send_header("Content-Length", str(len(self.server.body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(self.server.body)

    def log_message(self, format: str, *args: Any) -> None:
        pass


class _Listener(ServerListener):
    """The server's callbacks (on its own threads): which topics clients subscribe to."""

    def __init__(self, node: Live) -> None:
        self._node = node

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self._node.subscribed(channel.topic, +1)

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        self._node.subscribed(channel.topic, -1)


class Live(Node):
    """The ``live`` node: the Foxglove server forwarding the graph's topics, and the page."""

    def __init__(self) -> None:
        super().__init__("live")
        specs = [
            Param("host", "127.0.0.1", "address the server listens on", read_only=True),
            Param("port", 8765, "the Foxglove WebSocket server's port", (1, 65535), read_only=True),
            Param("page_port", 0, "the page's HTTP port (0: port + 1; -1: no page)", (-1, 65535),
                  read_only=True),
            Param("rate", 50.0, "per-sample topics forwarded per second of sample time [1/s]",
                  (0.1, 10000.0)),
            Param("backlog", 256, "messages queued per client; a slow client loses the oldest", (16, 100000),
                  read_only=True),
            Param("namespace_only", False, "serve only the topics inside this node's namespace",
                  read_only=True),
        ]  # fmt: skip
        self.params = Parameters(self, specs, self._configure)
        values = self.params.values
        ns = self.get_namespace().rstrip("/")
        self._within = ns + "/" if values["namespace_only"] and ns else ""
        self._per_sample = {self.resolve_topic_name(t) for t in PER_SAMPLE}
        self._latched = {self.resolve_topic_name(t) for t in LATCHED}
        msg_dir = Path(get_package_share_directory("hydro_msgs")) / "msg"
        self._typestore = typestore_with({"hydro_msgs": msg_dir})
        self._channels: dict[str, Channel | None] = {}  #: None: a topic not served
        self._types: dict[str, str] = {}
        self._readers: dict[str, Any] = {}
        self._last_sent: dict[str, int] = {}
        self._latest: dict[str, bytes] = {}  #: the latched topics' newest message
        self._now_ns = 0  #: the newest sample stamp forwarded (the log time of unstamped messages)
        self._lock = threading.Lock()
        self._subscribers: Counter[str] = Counter()  #: clients subscribed per topic (the SDK's threads)
        self._handed: set[str] = set()  #: latched topics with a new subscriber to hand the newest to
        host, port = str(values["host"]), int(values["port"])
        self.server = foxglove.start_server(
            name="hydro", host=host, port=port, server_listener=_Listener(self), capabilities=[],
            message_backlog_size=int(values["backlog"]),
        )  # fmt: skip
        self.page: _Page | None = None
        page_port = int(values["page_port"])
        if page_port >= 0:
            page_port = page_port or port + 1
            body = page_file().read_text().replace("{{WS_PORT}}", str(self.server.port)).encode()
            self.page = _Page((host, page_port), body)
            threading.Thread(target=self.page.serve_forever, name="live-page", daemon=True).start()
        self.create_timer(DISCOVERY_PERIOD_S, self._discover)
        self.create_timer(RECONCILE_PERIOD_S, self._reconcile)
        self._discover()
        page = f", page http://{host}:{page_port}/" if self.page is not None else ""
        self.get_logger().info(f"serving ws://{host}:{self.server.port} ({SUBPROTOCOL}){page}")

    def _configure(self, values: dict[str, Any]) -> None:
        self._interval_ns = max(1, round(1e9 / float(values["rate"])))

    def subscribed(self, topic: str, change: int) -> None:
        """A client (un)subscribed to ``topic`` (the server's threads: only counted here)."""
        with self._lock:
            self._subscribers[topic] = max(0, self._subscribers[topic] + change)
            if change > 0 and topic in self._latched:
                self._handed.add(topic)

    # --- the executor's thread ------------------------------------------------------------------------------
    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in IGNORED or topic in self._channels or not topic.startswith(self._within):
                continue
            if not self.get_publishers_info_by_topic(topic):
                continue
            msgtype = types[0]
            try:
                msgdef, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)
            except Exception as exc:  # a type the typestore does not know: not served
                self.get_logger().warning(f"not serving {topic} ({msgtype}): {exc}", once=True)
                self._channels[topic] = None
                continue
            schema = Schema(name=msgtype, encoding="ros2msg", data=msgdef.encode())
            self._channels[topic] = Channel(topic, schema=schema, message_encoding="cdr")
            self._types[topic] = msgtype

    def _reconcile(self) -> None:
        """Keep readers for the topics clients subscribe to, none for the others.

        Made and destroyed here, on the executor's thread, between callbacks.
        """
        with self._lock:
            wanted = {t for t, n in self._subscribers.items() if n > 0}
            handed, self._handed = self._handed, set()
        for topic in wanted - set(self._readers):
            if self._channels.get(topic) is None:
                continue
            qos = (
                LATCHED_QOS if topic in self._latched
                else SAMPLE_READER_QOS if topic in self._per_sample else VIEW_READER_QOS
            )  # fmt: skip
            message_class = _message_class(self._types[topic])
            self._readers[topic] = self.create_subscription(
                message_class, topic, self._forwarder(topic), qos, raw=True
            )
        for topic in set(self._readers) - wanted:
            self.destroy_subscription(self._readers.pop(topic))
            self._last_sent.pop(topic, None)
        for topic in handed & set(self._latest):
            channel = self._channels.get(topic)
            if channel is not None:
                channel.log(self._latest[topic], log_time=self._now_ns)

    def _forwarder(self, topic: str) -> Any:
        channel = self._channels[topic]
        assert channel is not None  # readers are made for served topics only
        if topic in self._per_sample:

            def forward_sample(raw: bytes) -> None:
                stamp = raw_stamp_ns(raw)
                if not due(stamp, self._interval_ns, self._last_sent.get(topic)):
                    return
                self._last_sent[topic] = stamp
                self._now_ns = max(self._now_ns, stamp)
                channel.log(raw, log_time=stamp)

            return forward_sample
        latched = topic in self._latched

        def forward(raw: bytes) -> None:
            if latched:
                self._latest[topic] = raw
            channel.log(raw, log_time=self._now_ns)

        return forward

    def close(self) -> None:
        """Stop serving (``spin_node`` calls this on the way out)."""
        if self.page is not None:
            self.page.shutdown()
            self.page.server_close()
        self.server.stop()


def _message_class(msgtype: str) -> type:
    import importlib

    package, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)  # type: ignore[no-any-return]


def main(args: list[str] | None = None) -> None:
    """Run the live view node until shutdown."""
    spin_node(Live, args)



