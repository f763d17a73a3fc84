"""rosbag2 bags (MCAP by default) written and read with the ``rosbags`` library, no ROS install needed.

Messages are stored as the CDR bytes received from the middleware (``raw=True`` subscriptions), so a bag holds
exactly what crossed the wire. The custom ``hydro_msgs`` definitions are registered from their ``.msg`` files.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

STORAGE_PLUGINS = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}


def typestore_with(msg_dirs: Mapping[str, Path]) -> Typestore:
    """ROS 2 Jazzy's standard types plus every ``.msg`` in ``msg_dirs`` (package → its ``msg/`` folder)."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for package, folder in msg_dirs.items():
        for path in sorted(Path(folder).glob("*.msg")):
            types.update(get_types_from_msg(path.read_text(), f"{package}/msg/{path.stem}"))
    typestore.register(types)
    return typestore


@dataclass(frozen=True)
class BagMessage:
    topic: str
    msgtype: str
    timestamp_ns: int
    raw: bytes


class BagWriter:
    """Append raw CDR messages to a new rosbag2 bag; topics are added on first use."""

    def __init__(
        self,
        path: Path,
        typestore: Typestore,
        *,
        storage: str = "mcap",
        custom_data: Mapping[str, str] | None = None,
    ) -> None:
        if storage not in STORAGE_PLUGINS:
            raise ValueError(f"storage must be one of {sorted(STORAGE_PLUGINS)}, got {storage!r}")
        if path.exists():
            raise ValueError(f"bag path {path} exists already; refusing to overwrite a recording")
        self._typestore = typestore
        self._writer = Writer(path, version=9, storage_plugin=STORAGE_PLUGINS[storage])
        self._writer.open()
        for key, value in (custom_data or {}).items():
            self._writer.set_custom_data(key, value)
        self._connections: dict[str, Any] = {}
        self.path = path
        self.count = 0

    def topics(self) -> dict[str, str]:
        return {topic: conn.msgtype for topic, conn in self._connections.items()}

    def add_topic(self, topic: str, msgtype: str) -> None:
        if topic in self._connections:
            return
        if msgtype not in self._typestore.fielddefs:
            raise ValueError(f"topic {topic}: message type {msgtype} is unknown to the bag's typestore")
        self._connections[topic] = self._writer.add_connection(topic, msgtype, typestore=self._typestore)

    def write(self, topic: str, msgtype: str, timestamp_ns: int, raw: bytes) -> None:
        self.add_topic(topic, msgtype)
        self._writer.write(self._connections[topic], timestamp_ns, raw)
        self.count += 1

    def close(self) -> None:
        """Finish the file and write ``metadata.yaml``: the bag is readable from here on."""
        self._writer.close()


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
    """(topic, timestamp_ns, message) in time order, decoded with the definitions stored in the bag itself,
    which is how a third-party reader (Foxglove, PlotJuggler, ``ros2 bag``) sees it."""
    with AnyReader([path]) as reader:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        for connection, timestamp, raw in reader.messages(connections=connections):
            yield connection.topic, timestamp, reader.deserialize(raw, connection.msgtype)


def header_stamp_ns(header: Any) -> int:
    """A decoded ``std_msgs/Header``'s stamp [ns] (sec, nanosec as stored)."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def raw_stamp_ns(raw: bytes) -> int:
    """The stamp [ns] a serialized message starts with (a ``Header``'s, or ``/clock``'s time): sec, nanosec
    right after the 4-byte CDR encapsulation, in the byte order it names."""
    sec, nanosec = struct.unpack_from("<iI" if raw[1] == 1 else ">iI", raw, 4)
    return int(sec) * 1_000_000_000 + int(nanosec)


def metadata_json(payload: Mapping[str, Any]) -> str:
    return json.dumps(payload, sort_keys=True, default=str)
