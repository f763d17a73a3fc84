"""The arm for a viewer: ``tf``, the URDF and the contact force as an arrow (docs/live.md).

``tf`` from ``joint_states``, the URDF on ``robot_description``, the contact force as an arrow on
``contact_force``.

What ``robot_state_publisher`` does on a full ROS install, with the core's kinematics and the plant file's
lengths (:mod:`hydro.plant.frames`; ``plant_params``, ``plate_location``). A reader beside the chain, never
in it: best-effort readers (a writer never waits for one, lockstep's acknowledgement window included), the
normal scheduler, and ``tf`` at ``rate`` per second of sample time (by stamp: the first sample at or after
each 1/``rate``; 50/s of a 500/s chain), each transform stamped with that sample's stamp. The URDF goes out
once, reliable and transient-local (a viewer that comes later is handed it). The graph runner starts it in
every graph (``hydro run --graph``), so bags carry ``/tf`` and ``/robot_description`` and open with the arm
in Foxglove; ``ros2 run hydro_bringup robot_state`` beside a graph started by hand.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from geometry_msgs.msg import Point, TransformStamped, WrenchStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage
from visualization_msgs.msg import Marker

from hydro import topics
from hydro.plant import frames
from hydro.plant.params import load_params
from hydro_bringup.messages import force_from, joint_sample_from
from hydro_bringup.parameters import Param, Parameters
from hydro_bringup.spinning import spin_node
from hydro_bringup.stamp_sync import set_stamp

#: the readers of the driver's samples: best effort (no writer waits for it), the newest few
VIEW_READER_QOS = QoSProfile(depth=8, reliability=ReliabilityPolicy.BEST_EFFORT)
#: ``tf``'s writer: reliable, volatile, as tf2's (depth 100)
TF_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
#: ``robot_description``: the newest, kept for late readers (robot_state_publisher's QoS)
DESCRIPTION_QOS = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def due(stamp_ns: int, interval_ns: int, last_ns: int | None) -> bool:
    """Return whether the sample stamped ``stamp_ns`` is due to be sent.

    Due: the first at or after a multiple of ``interval_ns`` since the one sent last (``last_ns``; None:
    nothing sent yet).
    """
    return last_ns is None or stamp_ns // interval_ns > last_ns // interval_ns


class RobotState(Node):
    """The ``robot_state`` node: ``tf``, ``robot_description`` and ``contact_force`` for a viewer."""

    def __init__(self) -> None:
        super().__init__("robot_state")
        specs = [
            Param("plant_params", "", "plant parameter file (empty: the package's unimate.yaml)",
                  read_only=True),
            Param(
                "plate_location", math.nan, "plate location x_e [m] to draw (NaN: the plant file's)",
                read_only=True,
            ),
            Param("rate", 50.0, "tf and contact_force per second of sample time [1/s]", (0.1, 1000.0)),
            Param("force_arrow_scale", 2.0e-4, "length of the contact force's arrow per newton [m/N]",
                  (0.0, 1.0)),
        ]  # fmt: skip
        self.params = Parameters(self, specs, self._configure)
        values = self.params.values
        path = values["plant_params"]
        self._plant = load_params(Path(path) if path else None)
        x_e = float(values["plate_location"])
        self._x_e = None if math.isnan(x_e) else x_e
        description = self.create_publisher(String, topics.ROBOT_DESCRIPTION, DESCRIPTION_QOS)
        description.publish(String(data=frames.urdf(self._plant, self._x_e)))
        self._tf = self.create_publisher(TFMessage, topics.TF, TF_QOS)
        self._marker = self.create_publisher(Marker, topics.CONTACT_FORCE, TF_QOS)
        self._last_tf: int | None = None
        self._last_marker: int | None = None
        frames.joint_transforms(np.array([0.0, 0.0, 1.0]), self._plant)  # the compiled kinematics, loaded now
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joints, VIEW_READER_QOS, raw=True)
        self.create_subscription(WrenchStamped, topics.WRENCH, self._on_wrench, VIEW_READER_QOS, raw=True)

    def _configure(self, values: dict[str, object]) -> None:
        self._interval_ns = max(1, round(1e9 / float(values["rate"])))  # type: ignore[arg-type]
        self._arrow_scale = float(values["force_arrow_scale"])  # type: ignore[arg-type]

    def _on_joints(self, raw: bytes) -> None:
        sample = joint_sample_from(self, raw)
        if sample is None:
            return
        stamp, joints = sample
        if not due(stamp, self._interval_ns, self._last_tf):
            return
        self._last_tf = stamp
        message = TFMessage()
        for t in frames.joint_transforms(joints.q, self._plant, self._x_e):
            ts = TransformStamped()
            set_stamp(ts.header, stamp, t.parent)
            ts.child_frame_id = t.child
            ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z = t.translation
            r = ts.transform.rotation
            r.x, r.y, r.z, r.w = t.rotation
            message.transforms.append(ts)
        self._tf.publish(message)

    def _on_wrench(self, raw: bytes) -> None:
        reading = force_from(self, raw)
        if reading is None:
            return
        stamp, force = reading
        if not due(stamp, self._interval_ns, self._last_marker):
            return
        self._last_marker = stamp
        arrow = Marker()
        set_stamp(arrow.header, stamp, frames.SENSOR_FRAME)
        arrow.ns, arrow.id, arrow.type, arrow.action = "contact_force", 0, Marker.ARROW, Marker.ADD
        # from the tool into the plate along the sensor's z, as long as the force is large (at least 1 mm)
        tip = Point(z=max(1e-3, max(0.0, force) * self._arrow_scale))
        arrow.points = [Point(), tip]
        arrow.pose.orientation.w = 1.0
        arrow.scale.x, arrow.scale.y, arrow.scale.z = 0.02, 0.04, 0.05  # shaft, head diameters, head length
        arrow.color.r, arrow.color.g, arrow.color.b, arrow.color.a = 0.85, 0.1, 0.1, 1.0
        arrow.text = f"{force:.1f} N"
        self._marker.publish(arrow)


def main(args: list[str] | None = None) -> None:
    """Run the robot state node until shutdown."""
    spin_node(RobotState, args)
