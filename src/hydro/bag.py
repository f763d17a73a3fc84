"""rosbag2 bags (MCAP by default): written with ``mcap``, read with ``rosbags``, no ROS install needed.

Messages are stored as the CDR bytes received from the middleware (``raw=True`` subscriptions), so a bag holds
exactly what crossed the wire. The custom ``hydro_msgs`` definitions are registered from their ``.msg`` files.

A bag survives its recorder (a SIGKILL, a crash, a power cut): :class:`BagWriter` closes the open chunk and
hands it to the operating system every :data:`FLUSH_PERIOD_S` (fsync'd, so a power cut loses no more), the
bag's ``custom_data`` is in the file from its first bytes, and every channel carries its type, offered QoS and
type hash. What a killed recorder leaves is an MCAP file without its summary and no ``metadata.yaml``;
:func:`repair_bag` (``hydro bag repair BAG``) rebuilds both from the file, dropping only the torn last record.

The layout is rosbag2's own (what ``ros2 bag record -s mcap`` writes): profile ``ros2``, one ``ros2msg``
schema per type, ``cdr`` channels with ``offered_qos_profiles`` and ``topic_type_hash`` metadata, a
``rosbag2`` metadata record with the serialized bag information at the end, and ``metadata.yaml`` (version 9)
beside the file. Bags written before by the ``rosbags`` writer read the same.
"""

from __future__ import annotations

import contextlib
import json
import os
import struct
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path
from typing import IO, Any, Literal

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.highlevel import AnyReader
from rosbags.interfaces import Qos
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.metadata import dump_qos_v9, parse_qos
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


@dataclass(frozen=True)
class BagMessage:
    topic: str
    msgtype: str
    timestamp_ns: int
    raw: bytes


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
    """What the periodic flushes cost (for the write benchmark): count, and wall time of the write to the OS
    and of the fsync, each [s]."""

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
        if topic not in self._bag.topics:
            self.add_topic(topic, msgtype)
        self._bag.write(topic, timestamp_ns, raw)
        self.count += 1

    def flush_if_due(self) -> None:
        """Hand what was written to the OS if it has waited :data:`FLUSH_PERIOD_S` (the recorder's timer calls
        this, so the last messages before a quiet spell reach the file too)."""
        self._bag.flush_if_due()

    @property
    def flush_stats(self) -> FlushStats:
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
    _fsync_directory(bag)


def _fsync_directory(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


# --- repair ------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class RepairResult:
    """What :func:`repair_bag` found and did."""

    bag: Path
    file: Path
    #: ``intact`` (complete file and metadata.yaml: nothing done), ``metadata`` (complete file, metadata.yaml
    #: rebuilt) or ``rewritten`` (the file had no summary: rewritten complete, metadata.yaml rebuilt)
    action: str
    messages: int
    topics: dict[str, int]
    start_ns: int
    end_ns: int
    #: bytes at the end of the file that held no complete record (the torn last write), 0 if none
    dropped_bytes: int
    #: the original file, kept under another name when it was rewritten (None: not rewritten, or not kept)
    damaged: Path | None

    @property
    def duration_s(self) -> float:
        return max(0, self.end_ns - self.start_ns) / 1e9 if self.messages else 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "bag": str(self.bag), "file": str(self.file), "action": self.action, "messages": self.messages,
            "topics": self.topics, "duration_s": self.duration_s, "dropped_bytes": self.dropped_bytes,
            "damaged": None if self.damaged is None else str(self.damaged),
        }  # fmt: skip


class _Prefix:
    """A file read only up to ``end`` (the last complete record): what follows is the torn last write."""

    def __init__(self, stream: IO[bytes], end: int) -> None:
        self._stream, self._end = stream, end

    def read(self, size: int = -1) -> bytes:
        left = self._end - self._stream.tell()
        return self._stream.read(left if size < 0 else min(size, left)) if left > 0 else b""


