"""The chain's hand-written CDR codec (hydro_bringup.wire) speaks exactly what ROS 2 puts on the wire.

Reference serializers: rclpy's (what a typed node publishes and expects) and rosbags' (what a bag reader
accepts; strict about the message size). Every schema, with random contents and empty sequences, both ways.
"""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.ros

NS = 1_000_000_000


def _types() -> dict[str, tuple[str, type]]:
    from geometry_msgs.msg import WrenchStamped
    from hydro_bringup import wire
    from hydro_msgs.msg import (
        ActuatorState,
        CartesianReference,
        ControllerDiagnostics,
        EnvironmentEstimate,
        JointSetpoint,
        ValveCommand,
    )
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState

    return {
        "sensor_msgs/msg/JointState": (wire.JOINT_STATE, JointState),
        "geometry_msgs/msg/WrenchStamped": (wire.WRENCH_STAMPED, WrenchStamped),
        "rosgraph_msgs/msg/Clock": (wire.CLOCK, Clock),
        "hydro_msgs/msg/ActuatorState": (wire.ACTUATOR_STATE, ActuatorState),
        "hydro_msgs/msg/CartesianReference": (wire.CARTESIAN_REFERENCE, CartesianReference),
        "hydro_msgs/msg/JointSetpoint": (wire.JOINT_SETPOINT, JointSetpoint),
        "hydro_msgs/msg/ValveCommand": (wire.VALVE_COMMAND, ValveCommand),
        "hydro_msgs/msg/ControllerDiagnostics": (wire.CONTROLLER_DIAGNOSTICS, ControllerDiagnostics),
        "hydro_msgs/msg/EnvironmentEstimate": (wire.ENVIRONMENT_ESTIMATE, EnvironmentEstimate),
    }


#: names at collection time; the message classes are imported in the tests (after the ROS environment is set)
TYPES = [
    "sensor_msgs/msg/JointState",
    "geometry_msgs/msg/WrenchStamped",
    "rosgraph_msgs/msg/Clock",
    "hydro_msgs/msg/ActuatorState",
    "hydro_msgs/msg/CartesianReference",
    "hydro_msgs/msg/JointSetpoint",
    "hydro_msgs/msg/ValveCommand",
    "hydro_msgs/msg/ControllerDiagnostics",
    "hydro_msgs/msg/EnvironmentEstimate",
]


def _random_values(schema: str, rng: random.Random, empty: bool) -> list[Any]:
    """Values for ``schema``; ``empty``: every sequence and string empty."""

    def n() -> int:
        return 0 if empty else rng.randint(1, 4)

    def text() -> str:
        return "" if empty else "".join(rng.choice("abcxyz_ü0") for _ in range(rng.randint(1, 9)))

    values: list[Any] = []
    for kind in schema:
        if kind in "HT":
            values.append(rng.randint(-(2**31), 2**31 - 1) * NS + rng.randint(0, NS - 1))
            if kind == "H":
                values.append(text())
        elif kind == "s":
            values.append(text())
        elif kind == "S":
            values.append(tuple(text() for _ in range(n())))
        elif kind == "d":
            values.append(rng.uniform(-1e6, 1e6))
        elif kind == "D":
            values.append(tuple(rng.uniform(-1e6, 1e6) for _ in range(n())))
        elif kind == "V":
            values.append(tuple(rng.uniform(-1e3, 1e3) for _ in range(3)))
        elif kind == "?":
            values.append(rng.random() < 0.5)
        elif kind == "B":
            values.append(tuple(rng.random() < 0.5 for _ in range(n())))
        elif kind == "U":
            values.append(tuple(rng.randint(0, 2**32 - 1) for _ in range(n())))
    return values


