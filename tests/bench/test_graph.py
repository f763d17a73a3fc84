"""``hydro bench graph`` computes its figures right: on a bag whose receive times are known exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hydro import topics
from hydro.bag import BagWriter, typestore_with
from hydro.base.clock import CONTROL_PERIOD
from hydro.base.timing import read_step_times, steal_model, steal_percent, steal_windows, step_timing
from hydro.bench.graph import (
    DRIVER_STATUS,
    chain_timing,
    driver_timing,
    lockstep_rate,
)

ROOT = Path(__file__).resolve().parents[2]
T = CONTROL_PERIOD
T_NS = 2_000_000


def _bag(tmp_path: Path, samples: list[tuple[int, int]], commands: list[tuple[int, int]]) -> Path:
    """joint_states (stamp k, received at t) and valve_command (stamp k, received at t), times in µs."""
    typestore = typestore_with({"hydro_msgs": ROOT / "hydro_msgs" / "msg"})
    types = typestore.types
    header = types["std_msgs/msg/Header"]
    stamp = types["builtin_interfaces/msg/Time"]
    path = tmp_path / "bag"
    tmp_path.mkdir(parents=True, exist_ok=True)
    writer = BagWriter(path, typestore)
    rows = [(t, "/" + topics.JOINT_STATES, k) for k, t in samples]
    rows += [(t, "/" + topics.VALVE_COMMAND, k) for k, t in commands]
    for t_us, topic, k in sorted(rows):
        h = header(stamp=stamp(sec=0, nanosec=k * T_NS), frame_id="")
        if topic.endswith(topics.JOINT_STATES):
            empty = np.zeros(0)
            msg = types["sensor_msgs/msg/JointState"](
                header=h, name=[], position=empty, velocity=empty, effort=empty
            )
            msgtype = "sensor_msgs/msg/JointState"
        else:
            msg = types["hydro_msgs/msg/ValveCommand"](header=h, name=[], voltage=np.zeros(0))
            msgtype = "hydro_msgs/msg/ValveCommand"
        writer.write(topic, msgtype, 10**9 + t_us * 1000, bytes(typestore.serialize_cdr(msg, msgtype)))
    writer.close()
    return path


def test_lockstep_rate_is_simulated_over_wall_time_between_first_and_last_sample(tmp_path: Path) -> None:
    # 101 samples every 3 ms of wall time (a re-sent sample 0 first: only its first receipt counts)
    samples = [(0, 0), (0, 200_000)] + [(k, 200_000 + 3_000 * k) for k in range(1, 101)]
    rate = lockstep_rate(_bag(tmp_path, samples, []), T)
    # the first period (0 → 203 ms: start-up) is left out: 99 periods of 3 ms for 2 ms simulated each
    assert rate["steady_real_time_factor"] == pytest.approx(2.0 / 3.0, abs=1e-3)
    assert rate["wall_per_period_ms"]["p50"] == pytest.approx(3.0)
    assert rate["wall_per_period_ms"]["max"] == pytest.approx(3.0)
    # a stall in the run shows: sample 50 waited 1 s
    stalled = [(k, t + (1_000_000 if k >= 50 else 0)) for k, t in samples]
    rate = lockstep_rate(_bag(tmp_path / "stalled", stalled, []), T)
    assert rate["wall_per_period_ms"]["max"] == pytest.approx(1003.0)
    assert rate["steady_real_time_factor"] == pytest.approx(0.198 / (0.297 + 1.0), abs=1e-3)


def test_chain_latency_and_missed_periods(tmp_path: Path) -> None:
    # realtime: samples every 2 ms; the command for k arrives 1 ms later, except k = 5 (2.5 ms: after k = 6
    # was out, a missed period) and k = 9 (never)
    samples = [(k, 2_000 * k) for k in range(12)]
    commands = [(k, 2_000 * k + (2_500 if k == 5 else 1_000)) for k in range(12) if k != 9]
    timing = chain_timing(_bag(tmp_path, samples, commands), T)
    assert timing["samples"] == 12 and timing["achieved_rate_hz"] == pytest.approx(500.0)
    assert timing["chain_latency_p50_ms"] == pytest.approx(1.0)
    assert timing["chain_latency_max_ms"] == pytest.approx(2.5)
    assert timing["missed_periods"] == 2  # k = 5 late, k = 9 unanswered
    assert timing["unanswered_samples"] == 1


def test_steal_share() -> None:
    assert steal_percent((100, 1_000), (150, 2_000)) == 5.0
    assert steal_percent((0, 0), (0, 0)) == 0.0


def test_step_timing_counts_a_gap_of_samples_as_that_many_periods() -> None:
    # samples 1, 2, 3 every 2 ms, then sample 6 (a re-sent or unrecorded 4, 5) 9 ms later: 3 ms per period
    timing = step_timing([1, 2, 3, 6], [0, 2_000_000, 4_000_000, 13_000_000], T)
    assert timing["timed_periods"] == 5
    assert timing["steady_real_time_factor"] == pytest.approx(5 * 2.0 / 13.0, abs=1e-3)
    assert timing["wall_per_period_ms"]["max"] == pytest.approx(3.0)
    assert timing["wall_per_period_ms"]["p50"] == pytest.approx(2.0)
    with pytest.raises(ValueError, match="at least 3"):
        step_timing([1, 2], [0, 1], T)
    with pytest.raises(ValueError, match="ascending"):
        step_timing([1, 3, 2], [0, 1, 2], T)


def _stolen_run(steal_by_window: list[float], at_no_steal_ms: float, ms_per_percent: float) -> tuple:
    """A host whose steal is constant within each 0.2 s window (/proc/stat read every 10 ms, 2 CPUs of
    100 jiffies/s) and a graph whose wall time per period grows by exactly ``ms_per_percent`` per % of it."""
    stat, steps, wall = [], [], []
    t_ns, k, steal, total = 0, 1, 0, 0
    for share in steal_by_window:
        per_period_ns = round((at_no_steal_ms + ms_per_percent * share) * 1e6)
        end = t_ns + 200_000_000
        for _ in range(20):
            stat.append((t_ns, steal, total))
            steal, total = steal + round(2 * share / 100), total + 2
            t_ns += 10_000_000
        while (wall[-1] if wall else -per_period_ns) + per_period_ns < end:
            wall.append((wall[-1] + per_period_ns) if wall else 0)
            steps.append(k)
            k += 1
    stat.append((t_ns, steal, total))
    return steps, wall, stat


def test_steal_model_recovers_the_pace_the_host_steal_sets() -> None:
    # 1.0 ms per period at no steal, +0.05 ms per % of steal: below 1x (2 ms) above 20 % steal
    steal = [0.0, 50.0, 100.0, 50.0, 0.0, 100.0]  # whole jiffies: 0, 1, 2 of 2 per 10 ms
    steps, wall, stat = _stolen_run(steal, 1.0, 0.05)
    windows = steal_windows(steps, wall, stat)
    assert [w[0] for w in windows] == steal
    # each window's periods take its pace, to the 1 ns the synthetic times are rounded to
    assert [w[1] for w in windows] == pytest.approx([1.0 + 0.05 * s for s in steal], abs=1e-6)
    model = steal_model(windows, T)
    assert model["wall_per_period_ms_at_no_steal"] == pytest.approx(1.0, abs=1e-3)
    assert model["ms_per_steal_percent"] == pytest.approx(0.05, abs=1e-4)
    assert model["real_time_factor_at_no_steal"] == pytest.approx(2.0, abs=0.01)
    assert model["real_time_below_steal_percent"] == pytest.approx(20.0, abs=0.1)
    assert model["correlation"] == 1.0 and model["steal_percent_range"] == [0.0, 100.0]


def test_steal_model_of_a_host_that_steals_nothing_reports_the_pace_and_no_line() -> None:
    steps, wall, stat = _stolen_run([0.0] * 4, 1.5, 0.05)
    model = steal_model(steal_windows(steps, wall, stat), T)
    assert model["ms_per_steal_percent"] is None
    assert model["wall_per_period_ms"] == pytest.approx(1.5, abs=1e-3)
    with pytest.raises(ValueError, match="at least 3 windows"):
        steal_model(steal_windows(steps, wall, stat)[:2], T)


def test_step_times_file_is_read_and_checked(tmp_path: Path) -> None:
    path = tmp_path / "steps.csv"
    path.write_text("k,monotonic_ns\n1,100\n2,2100\n")
    assert read_step_times(path) == ([1, 2], [100, 2100])
    path.write_text("1,100\n")
    with pytest.raises(ValueError, match="not a driver step-times file"):
        read_step_times(path)


def test_driver_timing_is_read_from_the_drivers_last_diagnostics(tmp_path: Path) -> None:
    typestore = typestore_with({"hydro_msgs": ROOT / "hydro_msgs" / "msg"})
    types = typestore.types
    msgtype = "diagnostic_msgs/msg/DiagnosticArray"

    def array(k: int, values: dict[str, str]) -> bytes:
        header = types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=k * T_NS), frame_id=""
        )
        status = types["diagnostic_msgs/msg/DiagnosticStatus"](
            level=b"\x00"[0], name=DRIVER_STATUS, message="lockstep running", hardware_id="",
            values=[types["diagnostic_msgs/msg/KeyValue"](key=key, value=v) for key, v in values.items()],
        )  # fmt: skip
        return bytes(typestore.serialize_cdr(types[msgtype](header=header, status=[status]), msgtype))

    final = {"t": "0.2000", "steady_real_time_factor": "1.25", "timed_periods": "99"}
    quantiles = (("p50", 1.5), ("p90", 2), ("p99", 3), ("max", 9))
    final.update({f"wall_per_period_ms_{q}": str(v) for q, v in quantiles})
    path = tmp_path / "bag"
    writer = BagWriter(path, typestore)
    writer.write("/" + topics.DIAGNOSTICS, msgtype, 1, array(0, {"t": "0.0000"}))  # while running: none
    writer.write("/" + topics.DIAGNOSTICS, msgtype, 2, array(100, final))
    writer.close()
    timing = driver_timing(path)
    assert timing == {
        "steady_real_time_factor": 1.25,
        "wall_per_period_ms": {"p50": 1.5, "p90": 2.0, "p99": 3.0, "max": 9.0},
        "timed_periods": 99,
    }
    empty = tmp_path / "empty"
    writer = BagWriter(empty, typestore)
    writer.write("/" + topics.DIAGNOSTICS, msgtype, 1, array(0, {"t": "0.0000"}))
    writer.close()
    with pytest.raises(ValueError, match="no step timing"):
        driver_timing(empty)


def test_a_lockstep_bag_with_a_gap_is_found_out(tmp_path: Path) -> None:
    from hydro.graph.run import missing_samples

    samples = [(k, 1_000 * k) for k in range(11)]  # t_0 … t_10 (t_10: the driver's final sample)
    commands = [(k, 1_000 * k + 500) for k in range(10) if k not in (4, 7)]
    bag = _bag(tmp_path, samples, commands)
    assert missing_samples(bag, 10, T) == {"/valve_command": [4, 7]}
    # the answer to the final sample is a shutdown race: not a gap
    complete = _bag(tmp_path / "complete", samples, [(k, 1_000 * k + 500) for k in range(10)])
    assert missing_samples(complete, 10, T) == {}
