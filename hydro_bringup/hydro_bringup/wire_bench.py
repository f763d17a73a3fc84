"""``hydro bench wire``: what one chain message costs to encode and decode, the nodes' codec and others.

This module is the ``wire_bench`` executable :mod:`hydro.bench.wire` starts; it measures the nodes' codec
(``hydro_bringup.wire`` through ``hydro_bringup.messages``) beside rosbags' and rclpy's.

Per message of the chain's most frequent shape, a ``sensor_msgs/JointState`` of three joints (the driver
publishes one per period, three nodes read it):

- ``fast_pack`` / ``fast_unpack``: the fixed-shape layout, core arrays ↔ bytes, as the nodes call it
  (``messages.joint_state_msg`` / ``messages.joint_sample_from``);
- ``general_decode``: the same call on another driver's shape (a frame id, another joint order), which the
  fixed layout hands to the general decoder;
- ``rosbags_serialize`` / ``rosbags_deserialize``: rosbags' CDR of a message object;
- ``rclpy_publish`` / ``rclpy_receive``: what a typed rclpy node spends beside the transport: the message
  object built from arrays and serialized / deserialized and read into arrays.

Each operation runs ``calls`` times per run, the runs interleaved; the median of ``runs`` runs is reported,
per call in µs of wall and of this thread's CPU time, with the machine, its load and the host's CPU steal
meanwhile (``/proc/stat``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from hydro.bag import typestore_with
from hydro.base.timing import cpu_times, machine, steal_percent
from hydro_bringup import messages

MSGTYPE = "sensor_msgs/msg/JointState"
NAMES = ("joint_1", "joint_2", "joint_3")
#: The reference of each ratio: (slower operation, faster one).
RATIOS = {
    "rosbags_deserialize / fast_unpack": ("rosbags_deserialize", "fast_unpack"),
    "rclpy_receive / fast_unpack": ("rclpy_receive", "fast_unpack"),
    "rosbags_serialize / fast_pack": ("rosbags_serialize", "fast_pack"),
    "rclpy_publish / fast_pack": ("rclpy_publish", "fast_pack"),
    "rosbags_deserialize / general_decode": ("rosbags_deserialize", "general_decode"),
}


class _Quiet:
    """Stands in for the node the message helpers warn through (the bench's messages are all valid)."""

    def get_logger(self) -> Any:
        raise AssertionError("the bench's messages must all decode")


def operations() -> dict[str, Callable[[], object]]:
    """The operations timed, each a call without arguments on fixed data."""
    typestore = typestore_with({})
    node: Any = _Quiet()
    t_ns = 12_345 * 2_000_000
    q, qd, effort = np.array([0.1, -0.2, 0.05]), np.array([1e-3, -2e-3, 0.0]), np.array([5.0, 6.0, 7.0])
    data = messages.joint_state_msg(t_ns, q, qd, effort)
    typed = deserialize_message(data, JointState)
    other = JointState(name=["joint_2", "joint_1", "joint_3"], position=list(q), velocity=list(qd))
    other.header.frame_id = "base"
    other_data = serialize_message(other)
    rosbags_msg = typestore.deserialize_cdr(data, MSGTYPE)
    assert messages.joint_sample_from(node, other_data) is not None

    def rclpy_publish() -> bytes:
        msg = JointState(name=list(NAMES), position=q.tolist(), velocity=qd.tolist(), effort=effort.tolist())
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        return serialize_message(msg)

    def rclpy_receive() -> tuple[int, Any, Any]:
        msg = deserialize_message(data, JointState)
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        return stamp, np.array(msg.position), np.array(msg.velocity)

    assert rclpy_publish() == serialize_message(typed)
    return {
        "fast_pack": lambda: messages.joint_state_msg(t_ns, q, qd, effort),
        "fast_unpack": lambda: messages.joint_sample_from(node, data),
        "general_decode": lambda: messages.joint_sample_from(node, other_data),
        "rosbags_serialize": lambda: typestore.serialize_cdr(rosbags_msg, MSGTYPE),
        "rosbags_deserialize": lambda: typestore.deserialize_cdr(data, MSGTYPE),
        "rclpy_publish": rclpy_publish,
        "rclpy_receive": rclpy_receive,
    }


def _time(operation: Callable[[], object], calls: int) -> tuple[float, float]:
    """(wall, CPU) µs per call over ``calls`` calls."""
    wall, cpu = time.perf_counter_ns(), time.thread_time_ns()
    for _ in range(calls):
        operation()
    return (time.perf_counter_ns() - wall) / calls / 1e3, (time.thread_time_ns() - cpu) / calls / 1e3


def bench_wire(runs: int = 7, calls: int = 5_000) -> dict[str, Any]:
    """Time every operation ``calls`` times in each of ``runs`` interleaved runs; return the report."""
    ops = operations()
    for operation in ops.values():  # warm up (first calls compile layouts, fill caches)
        _time(operation, 200)
    samples: dict[str, list[tuple[float, float]]] = {name: [] for name in ops}
    load_before = machine()
    steal_before = cpu_times()
    for _ in range(runs):
        for name, operation in ops.items():
            samples[name].append(_time(operation, calls))
    steal = steal_percent(steal_before, cpu_times())
    per_call = {
        name: {
            "wall_us": round(statistics.median(w for w, _ in values), 3),
            "cpu_us": round(statistics.median(c for _, c in values), 3),
        }
        for name, values in samples.items()
    }
    ratios = {
        label: {
            "wall": round(per_call[slow]["wall_us"] / per_call[fast]["wall_us"], 2),
            "cpu": round(per_call[slow]["cpu_us"] / per_call[fast]["cpu_us"], 2),
        }
        for label, (slow, fast) in RATIOS.items()
    }
    return {
        "message": f"{MSGTYPE}, 3 joints",
        "runs": runs,
        "calls_per_run": calls,
        "per_call": per_call,
        "ratios": ratios,
        "machine_before": load_before,
        "machine_after": machine(),
        "steal_percent": steal,
    }


def main(argv: Sequence[str] | None = None) -> int:
    """``hydro bench wire`` (:mod:`hydro.bench.cli` checks the options): the result as indented JSON."""
    parser = argparse.ArgumentParser(prog="hydro bench wire", description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="runs, interleaved (median reported)")
    parser.add_argument("--calls", type=int, default=5_000, help="calls per operation and run")
    args = parser.parse_args(argv)
    print(json.dumps(bench_wire(args.runs, args.calls), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
