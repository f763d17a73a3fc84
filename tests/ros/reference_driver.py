"""A small independent hardware driver, written from docs/driver.md's topic-contract table alone.

It stands in for "somebody else's driver" in the tests: typed rclpy messages (no hydro wire codec), ROS's
default QoS — reliable, volatile, depth 10 — on every topic it publishes and reads (``safety_state`` and
``diagnostics`` included), stamps from its own ROS clock (the system clock: not counted from 0, not on a
k·T grid), its own wall-clock timer, and its own crude plant. It imports nothing of hydro: what it knows
of the graph is the contract (topic names, types, units, frames, parameters, statuses).

The crude plant: each joint is a valve-controlled actuator moving at ``valve_gain`` × (voltage beyond a
``deadband``) — no dynamics, no friction, no pressures to speak of — with the joint positions read through
encoders of the declared ``encoder_resolution``; the tool meets a plate (a spring, ``plate_stiffness``, at
``plate_location`` along the force axis x = −z of the base frame). That is enough for the controllers to
close the loop on: a hydraulic arm is, to first order, a velocity source.

Safety as the contract states it: commands saturated at ±``u_max``; a command whose stamp names a sample
published more than ``command_max_age`` ago, or not published, or stamped before the newest command
accepted, is refused and counted; commands come from one publisher at a time (the first whose command is
applied holds the claim until it has been silent for ``watchdog_timeout`` or a stop latches; the others'
are refused and counted); no accepted command for ``watchdog_timeout`` → 0 V; ``estop`` true latches the
valves closed, as does a contact force above ``force_limit``, until ``estop_reset`` (refused while the
cause is still there: any e-stop publisher whose last message said true, or a silent heartbeat); in
heartbeat mode (``estop_heartbeat`` > 0) it starts latched until the e-stop input is heard, and any of its
publishers silent for longer latches a stop; non-finite, wrong-sized and unnamed commands are dropped;
every parameter is read-only (fixed at start). Who published a message is its publisher's GID
(:class:`GidReader`: rclpy 7.1 does not hand it to a callback).

Run it like any ROS 2 executable: ``python tests/ros/reference_driver.py --ros-args -p plate_stiffness:=…``.
With ``stamps_file`` set it writes the stamp of every sample it published (one per line, ns) on exit.
"""

from __future__ import annotations

import ctypes
import math
import signal
import sys
import time
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from hydro_msgs.msg import ActuatorState, SafetyState, ValveCommand
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

JOINTS = ["joint_1", "joint_2", "joint_3"]
DEFAULT_QOS = QoSProfile(depth=10)  # reliable, volatile, keep last 10: ROS's default
READ_ONLY = ParameterDescriptor(read_only=True)  # the contract: every parameter fixed at start
HARDWARE_ID = "reference-arm-0"
A2 = 0.15  # this arm's shoulder offset [m]


class _Allocator(ctypes.Structure):  # rcutils_allocator_t
    _fields_ = [(n, ctypes.c_void_p) for n in ("allocate", "deallocate", "reallocate", "zero_allocate",
                                                "state")]


class _Buffer(ctypes.Structure):  # rcl_serialized_message_t
    _fields_ = [("buffer", ctypes.POINTER(ctypes.c_uint8)), ("length", ctypes.c_size_t),
                ("capacity", ctypes.c_size_t), ("allocator", _Allocator)]  # fmt: skip


class _Info(ctypes.Structure):  # rmw_message_info_t of rmw Jazzy (a 16-byte GID)
    _fields_ = [("source_timestamp", ctypes.c_int64), ("received_timestamp", ctypes.c_int64),
                ("publication_sequence_number", ctypes.c_uint64),
                ("reception_sequence_number", ctypes.c_uint64),
                ("implementation", ctypes.c_char_p), ("gid", ctypes.c_uint8 * 16),
                ("from_intra_process", ctypes.c_bool)]  # fmt: skip


