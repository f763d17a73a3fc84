"""What recording costs (``hydro bench bag-write``).

:func:`bench_bag_write` times the bag writer against the one it replaced (the ``rosbags`` MCAP writer, which
writes a chunk only per MiB and its index only on close), flat out and at the graph's pace.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer

from hydro.bag import BagWriter, typestore_with
from hydro.base.timing import cpu_times, machine, steal_percent

#: The per-sample topics a lockstep graph records (hydro.graph.run.PER_SAMPLE_TOPICS has ten).
BENCH_TOPICS = 10
JOINT_STATE = "sensor_msgs/msg/JointState"


def _joint_state_cdr() -> bytes:
    """A 3-joint ``JointState`` as the driver sends it (156 bytes of CDR)."""
    typestore = typestore_with({})
    t = typestore.types
    header = t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=1, nanosec=2), frame_id="")
    msg = t[JOINT_STATE](
        header=header, name=["joint_1", "joint_2", "joint_3"], position=np.zeros(3), velocity=np.zeros(3),
        effort=np.zeros(3),
    )  # fmt: skip
    return bytes(typestore.serialize_cdr(msg, JOINT_STATE))


def _write(variant: str, folder: Path, messages: int, pace_hz: float | None) -> dict[str, Any]:
    """One run: ``messages`` over :data:`BENCH_TOPICS` topics, flat out or at ``pace_hz`` messages/s."""
    typestore = typestore_with({})
    raw = _joint_state_cdr()
    names = [f"/topic_{i}" for i in range(BENCH_TOPICS)]
    path = folder / f"{variant}-{time.monotonic_ns()}"
    if variant == "rosbags":  # the writer before: rosbags' MCAP storage
        legacy = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        legacy.open()
        conns = [legacy.add_connection(n, JOINT_STATE, typestore=typestore) for n in names]

        def write(i: int, t_ns: int) -> None:
            legacy.write(conns[i % BENCH_TOPICS], t_ns, raw)

        close: Callable[[], None] = legacy.close
        stats = None
    else:
        writer = BagWriter(path, typestore, fsync=variant == "mcap_flush_fsync")
        for n in names:
            writer.add_topic(n, JOINT_STATE)

        def write(i: int, t_ns: int) -> None:
            writer.write(names[i % BENCH_TOPICS], JOINT_STATE, t_ns, raw)

        close = writer.close
        stats = writer.flush_stats
    batch = (
        50  # paced runs: a batch every 50 / pace_hz s (the recorder takes what its readers hold in bursts)
    )
    wall0, cpu0 = time.perf_counter(), time.process_time()
    for i in range(messages):
        write(i, 1_700_000_000_000_000_000 + i * 100_000)
        if pace_hz is not None and i % batch == batch - 1:
            lag = wall0 + (i + 1) / pace_hz - time.perf_counter()
            if lag > 0:
                time.sleep(lag)
        if stats is not None and i % batch == 0:
            writer.flush_if_due()
    close()
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    result: dict[str, Any] = {
        "wall_s": wall,
        "cpu_s": cpu,
        "bytes": sum(p.stat().st_size for p in path.iterdir()),
    }
    if stats is not None:
        result.update(flushes=stats.flushes, write_ms=[s * 1e3 for s in stats.write_s],
                      fsync_ms=[s * 1e3 for s in stats.fsync_s])  # fmt: skip
    for p in path.iterdir():
        p.unlink()
    path.rmdir()
    return result


def _quantiles(values: list[float]) -> dict[str, float]:
    if not values:
        return {}
    a = np.asarray(values)
    return {q: round(float(np.percentile(a, p)), 3) for q, p in (("p50", 50), ("p99", 99))} | {
        "max": round(float(a.max()), 3)
    }


VARIANTS = ("rosbags", "mcap_flush", "mcap_flush_fsync")


def bench_bag_write(
    messages: int = 50_000, runs: int = 5, pace_hz: float = 5_000.0, pace_s: float = 6.0,
    folder: Path | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Return the messages/s of each writer variant flat out, and the flushes' cost at the graph's pace.

    Flat out: wall and CPU, median of ``runs``, the variants taking turns. At the graph's pace (``pace_hz``
    messages/s for ``pace_s``: ten topics at T = 2 ms): each flush's write to the OS and fsync [ms], the
    share of the time they take, bytes per message.
    """
    folder = Path(tempfile.mkdtemp(prefix="hydro-bench-bag-", dir=folder))
    before = cpu_times()
    flat: dict[str, list[dict[str, Any]]] = {v: [] for v in VARIANTS}
    for _ in range(runs):
        for variant in VARIANTS:
            flat[variant].append(_write(variant, folder, messages, None))
    paced = {v: _write(v, folder, int(pace_hz * pace_s), pace_hz) for v in VARIANTS[1:]}
    steal = steal_percent(before, cpu_times())
    folder.rmdir()
    out: dict[str, Any] = {
        "messages": messages,
        "message_bytes": len(_joint_state_cdr()),
        "topics": BENCH_TOPICS,
    }
    for variant, rows in flat.items():
        out[variant] = {
            "wall_messages_per_s": round(statistics.median(messages / r["wall_s"] for r in rows)),
            "cpu_messages_per_s": round(statistics.median(messages / r["cpu_s"] for r in rows)),
            "runs_wall_messages_per_s": [round(messages / r["wall_s"]) for r in rows],
            "bytes_per_message": round(rows[0]["bytes"] / messages, 1),
        }
    base = out["rosbags"]["cpu_messages_per_s"]
    for variant in VARIANTS[1:]:
        out[variant]["cpu_ratio_to_rosbags"] = round(out[variant]["cpu_messages_per_s"] / base, 3)
        r = paced[variant]
        flushing = sum(r["write_ms"]) + sum(r["fsync_ms"])
        out[variant]["paced"] = {
            "messages_per_s": pace_hz, "seconds": pace_s, "flushes": r["flushes"],
            "flushes_per_s": round(r["flushes"] / r["wall_s"], 2), "write_ms": _quantiles(r["write_ms"]),
            "fsync_ms": _quantiles(r["fsync_ms"]),
            "flush_share_of_time_percent": round(0.1 * flushing / r["wall_s"], 3),
            "cpu_percent": round(100 * r["cpu_s"] / r["wall_s"], 1),
        }  # fmt: skip
    out["machine"] = machine()
    out["cpu_steal_percent"] = round(steal, 1)
    out["note"] = (
        f"flat out: {messages} messages of {out['message_bytes']} bytes over {BENCH_TOPICS} topics per run, "
        f"median of {runs} runs, variants interleaved; rosbags = the writer before (a chunk per MiB, nothing "
        "readable before close); mcap_flush = hydro.bag.BagWriter handing a chunk to the OS every "
        "FLUSH_PERIOD_S; mcap_flush_fsync = the same with fsync (the recorder's default). paced: at the "
        "graph's rate, what each flush costs"
    )
    return out