MAGIC = b"\x89MCAP0\r\n"
_OPCODES = range(
    0x01, 0x10
)  # the MCAP record kinds; 0x00 is what a zero-filled (never written) block reads as


def _complete_length(stream: IO[bytes], size: int) -> tuple[int, bool]:
    """Bytes of the file that are whole records (from the magic on), and whether it ends with a footer."""
    stream.seek(0)
    if stream.read(len(MAGIC)) != MAGIC:
        return 0, False
    position = len(MAGIC)
    while position + 9 <= size:
        stream.seek(position)
        opcode, length = struct.unpack("<BQ", stream.read(9))
        if opcode not in _OPCODES or position + 9 + length > size:
            break
        position += 9 + length
        if opcode == 0x02:  # footer: the closing magic follows
            stream.seek(position)
            return position, stream.read(len(MAGIC)) == MAGIC
    return position, False


def repair_bag(path: Path, *, keep_damaged: bool = True) -> RepairResult:
    """Make the MCAP bag ``path`` readable again after its recorder died (or lost its ``metadata.yaml``).

    The file is read record by record up to its last whole record (chunk CRCs checked); a file without its
    summary is rewritten complete (the original kept as ``<file>.damaged`` unless ``keep_damaged`` is False),
    and ``metadata.yaml`` is rebuilt from what the file holds: topics with types, offered QoS and type hashes,
    message counts, start and duration, ``custom_data``. A complete bag with its ``metadata.yaml`` is left as
    it is. Raises ``ValueError`` (one line) for what cannot be repaired.
    """
    if not path.is_dir():
        raise ValueError(f"bag {path}: not a bag directory")
    files = sorted(path.glob("*.mcap"))
    if len(files) != 1:
        found = ", ".join(p.name for p in files) or "none"
        raise ValueError(
            f"bag {path}: expected one .mcap file, found {found} (only MCAP bags can be repaired)"
        )
    file = files[0]
    size = file.stat().st_size
    with file.open("rb") as stream:
        complete_end, complete = _complete_length(stream, size)
        if complete_end == 0:
            raise ValueError(f"bag {path}: {file.name} holds no MCAP data ({size} bytes): nothing to recover")
        if complete and (path / "metadata.yaml").is_file():
            scan = _scan(stream, complete_end, None)
            return _result(path, file, "intact", scan, 0, None)
        if complete:
            scan = _scan(stream, complete_end, None)
            write_metadata_yaml(path, scan.information(file.name))
            return _result(path, file, "metadata", scan, 0, None)
        tmp = file.with_name(file.name + ".repairing")
        with tmp.open("wb") as out:
            writer = McapWriter(out, chunk_size=CHUNK_SIZE, compression=CompressionType.NONE)
            scan = _scan(stream, complete_end, writer)
            information = scan.information(file.name)
            writer.add_metadata(
                ROSBAG2_RECORD, {"serialized_metadata": yaml.safe_dump(information, sort_keys=False)}
            )
            writer.finish()  # type: ignore[no-untyped-call]
            out.flush()
            os.fsync(out.fileno())
    damaged = file.with_name(file.name + DAMAGED_SUFFIX) if keep_damaged else None
    if damaged is not None:
        with contextlib.suppress(FileNotFoundError):
            damaged.unlink()
        os.link(file, damaged)  # the original under a second name first: never a moment without it
    tmp.replace(file)
    _fsync_directory(path)
    write_metadata_yaml(path, information)
    return _result(path, file, "rewritten", scan, size - scan.end, damaged)


@dataclass
class _Scan:
    topics: dict[int, TopicRecord] = field(default_factory=dict)
    custom: dict[str, str] = field(default_factory=dict)
    start_ns: int = 2**63 - 1
    end_ns: int = 0
    end: int = 0  #: bytes of the file taken (up to the end of the last good record)

    def information(self, file_name: str) -> dict[str, Any]:
        return bag_information(file_name, list(self.topics.values()), self.start_ns, self.end_ns, self.custom)


