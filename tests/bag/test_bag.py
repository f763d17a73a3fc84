"""Bags survive their writer: what was flushed is on disk, ``repair_bag`` makes any cut of the file whole
again, and every bag (new, repaired, or written by the ``rosbags`` writer before) reads back identically with
hydro's reader (rosbags) and Foxglove's independent ``mcap`` / ``mcap-ros2-support`` reader."""

from __future__ import annotations

import itertools
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.errors import ReaderError

from hydro.bag import (
    DAMAGED_SUFFIX,
    FLUSH_PERIOD_S,
    BagWriter,
    bag_custom_data,
    raw_stamp_ns,
    read_bag,
    repair_bag,
    typestore_with,
)
from hydro.cli import main

ROOT = Path(__file__).resolve().parents[2]
TYPESTORE = typestore_with({"hydro_msgs": ROOT / "hydro_msgs" / "msg"})
T = TYPESTORE.types
JOINT, VALVE = "sensor_msgs/msg/JointState", "hydro_msgs/msg/ValveCommand"
T0 = 1_700_000_000_000_000_000
CUSTOM = {"scenario": "duration: 1.0\n", "git_commit": "abc"}
INFINITE = QosTime(2147483647, 4294967295)
OFFERED = Qos(
    QosHistory.UNKNOWN, 0, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, INFINITE, INFINITE,
    QosLiveliness.AUTOMATIC, INFINITE, False,
)  # fmt: skip


def _header(k: int) -> object:
    sec, nanosec = divmod(k * 2_000_000, 1_000_000_000)
    return T["std_msgs/msg/Header"](
        stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=""
    )


def joint_cdr(k: int) -> bytes:
    msg = T[JOINT](
        header=_header(k), name=["joint_1", "joint_2", "joint_3"], position=np.full(3, 0.001 * k),
        velocity=np.zeros(3), effort=np.zeros(3),
    )  # fmt: skip
    return bytes(TYPESTORE.serialize_cdr(msg, JOINT))


def valve_cdr(k: int) -> bytes:
    msg = T[VALVE](header=_header(k), name=["joint_1"], voltage=np.array([0.5 * k]))
    return bytes(TYPESTORE.serialize_cdr(msg, VALVE))


def _write(path: Path, samples: int, flush_period: float = FLUSH_PERIOD_S, close: bool = True) -> BagWriter:
    writer = BagWriter(path, TYPESTORE, custom_data=CUSTOM, flush_period=flush_period)
    writer.add_topic("/joint_states", JOINT, [OFFERED])
    for k in range(samples):
        writer.write("/joint_states", JOINT, T0 + 1000 * k, joint_cdr(k))
        writer.write("/valve_command", VALVE, T0 + 1000 * k + 500, valve_cdr(k))
    if close:
        writer.close()
    return writer


def hydro_messages(bag: Path) -> list[tuple[str, int, bytes]]:
    return [(m.topic, m.timestamp_ns, m.raw) for m in read_bag(bag)]


def independent_messages(bag: Path) -> list[tuple[str, int, bytes]]:
    """The bag's messages as Foxglove's ``mcap`` reader sees them (its own index, summary and CRC checks)."""
    (file,) = bag.glob("*.mcap")
    with file.open("rb") as stream:
        reader = make_reader(stream, validate_crcs=True)
        return [
            (c.topic, m.log_time, bytes(m.data)) for _s, c, m in reader.iter_messages(log_time_order=True)
        ]


