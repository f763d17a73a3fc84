"""Lockstep under load is only slower: a recorder that stops taking holds the chain up instead of losing
samples (the driver waits for every reader's acknowledgements every ``ack_window`` samples)."""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from conftest import Spinner, shutdown_rclpy, wait_until

from hydro.base.timing import read_step_times
from hydro.graph.run import GraphRun, run_graph

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
WINDOW = 200  #: the driver's ack_window in this test [samples]
FREEZE_S = 1.0  #: how long the recorder is stopped: under the 2 s a silent process stays in the graph
STARTUP_S = 120.0


def _pid_of(needle: str) -> int | None:
    """The process whose command line holds ``needle``."""
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                cmdline = Path(f"/proc/{entry}/cmdline").read_bytes().replace(b"\0", b" ").decode()
            except OSError:
                continue
            if needle in cmdline:
                return int(entry)
    return None


def test_a_stopped_recorder_holds_the_lockstep_chain_up_and_the_bag_keeps_every_sample(
    tmp_path: Path,
) -> None:
    import rclpy
    from rclpy.node import Node
    from rosgraph_msgs.msg import Clock

    from hydro import topics

    data = yaml.safe_load((ROOT / "scenarios" / "benchmark.yaml").read_text())
    data["duration"] = 3.0
    path = tmp_path / "benchmark.yaml"
    path.write_text(yaml.safe_dump(data))
    bag, steps_csv = tmp_path / "bag", tmp_path / "steps.csv"
    result: dict[str, Any] = {}

    def run() -> None:
        try:
            result["run"] = run_graph(
                path, "lockstep", bag=bag, step_times=steps_csv, driver_parameters={"ack_window": WINDOW}
            )
        except BaseException as exc:  # reported by the test thread
            result["error"] = exc

    rclpy.init()
    probe = Node("load_probe")
    clock_ns = [-1]

    def on_clock(raw: bytes) -> None:  # builtin_interfaces/Time after the 4-byte CDR header
        clock_ns[0] = int.from_bytes(raw[4:8], "little") * 1_000_000_000 + int.from_bytes(raw[8:12], "little")

    probe.create_subscription(Clock, topics.CLOCK, on_clock, 10, raw=True)
    spinner = Spinner(probe).start()
    closed: list[bool] = []

    def close_probe() -> None:  # before the graph stops (docs/conventions.md, "Probes go before the graph")
        if not closed:
            closed.append(True)
            spinner.stop()
            probe.destroy_node()
            shutdown_rclpy()

    runner = threading.Thread(target=run)
    runner.start()
    try:
        half_a_second = 500_000_000
        started = wait_until(
            lambda: clock_ns[0] >= half_a_second or not runner.is_alive(), STARTUP_S, Spinner.wait
        )
        assert started
        assert runner.is_alive(), result
        recorder = _pid_of(str(tmp_path / "bag.logs" / "params" / "recorder.yaml"))
        assert recorder is not None, "recorder process not found"
        close_probe()  # its work is done; the graph has 2.5 simulated seconds to run, held by the recorder
        os.kill(recorder, signal.SIGSTOP)
        frozen = time.monotonic_ns()
        time.sleep(FREEZE_S)  # the fault injected: a recorder that takes nothing for a second
        thawed = time.monotonic_ns()
        os.kill(recorder, signal.SIGCONT)
    finally:
        close_probe()
        runner.join(timeout=600.0)
    assert "error" not in result, result.get("error")
    graph_run: GraphRun = result["run"]
    assert graph_run.missing == {}  # every sample of every per-sample topic is in the bag
    steps, wall_ns = read_step_times(steps_csv)
    during = np.count_nonzero((np.array(wall_ns) > frozen) & (np.array(wall_ns) < thawed))
    # the driver stepped at most to the next multiple of the window, then waited for the recorder
    assert during <= WINDOW + 1, (during, WINDOW)
    assert steps[-1] == round(data["duration"] / data["control_period"])
