"""Repairing a bag whose recorder died (``hydro bag repair BAG``, :mod:`hydro.bag`).

:func:`repair_bag` completes its MCAP file from its last whole record and rebuilds ``metadata.yaml``.
"""

from __future__ import annotations

import contextlib
import os
import struct
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path
from typing import IO, Any

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, DataEnd, Footer, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2.metadata import parse_qos

from hydro.bag.write import (
    CHUNK_SIZE,
    CUSTOM_DATA_RECORD,
    DAMAGED_SUFFIX,
    ROSBAG2_RECORD,
    TopicRecord,
    bag_information,
    fsync_directory,
    write_metadata_yaml,
)


@dataclass(frozen=True)
class RepairResult:
    """What :func:`repair_bag` found and did."""

    bag: Path
    file: Path
    #: ``intact`` (complete file and metadata.yaml: nothing done), ``metadata`` (complete file, metadata.yaml
    #: rebuilt) or ``rewritten`` (the file had no summary, or a chunk failed its CRC: rewritten complete
    #: without it, metadata.yaml rebuilt)
    action: str
    messages: int
    topics: dict[str, int]
    start_ns: int
    end_ns: int
    #: bytes that held no record that parsed (the torn last write), 0 if none; corrupted chunks apart
    dropped_bytes: int
    #: the original file, kept under another name when it was rewritten (None: not rewritten, or not kept)
    damaged: Path | None
    #: byte offsets of the chunks dropped because their CRC failed (or they would not decompress)
    corrupted_chunks: tuple[int, ...] = ()

    @property
    def duration_s(self) -> float:
        """The time from the first to the last message [s] (0 for a bag without messages)."""
        return max(0, self.end_ns - self.start_ns) / 1e9 if self.messages else 0.0

    def as_dict(self) -> dict[str, Any]:
        """Return the result as a plain dict (paths as strings), for JSON or YAML output."""
        return {
            "bag": str(self.bag), "file": str(self.file), "action": self.action, "messages": self.messages,
            "topics": self.topics, "duration_s": self.duration_s, "dropped_bytes": self.dropped_bytes,
            "damaged": None if self.damaged is None else str(self.damaged),
            "corrupted_chunks": list(self.corrupted_chunks),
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

    The file is read record by record up to its last whole record, every chunk's CRC checked; a file without
    its summary, or with a chunk whose CRC fails, is rewritten complete without the corrupted chunks (the
    original kept as ``<file>.damaged`` unless ``keep_damaged`` is False), and ``metadata.yaml`` is rebuilt
    from what the file holds: topics with types, offered QoS and type hashes, message counts, start and
    duration, ``custom_data``. A complete, sound bag with its ``metadata.yaml`` is left as it is. Raises
    ``ValueError`` (one line) for what cannot be repaired.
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
        if complete:
            scan = _scan(stream, complete_end, None)
            if scan.sound and (path / "metadata.yaml").is_file():
                return _result(path, file, "intact", scan, 0, None)
            if scan.sound:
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
    fsync_directory(path)
    write_metadata_yaml(path, information)
    dropped = size - scan.end if not complete else complete_end - scan.end if scan.broken else 0
    return _result(path, file, "rewritten", scan, dropped, damaged)


@dataclass
class _Scan:
    topics: dict[int, TopicRecord] = field(default_factory=dict)
    custom: dict[str, str] = field(default_factory=dict)
    start_ns: int = 2**63 - 1
    end_ns: int = 0
    end: int = 0  #: bytes of the file taken (up to the end of the last good record)
    corrupted: list[int] = field(default_factory=list)  #: offsets of the chunks dropped (CRC)
    broken: bool = False  #: the records stopped parsing before ``end`` (or a CRC of the data section failed)

    @property
    def sound(self) -> bool:
        """Whether every record up to the end parsed and every CRC held."""
        return not self.corrupted and not self.broken

    def information(self, file_name: str) -> dict[str, Any]:
        return bag_information(file_name, list(self.topics.values()), self.start_ns, self.end_ns, self.custom)


def _scan(stream: IO[bytes], end: int, writer: McapWriter | None) -> _Scan:
    """Read every record of the file's first ``end`` bytes, copying it to ``writer`` when given.

    Copied are schemas, channels, messages, metadata: the summary is the writer's to make. A chunk whose CRC
    fails (or that does not decompress) is dropped whole and the records after it are still read; the scan
    stops where the records no longer parse.
    """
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

    position, footer = 0, False
    try:
        for record in reader.records:
            footer = isinstance(record, Footer)
            if isinstance(record, Chunk):
                try:  # a chunk counts whole or not at all
                    inner = list(breakup_chunk(record, validate_crc=True))
                except (McapError, ValueError, struct.error, RuntimeError):
                    scan.corrupted.append(position)
                    inner = []
                for item in inner:
                    take(item)
            elif isinstance(record, Header | Footer | DataEnd):
                continue
            else:
                take(record)
            position = stream.tell()
    except (McapError, ValueError, struct.error) as error:
        # the closing magic lies beyond ``end``, after the footer; the data section's CRC fails after a
        # corrupted chunk, as it must; else what follows the last record that parsed is dropped
        if not (footer or (isinstance(getattr(error, "record", None), DataEnd) and scan.corrupted)):
            scan.end, scan.broken = position, True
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
        path, file, action, sum(topics.values()), topics, scan.start_ns, scan.end_ns, dropped, damaged,
        tuple(scan.corrupted),
    )
