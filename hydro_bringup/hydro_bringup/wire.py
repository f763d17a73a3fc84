"""The chain's messages as the CDR bytes that cross the middleware, encoded and decoded with ``struct``.

rclpy turns every message into a Python object field by field (a ``JointState`` costs ≈ 80 µs to receive and
≈ 80 µs to build and publish on this machine); the chain moves ten such messages per 2 ms period through
six processes, which alone saturated two cores. The nodes therefore subscribe with ``raw=True`` and publish
``bytes``: this module reads and writes exactly the serialized form rmw_fastrtps uses (XCDR1, the ROS 2
encapsulation header ``00 01 00 00`` = little-endian CDR, fields aligned to their size relative to the start
of the payload), so every other ROS 2 node — typed subscribers, ``ros2 topic echo``, bags — sees ordinary
messages. Big-endian CDR (header ``00 00``) is read too; what is written is always little-endian.

A message layout is a :data:`Schema`, a string of field kinds, one character per field in ``.msg`` order:

====  ==============================================  =====================================
kind  ROS field                                       Python value
====  ==============================================  =====================================
``H`` ``std_msgs/Header``                             two values: stamp [ns] (int), frame_id
``T`` ``builtin_interfaces/Time``                     stamp [ns] (int)
``s`` ``string``                                      str
``S`` ``string[]``                                    tuple of str
``d`` ``float64``                                     float
``D`` ``float64[]``                                   tuple of float
``V`` ``geometry_msgs/Vector3``                       tuple of 3 floats
``?`` ``bool``                                        bool
``B`` ``bool[]``                                      tuple of bool
``U`` ``uint32[]``                                    tuple of int
====  ==============================================  =====================================

:func:`decode` raises :class:`WireError` (a ``ValueError``) with the reason for bytes that do not hold the
layout (truncated, wrong encapsulation, a string without its terminator); the tests check every schema
against rclpy's own serializer and rosbags' in both directions.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any

Schema = str

#: Layouts of the messages the chain moves (hydro_msgs/msg/*.msg and the standard ones the driver speaks).
JOINT_STATE: Schema = "HSDDD"  # sensor_msgs/JointState
WRENCH_STAMPED: Schema = "HVV"  # geometry_msgs/WrenchStamped: force, torque
CLOCK: Schema = "T"  # rosgraph_msgs/Clock
ACTUATOR_STATE: Schema = "HSDDdDD"  # hydro_msgs/ActuatorState
#: hydro_msgs/CartesianReference: position, velocity, acceleration, force
CARTESIAN_REFERENCE: Schema = "HVVVV"
JOINT_SETPOINT: Schema = "HSDDD"  # hydro_msgs/JointSetpoint: name, position, velocity, acceleration
VALVE_COMMAND: Schema = "HSD"  # hydro_msgs/ValveCommand: name, voltage
CONTROLLER_DIAGNOSTICS: Schema = "HsSDDDDBU"  # hydro_msgs/ControllerDiagnostics
#: hydro_msgs/EnvironmentEstimate: estimator, location, stiffness, valid
ENVIRONMENT_ESTIMATE: Schema = "Hsdd?"

_LITTLE = b"\x00\x01\x00\x00"
_NS = 1_000_000_000


class WireError(ValueError):
    """Bytes that do not hold the expected message layout."""


class _Structs:
    """Precompiled ``struct`` formats of one byte order."""

    def __init__(self, order: str) -> None:
        self.u32 = struct.Struct(order + "I")
        self.time = struct.Struct(order + "iI")
        self.f64 = struct.Struct(order + "d")
        self.vec3 = struct.Struct(order + "3d")
        self.order = order
        self._arrays: dict[tuple[str, int], struct.Struct] = {}

    def array(self, code: str, n: int) -> struct.Struct:
        key = (code, n)
        compiled = self._arrays.get(key)
        if compiled is None:
            compiled = self._arrays[key] = struct.Struct(f"{self.order}{n}{code}")
        return compiled


_LE, _BE = _Structs("<"), _Structs(">")


# -- decoding: one reader per field kind, (payload, pos, structs) → (value, next pos) ------------------------
def _read_string(data: bytes, pos: int, s: _Structs) -> tuple[str, int]:
    pos += -pos % 4
    (n,) = s.u32.unpack_from(data, pos)
    pos += 4
    if n == 0:  # strictly CDR sends 1 (the terminator) for "", some writers send 0
        return "", pos
    if n > len(data) - pos or data[pos + n - 1] != 0:
        raise WireError(f"malformed string (length {n}) at payload byte {pos - 4} of {len(data)}")
    try:
        return data[pos : pos + n - 1].decode(), pos + n
    except UnicodeDecodeError as exc:
        raise WireError(f"string at payload byte {pos - 4} is not UTF-8") from exc


def _read_time(data: bytes, pos: int, s: _Structs) -> tuple[int, int]:
    pos += -pos % 4
    sec, nsec = s.time.unpack_from(data, pos)
    return sec * _NS + nsec, pos + 8


def _read_count(data: bytes, pos: int, s: _Structs, width: int, what: str) -> tuple[int, int]:
    """A sequence's length (aligned uint32) → (n, pos after it); WireError if n entries of ``width``
    bytes cannot fit in what is left."""
    pos += -pos % 4
    (n,) = s.u32.unpack_from(data, pos)
    pos += 4
    if width * n > len(data) - pos:
        raise WireError(f"{what} sequence of {n} entries runs past the {len(data)}-byte message")
    return n, pos


def _read_strings(data: bytes, pos: int, s: _Structs) -> tuple[tuple[str, ...], int]:
    n, pos = _read_count(data, pos, s, 1, "string")
    items = []
    for _ in range(n):
        text, pos = _read_string(data, pos, s)
        items.append(text)
    return tuple(items), pos


def _read_f64(data: bytes, pos: int, s: _Structs) -> tuple[float, int]:
    pos += -pos % 8
    return s.f64.unpack_from(data, pos)[0], pos + 8


def _read_f64s(data: bytes, pos: int, s: _Structs) -> tuple[tuple[float, ...], int]:
    n, pos = _read_count(data, pos, s, 8, "float64")
    if n == 0:
        return (), pos
    pos += -pos % 8  # the elements are 8-aligned (a struct.error past the end becomes a WireError)
    return s.array("d", n).unpack_from(data, pos), pos + 8 * n


def _read_u32s(data: bytes, pos: int, s: _Structs) -> tuple[tuple[int, ...], int]:
    n, pos = _read_count(data, pos, s, 4, "uint32")
    return s.array("I", n).unpack_from(data, pos), pos + 4 * n


def _read_bools(data: bytes, pos: int, s: _Structs) -> tuple[tuple[bool, ...], int]:
    n, pos = _read_count(data, pos, s, 1, "bool")
    return tuple(b != 0 for b in data[pos : pos + n]), pos + n


def _read_vec3(data: bytes, pos: int, s: _Structs) -> tuple[tuple[float, float, float], int]:
    pos += -pos % 8
    return s.vec3.unpack_from(data, pos), pos + 24


def _read_bool(data: bytes, pos: int, s: _Structs) -> tuple[bool, int]:
    if pos >= len(data):
        raise WireError("bool past the end of the message")
    return data[pos] != 0, pos + 1


_READERS = {
    "T": _read_time,
    "s": _read_string,
    "S": _read_strings,
    "d": _read_f64,
    "D": _read_f64s,
    "U": _read_u32s,
    "B": _read_bools,
    "V": _read_vec3,
    "?": _read_bool,
}


def _compiled(schema: Schema, table: dict[str, Any], cache: dict[Schema, tuple[Any, ...]]) -> tuple[Any, ...]:
    """The per-field functions of ``schema`` from ``table`` (kind → function), a Header (``H``) being its
    Time and string; cached per schema."""
    functions = cache.get(schema)
    if functions is None:
        unknown = set(schema) - set(table) - {"H"}
        if unknown:
            raise ValueError(f"unknown field kind(s) {sorted(unknown)} in schema {schema!r}")
        functions = cache[schema] = tuple(table[k] for k in schema.replace("H", "Ts"))
    return functions


_COMPILED_READERS: dict[Schema, tuple[Any, ...]] = {}


def decode(schema: Schema, data: bytes) -> tuple[Any, ...]:
    """The field values (as :func:`encode` takes them) of the CDR message ``data`` of layout ``schema``."""
    if len(data) < 4 or data[0] != 0 or data[1] > 1:
        raise WireError(f"not a CDR message (encapsulation header {bytes(data[:4]).hex()})")
    s = _LE if data[1] == 1 else _BE
    payload = bytes(data[4:])  # CDR aligns relative to the payload
    out = []
    pos = 0
    try:
        for read in _compiled(schema, _READERS, _COMPILED_READERS):
            value, pos = read(payload, pos, s)
            out.append(value)
    except struct.error as exc:
        raise WireError(f"message truncated ({len(data)} bytes): {exc}") from exc
    return tuple(out)


# -- encoding: one writer per field kind, (payload, value) appended in place ------------------------------
def _pad(out: bytearray, size: int) -> None:
    pad = -len(out) % size
    if pad:
        out += b"\x00" * pad


def _write_string(out: bytearray, text: str) -> None:
    raw = text.encode()
    _pad(out, 4)
    out += _LE.u32.pack(len(raw) + 1)
    out += raw
    out += b"\x00"


def _write_time(out: bytearray, t_ns: int) -> None:
    _pad(out, 4)
    out += _LE.time.pack(*divmod(int(t_ns), _NS))


def _write_strings(out: bytearray, items: Sequence[str]) -> None:
    _pad(out, 4)
    out += _LE.u32.pack(len(items))
    for text in items:
        _write_string(out, text)


def _write_f64(out: bytearray, value: float) -> None:
    _pad(out, 8)
    out += _LE.f64.pack(value)


def _write_f64s(out: bytearray, items: Sequence[float]) -> None:
    n = len(items)
    _pad(out, 4)
    out += _LE.u32.pack(n)
    if n:
        _pad(out, 8)
        out += _LE.array("d", n).pack(*items)


def _write_u32s(out: bytearray, items: Sequence[int]) -> None:
    _pad(out, 4)
    out += _LE.u32.pack(len(items))
    out += _LE.array("I", len(items)).pack(*items)


def _write_bools(out: bytearray, items: Sequence[bool]) -> None:
    _pad(out, 4)
    out += _LE.u32.pack(len(items))
    out += bytes(1 if b else 0 for b in items)


def _write_vec3(out: bytearray, value: Sequence[float]) -> None:
    _pad(out, 8)
    out += _LE.vec3.pack(*value)


def _write_bool(out: bytearray, value: bool) -> None:
    out += b"\x01" if value else b"\x00"


_WRITERS = {
    "T": _write_time,
    "s": _write_string,
    "S": _write_strings,
    "d": _write_f64,
    "D": _write_f64s,
    "U": _write_u32s,
    "B": _write_bools,
    "V": _write_vec3,
    "?": _write_bool,
}
_COMPILED_WRITERS: dict[Schema, tuple[Any, ...]] = {}


def encode(schema: Schema, values: Sequence[Any]) -> bytes:
    """``values`` (one per field, two for ``H``) as the CDR bytes of a message of layout ``schema``."""
    writers = _compiled(schema, _WRITERS, _COMPILED_WRITERS)
    if len(values) != len(writers):
        raise ValueError(f"schema {schema!r} takes {len(writers)} values, got {len(values)}")
    out = bytearray()
    for write, value in zip(writers, values, strict=True):
        write(out, value)
    return _LITTLE + out


# -- fixed layouts: one struct call for a message whose strings and sequence lengths are known -------------
class Layout:
    """The byte layout of a ``schema`` message whose strings and sequence lengths are those of ``template``.

    The chain's messages always have the same shape (joint names ``joint_1..3``, 3-element arrays, an empty
    frame id), so their numbers sit at fixed offsets: :meth:`pack` writes one with a single ``struct`` call
    and :meth:`unpack` reads one, returning ``None`` (use :func:`decode`) when the bytes have another shape —
    another driver's frame id or joint order, big-endian CDR. Padding is ignored on reading (rclpy leaves it
    uninitialised) and written as zeros.

    Numbers are the template's time, float, bool and uint32 fields flattened in ``.msg`` order, a time as
    one int [ns].
    """

    def __init__(self, schema: Schema, template: Sequence[Any]) -> None:
        writers = _compiled(schema, _WRITERS, _COMPILED_WRITERS)
        if len(template) != len(writers):
            raise ValueError(f"schema {schema!r} takes {len(writers)} values, got {len(template)}")
        kinds = schema.replace("H", "Ts")  # a Header is its Time and its frame_id string
        fmt: list[str] = []
        constants: list[bytes] = []
        args: list[tuple[str, int]] = []  # ("c", index of constant) | ("n", index of number) | ("t", number)
        self._times: list[int] = []  # positions in the unpacked tuple of each time's seconds
        size = 0  # payload bytes so far
        n_numbers = 0
        pending = bytearray()  # constant bytes not yet emitted

        def flush() -> None:
            if pending:
                fmt.append(f"{len(pending)}s")
                args.append(("c", len(constants)))
                constants.append(bytes(pending))
                pending.clear()

        def pad(align: int) -> None:
            nonlocal size
            n = -size % align
            if n:
                flush()
                fmt.append(f"{n}x")
                size += n

        def constant(raw: bytes) -> None:
            nonlocal size
            pending.extend(raw)
            size += len(raw)

        def numbers(code: str, count: int, width: int) -> None:
            nonlocal size, n_numbers
            flush()
            if count:
                fmt.append(f"{count}{code}")
            for _ in range(count):
                args.append(("n", n_numbers))
                n_numbers += 1
            size += count * width

        for kind, value in zip(kinds, template, strict=True):
            if kind == "T":
                pad(4)
                flush()
                fmt.append("iI")
                args.append(("t", n_numbers))
                n_numbers += 1
                size += 8
            elif kind == "s":
                pad(4)
                raw = value.encode()
                constant(_LE.u32.pack(len(raw) + 1) + raw + b"\x00")
            elif kind == "S":
                pad(4)
                constant(_LE.u32.pack(len(value)))
                for text in value:
                    pad(4)
                    raw = text.encode()
                    constant(_LE.u32.pack(len(raw) + 1) + raw + b"\x00")
            elif kind == "d":
                pad(8)
                numbers("d", 1, 8)
            elif kind in "DUB":
                pad(4)
                constant(_LE.u32.pack(len(value)))
                if kind == "D" and len(value):
                    pad(8)
                numbers({"D": "d", "U": "I", "B": "?"}[kind], len(value), {"D": 8, "U": 4, "B": 1}[kind])
            elif kind == "V":
                pad(8)
                numbers("d", 3, 8)
            elif kind == "?":
                numbers("?", 1, 1)
        flush()
        self.schema = schema
        self.n_numbers = n_numbers
        self._struct = struct.Struct("<4s" + "".join(fmt))
        self.size = self._struct.size
        self._constants = tuple(constants)
        # positions in the unpacked tuple (entry 0 is the encapsulation header)
        const_positions: list[int] = []
        number_positions: list[tuple[str, int]] = []
        at = 1
        for what, _index in args:
            if what == "c":
                const_positions.append(at)
                at += 1
            elif what == "t":
                number_positions.append(("t", at))
                at += 2
            else:
                number_positions.append(("n", at))
                at += 1
        self._const_positions = tuple(const_positions)
        self._number_positions = tuple(number_positions)
        self._template_args = args
        self._pack, self._unpack = self._compile()

    def _compile(self) -> tuple[Any, Any]:
        """Straight-line pack/unpack functions for this layout (one struct call each, no per-field loop)."""
        names = [f"n{i}" for i in range(self.n_numbers)]
        args = ["LITTLE"]
        for what, index in self._template_args:
            args.append(
                f"C[{index}]"
                if what == "c"
                else f"*divmod(int(n{index}), NS)"
                if what == "t"
                else f"n{index}"
            )
        checks = " or ".join(f"v[{p}] != C[{i}]" for i, p in enumerate(self._const_positions)) or "False"
        picks = ", ".join(
            f"v[{p}] * NS + v[{p + 1}]" if what == "t" else f"v[{p}]" for what, p in self._number_positions
        )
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
            "C": self._constants,
            "NS": _NS,
            "SIZE": self.size,
        }
        exec(compile(source, f"<wire.Layout {self.schema}>", "exec"), namespace)  # our own generated text
        return namespace["pack"], namespace["unpack"]

    def pack(self, *numbers: Any) -> bytes:
        """The message with these numbers (``n_numbers`` of them; a time as int ns)."""
        if len(numbers) != self.n_numbers:
            raise ValueError(f"layout of {self.schema!r} takes {self.n_numbers} numbers, got {len(numbers)}")
        return self._pack(*numbers)  # type: ignore[no-any-return]

    def unpack(self, data: bytes) -> list[Any] | None:
        """The numbers of ``data`` if it has this layout (little-endian, same strings, lengths), else None."""
        return self._unpack(data)  # type: ignore[no-any-return]
