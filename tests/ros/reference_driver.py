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
published more than ``command_max_age`` ago, or not published, is refused and counted; no accepted command
for ``watchdog_timeout`` → 0 V; ``estop`` true latches the valves closed, as does a contact force above
``force_limit``, until ``estop_reset`` (refused while the cause is still there); non-finite and
wrong-sized commands are dropped.

Run it like any ROS 2 executable: ``python tests/ros/reference_driver.py --ros-args -p plate_stiffness:=…``.
With ``stamps_file`` set it writes the stamp of every sample it published (one per line, ns) on exit.
"""

from __future__ import annotations

import math
import signal
import sys
import time
from collections import OrderedDict

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from hydro_msgs.msg import ActuatorState, SafetyState, ValveCommand
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

JOINTS = ["joint_1", "joint_2", "joint_3"]
DEFAULT_QOS = QoSProfile(depth=10)  # reliable, volatile, keep last 10: ROS's default
HARDWARE_ID = "reference-arm-0"
A2 = 0.15  # this arm's shoulder offset [m]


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
        self.p = {name: self.declare_parameter(name, value).value for name, value in p.items()}
        self.T = float(self.p["control_period"])
        self.q = [float(v) for v in self.p["initial_position"]]
        self.u = [0.0, 0.0, 0.0]  # the last accepted command
        self.applied = [0.0, 0.0, 0.0]
        self.last_accepted = time.monotonic()
        self.commanded = False
        self.latched = ""  # the cause of a latched stop ("" = none)
        self.stops = self.trips = self.refused_old = self.refused_future = self.dropped = 0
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
        self.create_subscription(ValveCommand, "valve_command", self.on_command, DEFAULT_QOS)
        best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
        for qos in (DEFAULT_QOS, best_effort):
            self.create_subscription(Bool, "estop", self.on_estop, qos)
        self.create_service(Trigger, "estop_reset", self.on_reset)
        self._last_tick = time.monotonic()
        self.create_timer(self.T, self.tick)
        self.create_timer(0.1, self.publish_diagnostics)
        self.safety_changed = True

    # -- inputs --------------------------------------------------------------------------------------
    def on_command(self, msg: ValveCommand) -> None:
        u = list(msg.voltage)
        if len(u) != 3 or not all(math.isfinite(v) for v in u):
            self.dropped += 1
            return
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        sent = self.published.get(stamp)
        now = time.monotonic()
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
        if not self.commanded:  # the valves open: a change of safety_state (valves_closed)
            self.safety_changed = True
        self.commanded = True

    def on_estop(self, msg: Bool) -> None:
        self.estop_asserted = bool(msg.data)
        if msg.data and self.latched != "e-stop":
            self.latch("e-stop")

    def on_reset(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if self.estop_asserted:
            response.success, response.message = False, "the stop button is still pressed"
        elif self.force > float(self.p["force_limit"]):
            response.success, response.message = False, f"contact force {self.force:.0f} N over the limit"
        else:
            response.success, response.message = True, "released" if self.latched else "nothing latched"
            if self.latched:
                self.latched = ""
                self.safety_changed = True
        return response

    def latch(self, cause: str) -> None:
        self.latched = cause
        self.stops += 1
        self.safety_changed = True

    # -- the period ----------------------------------------------------------------------------------
    def tick(self) -> None:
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
        causes = {"": 0, "e-stop": 1, "force limit": 3}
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
                status("commands", 0, "ok", refused_old=self.refused_old, refused_future=self.refused_future,
                       dropped=self.dropped),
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
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