class GidReader:
    """Messages of a topic with their publisher's GID: rclpy 7.1 passes no GID to a callback, so a typed
    subscription on the node rings the bell, and a twin subscription on a node no executor spins is taken
    through rcl (ctypes) with its message info. ``on_message(msg, gid)``."""

    def __init__(self, node: Node, hidden: Node, msg_type: Any, topic: str, qos: QoSProfile,
                 on_message: Callable[[Any, bytes], None],
                 on_bell: Callable[[Any], None] = lambda _m: None) -> None:  # fmt: skip
        self.rcl, rcutils = ctypes.CDLL("librcl.so"), ctypes.CDLL("librcutils.so")
        self.rcl.rcl_take_serialized_message.argtypes = [ctypes.c_void_p] * 4
        rcutils.rcutils_get_default_allocator.restype = _Allocator
        self.buffer, self.info, allocator = _Buffer(), _Info(), rcutils.rcutils_get_default_allocator()
        rcutils.rcutils_uint8_array_init(
            ctypes.byref(self.buffer), ctypes.c_size_t(256), ctypes.byref(allocator)
        )
        self.msg_type, self.on_message = msg_type, on_message
        # the bell's own copy goes to on_bell too: a message that reached it before the twin matched
        self.bell = node.create_subscription(msg_type, topic, lambda m: (self.drain(), on_bell(m)), qos)
        self.twin = hidden.create_subscription(msg_type, self.bell.topic_name, lambda _m: None, qos)

    def drain(self) -> None:
        while True:
            with self.twin.handle:
                ret = self.rcl.rcl_take_serialized_message(
                    self.twin.handle.pointer, ctypes.byref(self.buffer), ctypes.byref(self.info), None
                )
            if ret != 0:
                return
            data = ctypes.string_at(self.buffer.buffer, self.buffer.length)
            self.on_message(deserialize_message(data, self.msg_type), bytes(self.info.gid))


