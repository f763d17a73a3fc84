"""The chain's CDR codec (hydro_bringup.wire) speaks exactly what ROS 2 puts on the wire.

Reference serializers: rclpy's (what a typed node publishes and expects) and rosbags' (what a bag reader
accepts; strict about the message size). Every message type the chain moves, with random contents and with
empty strings and sequences: the fixed layout written here is what rclpy reads and rosbags re-serializes
byte for byte; a typed node's bytes read back through the layout and through the general decoder; big-endian
CDR and other shapes go the general way; every truncation is refused with a reason.
"""

from __future__ import annotations

import dataclasses
import random
from typing import Any

import pytest

pytestmark = pytest.mark.ros

NS = 1_000_000_000

#: names at collection time; the modules are imported in the tests (after the ROS environment is set)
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


def _rclpy_class(msgtype: str) -> type:
    import importlib

    package, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)  # type: ignore[no-any-return]


def _random_shape(msgtype: str, rng: random.Random, empty: bool) -> tuple[dict[str, Any], list[Any]]:
    """A random (shape, numbers) of ``msgtype``, walking its definition in rosbags' typestore; ``empty``:
    every string and sequence empty."""
    from hydro_bringup import wire
    from rosbags.interfaces import Nodetype

    shape: dict[str, Any] = {}
    numbers: list[Any] = []

    def text() -> str:
        return "" if empty else "".join(rng.choice("abcxyz_ü0") for _ in range(rng.randint(1, 9)))

    def number(basename: str) -> Any:
        if basename == "bool":
            return rng.random() < 0.5
        if basename == "float64":
            return rng.uniform(-1e6, 1e6)
        if basename == "uint32":
            return rng.randint(0, 2**32 - 1)
        raise AssertionError(f"no random {basename}: add it")

    def walk(name: str, prefix: str) -> None:
        for field, (kind, detail) in wire.TYPESTORE.fielddefs[name][1]:
            path = f"{prefix}{field}"
            if kind == Nodetype.NAME and detail == wire.TIME:
                numbers.append(rng.randint(-(2**31), 2**31 - 1) * NS + rng.randint(0, NS - 1))
            elif kind == Nodetype.NAME:
                walk(detail, f"{path}.")
            elif kind == Nodetype.BASE and detail[0] == "string":
                shape[path] = text()
            elif kind == Nodetype.BASE:
                numbers.append(number(detail[0]))
            elif kind == Nodetype.SEQUENCE and detail[0][1][0] == "string":
                shape[path] = tuple(text() for _ in range(0 if empty else rng.randint(1, 4)))
            elif kind == Nodetype.SEQUENCE:
                shape[path] = 0 if empty else rng.randint(1, 4)
                numbers.extend(number(detail[0][1][0]) for _ in range(shape[path]))
            else:
                raise AssertionError(f"{name}.{path}: no random {kind}: add it")

    walk(msgtype, "")
    return shape, numbers


def _flat(msg: Any) -> tuple[dict[str, Any], list[Any]]:
    """(shape, numbers) of a message object, rclpy's or rosbags', in ``.msg`` order (a time as int ns)."""
    shape: dict[str, Any] = {}
    numbers: list[Any] = []

    def fields(obj: Any) -> list[str]:
        if hasattr(obj, "get_fields_and_field_types"):  # rclpy
            return list(obj.get_fields_and_field_types())
        return [f.name for f in dataclasses.fields(obj) if not f.name.startswith("__")]  # rosbags

    def is_time(obj: Any) -> bool:
        if hasattr(obj, "__msgtype__"):  # rosbags
            return obj.__msgtype__ == "builtin_interfaces/msg/Time"  # type: ignore[no-any-return]
        return type(obj).__module__.startswith("builtin_interfaces.") and type(obj).__name__ == "Time"

    def walk(obj: Any, prefix: str) -> None:
        for field in fields(obj):
            value, path = getattr(obj, field), f"{prefix}{field}"
            if is_time(value):
                numbers.append(int(value.sec) * NS + int(value.nanosec))
            elif hasattr(value, "get_fields_and_field_types") or dataclasses.is_dataclass(value):
                walk(value, f"{path}.")
            elif isinstance(value, str):
                shape[path] = value
            elif isinstance(value, bool | int | float):
                numbers.append(value)
            elif len(value) and isinstance(value[0], str):
                shape[path] = tuple(value)
            else:  # numbers: a list, array.array or numpy array
                items = [v.item() if hasattr(v, "item") else v for v in value]
                shape[path] = len(items)
                numbers.extend(items)

    walk(msg, "")
    return shape, numbers


