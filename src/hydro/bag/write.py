"""Writing a rosbag2 bag (MCAP by default, with ``mcap``): :class:`BagWriter`.

Also the bag information (``metadata.yaml``) a bag carries, which :mod:`hydro.bag.repair` rebuilds from
the file (the format: :mod:`hydro.bag`).
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path
from typing import IO, Any, Literal

import yaml
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.interfaces import Qos
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.metadata import dump_qos_v9
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

STORAGE_PLUGINS = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}

#: Longest a written message waits in the writer's memory before it goes to the operating system [s]: what a
#: SIGKILLed recorder can lose of what it wrote (it flushes when a message comes that late, and on its timer).
FLUSH_PERIOD_S = 0.5
#: A chunk is closed when it holds this much, or at the flush period, whichever comes first [bytes].
CHUNK_SIZE = 1 << 20
#: Name of the MCAP metadata record holding the bag's ``custom_data``, written when the bag opens (rosbag2's
#: own ``rosbag2`` record comes only with the summary, which a killed recorder never writes).
CUSTOM_DATA_RECORD = "custom_data"
#: rosbag2's metadata record (written on close): the bag information as YAML under ``serialized_metadata``.
ROSBAG2_RECORD = "rosbag2"
METADATA_VERSION: Literal[9] = 9
DAMAGED_SUFFIX = ".damaged"


def typestore_with(msg_dirs: Mapping[str, Path]) -> Typestore:
    """ROS 2 Jazzy's standard types plus every ``.msg`` in ``msg_dirs`` (package → its ``msg/`` folder)."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for package, folder in msg_dirs.items():
        for path in sorted(Path(folder).glob("*.msg")):
            types.update(get_types_from_msg(path.read_text(), f"{package}/msg/{path.stem}"))
    typestore.register(types)
    return typestore


@dataclass
class TopicRecord:
    """One topic of a bag as ``metadata.yaml`` lists it."""

    topic: str
    msgtype: str
    offered_qos: list[Qos] = field(default_factory=list)
    type_hash: str = ""
    serialization_format: str = "cdr"
    count: int = 0


@dataclass
class FlushStats:
    """What the periodic flushes cost (for the write benchmark).

    Their count, and the wall time of the write to the OS and of the fsync, each [s].
    """

    flushes: int = 0
    write_s: list[float] = field(default_factory=list)
    fsync_s: list[float] = field(default_factory=list)


class BagWriter:
    """Append raw CDR messages to a new rosbag2 bag; topics are added on first use.

    MCAP (the default) goes through :class:`_McapBag`, which a killed recorder cannot take along (see the
    module's docstring); ``sqlite3`` through the ``rosbags`` writer (readable only once closed).
    """

    def __init__(
        self,
        path: Path,
        typestore: Typestore,
        *,
        storage: str = "mcap",
        custom_data: Mapping[str, str] | None = None,
        flush_period: float = FLUSH_PERIOD_S,
        fsync: bool = True,
    ) -> None:
        if storage not in STORAGE_PLUGINS:
            raise ValueError(f"storage must be one of {sorted(STORAGE_PLUGINS)}, got {storage!r}")
        if path.exists():
            raise ValueError(f"bag path {path} exists already; refusing to overwrite a recording")
        if not flush_period > 0.0:
            raise ValueError(f"flush_period must be > 0 s, got {flush_period}")
        self._typestore = typestore
        custom = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._bag: _McapBag | _RosbagsBag = (
            _McapBag(path, custom, flush_period, fsync) if storage == "mcap" else _RosbagsBag(path, custom)
        )
        self.path = path
        self.count = 0

    def topics(self) -> dict[str, str]:
        """Return topic → message type of every topic added so far."""
        return {topic: record.msgtype for topic, record in self._bag.topics.items()}

    def add_topic(self, topic: str, msgtype: str, offered_qos: Sequence[Qos] = ()) -> None:
        """Register ``topic`` (no-op when known) with the QoS its publishers offer (stored for playback)."""
        if topic in self._bag.topics:
            return
        if msgtype not in self._typestore.fielddefs:
            raise ValueError(f"topic {topic}: message type {msgtype} is unknown to the bag's typestore")
        msgdef, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)
        record = TopicRecord(topic, msgtype, list(offered_qos), self._typestore.hash_rihs01(msgtype))
        self._bag.add(record, msgdef)

    def write(self, topic: str, msgtype: str, timestamp_ns: int, raw: bytes) -> None:
        """Append one raw CDR message stamped ``timestamp_ns`` [ns], adding its topic on first use."""
        if topic not in self._bag.topics:
            self.add_topic(topic, msgtype)
        self._bag.write(topic, timestamp_ns, raw)
        self.count += 1

    def flush_if_due(self) -> None:
        """Hand what was written to the OS if it has waited :data:`FLUSH_PERIOD_S`.

        The recorder's timer calls this, so the last messages before a quiet spell reach the file too.
        """
        self._bag.flush_if_due()

    @property
    def flush_stats(self) -> FlushStats:
        """What the periodic flushes have cost so far."""
        return self._bag.stats

    def close(self) -> None:
        """Finish the file and write ``metadata.yaml``: the bag is readable from here on."""
        self._bag.close()