class ReferenceDriver(Node):
    def __init__(self) -> None:
        super().__init__("reference_driver")
        p = {
            "control_period": 0.005,
            "initial_position": [0.0, 0.21, 1.3],
            "encoder_resolution": [5.0e-4, 5.0e-4, 1.0e-4],
            "joint_min": [-1.7, -0.6, 0.9],
            "joint_max": [1.7, 0.6, 1.66],
            "valve_gain": [0.1, 0.1, 0.05],
            "deadband": 0.9,
            "plate_location": 0.13,
            "plate_stiffness": 70000.0,
            "force_range": 5000.0,
            "u_max": 3.0,
            "watchdog_timeout": 0.05,
            "force_limit": 4000.0,
            "command_max_age": 0.1,
            "estop_heartbeat": 0.0,
            "stamps_file": "",
        }
        # a faulty driver on request: the contract parameters named here are used at their defaults but
        # not declared (tests/ros/test_external_driver.py: conformance names what a driver lacks)
        undeclared = self.declare_parameter("undeclared", "", READ_ONLY).value.split(",")
        self.p = {
            name: value if name in undeclared else self.declare_parameter(name, value, READ_ONLY).value
            for name, value in p.items()
        }
        self.T = float(self.p["control_period"])
        self.q = [float(v) for v in self.p["initial_position"]]
        self.u = [0.0, 0.0, 0.0]  # the last accepted command
        self.applied = [0.0, 0.0, 0.0]
        self.last_accepted = time.monotonic()
        self.commanded = False
        self.latched = ""  # the cause of a latched stop ("" = none)
        self.stops = self.trips = self.refused_old = self.refused_future = self.dropped = 0
        self.refused_reordered = self.refused_foreign = 0
        self.newest_accepted = -1  # stamp of the newest command accepted [ns]
        self.commander: bytes | None = None  # the GID holding the claim on valve_command
        self.commander_heard = -math.inf
        self.estops: dict[bytes, bool] = {}  # each e-stop publisher's last message
        self.estop_heard: dict[bytes, float] = {}  # when each e-stop publisher was last heard (monotonic)
        self.estop_asserted = False
        self.watchdog_open = False
        self.force = 0.0
        self.published: OrderedDict[int, float] = OrderedDict()  # stamp → monotonic time published
        self.stamps: list[int] = []
        self.pub_joints = self.create_publisher(JointState, "joint_states", DEFAULT_QOS)
        self.pub_wrench = self.create_publisher(
            WrenchStamped, "force_torque_sensor_broadcaster/wrench", DEFAULT_QOS
        )
        self.pub_actuators = self.create_publisher(ActuatorState, "actuator_states", DEFAULT_QOS)
        self.pub_diagnostics = self.create_publisher(DiagnosticArray, "diagnostics", DEFAULT_QOS)
        self.pub_safety = self.create_publisher(SafetyState, "safety_state", DEFAULT_QOS)
        self.hidden = Node(f"_{self.get_name()}_gids", namespace=self.get_namespace(), context=self.context,
                           use_global_arguments=False, start_parameter_services=False)  # fmt: skip
        self.readers = [
            GidReader(self, self.hidden, ValveCommand, "valve_command", DEFAULT_QOS, self.on_command)
        ]
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        for qos in (DEFAULT_QOS, best_effort):
            self.readers.append(GidReader(self, self.hidden, Bool, "estop", qos, self.on_estop, self.on_bell))
        self.create_service(Trigger, "estop_reset", self.on_reset)
        self._last_tick = time.monotonic()
        self.create_timer(self.T, self.tick)
        self.create_timer(0.1, self.publish_diagnostics)
        self.safety_changed = True
        if self.heartbeat > 0.0:  # heartbeat mode: latched until the e-stop input is heard
            self.latch("e-stop heartbeat")

    @property
    def heartbeat(self) -> float:
        return float(self.p["estop_heartbeat"])

    def heartbeat_silent(self, now: float) -> bool:
        """Heartbeat mode: whether the e-stop input is unheard, or any publisher of it is silent."""
        if self.heartbeat <= 0.0:
            return False
        return not self.estop_heard or any(now - t > self.heartbeat for t in self.estop_heard.values())

    # -- inputs --------------------------------------------------------------------------------------
    def on_command(self, msg: ValveCommand, gid: bytes) -> None:
        now = time.monotonic()
        if gid == self.commander:
            self.commander_heard = now
        elif self.commander is not None and now - self.commander_heard <= float(self.p["watchdog_timeout"]):
            self.refused_foreign += 1  # another publisher holds the claim
            return
        u = list(msg.voltage)
        if len(u) != 3 or not all(math.isfinite(v) for v in u) or sorted(msg.name) != JOINTS:
            self.dropped += 1
            return
        u = [u[list(msg.name).index(j)] for j in JOINTS]
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if stamp < self.newest_accepted:
            self.refused_reordered += 1
            return
        sent = self.published.get(stamp)
        if sent is None:
            if self.published and stamp > next(reversed(self.published)):
                self.refused_future += 1
            else:
                self.refused_old += 1
            return
        if now - sent > float(self.p["command_max_age"]):
            self.refused_old += 1
            return
        limit = float(self.p["u_max"])
        self.u = [max(-limit, min(limit, v)) for v in u]
        self.last_accepted = now
        self.newest_accepted = stamp
        self.commander, self.commander_heard = gid, now
        if not self.commanded:  # the valves open: a change of safety_state (valves_closed)
            self.safety_changed = True
        self.commanded = True

    def on_estop(self, msg: Bool, gid: bytes) -> None:
        self.estops[gid] = bool(msg.data)  # a false releases only its own publisher's true
        self.estop_heard[gid] = time.monotonic()
        if any(self.estops.values()) != self.estop_asserted:  # safety_state's estop_asserted changes
            self.safety_changed = True
        self.estop_asserted = any(self.estops.values())
        if msg.data and self.latched != "e-stop":
            self.latch("e-stop")

    def on_bell(self, msg: Bool) -> None:  # any e-stop true latches, attributed or not
        if msg.data and self.latched != "e-stop":
            self.latch("e-stop")

    def on_reset(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        for reader in self.readers:
            reader.drain()
        present = {bytes(i.endpoint_gid)[:16] for i in self.get_publishers_info_by_topic("estop")}
        self.estops = {g: v for g, v in self.estops.items() if g in present}  # gone: no longer blocks
        self.estop_heard = {g: t for g, t in self.estop_heard.items() if g in present}
        if any(self.estops.values()) != self.estop_asserted:
            self.safety_changed = True
        self.estop_asserted = any(self.estops.values())
        if self.estop_asserted:
            pressed = [g.hex(".") for g, v in self.estops.items() if v]
            response.success, response.message = False, f"the stop button is still pressed: {pressed}"
        elif self.heartbeat_silent(time.monotonic()):
            response.success = False
            response.message = f"the e-stop heartbeat is silent (expected every {self.heartbeat} s)"
        elif self.force > float(self.p["force_limit"]):
            response.success, response.message = False, f"contact force {self.force:.0f} N over the limit"
        else:
            response.success, response.message = True, "released" if self.latched else "nothing latched"
            if self.latched:
                self.latched = ""
                self.safety_changed = True
        return response

    def latch(self, cause: str) -> None:
        self.commander = None  # a stop ends the claim
        self.latched = cause
        self.stops += 1
        self.safety_changed = True

    # -- the period ----------------------------------------------------------------------------------
    def tick(self) -> None:
        for reader in self.readers:
            reader.drain()  # a message whose bell rang before it reached the twin
        now = time.monotonic()
        # the arm moves in real time: over the time since the last tick (a late timer is late, not slower)
        dt = min(now - self._last_tick, 5 * self.T)
        self._last_tick = now
        watchdog = self.commanded and now - self.last_accepted > float(self.p["watchdog_timeout"])
        if watchdog and not self.watchdog_open:
            self.trips += 1
        if watchdog != self.watchdog_open:
            self.safety_changed = True
        self.watchdog_open = watchdog
        closed = bool(self.latched) or watchdog or not self.commanded
        self.applied = [0.0, 0.0, 0.0] if closed else list(self.u)
        band, gains = float(self.p["deadband"]), self.p["valve_gain"]
        for j in range(3):
            v = self.applied[j]
            flow = math.copysign(max(0.0, abs(v) - band), v)
            q = self.q[j] + gains[j] * flow * dt
            self.q[j] = min(max(q, self.p["joint_min"][j]), self.p["joint_max"][j])
        x = -(A2 * math.cos(self.q[1]) - self.q[2] * math.sin(self.q[1]))  # force axis x = −z
        self.force = max(0.0, float(self.p["plate_stiffness"]) * (x - float(self.p["plate_location"])))
        if self.force > float(self.p["force_limit"]) and not self.latched:
            self.latch("force limit")
        if self.estop_heard and self.heartbeat_silent(now) and not self.latched:
            self.latch("e-stop heartbeat")
        self.publish_sample(now)

    def publish_sample(self, now: float) -> None:
        stamp = self.get_clock().now().to_msg()
        t_ns = stamp.sec * 1_000_000_000 + stamp.nanosec
        if self.safety_changed:
            self.publish_safety(stamp)
        res = self.p["encoder_resolution"]
        measured = [round(self.q[j] / res[j]) * res[j] for j in range(3)]
        # joint torques/forces that hold the contact force: Jᵀ f for f along x = −z
        s2, c2 = math.sin(self.q[1]), math.cos(self.q[1])
        effort = [0.0, -(-A2 * s2 - self.q[2] * c2) * self.force, s2 * self.force]
        velocity = [
            g * math.copysign(max(0.0, abs(v) - float(self.p["deadband"])), v)
            for g, v in zip(self.p["valve_gain"], self.applied, strict=True)
        ]
        wrench = WrenchStamped()
        wrench.header.stamp, wrench.header.frame_id = stamp, "force_sensor"
        wrench.wrench.force.z = min(self.force, float(self.p["force_range"]))
        self.pub_wrench.publish(wrench)
        joints = JointState(name=JOINTS, position=measured, velocity=velocity, effort=effort)
        joints.header.stamp = stamp
        self.pub_joints.publish(joints)
        actuators = ActuatorState(
            name=JOINTS, chamber_a_pressure=[0.0] * 3, chamber_b_pressure=[0.0] * 3, supply_pressure=0.0,
            spool_position=[0.0] * 3, applied_voltage=list(self.applied),
        )  # fmt: skip
        actuators.header.stamp = stamp
        self.pub_actuators.publish(actuators)
        self.published[t_ns] = now
        while len(self.published) > 1000:
            self.published.popitem(last=False)
        self.stamps.append(t_ns)

    def publish_safety(self, stamp: object) -> None:
        msg = SafetyState()
        msg.header.stamp = stamp
        causes = {"": 0, "e-stop": 1, "e-stop heartbeat": 2, "force limit": 3}
        msg.latched = bool(self.latched)
        msg.valves_closed = msg.latched or self.watchdog_open or not self.commanded
        msg.hold = msg.latched or self.watchdog_open
        msg.cause = causes[self.latched] if self.latched else (4 if self.watchdog_open else 0)
        msg.reason = self.latched or ("watchdog" if self.watchdog_open else "")
        msg.estop_asserted, msg.stops = self.estop_asserted, self.stops
        msg.voltage_limit, msg.force_limit = float(self.p["u_max"]), float(self.p["force_limit"])
        msg.watchdog_timeout = float(self.p["watchdog_timeout"])
        msg.command_max_age = float(self.p["command_max_age"])
        msg.estop_heartbeat = float(self.p["estop_heartbeat"])
        self.pub_safety.publish(msg)
        self.safety_changed = False

    def publish_diagnostics(self) -> None:
        def status(name: str, level: int, message: str, **values: object) -> DiagnosticStatus:
            return DiagnosticStatus(
                level=bytes([level]), name=f"reference_driver: {name}", message=message,
                hardware_id=HARDWARE_ID, values=[KeyValue(key=k, value=str(v)) for k, v in values.items()],
            )  # fmt: skip

        saturated = any(abs(v) >= float(self.p["u_max"]) for v in self.applied)
        array = DiagnosticArray(
            status=[
                status("watchdog", 1 if self.watchdog_open else 0, "tripped" if self.watchdog_open else "ok",
                       trips=self.trips),
                status("safety", 2 if self.latched else 0, self.latched or "ok", stops=self.stops),
                status("commands", 1 if self.refused_foreign else 0, "ok", refused_old=self.refused_old,
                       refused_future=self.refused_future, refused_reordered=self.refused_reordered,
                       refused_foreign=self.refused_foreign, dropped=self.dropped),
                status("e-stop", 2 if self.estop_asserted else 0, "asserted" if self.estop_asserted else ""),
                status("saturation", 1 if saturated else 0, "saturated" if saturated else "ok"),
                status("force sensor", 1 if self.force > float(self.p["force_range"]) else 0, "ok"),
            ]
        )  # fmt: skip
        array.header.stamp = self.get_clock().now().to_msg()
        self.pub_diagnostics.publish(array)

    def write_stamps(self) -> None:
        if self.p["stamps_file"]:
            with open(self.p["stamps_file"], "w") as out:
                out.write("".join(f"{s}\n" for s in self.stamps))


def main() -> None:
    rclpy.init(args=sys.argv)
    node = ReferenceDriver()
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)  # returns on a signal, where spin() would not
    except (KeyboardInterrupt, ExternalShutdownException):  # SIGINT / SIGTERM: rclpy's handlers
        pass
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM):  # a second signal must not cut the stamps file short
            signal.signal(sig, signal.SIG_IGN)
        node.write_stamps()
        node.hidden.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
