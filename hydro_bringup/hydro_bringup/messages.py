"""Messages of the chain ↔ core arrays, in one place: checked on the way in, stamped on the way out.

Messages travel as CDR bytes (``hydro_bringup.wire``: subscriptions are ``raw=True``, publishers are given
``bytes``), so no rclpy message object is built per sample. Every ``*_from(node, data)`` returns
``(stamp [ns], value)``, or None (after a throttled warning naming the topic and the reason) for a message
that does not decode, is not finite or not the right size, so a node simply drops it. Every ``*_msg``
returns the bytes to publish, its header naming its frame (REP-105): ``base_link`` for joint-space and
base-frame messages, ``force_sensor`` for the wrench (:mod:`hydro.plant.frames`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np
from hydro_msgs.msg import SafetyState
from rclpy.node import Node

from hydro import topics
from hydro.plant.frames import BASE_FRAME as BASE_FRAME  # the frames hydro's messages name
from hydro.plant.frames import SENSOR_FRAME as SENSOR_FRAME
from hydro.safety.limits import SafetyConfig
from hydro.safety.valves import CAUSES, SafetyStatus
from hydro_bringup import wire
from hydro_bringup.checked import checked_array, warn_throttled
from hydro_bringup.stamp_sync import set_stamp, stamp_ns

Vector = np.ndarray
_NAMES = tuple(topics.JOINT_NAMES)
_ZERO3 = (0.0, 0.0, 0.0)


class JointSample(NamedTuple):
    """A ``joint_states`` sample as core arrays: joint positions and velocities."""

    q: Vector  #: joint positions [rad, rad, m]
    qd: Vector  #: joint velocities [rad/s, rad/s, m/s]


class Reference(NamedTuple):
    """A CartesianReference in base-frame arrays [m, m/s, m/s², N]."""

    position: Vector
    velocity: Vector
    acceleration: Vector
    force: Vector


class Setpoint(NamedTuple):
    """A JointSetpoint as core arrays: joint positions, velocities and accelerations."""

    theta: Vector
    theta_dot: Vector
    theta_ddot: Vector


def _per_joint(*fields: str, **strings: str) -> wire.Shape:
    """Return the shape of a message in ``base_link`` naming the three joints.

    One entry per joint in each of ``fields``; ``strings`` fix further strings.
    """
    return {"header.frame_id": BASE_FRAME, "name": _NAMES, **dict.fromkeys(fields, len(_NAMES)), **strings}


_IN_BASE = {"header.frame_id": BASE_FRAME}


# The shapes this chain publishes: one struct call each way (other shapes go through wire.decode).
JOINT_STATE = wire.Layout(wire.JOINT_STATE, _per_joint("position", "velocity", "effort"))
#: another driver's joint_states without a frame id (ROS's default header), read the fast way too
JOINT_STATE_UNFRAMED = wire.Layout(
    wire.JOINT_STATE, {**_per_joint("position", "velocity", "effort"), "header.frame_id": ""}
)
WRENCH = wire.Layout(wire.WRENCH_STAMPED, {"header.frame_id": SENSOR_FRAME})
CARTESIAN_REFERENCE = wire.Layout(wire.CARTESIAN_REFERENCE, _IN_BASE)
JOINT_SETPOINT = wire.Layout(wire.JOINT_SETPOINT, _per_joint("position", "velocity", "acceleration"))
VALVE_COMMAND = wire.Layout(wire.VALVE_COMMAND, _per_joint("voltage"))
ACTUATOR_STATE = wire.Layout(
    wire.ACTUATOR_STATE,
    _per_joint("chamber_a_pressure", "chamber_b_pressure", "spool_position", "applied_voltage"),
)
CLOCK = wire.Layout(wire.CLOCK)


def _warn(node: Node, topic: str, reason: str) -> None:
    warn_throttled(node, f"dropped {topic}", f"dropped {topic}: {reason}")


def _decoded(node: Node, msgtype: str, data: bytes, topic: str) -> Any:
    """The message object of another shape (:func:`hydro_bringup.wire.decode`), or None after a warning."""
    try:
        return wire.decode(msgtype, data)
    except wire.WireError as exc:
        _warn(node, topic, str(exc))
        return None


def _xyz(*vectors: Any) -> list[float]:
    return [float(getattr(v, axis)) for v in vectors for axis in "xyz"]


def _finite(node: Node, topic: str, fields: Sequence[str], numbers: Sequence[float], width: int) -> bool:
    """True when every number is finite; else a warning naming the first field (``width`` numbers each)."""
    if all(map(math.isfinite, numbers)):
        return True
    bad = next(i for i, v in enumerate(numbers) if not math.isfinite(v))
    field = fields[bad // width]
    values = list(numbers[(bad // width) * width : (bad // width + 1) * width])
    _warn(node, topic, f"{field} is not finite ({values})")
    return False


def _arrays(
    node: Node, topic: str, names: Sequence[str], fields: Sequence[str], columns: Sequence[Sequence[float]]
) -> list[Vector] | None:
    """Per-joint arrays (checked, in :data:`topics.JOINT_NAMES` order) of a message that names its joints."""
    arrays = []
    for field, column in zip(fields, columns, strict=True):
        array = checked_array(node, column, 3, field, topic=topic)
        if array is None:
            return None
        arrays.append(array)
    if not names or tuple(names) == _NAMES:
        return arrays
    if sorted(names) != sorted(_NAMES) or len(names) != 3:
        _warn(node, topic, f"joint names {list(names)} are not {list(_NAMES)}")
        return None
    order = [list(names).index(n) for n in _NAMES]
    return [a[order] for a in arrays]


def joint_sample_from(node: Node, data: bytes) -> tuple[int, JointSample] | None:
    """Decode a ``joint_states`` message into (stamp [ns], :class:`JointSample`), or None."""
    topic = topics.JOINT_STATES
    numbers = JOINT_STATE.unpack(data)
    if numbers is None:
        numbers = JOINT_STATE_UNFRAMED.unpack(data)
    if numbers is not None:
        if not _finite(node, topic, ("position", "velocity", "effort"), numbers[1:], 3):
            return None
        return numbers[0], JointSample(np.array(numbers[1:4]), np.array(numbers[4:7]))
    msg = _decoded(node, wire.JOINT_STATE, data, topic)
    if msg is None:
        return None
    arrays = _arrays(node, topic, msg.name, ("position", "velocity"), (msg.position, msg.velocity))
    return None if arrays is None else (stamp_ns(msg.header), JointSample(*arrays))


def force_from(node: Node, data: bytes) -> tuple[int, float] | None:
    """The single-axis sensor reading f [N] (compression positive, the sensor frame's z)."""
    topic = topics.WRENCH
    numbers = WRENCH.unpack(data)
    if numbers is None:  # another frame id
        msg = _decoded(node, wire.WRENCH_STAMPED, data, topic)
        if msg is None:
            return None
        numbers = [stamp_ns(msg.header), *_xyz(msg.wrench.force, msg.wrench.torque)]
    if not _finite(node, topic, ("force", "torque"), numbers[1:], 3):
        return None
    return numbers[0], float(numbers[3])


def reference_from(node: Node, data: bytes, topic: str) -> tuple[int, Reference] | None:
    """Decode a CartesianReference on ``topic`` into (stamp [ns], :class:`Reference`), or None."""
    numbers = CARTESIAN_REFERENCE.unpack(data)
    if numbers is None:  # a frame id
        msg = _decoded(node, wire.CARTESIAN_REFERENCE, data, topic)
        if msg is None:
            return None
        numbers = [stamp_ns(msg.header), *_xyz(msg.position, msg.velocity, msg.acceleration, msg.force)]
    fields_ = ("position", "velocity", "acceleration", "force")
    if not _finite(node, topic, fields_, numbers[1:], 3):
        return None
    a = np.array(numbers[1:], dtype=float).reshape(4, 3)
    return numbers[0], Reference(a[0], a[1], a[2], a[3])


def setpoint_from(node: Node, data: bytes) -> tuple[int, Setpoint] | None:
    """Decode a ``joint_setpoint`` message into (stamp [ns], :class:`Setpoint`), or None."""
    topic = topics.JOINT_SETPOINT
    fields_ = ("position", "velocity", "acceleration")
    numbers = JOINT_SETPOINT.unpack(data)
    if numbers is not None:
        if not _finite(node, topic, fields_, numbers[1:], 3):
            return None
        a = np.array(numbers[1:], dtype=float).reshape(3, 3)
        return numbers[0], Setpoint(a[0], a[1], a[2])
    msg = _decoded(node, wire.JOINT_SETPOINT, data, topic)
    if msg is None:
        return None
    arrays = _arrays(node, topic, msg.name, fields_, (msg.position, msg.velocity, msg.acceleration))
    return None if arrays is None else (stamp_ns(msg.header), Setpoint(*arrays))


def valve_command_from(node: Node, data: bytes) -> tuple[int, Vector] | None:
    """Decode a ``valve_command`` message into (stamp [ns], voltage per joint), or None."""
    topic = topics.VALVE_COMMAND
    numbers = VALVE_COMMAND.unpack(data)
    if numbers is not None:
        if not _finite(node, topic, ("voltage",), numbers[1:], 3):
            return None
        return numbers[0], np.array(numbers[1:])
    msg = _decoded(node, wire.VALVE_COMMAND, data, topic)
    if msg is None:
        return None
    if not msg.name:  # a voltage goes to the valve it names: an unnamed list could drive the wrong joint
        _warn(node, topic, "no joint names: a valve command must name the joint of each voltage")
        return None
    arrays = _arrays(node, topic, msg.name, ("voltage",), (msg.voltage,))
    return None if arrays is None else (stamp_ns(msg.header), arrays[0])


def _v3(values: Vector | None) -> Sequence[float]:
    """Three floats (a core array, a list or tuple; None: zeros)."""
    if values is None:
        return _ZERO3
    floats = values.tolist() if isinstance(values, np.ndarray) else [float(v) for v in values]
    if len(floats) != 3:
        raise ValueError(f"expected 3 values, got {len(floats)}")
    return floats  # type: ignore[no-any-return]


def reference_msg(
    t_ns: int,
    position: Vector,
    force: Vector,
    velocity: Vector | None = None,
    acceleration: Vector | None = None,
) -> bytes:
    """Encode a CartesianReference stamped ``t_ns`` (``velocity``, ``acceleration`` None: zeros)."""
    return CARTESIAN_REFERENCE.pack(t_ns, *_v3(position), *_v3(velocity), *_v3(acceleration), *_v3(force))


def setpoint_msg(t_ns: int, theta: Vector, theta_dot: Vector, theta_ddot: Vector) -> bytes:
    """Encode a JointSetpoint stamped ``t_ns``."""
    return JOINT_SETPOINT.pack(t_ns, *_v3(theta), *_v3(theta_dot), *_v3(theta_ddot))


def valve_command_msg(t_ns: int, u: Vector) -> bytes:
    """Encode a ValveCommand stamped ``t_ns`` with the voltages ``u``."""
    return VALVE_COMMAND.pack(t_ns, *_v3(u))


def joint_state_msg(t_ns: int, q: Vector, qd: Vector, effort: Vector) -> bytes:
    """Encode a JointState stamped ``t_ns``: positions, velocities and efforts."""
    return JOINT_STATE.pack(t_ns, *_v3(q), *_v3(qd), *_v3(effort))


def wrench_msg(t_ns: int, force_z: float) -> bytes:
    """The sensor frame's wrench: the single-axis force on z, every other component 0."""
    return WRENCH.pack(t_ns, 0.0, 0.0, float(force_z), 0.0, 0.0, 0.0)


def actuator_state_msg(
    t_ns: int, p_a: Vector, p_b: Vector, p_s: float, x_sp: Vector, u_applied: Vector
) -> bytes:
    """Encode an ActuatorState stamped ``t_ns``: chamber and supply pressures, spools, applied voltages."""
    return ACTUATOR_STATE.pack(t_ns, *_v3(p_a), *_v3(p_b), float(p_s), *_v3(x_sp), *_v3(u_applied))


def clock_msg(t_ns: int) -> bytes:
    """Encode a ``/clock`` message of time ``t_ns``."""
    return CLOCK.pack(t_ns)


def controller_diagnostics_msg(
    t_ns: int,
    law: str,
    position_error: Vector,
    velocity_estimate: Vector,
    integral: Vector,
    voltage: Vector,
    u_sat: Vector,
    augmentations: Vector,
) -> bytes:
    """Encode the ControllerDiagnostics of ``law`` stamped ``t_ns``, saturation flagged per joint."""
    layout = diagnostics_layout(law)
    saturated = [bool(abs(u) >= s) for u, s in zip(voltage, u_sat, strict=True)]
    return layout.pack(
        t_ns,
        *_v3(position_error),
        *_v3(velocity_estimate),
        *_v3(integral),
        *_v3(voltage),
        *saturated,
        *(int(n) for n in augmentations),
    )


_DIAGNOSTICS_ARRAYS = (
    "position_error", "velocity_estimate", "integral", "control_voltage", "saturated", "augmentation_count",
)  # fmt: skip
_DIAGNOSTICS_LAYOUTS: dict[str, wire.Layout] = {}


def diagnostics_layout(law: str) -> wire.Layout:
    """Return the ``controller_diagnostics`` layout for the law string ``law``.

    Built once per string (a node has one or two). Building one checks it against rosbags' serializer, whose
    code it generates first: 18 ms of CPU on this machine — a node calls this when it configures its laws, not
    on a sample (the first sample's command of an NPI controller that built it there answered a sample 40 ms
    old).
    """
    layout = _DIAGNOSTICS_LAYOUTS.get(law)
    if layout is None:
        shape = _per_joint(*_DIAGNOSTICS_ARRAYS, law=law)
        layout = _DIAGNOSTICS_LAYOUTS[law] = wire.Layout(wire.CONTROLLER_DIAGNOSTICS, shape)
    return layout


def estimate_msg(t_ns: int, estimator: str, x_e_hat: float, k_e_hat: float, valid: bool) -> bytes:
    """Encode the ``environment_estimate`` of ``estimator`` stamped ``t_ns``."""
    return estimate_layout(estimator).pack(t_ns, float(x_e_hat), float(k_e_hat), bool(valid))


_ESTIMATE_LAYOUTS: dict[str, wire.Layout] = {}


def estimate_layout(estimator: str) -> wire.Layout:
    """Return the ``environment_estimate`` layout for ``estimator``.

    Built once per name (a node has one); a node calls this when it installs its modifier, not on a sample
    (:func:`diagnostics_layout`).
    """
    layout = _ESTIMATE_LAYOUTS.get(estimator)
    if layout is None:
        shape = {**_IN_BASE, "estimator": estimator}
        layout = _ESTIMATE_LAYOUTS[estimator] = wire.Layout(wire.ENVIRONMENT_ESTIMATE, shape)
    return layout


# -- the driver's safety state (on change only: typed messages, no per-sample cost) ------------------------
def safety_state_msg(t_ns: int, status: SafetyStatus, config: SafetyConfig) -> Any:
    """Return the driver's safety status and its limits as a ``hydro_msgs/SafetyState``.

    The status is a :class:`hydro.safety.valves.SafetyStatus`.
    """
    msg = SafetyState(
        valves_closed=status.valves_closed, hold=status.hold, cause=CAUSES.index(status.cause),
        reason=status.reason, latched=status.latched, estop_asserted=status.estop_asserted,
        stops=status.stops, voltage_limit=config.u_max, force_limit=config.force_limit,
        watchdog_timeout=config.watchdog_timeout, command_max_age=config.command_max_age,
        estop_heartbeat=config.estop_heartbeat,
    )  # fmt: skip
    set_stamp(msg.header, t_ns, BASE_FRAME)
    return msg


def safety_status_from(node: Node, msg: Any) -> SafetyStatus | None:
    """Return a received ``SafetyState`` as a :class:`hydro.safety.valves.SafetyStatus`.

    None, with a warning, if the cause is not one of the defined constants.
    """
    if not 0 <= msg.cause < len(CAUSES):
        _warn(node, topics.SAFETY_STATE, f"unknown cause {msg.cause}")
        return None
    return SafetyStatus(
        valves_closed=bool(msg.valves_closed), hold=bool(msg.hold), cause=CAUSES[msg.cause],
        reason=str(msg.reason), latched=bool(msg.latched), estop_asserted=bool(msg.estop_asserted),
        stops=int(msg.stops),
    )  # fmt: skip