class _McapBag:
    """rosbag2 MCAP storage that flushes a chunk at least every ``flush_period`` seconds."""

    def __init__(self, path: Path, custom: dict[str, str], flush_period: float, fsync: bool) -> None:
        path.mkdir(mode=0o755, parents=True)
        self.file = path / f"{path.name}.mcap"
        self._stream: IO[bytes] = self.file.open("xb")
        self._mcap = McapWriter(self._stream, chunk_size=CHUNK_SIZE, compression=CompressionType.NONE)
        self._mcap.start(profile="ros2", library=f"hydro (mcap {version('mcap')})")
        self._mcap.add_metadata(CUSTOM_DATA_RECORD, custom)
        self.path, self.custom = path, custom
        self.topics: dict[str, TopicRecord] = {}
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._period, self._fsync = flush_period, fsync
        self._pending = False
        self.stats = FlushStats()
        self.start_ns, self.end_ns = 2**63 - 1, 0
        self._flush()  # the header and custom_data are on disk before the first message
        self._due = time.monotonic() + flush_period

    def add(self, record: TopicRecord, msgdef: str) -> None:
        if record.msgtype not in self._schemas:
            encoding = "ros2idl" if msgdef.startswith("=" * 80 + "\nIDL: ") else "ros2msg"
            self._schemas[record.msgtype] = self._mcap.register_schema(
                record.msgtype, encoding, msgdef.encode()
            )
        self._channels[record.topic] = self._mcap.register_channel(
            record.topic, record.serialization_format, self._schemas[record.msgtype], channel_metadata(record)
        )
        self.topics[record.topic] = record

    def write(self, topic: str, timestamp_ns: int, raw: bytes) -> None:
        self._mcap.add_message(self._channels[topic], timestamp_ns, raw, timestamp_ns)
        self.topics[topic].count += 1
        self.start_ns = min(self.start_ns, timestamp_ns)
        self.end_ns = max(self.end_ns, timestamp_ns)
        self._pending = True
        if time.monotonic() >= self._due:
            self._flush()

    def flush_if_due(self) -> None:
        if self._pending and time.monotonic() >= self._due:
            self._flush()

    def _flush(self) -> None:
        started = time.perf_counter()
        self._mcap.flush()  # type: ignore[no-untyped-call]  # closes the chunk in progress, writes it out
        written = time.perf_counter()
        if self._fsync:
            os.fsync(self._stream.fileno())
        done = time.perf_counter()
        self.stats.flushes += 1
        self.stats.write_s.append(written - started)
        self.stats.fsync_s.append(done - written)
        self._pending = False
        self._due = time.monotonic() + self._period

    def close(self) -> None:
        information = bag_information(
            self.file.name, list(self.topics.values()), self.start_ns, self.end_ns, self.custom
        )
        self._mcap.add_metadata(
            ROSBAG2_RECORD, {"serialized_metadata": yaml.safe_dump(information, sort_keys=False)}
        )
        self._mcap.finish()  # type: ignore[no-untyped-call]
        self._stream.flush()
        os.fsync(self._stream.fileno())
        self._stream.close()
        write_metadata_yaml(self.path, information)


