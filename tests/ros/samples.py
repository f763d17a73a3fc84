"""One deterministic sample of every hydro_msgs message, and a plain-data view to compare messages by value.

Shared by the publisher process (``sample_publisher.py``) and the tests that receive or read them back.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

CUSTOM_TYPES = (
    "ValveCommand",
    "ActuatorState",
    "JointSetpoint",
    "CartesianReference",
    "EnvironmentEstimate",
    "ControllerDiagnostics",
    "SafetyState",
)
JOINTS = ["joint_1", "joint_2", "joint_3"]


def topic_of(name: str) -> str:
    return f"/sample/{name}"


def _stamp(msg: Any, sec: int, nanosec: int, frame: str) -> None:
    msg.header.stamp.sec = sec
    msg.header.stamp.nanosec = nanosec
    msg.header.frame_id = frame


def make_sample(name: str) -> Any:
    """A message of type hydro_msgs/msg/<name> whose every field holds a distinct, non-default value."""
    import hydro_msgs.msg as m
    from geometry_msgs.msg import Vector3

    msg = getattr(m, name)()
    _stamp(msg, 12, 345_678_901, f"frame_{name}")
    if name == "ValveCommand":
        msg.name, msg.voltage = JOINTS, [-3.0, 0.1234567890123, 2.999]
    elif name == "ActuatorState":
        msg.name = JOINTS
        msg.chamber_a_pressure = [7.0e6, 3.5e6, 1.0e5]
        msg.chamber_b_pressure = [1.0e5, 3.25e6, 6.9e6]
        msg.supply_pressure = 7.0e6
        msg.spool_position = [-1.0e-4, 0.0, 2.5e-4]
        msg.applied_voltage = [-3.0, 0.0, 1.75]
    elif name == "JointSetpoint":
        msg.name = JOINTS
        msg.position, msg.velocity, msg.acceleration = (
            [0.1, -0.2, 1.3],
            [0.01, 0.02, -0.03],
            [1e-3, -2e-3, 3e-3],
        )
    elif name == "CartesianReference":
        msg.position = Vector3(x=1.3, y=-0.01, z=-0.13)
        msg.velocity = Vector3(x=0.001, y=0.002, z=-0.003)
        msg.acceleration = Vector3(x=-0.1, y=0.2, z=0.3)
        msg.force = Vector3(x=0.0, y=0.0, z=-1000.0)
    elif name == "EnvironmentEstimate":
        msg.estimator, msg.location, msg.stiffness, msg.valid = "indirect_adaptive", 0.1446, 34956.0, True
    elif name == "ControllerDiagnostics":
        msg.law, msg.name = "npi", JOINTS
        msg.position_error = [8.7e-4, -1.2e-5, 1.05e-4]
        msg.velocity_estimate = [0.0, 0.05, -0.001]
        msg.integral = [0.5, -1.25, 2.0]
        msg.control_voltage = [3.0, -0.9, 0.09]
        msg.saturated = [True, False, False]
        msg.augmentation_count = [0, 3, 4_000_000_000]
    elif name == "SafetyState":
        msg.valves_closed, msg.hold, msg.cause, msg.latched, msg.estop_asserted = True, True, 3, True, False
        msg.reason, msg.stops = "contact force 2512 N above the limit 2500 N", 7
        msg.voltage_limit, msg.force_limit, msg.watchdog_timeout = 2.5, 2500.0, 0.05
        msg.command_max_age, msg.estop_heartbeat = 0.02, 0.1
    else:
        raise ValueError(f"no sample for {name}")
    return msg


def as_plain(msg: Any) -> Any:
    """Nested dicts/lists of Python scalars for an rclpy message or a rosbags dataclass alike."""
    if isinstance(msg, (bool, int, float, str)):
        return msg
    if isinstance(msg, (list, tuple)) or (
        hasattr(msg, "tolist") and not hasattr(msg, "__dataclass_fields__")
    ):
        seq = msg.tolist() if isinstance(msg, np.ndarray) else list(msg)
        return [as_plain(v) for v in seq]
    if hasattr(msg, "get_fields_and_field_types"):  # rclpy message
        names = list(msg.get_fields_and_field_types())
    else:  # rosbags dataclass: its fields, without the message's constants (UPPER_CASE in ROS)
        names = [f.name for f in dataclasses.fields(msg) if f.name != "__msgtype__" and not f.name.isupper()]
    return {n: as_plain(getattr(msg, n)) for n in names}
