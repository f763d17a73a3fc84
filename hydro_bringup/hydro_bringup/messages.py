"""Messages of the chain ↔ core arrays, in one place: checked on the way in, stamped on the way out.

Every ``*_from`` function returns None (after a throttled warning) for a message that is not finite or
not the right size, so a node simply drops it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from geometry_msgs.msg import Vector3, WrenchStamped
from hydro_msgs.msg import (
    CartesianReference,
    ControllerDiagnostics,
    EnvironmentEstimate,
    JointSetpoint,
    ValveCommand,
)
from rclpy.node import Node
from sensor_msgs.msg import JointState

from hydro import topics
from hydro_bringup.plumbing import checked_array, checked_scalars, set_stamp

Vector = np.ndarray


class JointSample(NamedTuple):
    q: Vector  #: joint positions [rad, rad, m]
    qd: Vector  #: joint velocities [rad/s, rad/s, m/s]


class Reference(NamedTuple):
    """A CartesianReference in base-frame arrays [m, m/s, m/s², N]."""

    position: Vector
    velocity: Vector
    acceleration: Vector
    force: Vector


class Setpoint(NamedTuple):
    theta: Vector
    theta_dot: Vector
    theta_ddot: Vector


def _vector3(v: Vector3) -> tuple[float, float, float]:
    return (v.x, v.y, v.z)


def _set_vector3(target: Vector3, values: Vector) -> None:
    target.x, target.y, target.z = (float(v) for v in values)


def _ordered(node: Node, names: list[str], values: Vector, topic: str) -> Vector | None:
    """``values`` in the order of :data:`topics.JOINT_NAMES` (a driver may send another order)."""
    if not names or tuple(names) == topics.JOINT_NAMES:
        return values
    if sorted(names) != sorted(topics.JOINT_NAMES):
        node.get_logger().warning(
            f"dropped {topic}: joint names {names} are not {list(topics.JOINT_NAMES)}",
            throttle_duration_sec=2.0,
        )
        return None
    return np.array([values[names.index(n)] for n in topics.JOINT_NAMES])


def joint_sample_from(node: Node, msg: JointState) -> JointSample | None:
    q = checked_array(node, msg.position, 3, "position", topic=topics.JOINT_STATES)
    qd = checked_array(node, msg.velocity, 3, "velocity", topic=topics.JOINT_STATES)
    if q is None or qd is None:
        return None
    names = list(msg.name)
    q_o, qd_o = _ordered(node, names, q, topics.JOINT_STATES), _ordered(node, names, qd, topics.JOINT_STATES)
    return None if q_o is None or qd_o is None else JointSample(q_o, qd_o)


def force_from(node: Node, msg: WrenchStamped) -> float | None:
    """The single-axis sensor reading f [N] (compression positive, the sensor frame's z)."""
    w = msg.wrench
    values = {f"force.{a}": getattr(w.force, a) for a in "xyz"}
    values.update({f"torque.{a}": getattr(w.torque, a) for a in "xyz"})
    return float(w.force.z) if checked_scalars(node, values, topic=topics.WRENCH) else None


def reference_from(node: Node, msg: CartesianReference, topic: str) -> Reference | None:
    arrays = [
        checked_array(node, _vector3(getattr(msg, field)), 3, field, topic=topic)
        for field in ("position", "velocity", "acceleration", "force")
    ]
    if any(a is None for a in arrays):
        return None
    position, velocity, acceleration, force = arrays
    assert position is not None and velocity is not None and acceleration is not None and force is not None
    return Reference(position, velocity, acceleration, force)


def setpoint_from(node: Node, msg: JointSetpoint) -> Setpoint | None:
    arrays = [
        checked_array(node, getattr(msg, field), 3, field, topic=topics.JOINT_SETPOINT)
        for field in ("position", "velocity", "acceleration")
    ]
    if any(a is None for a in arrays):
        return None
    names = list(msg.name)
    ordered = [_ordered(node, names, a, topics.JOINT_SETPOINT) for a in arrays if a is not None]
    if any(a is None for a in ordered):
        return None
    theta, theta_dot, theta_ddot = ordered
    assert theta is not None and theta_dot is not None and theta_ddot is not None
    return Setpoint(theta, theta_dot, theta_ddot)


def reference_msg(
    t_ns: int,
    position: Vector,
    force: Vector,
    velocity: Vector | None = None,
    acceleration: Vector | None = None,
) -> CartesianReference:
    msg = CartesianReference()
    set_stamp(msg.header, t_ns)
    _set_vector3(msg.position, position)
    _set_vector3(msg.force, force)
    if velocity is not None:
        _set_vector3(msg.velocity, velocity)
    if acceleration is not None:
        _set_vector3(msg.acceleration, acceleration)
    return msg


def setpoint_msg(t_ns: int, theta: Vector, theta_dot: Vector, theta_ddot: Vector) -> JointSetpoint:
    msg = JointSetpoint()
    set_stamp(msg.header, t_ns)
    msg.name = list(topics.JOINT_NAMES)
    msg.position, msg.velocity, msg.acceleration = theta.tolist(), theta_dot.tolist(), theta_ddot.tolist()
    return msg


def valve_command_msg(t_ns: int, u: Vector) -> ValveCommand:
    msg = ValveCommand()
    set_stamp(msg.header, t_ns)
    msg.name = list(topics.JOINT_NAMES)
    msg.voltage = [float(v) for v in u]
    return msg


def controller_diagnostics_msg(
    t_ns: int,
    law: str,
    position_error: Vector,
    velocity_estimate: Vector,
    integral: Vector,
    voltage: Vector,
    u_sat: Vector,
    augmentations: Vector,
) -> ControllerDiagnostics:
    msg = ControllerDiagnostics()
    set_stamp(msg.header, t_ns)
    msg.law = law
    msg.name = list(topics.JOINT_NAMES)
    msg.position_error = position_error.tolist()
    msg.velocity_estimate = velocity_estimate.tolist()
    msg.integral = integral.tolist()
    msg.control_voltage = voltage.tolist()
    msg.saturated = [bool(abs(u) >= s) for u, s in zip(voltage, u_sat, strict=True)]
    msg.augmentation_count = [int(n) for n in augmentations]
    return msg


def estimate_msg(
    t_ns: int, estimator: str, x_e_hat: float, k_e_hat: float, valid: bool
) -> EnvironmentEstimate:
    msg = EnvironmentEstimate()
    set_stamp(msg.header, t_ns)
    msg.estimator = estimator
    msg.location, msg.stiffness, msg.valid = float(x_e_hat), float(k_e_hat), bool(valid)
    return msg