def _scan(stream: IO[bytes], end: int, writer: McapWriter | None) -> _Scan:
    """Every record of the file's first ``end`` bytes, copied to ``writer`` when given (schemas, channels,
    messages, metadata: the summary is the writer's to make). Stops at a chunk whose CRC fails."""
    stream.seek(0)
    reader = StreamReader(_Prefix(stream, end), emit_chunks=True, validate_crcs=True)  # type: ignore[arg-type]
    scan = _Scan(end=end)
    schemas: dict[int, Schema] = {}
    schema_ids: dict[int, int] = {}
    channel_ids: dict[int, int] = {}
    serialized: dict[str, Any] = {}
    if writer is not None:
        writer.start(profile="ros2", library=f"hydro repair (mcap {version('mcap')})")

    def take(record: Any) -> None:
        if isinstance(record, Schema):
            schemas[record.id] = record
            if writer is not None and record.id not in schema_ids:
                schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
        elif isinstance(record, Channel) and record.id not in scan.topics:
            schema = schemas.get(record.schema_id)
            meta = record.metadata
            scan.topics[record.id] = TopicRecord(
                record.topic, schema.name if schema is not None else "",
                parse_qos(meta.get("offered_qos_profiles", "")), meta.get("topic_type_hash", ""),
                record.message_encoding,
            )  # fmt: skip
            if writer is not None:
                channel_ids[record.id] = writer.register_channel(
                    record.topic, record.message_encoding, schema_ids.get(record.schema_id, 0), dict(meta)
                )
        elif isinstance(record, Message):
            topic = scan.topics.get(record.channel_id)
            if topic is None:
                return  # a message of a channel never declared: nothing can read it
            topic.count += 1
            scan.start_ns = min(scan.start_ns, record.log_time)
            scan.end_ns = max(scan.end_ns, record.log_time)
            if writer is not None:
                writer.add_message(
                    channel_ids[record.channel_id], record.log_time, record.data, record.publish_time,
                    record.sequence,
                )  # fmt: skip
        elif isinstance(record, Metadata):
            if record.name == CUSTOM_DATA_RECORD:
                scan.custom.update(record.metadata)
                if writer is not None:
                    writer.add_metadata(record.name, dict(record.metadata))
            elif record.name == ROSBAG2_RECORD:  # a bag closed by a rosbag2 writer: its custom data
                with contextlib.suppress(yaml.YAMLError, AttributeError, TypeError):
                    serialized.update(yaml.safe_load(record.metadata.get("serialized_metadata", "")) or {})
            elif writer is not None:
                writer.add_metadata(record.name, dict(record.metadata))

    position = 0
    try:
        for record in reader.records:
            if isinstance(record, Chunk):
                inner = breakup_chunk(record, validate_crc=True)  # a chunk counts whole or not at all
                for item in inner:
                    take(item)
            elif isinstance(record, Header | Footer | DataEnd):
                continue
            else:
                take(record)
            position = stream.tell()
    except (McapError, ValueError, struct.error):
        scan.end = position  # a chunk that fails its CRC and what follows it are dropped
    if not scan.custom and isinstance(serialized.get("custom_data"), dict):
        scan.custom = {str(k): str(v) for k, v in serialized["custom_data"].items()}
    hashes = {
        t["topic_metadata"]["name"]: t["topic_metadata"].get("type_description_hash", "")
        for t in serialized.get("topics_with_message_count", []) or []
        if isinstance(t, dict) and isinstance(t.get("topic_metadata"), dict)
    }
    for topic in scan.topics.values():
        topic.type_hash = topic.type_hash or hashes.get(topic.topic, "")
    return scan


def _result(
    path: Path, file: Path, action: str, scan: _Scan, dropped: int, damaged: Path | None
) -> RepairResult:
    topics = {t.topic: t.count for t in scan.topics.values()}
    return RepairResult(
        path, file, action, sum(topics.values()), topics, scan.start_ns, scan.end_ns, dropped, damaged
    )


# --- reading -----------------------------------------------------------------------------------------------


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