def _same(shape: dict[str, Any], numbers: list[Any], flat: tuple[dict[str, Any], list[Any]]) -> bool:
    """A flattened message equals (shape, numbers); an empty string sequence flattens as length 0."""
    got_shape, got_numbers = flat
    canonical = {k: (0 if v == () else v) for k, v in shape.items()}
    return {k: (0 if v == () else v) for k, v in got_shape.items()} == canonical and got_numbers == numbers


@pytest.mark.parametrize("empty", [False, True], ids=["filled", "empty"])
@pytest.mark.parametrize("msgtype", TYPES)
def test_layouts_agree_with_rclpy_and_rosbags(msgtype: str, empty: bool) -> None:
    from hydro_bringup import wire
    from rclpy.serialization import deserialize_message, serialize_message

    cls = _rclpy_class(msgtype)
    rng = random.Random(f"{msgtype}{empty}")
    for _ in range(20):
        shape, numbers = _random_shape(msgtype, rng, empty)
        layout = wire.Layout(msgtype, shape)
        ours = layout.pack(*numbers)
        # what a typed ROS node receives from our bytes
        typed = deserialize_message(ours, cls)
        assert _same(shape, numbers, _flat(typed))
        # what we read from a typed ROS node's bytes (rclpy leaves padding and trailing bytes uninitialised):
        # through the layout and through the general decoder
        theirs = serialize_message(typed)
        assert layout.unpack(theirs) == numbers
        assert _same(shape, numbers, _flat(wire.decode(msgtype, theirs)))
        # byte for byte what rosbags writes (so bags of our bytes pass its strict size check)
        assert ours == bytes(wire.TYPESTORE.serialize_cdr(wire.decode(msgtype, ours), msgtype))
        # big-endian CDR (another machine's driver): not this layout, read the same by the general decoder
        big = bytes(wire.TYPESTORE.serialize_cdr(wire.decode(msgtype, ours), msgtype, little_endian=False))
        assert layout.unpack(big) is None
        assert _same(shape, numbers, _flat(wire.decode(msgtype, big)))


@pytest.mark.parametrize("msgtype", TYPES)
def test_every_truncation_is_refused_with_a_reason(msgtype: str) -> None:
    from hydro_bringup import wire

    shape, numbers = _random_shape(msgtype, random.Random(msgtype), empty=False)
    data = wire.Layout(msgtype, shape).pack(*numbers)
    for cut in range(len(data)):
        with pytest.raises(wire.WireError, match=msgtype):
            wire.decode(msgtype, data[:cut])


def test_fixed_layouts_step_aside_for_other_shapes() -> None:
    from hydro_bringup import messages, wire

    names = ("joint_1", "joint_2", "joint_3")
    numbers = [12 * NS + 345, 0.1, -0.2, 1.3, 0.0, 1e-3, -2.0, 5.0, 6.0, 7.0]
    packed = messages.JOINT_STATE.pack(*numbers)
    assert _same(
        {"header.frame_id": messages.BASE_FRAME, "name": names, "position": 3, "velocity": 3, "effort": 3},
        numbers,
        _flat(wire.decode(wire.JOINT_STATE, packed)),
    )
    # a driver's joint_states without a frame id (ROS's default header) is read the fast way too
    unframed = wire.Layout(wire.JOINT_STATE, {"name": names, "position": 3, "velocity": 3, "effort": 3})
    assert messages.JOINT_STATE_UNFRAMED.unpack(unframed.pack(*numbers)) == numbers
    # another driver's shapes: a frame id, another joint order, other lengths, big-endian → not this layout
    for shape in (
        {"header.frame_id": "base", "name": names, "position": 3, "velocity": 3, "effort": 3},
        {"name": ("joint_2", "joint_1", "joint_3"), "position": 3, "velocity": 3, "effort": 3},
        {"name": names, "position": 3, "velocity": 3},
    ):
        other = wire.Layout(wire.JOINT_STATE, shape)
        assert messages.JOINT_STATE.unpack(other.pack(*numbers[: other.n_numbers])) is None
    assert messages.JOINT_STATE.unpack(b"\x00\x00\x00\x00" + packed[4:]) is None
    assert messages.JOINT_STATE.unpack(packed[:-1]) is None


def test_a_layout_refuses_a_shape_its_type_does_not_have() -> None:
    from hydro_bringup import wire

    with pytest.raises(ValueError, match="no string or sequence field positions"):
        wire.Layout(wire.JOINT_STATE, {"positions": 3})
    with pytest.raises(ValueError, match=r"JointState\.position takes int"):
        wire.Layout(wire.JOINT_STATE, {"position": "3"})
    with pytest.raises(ValueError, match="unknown message type"):
        wire.Layout("hydro_msgs/msg/Nothing")