def test_a_bag_reads_back_identically_with_hydro_and_the_independent_reader(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    _write(bag, 300)
    expected = sorted(
        [("/joint_states", T0 + 1000 * k, joint_cdr(k)) for k in range(300)]
        + [("/valve_command", T0 + 1000 * k + 500, valve_cdr(k)) for k in range(300)],
        key=lambda m: m[1],
    )
    assert hydro_messages(bag) == expected
    assert independent_messages(bag) == expected
    with (bag / "bag.mcap").open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = [(c.topic, msg) for _s, c, _m, msg in reader.iter_decoded_messages(log_time_order=True)]
    assert [list(msg.voltage) for topic, msg in decoded if topic == "/valve_command"] == [
        [0.5 * k] for k in range(300)
    ]
    assert bag_custom_data(bag) == CUSTOM
    with Reader(bag) as reader:
        topics = {c.topic: c for c in reader.connections}
        assert {t: c.msgcount for t, c in topics.items()} == {"/joint_states": 300, "/valve_command": 300}
        assert topics["/joint_states"].ext.offered_qos_profiles == [OFFERED]
        assert topics["/valve_command"].digest == TYPESTORE.hash_rihs01(VALVE)
        assert reader.duration == 1000 * 299 + 500 + 1


def test_what_was_flushed_survives_a_sigkill_of_the_writing_process(tmp_path: Path) -> None:
    """A real process writes one stamped message per millisecond (receive time = the wall clock, as the
    recorder does) and is SIGKILLed at several phases of its flush cycle: the repaired bag holds every message
    up to its newest one, and that one was written at most a flush period (plus the time to the next
    message and the flush itself: 1 s at most, the issue's bound) before the kill."""
    child = f"""
import sys, time
sys.path.insert(0, {str(Path(__file__).parent)!r})
from test_bag import TYPESTORE, JOINT, joint_cdr
from hydro.bag import BagWriter
from pathlib import Path
writer = BagWriter(Path(sys.argv[1]), TYPESTORE)
k = 0
while True:
    writer.write("/joint_states", JOINT, time.time_ns(), joint_cdr(k))
    k += 1
    time.sleep(0.001)
"""
    for i, phase in enumerate((0.05, 0.29, 0.53, 0.77)):
        bag = tmp_path / f"bag{i}"
        proc = subprocess.Popen([sys.executable, "-c", child, str(bag)])
        try:
            deadline = time.monotonic() + 60.0
            while (
                not (bag / f"{bag.name}.mcap").is_file() or (bag / f"{bag.name}.mcap").stat().st_size < 50_000
            ):
                assert time.monotonic() < deadline, "the writer never flushed"
                assert proc.poll() is None, proc.returncode
                time.sleep(0.01)
            time.sleep(phase)  # the kill's moment in the flush cycle (the experiment, not a wait)
            killed_ns = time.time_ns()
            proc.send_signal(signal.SIGKILL)
        finally:
            proc.kill()
            proc.wait()
        assert not (bag / "metadata.yaml").exists()
        result = repair_bag(bag)
        assert result.action == "rewritten"
        messages = hydro_messages(bag)
        assert [raw_stamp_ns(raw) for _t, _ts, raw in messages] == [
            k * 2_000_000 for k in range(len(messages))
        ]
        assert independent_messages(bag) == messages
        lost_s = (killed_ns - messages[-1][1]) / 1e9
        assert 0.0 <= lost_s <= 1.0, (phase, lost_s)


def test_repair_recovers_every_whole_chunk_of_a_file_cut_at_any_point(tmp_path: Path) -> None:
    """The file as a killed writer leaves it, cut anywhere: each cut repairs to exactly the messages of the
    chunks that lie wholly before it, readable by both readers, with custom data and topics intact."""
    source = tmp_path / "source"
    writer = _write(source, 400, flush_period=1e-9, close=False)  # a chunk per message pair
    killed = (source / "source.mcap").read_bytes()  # what is on disk when the writer dies here
    writer.close()
    with (source / "source.mcap").open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    assert len(chunks) >= 400
    ends = [c.chunk_start_offset + c.chunk_length for c in chunks]
    counts = np.cumsum([_chunk_messages(c, summary) for c in chunks])
    everything = hydro_messages(source)
    cuts = sorted(
        {len(killed)} | {e + d for e in ends[::37] for d in (-1, 0, 1)} | {e - 20 for e in ends[5::53]}
    )
    for cut in cuts:
        bag = tmp_path / f"cut{cut}"
        bag.mkdir()
        (bag / f"cut{cut}.mcap").write_bytes(killed[:cut])
        result = repair_bag(bag, keep_damaged=cut % 2 == 0)
        whole = sum(1 for e in ends if e <= cut)
        expected = int(counts[whole - 1]) if whole else 0
        assert result.messages == expected, cut
        messages = hydro_messages(bag)
        assert messages == everything[:expected]
        assert independent_messages(bag) == messages
        assert bag_custom_data(bag) == CUSTOM
        assert (bag / f"cut{cut}.mcap{DAMAGED_SUFFIX}").exists() == (cut % 2 == 0)
        if expected:
            with Reader(bag) as reader:
                qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
            assert qos["/joint_states"] == [OFFERED]


def _chunk_messages(chunk: object, summary: object) -> int:
    """Messages in one chunk, from its message index offsets (the summary's statistics are per file)."""
    offsets = sorted(chunk.message_index_offsets.values())  # type: ignore[attr-defined]
    end = chunk.chunk_start_offset + chunk.chunk_length + chunk.message_index_length  # type: ignore[attr-defined]
    bounds = [*offsets, end]
    return sum((b - a - 15) // 16 for a, b in itertools.pairwise(bounds))


def _flip_in_a_chunk(source: Path, data: bytes, which: float = 0.5) -> tuple[bytes, int, int]:
    """``data`` (the file of ``source``, or what a killed writer left of it) with one byte of the chunk at
    ``which`` of the file's chunks flipped inside its records (not its header: the record still parses,
    its CRC no longer matches); with that chunk's offset and message count."""
    with (source / "source.mcap").open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    chunks = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    chunk = chunks[int(which * (len(chunks) - 1))]
    flipped = bytearray(data)
    flipped[chunk.chunk_start_offset + chunk.chunk_length - 1] ^= 0xFF  # the last byte of its records
    return bytes(flipped), chunk.chunk_start_offset, _chunk_messages(chunk, summary)


def test_a_corrupted_chunk_is_dropped_and_the_chunks_after_it_recovered(tmp_path: Path) -> None:
    """A killed writer's file with a bit flip inside one chunk: that chunk's messages are dropped, every
    other whole chunk's kept, and both readers read the result."""
    source = tmp_path / "source"
    writer = _write(source, 100, flush_period=1e-9, close=False)  # a chunk per message pair
    killed = (source / "source.mcap").read_bytes()
    writer.close()
    data, offset, lost = _flip_in_a_chunk(source, killed)
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "bag.mcap").write_bytes(data)
    result = repair_bag(bag)
    messages = hydro_messages(bag)
    with (source / "source.mcap").open("rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None
    whole = sum(
        _chunk_messages(c, summary)
        for c in summary.chunk_indexes
        if c.chunk_start_offset + c.chunk_length <= len(killed)
    )
    assert result.corrupted_chunks == (offset,) and lost > 0
    assert len(messages) == result.messages == whole - lost
    assert messages == [m for m in hydro_messages(source) if m in messages]  # in order, none invented
    assert independent_messages(bag) == messages


def test_a_flipped_byte_in_a_complete_bag_is_found_and_its_chunk_dropped(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Issue 24: a closed bag with one flipped byte was called intact, and hydro's reader then refused it.
    Repair finds the chunk by its CRC, rewrites the file without it (every other message kept) and says
    so in one line."""
    source = tmp_path / "source"
    _write(source, 100, flush_period=1e-9)
    everything = hydro_messages(source)
    data, offset, lost = _flip_in_a_chunk(source, (source / "source.mcap").read_bytes())
    bag = tmp_path / "bag"
    shutil.copytree(source, bag)
    (bag / "source.mcap").write_bytes(data)
    with pytest.raises(ReaderError, match="checksum"):  # what the issue saw: the reader refuses it
        hydro_messages(bag)
    assert main(["bag", "repair", str(bag)]) == 0
    said = capsys.readouterr().out
    assert f"1 corrupted chunk(s) dropped (CRC; at byte {offset})" in said, said
    messages = hydro_messages(bag)
    assert len(messages) == len(everything) - lost and lost > 0
    assert messages == [m for m in everything if m in messages]
    assert independent_messages(bag) == messages
    assert bag_custom_data(bag) == CUSTOM
    assert repair_bag(bag).action == "intact"  # and now it is


def test_repair_rebuilds_the_metadata_of_a_complete_bag_and_leaves_an_intact_one_alone(
    tmp_path: Path,
) -> None:
    bag = tmp_path / "bag"
    _write(bag, 50)
    original = yaml.safe_load((bag / "metadata.yaml").read_text())
    assert repair_bag(bag).action == "intact"
    (bag / "metadata.yaml").unlink()
    assert repair_bag(bag).action == "metadata"
    assert yaml.safe_load((bag / "metadata.yaml").read_text()) == original
    assert not list(bag.glob(f"*{DAMAGED_SUFFIX}"))


def test_bags_of_the_rosbags_writer_read_as_before_and_repair_too(tmp_path: Path) -> None:
    bag = tmp_path / "old"
    writer = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    writer.set_custom_data("scenario", "x")
    conn = writer.add_connection("/joint_states", JOINT, typestore=TYPESTORE)
    for k in range(20):
        writer.write(conn, T0 + k, joint_cdr(k))
    writer.close()
    expected = [("/joint_states", T0 + k, joint_cdr(k)) for k in range(20)]
    assert hydro_messages(bag) == expected
    (bag / "metadata.yaml").unlink()
    assert repair_bag(bag).action == "metadata"
    assert hydro_messages(bag) == expected and bag_custom_data(bag) == {"scenario": "x"}
    with Reader(bag) as reader:
        assert reader.connections[0].digest == TYPESTORE.hash_rihs01(JOINT)


def test_sqlite3_bags_still_write_and_read(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    writer = BagWriter(bag, TYPESTORE, storage="sqlite3", custom_data=CUSTOM)
    writer.write("/joint_states", JOINT, T0, joint_cdr(0))
    writer.close()
    assert hydro_messages(bag) == [("/joint_states", T0, joint_cdr(0))] and bag_custom_data(bag) == CUSTOM
    with pytest.raises(ValueError, match=r"expected one \.mcap file, found none"):
        repair_bag(bag)


def test_what_cannot_be_repaired_is_refused_in_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "empty.mcap").write_bytes(b"")  # a recorder killed before its first write
    assert main(["bag", "repair", str(empty)]) == 2
    assert capsys.readouterr().err.strip() == (
        f"hydro: error: bag {empty}: empty.mcap holds no MCAP data (0 bytes): nothing to recover"
    )
    assert main(["bag", "repair", str(tmp_path / "missing")]) == 2
    assert "not a bag directory" in capsys.readouterr().err


def test_a_writer_killed_before_any_message_leaves_its_custom_data(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    writer = BagWriter(bag, TYPESTORE, custom_data=CUSTOM)
    shutil.copy(bag / "bag.mcap", tmp_path / "early.mcap")  # on disk right after the open
    writer.close()
    early = tmp_path / "early"
    early.mkdir()
    os.replace(tmp_path / "early.mcap", early / "early.mcap")
    result = repair_bag(early)
    assert result.messages == 0 and bag_custom_data(early) == CUSTOM and hydro_messages(early) == []
    assert main(["bag", "repair", "--json", str(early)]) == 0
