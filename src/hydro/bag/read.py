"""Reading a bag back (:mod:`hydro.bag`).

Its messages as raw CDR or decoded with the definitions it stores, its ``custom_data``, the stamps of
serialized and decoded messages.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader


@dataclass(frozen=True)
class BagMessage:
    """One message of a bag as stored: topic, message type, receive stamp [ns] and raw CDR bytes."""

    topic: str
    msgtype: str
    timestamp_ns: int
    raw: bytes


def read_bag(path: Path, topics: list[str] | None = None) -> Iterator[BagMessage]:
    """Every message of the bag (optionally only ``topics``) in time order, as raw CDR."""
    with Reader(path) as reader:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        for connection, timestamp, raw in reader.messages(connections=connections):
            yield BagMessage(connection.topic, connection.msgtype, timestamp, bytes(raw))


def bag_custom_data(path: Path) -> dict[str, str]:
    """The ``custom_data`` of the bag's ``metadata.yaml`` (scenario, parameters, git commit)."""
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {str(k): str(v) for k, v in (info.get("custom_data") or {}).items()}


def read_bag_decoded(path: Path, topics: list[str] | None = None) -> Iterator[tuple[str, int, Any]]:
    """Yield (topic, timestamp_ns, message) in time order, decoded with the bag's own definitions.

    Decoded with the definitions stored in the bag itself, which is how a third-party reader (Foxglove,
    PlotJuggler, ``ros2 bag``) sees it.
    """
    with AnyReader([path]) as reader:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        for connection, timestamp, raw in reader.messages(connections=connections):
            yield connection.topic, timestamp, reader.deserialize(raw, connection.msgtype)


def header_stamp_ns(header: Any) -> int:
    """A decoded ``std_msgs/Header``'s stamp [ns] (sec, nanosec as stored)."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def raw_stamp_ns(raw: bytes) -> int:
    """Return the stamp [ns] a serialized message starts with (a ``Header``'s, or ``/clock``'s time).

    It is sec, nanosec right after the 4-byte CDR encapsulation, in the byte order it names.
    """
    sec, nanosec = struct.unpack_from("<iI" if raw[1] == 1 else ">iI", raw, 4)
    return int(sec) * 1_000_000_000 + int(nanosec)