class _RosbagsBag:
    """sqlite3 storage through the ``rosbags`` writer."""

    def __init__(self, path: Path, custom: dict[str, str]) -> None:
        self._writer = Writer(path, version=METADATA_VERSION, storage_plugin=StoragePlugin.SQLITE3)
        self._writer.open()
        for key, value in custom.items():
            self._writer.set_custom_data(key, value)
        self.topics: dict[str, TopicRecord] = {}
        self._connections: dict[str, Any] = {}
        self.stats = FlushStats()

    def add(self, record: TopicRecord, msgdef: str) -> None:
        self._connections[record.topic] = self._writer.add_connection(
            record.topic, record.msgtype, msgdef=msgdef, rihs01=record.type_hash,
            offered_qos_profiles=record.offered_qos,
        )  # fmt: skip
        self.topics[record.topic] = record

    def write(self, topic: str, timestamp_ns: int, raw: bytes) -> None:
        self._writer.write(self._connections[topic], timestamp_ns, raw)
        self.topics[topic].count += 1

    def flush_if_due(self) -> None:
        pass

    def close(self) -> None:
        self._writer.close()


def qos_yaml(profiles: Sequence[Qos]) -> str:
    """Offered QoS profiles as rosbag2 (metadata version 9) stores them in a channel's metadata."""
    return yaml.safe_dump(dump_qos_v9(list(profiles)), sort_keys=False).strip()


def channel_metadata(record: TopicRecord) -> dict[str, str]:
    """Return the metadata rosbag2 stores on a topic's channel: offered QoS profiles and type hash."""
    return {"offered_qos_profiles": qos_yaml(record.offered_qos), "topic_type_hash": record.type_hash}


def bag_information(
    file_name: str, topics: Sequence[TopicRecord], start_ns: int, end_ns: int, custom: Mapping[str, str]
) -> dict[str, Any]:
    """``rosbag2_bagfile_information`` of a one-file MCAP bag (what ``metadata.yaml`` holds)."""
    count = sum(t.count for t in topics)
    duration = max(0, end_ns - start_ns) if count else 0
    start = start_ns if count else 2**63 - 1
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.topic,
                    "type": t.msgtype,
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": dump_qos_v9(t.offered_qos),
                    "type_description_hash": t.type_hash,
                },
                "message_count": t.count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [
            {
                "path": file_name,
                "starting_time": {"nanoseconds_since_epoch": start},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        "custom_data": dict(custom) or None,
        "ros_distro": "jazzy",
    }


def write_metadata_yaml(bag: Path, information: Mapping[str, Any]) -> None:
    """``metadata.yaml`` written whole or not at all (temporary file, fsync, rename)."""
    target = bag / "metadata.yaml"
    tmp = target.with_suffix(".yaml.tmp")
    with tmp.open("w", encoding="utf-8") as out:
        yaml.safe_dump({"rosbag2_bagfile_information": dict(information)}, out, sort_keys=False)
        out.flush()
        os.fsync(out.fileno())
    tmp.replace(target)
    fsync_directory(bag)


def fsync_directory(folder: Path) -> None:
    """Fsync ``folder`` itself, so the names of the files in it survive a power cut."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def metadata_json(payload: Mapping[str, Any]) -> str:
    """Return ``payload`` as JSON with sorted keys (values JSON cannot hold as their ``str``)."""
    return json.dumps(payload, sort_keys=True, default=str)