def _flat(msg: Any) -> list[Any]:
    """A ROS message object as the value list of its wire schema (nested messages flattened)."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import Vector3
    from std_msgs.msg import Header

    if isinstance(msg, Time):
        return [msg.sec * NS + msg.nanosec]
    if isinstance(msg, Header):
        return [msg.stamp.sec * NS + msg.stamp.nanosec, msg.frame_id]
    if isinstance(msg, Vector3):
        return [(msg.x, msg.y, msg.z)]
    out: list[Any] = []
    for field in msg.get_fields_and_field_types():
        value = getattr(msg, field)
        if hasattr(value, "get_fields_and_field_types"):
            out.extend(_flat(value))
        elif isinstance(value, str | bool | int | float):
            out.append(value)
        else:  # sequences (lists, array.array)
            out.append(tuple(value))
    return out


def _message(cls: type, values: list[Any]) -> Any:
    """The ROS message object of ``cls`` holding ``values`` (the inverse of :func:`_flat`)."""
    from builtin_interfaces.msg import Time
    from geometry_msgs.msg import Vector3
    from std_msgs.msg import Header

    it = iter(values)

    def fill(target: Any) -> Any:
        if isinstance(target, Time):
            target.sec, target.nanosec = divmod(next(it), NS)
            return target
        if isinstance(target, Header):
            target.stamp.sec, target.stamp.nanosec = divmod(next(it), NS)
            target.frame_id = next(it)
            return target
        if isinstance(target, Vector3):
            target.x, target.y, target.z = next(it)
            return target
        for field in target.get_fields_and_field_types():
            current = getattr(target, field)
            if hasattr(current, "get_fields_and_field_types"):
                fill(current)
            else:
                value = next(it)
                setattr(target, field, list(value) if isinstance(value, tuple) else value)
        return target

    return fill(cls())


@pytest.fixture(scope="module")
def typestore():  # type: ignore[no-untyped-def]
    from ament_index_python.packages import get_package_share_directory

    from hydro.bag import typestore_with

    return typestore_with({"hydro_msgs": Path(get_package_share_directory("hydro_msgs")) / "msg"})


@pytest.mark.parametrize("empty", [False, True], ids=["filled", "empty"])
@pytest.mark.parametrize("msgtype", TYPES)
def test_encode_and_decode_agree_with_rclpy_and_rosbags(msgtype: str, empty: bool, typestore) -> None:  # type: ignore[no-untyped-def]
    from hydro_bringup import wire
    from rclpy.serialization import deserialize_message, serialize_message

    schema, cls = _types()[msgtype]
    rng = random.Random(f"{msgtype}{empty}")
    for _ in range(20):
        values = _random_values(schema, rng, empty)
        ours = wire.encode(schema, values)
        # what a typed ROS node receives from our bytes
        assert _flat(deserialize_message(ours, cls)) == values
        # what we read from a typed ROS node's bytes (rclpy leaves padding and trailing bytes uninitialised)
        theirs = serialize_message(_message(cls, values))
        assert list(wire.decode(schema, theirs)) == values
        # byte for byte what rosbags writes (so bags of our bytes pass its strict size check)
        assert ours == bytes(typestore.serialize_cdr(typestore.deserialize_cdr(ours, msgtype), msgtype))
        # big-endian CDR (another machine's driver) reads the same
        big = typestore.serialize_cdr(typestore.deserialize_cdr(ours, msgtype), msgtype, little_endian=False)
        assert list(wire.decode(schema, bytes(big))) == values


@pytest.mark.parametrize("msgtype", TYPES)
def test_every_truncation_is_refused_with_a_reason(msgtype: str) -> None:
    from hydro_bringup import wire

    schema, _cls = _types()[msgtype]
    data = wire.encode(schema, _random_values(schema, random.Random(msgtype), empty=False))
    for cut in range(len(data)):
        with pytest.raises(wire.WireError):
            wire.decode(schema, data[:cut])


def test_fixed_layouts_are_the_general_encoding_and_step_aside_for_other_shapes() -> None:
    from hydro_bringup import messages, wire
    from rclpy.serialization import serialize_message

    _schema, cls = _types()["sensor_msgs/msg/JointState"]
    names = ("joint_1", "joint_2", "joint_3")
    values = [12 * NS + 345, "", names, (0.1, -0.2, 1.3), (0.0, 1e-3, -2.0), (5.0, 6.0, 7.0)]
    numbers = [values[0], *values[3], *values[4], *values[5]]
    packed = messages.JOINT_STATE.pack(*numbers)
    assert packed == wire.encode(wire.JOINT_STATE, values)
    assert messages.JOINT_STATE.unpack(serialize_message(_message(cls, values))) == numbers
    # another driver's shapes: a frame id, another joint order, big-endian → not this layout (general path)
    for other in (
        [*values[:1], "base", *values[2:]],
        [*values[:2], ("joint_2", "joint_1", "joint_3"), *values[3:]],
    ):
        assert messages.JOINT_STATE.unpack(wire.encode(wire.JOINT_STATE, other)) is None
    assert messages.JOINT_STATE.unpack(b"\x00\x00\x00\x00" + packed[4:]) is None
    assert messages.JOINT_STATE.unpack(packed[:-1]) is None
