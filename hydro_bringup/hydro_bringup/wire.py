"""The chain's messages as the CDR bytes that cross the middleware.

Their layouts are derived from the interface definitions.

rclpy turns every message into a Python object field by field (a ``JointState`` costs ≈ 80 µs to receive and
≈ 80 µs to build and publish on this machine); the chain moves ten such messages per 2 ms period through
six processes, which alone saturated two cores. The nodes therefore subscribe with ``raw=True`` and publish
``bytes`` in exactly the serialized form rmw_fastrtps uses (XCDR1, the ROS 2 encapsulation header
``00 01 00 00`` = little-endian CDR, fields aligned to their size relative to the start of the payload), so
every other ROS 2 node — typed subscribers, ``ros2 topic echo``, bags — sees ordinary messages.

Every layout comes from the message definitions themselves: :data:`TYPESTORE` is rosbags' typestore of ROS 2
Jazzy with ``hydro_msgs/msg/*.msg`` registered from the installed package, and nothing here spells a field.

- :class:`Layout`, the fast path: a message type whose strings and sequence lengths are fixed (the chain's
  joint names, 3-element arrays, its frame ids) has its numbers at fixed offsets, written and read with one
  ``struct`` call; the layout is checked against rosbags' serializer when it is built.
- :func:`decode`, every other shape (another driver's frame id or joint order, big-endian CDR): rosbags'
  deserializer, its message object returned; bytes that do not hold the type raise :class:`WireError` (a
  ``ValueError``) with the reason.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, cast

from ament_index_python.packages import get_package_share_directory
from rosbags.interfaces import Nodetype
from rosbags.serde import SerdeError

from hydro.bag import typestore_with

#: ROS 2 Jazzy's standard types and hydro_msgs, from their definitions (the installed ``msg/*.msg``).
TYPESTORE = typestore_with({"hydro_msgs": Path(get_package_share_directory("hydro_msgs")) / "msg"})

#: The message types the chain moves (hydro_msgs and the standard ones the driver speaks).
JOINT_STATE = "sensor_msgs/msg/JointState"
WRENCH_STAMPED = "geometry_msgs/msg/WrenchStamped"
CLOCK = "rosgraph_msgs/msg/Clock"
ACTUATOR_STATE = "hydro_msgs/msg/ActuatorState"
CARTESIAN_REFERENCE = "hydro_msgs/msg/CartesianReference"
JOINT_SETPOINT = "hydro_msgs/msg/JointSetpoint"
VALVE_COMMAND = "hydro_msgs/msg/ValveCommand"
CONTROLLER_DIAGNOSTICS = "hydro_msgs/msg/ControllerDiagnostics"
ENVIRONMENT_ESTIMATE = "hydro_msgs/msg/EnvironmentEstimate"

#: A nested message read as one number: a time, as int nanoseconds.
TIME = "builtin_interfaces/msg/Time"

_LITTLE = b"\x00\x01\x00\x00"
_NS = 1_000_000_000
_U32 = struct.Struct("<I")
#: struct code and size of each fixed-size ROS base type (CDR aligns each to its size)
_NUMBERS: dict[str, tuple[str, int]] = {
    "bool": ("?", 1), "byte": ("B", 1), "char": ("B", 1), "int8": ("b", 1), "uint8": ("B", 1),
    "int16": ("h", 2), "uint16": ("H", 2), "int32": ("i", 4), "uint32": ("I", 4),
    "int64": ("q", 8), "uint64": ("Q", 8), "float32": ("f", 4), "float64": ("d", 8),
}  # fmt: skip

#: What a :class:`Layout` takes for a field of fixed shape: a string field's text, a string sequence's
#: texts, a number sequence's length.
Shape = Mapping[str, "str | int | Sequence[str]"]


class WireError(ValueError):
    """Bytes that do not hold the expected message type."""


def decode(msgtype: str, data: bytes) -> Any:
    """The message ``data`` of type ``msgtype`` as rosbags' message object (big- or little-endian CDR).

    rosbags' own deserializer, without its check that nothing follows the message: rclpy's serializer (a
    typed peer) leaves up to 8 uninitialised bytes after a message with empty sequences, which a bag
    reader may refuse but a subscriber must read.
    """
    if len(data) < 4 or data[0] != 0 or data[1] > 1:
        raise WireError(f"not a {msgtype}: not CDR (encapsulation header {bytes(data[:4]).hex()})")
    msgdef = TYPESTORE.get_msgdef(msgtype)
    read = msgdef.deserialize_cdr_le if data[1] == 1 else msgdef.deserialize_cdr_be
    try:
        message, _end = read(data[4:], 0, msgdef.cls, TYPESTORE)  # CDR aligns relative to the payload
    except (SerdeError, struct.error, UnicodeDecodeError, ValueError, IndexError) as exc:
        raise WireError(f"not a {msgtype} ({len(data)} bytes): {exc}") from None
    return message


class Layout:
    """The byte layout of a ``msgtype`` message whose strings and sequence lengths are fixed by ``shape``.

    ``shape`` maps a field's dotted path (``name``, ``header.frame_id``, ``position``) to its fixed value:
    the text of a string, the texts of a string sequence, the length of a number sequence. A string not
    named is empty, a sequence not named has no entries. The numbers of a message are then its time and
    number fields flattened in ``.msg`` order, a time as one int [ns]: :meth:`pack` writes a message with a
    single ``struct`` call and :meth:`unpack` reads one, returning ``None`` (use :func:`decode`) when the
    bytes have another shape — another driver's frame id or joint order, big-endian CDR. Padding is ignored
    on reading (rclpy leaves it uninitialised) and written as zeros.
    """

    def __init__(self, msgtype: str, shape: Shape | None = None) -> None:
        if msgtype not in TYPESTORE.fielddefs:
            raise ValueError(f"unknown message type {msgtype}")
        self.msgtype = msgtype
        self._shape = dict(shape or {})
        self._used: set[str] = set()
        self._fmt: list[str] = []
        self._constants: list[bytes] = []
        #: ("c", index of constant) | ("n", index of number) | ("t", index of number): the struct's arguments
        self._args: list[tuple[str, int]] = []
        self._size = 0  # payload bytes so far
        self.n_numbers = 0
        self._pending = bytearray()  # constant bytes not yet emitted
        self._fields(msgtype, "")
        self._flush()
        unknown = sorted(set(self._shape) - self._used)
        if unknown:
            raise ValueError(f"{msgtype} has no string or sequence field {', '.join(unknown)}")
        self._struct = struct.Struct("<4s" + "".join(self._fmt))
        self.size = self._struct.size
        self._pack, self._unpack = self._compile()
        self._check()

    # -- the layout, field by field from the definition --------------------------------------------------
    def _fields(self, msgtype: str, prefix: str) -> None:
        _consts, fields = TYPESTORE.fielddefs[msgtype]
        for name, desc in fields:
            kind, detail = desc[0], cast(Any, desc[1])  # the shape of detail follows kind
            path = f"{prefix}{name}"
            if kind == Nodetype.NAME:
                if detail == TIME:
                    self._pad(4)
                    self._flush()
                    self._fmt.append("iI")
                    self._args.append(("t", self.n_numbers))
                    self.n_numbers += 1
                    self._size += 8
                else:
                    self._fields(str(detail), f"{path}.")
            elif kind == Nodetype.BASE:
                if detail[0] == "string":
                    text = self._fixed(path, str, "")
                    self._string(text)
                else:
                    self._numbers(path, detail[0], 1)
            elif kind == Nodetype.ARRAY:
                element, length = detail
                if element[0] != Nodetype.BASE or element[1][0] == "string":
                    raise ValueError(f"{msgtype}.{path}: only arrays of numbers have a fixed layout")
                self._numbers(path, element[1][0], length)
            elif kind == Nodetype.SEQUENCE:
                element, _bound = detail
                if element[0] != Nodetype.BASE:
                    raise ValueError(f"{msgtype}.{path}: a sequence of messages has no fixed layout")
                self._pad(4)
                if element[1][0] == "string":
                    texts = self._fixed(path, tuple, ())
                    self._constant(_U32.pack(len(texts)))
                    for text in texts:
                        self._pad(4)
                        self._string(str(text))
                else:
                    length = self._fixed(path, int, 0)
                    self._constant(_U32.pack(length))
                    if length:
                        self._numbers(path, element[1][0], length)

    def _fixed(self, path: str, kind: type, default: Any) -> Any:
        value: Any = self._shape.get(path, default)
        if kind is tuple and isinstance(value, list | tuple) and all(isinstance(v, str) for v in value):
            value = tuple(value)
        if isinstance(value, bool) or not isinstance(value, kind):
            raise ValueError(f"{self.msgtype}.{path} takes {kind.__name__}, got {value!r}")
        if kind is int and cast(int, value) < 0:
            raise ValueError(f"{self.msgtype}.{path}: a sequence length is >= 0, got {value}")
        self._used.add(path)
        return value

    def _numbers(self, path: str, basename: str, count: int) -> None:
        if basename not in _NUMBERS:
            raise ValueError(f"{self.msgtype}.{path}: {basename} has no fixed layout")
        code, width = _NUMBERS[basename]
        self._pad(width)
        self._flush()
        self._fmt.append(f"{count}{code}")
        for _ in range(count):
            self._args.append(("n", self.n_numbers))
            self.n_numbers += 1
        self._size += count * width

    def _string(self, text: str) -> None:
        self._pad(4)
        raw = text.encode()
        self._constant(_U32.pack(len(raw) + 1) + raw + b"\x00")

    def _pad(self, align: int) -> None:
        n = -self._size % align
        if n:
            self._flush()
            self._fmt.append(f"{n}x")
            self._size += n

    def _constant(self, raw: bytes) -> None:
        self._pending.extend(raw)
        self._size += len(raw)

    def _flush(self) -> None:
        if self._pending:
            self._fmt.append(f"{len(self._pending)}s")
            self._args.append(("c", len(self._constants)))
            self._constants.append(bytes(self._pending))
            self._pending.clear()

    # -- straight-line pack/unpack -----------------------------------------------------------------------
    def _compile(self) -> tuple[Callable[..., bytes], Callable[[bytes], list[Any] | None]]:
        """Pack/unpack functions for this layout (one struct call each, no per-field loop)."""
        const_positions: list[int] = []
        number_positions: list[tuple[str, int]] = []
        at = 1  # entry 0 of the unpacked tuple is the encapsulation header
        for what, _index in self._args:
            if what == "c":
                const_positions.append(at)
                at += 1
            else:
                number_positions.append((what, at))
                at += 2 if what == "t" else 1
        names = [f"n{i}" for i in range(self.n_numbers)]
        args = ["LITTLE"] + [
            f"C[{i}]" if what == "c" else f"*divmod(int(n{i}), NS)" if what == "t" else f"n{i}"
            for what, i in self._args
        ]
        checks = " or ".join(f"v[{p}] != C[{i}]" for i, p in enumerate(const_positions)) or "False"
        picks = ", ".join(f"v[{p}] * NS + v[{p + 1}]" if w == "t" else f"v[{p}]" for w, p in number_positions)
        source = (
            f"def pack({', '.join(names)}):\n"
            f"    return PACK({', '.join(args)})\n"
            "def unpack(data):\n"
            "    if len(data) < SIZE or data[:2] != b'\\x00\\x01':\n"
            "        return None\n"
            "    v = UNPACK(data)\n"
            f"    if {checks}:\n"
            "        return None\n"
            f"    return [{picks}]\n"
        )
        namespace: dict[str, Any] = {
            "PACK": self._struct.pack,
            "UNPACK": self._struct.unpack_from,
            "LITTLE": _LITTLE,
            "C": tuple(self._constants),
            "NS": _NS,
            "SIZE": self.size,
        }
        exec(compile(source, f"<wire.Layout {self.msgtype}>", "exec"), namespace)  # our own generated text
        return namespace["pack"], namespace["unpack"]

    def _check(self) -> None:
        """Check that the layout is rosbags' serialization of the type.

        A message packed here reads back and re-serializes to the same bytes there (distinct numbers, so a
        field out of place shows).
        """
        numbers = [_probe(i, code) for i, code in enumerate(self._codes())]
        packed = self.pack(*numbers)
        again = bytes(TYPESTORE.serialize_cdr(decode(self.msgtype, packed), self.msgtype, little_endian=True))
        if again != packed or self.unpack(packed) != numbers:
            raise AssertionError(f"wire.Layout of {self.msgtype} disagrees with its definition")

    def _codes(self) -> list[str]:
        """The struct code of each number ("t" for a time)."""
        codes: list[str] = []
        for entry in self._fmt:
            if entry.endswith(("s", "x")):
                continue
            if entry == "iI":
                codes.append("t")
            else:
                codes.extend(entry[-1] * int(entry[:-1]))
        return codes

    def pack(self, *numbers: Any) -> bytes:
        """The message with these numbers (``n_numbers`` of them; a time as int ns)."""
        if len(numbers) != self.n_numbers:
            raise ValueError(f"layout of {self.msgtype} takes {self.n_numbers} numbers, got {len(numbers)}")
        return self._pack(*numbers)

    def unpack(self, data: bytes) -> list[Any] | None:
        """The numbers of ``data`` if it has this layout (little-endian, same strings, lengths), else None."""
        return self._unpack(data)


def _probe(i: int, code: str) -> Any:
    """A distinct value of struct ``code`` for the ``i``-th number ("t": a time [ns])."""
    if code == "t":
        return (1_000 + i) * _NS + i
    if code == "?":
        return i % 2 == 1
    if code in "fd":
        return float(i) + 0.5
    return i + 1
