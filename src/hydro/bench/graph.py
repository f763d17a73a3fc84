"""``hydro bench graph --json``: how fast and how punctual the node graph is on this machine.

- lockstep: simulated seconds per wall second of the benchmark scenario — one process per node with the
  chain at SCHED_FIFO (the runner's default), the same at normal scheduling, and the controllers composed
  in one process — from launch (start-up included) and while stepping (steady, on the driver's clock);
- realtime: achieved control rate, chain latency (``joint_states`` t_k received → ``valve_command`` t_k
  received, both by the recorder, on one clock) p50/p99/max, and missed periods (commands for t_k that
  arrived after sample t_k+1, so the driver applied a stale command for a period);
- the host's CPU steal (``/proc/stat``): per run, and per lockstep layout a line through the wall time per
  period against the steal of 0.2 s windows — on a shared VM the steal, not the load, sets the pace from one
  minute to the next, so the figure says how fast at no steal and up to which steal the graph keeps 1x.
"""

from __future__ import annotations

import json
import os
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from hydro import topics
from hydro.bag import header_stamp_ns, read_bag_decoded
from hydro.base.clock import sample_stamp_ns
from hydro.base.timing import (
    cpu_times,
    machine,
    read_step_times,
    steal_model,
    steal_percent,
    steal_windows,
    step_timing,
    timing_from_values,
)
from hydro.bench.hostprobe import HostProbes
from hydro.bench.stall_analysis import stall_report
from hydro.graph.compose import REALTIME_PRIORITY
from hydro.graph.run import run_graph
from hydro.scenario.spec import load_scenario, write_copy

#: Name of the driver's own status in its ``diagnostics`` (hydro_sim/driver.py).
DRIVER_STATUS = "hydro_sim: driver"

#: Control period of the realtime run [s]. At T = 2 ms the chain's latency through six Python processes on
#: two cores (p50 ≈ 2 ms) is a whole period; at 5 ms it fits. The benchmark scenario regulates as well at
#: 5 ms in process (1000 N: final 999.97 N, overshoot 43 N, vs 1000.86 N / 45 N at 2 ms; measured).
REALTIME_PERIOD_S = 0.005

#: Window of the steal model [s]: /proc/stat counts in 10 ms jiffies, so a 0.2 s window on two CPUs
#: resolves steal to 2.5 % and still holds ~100 control periods at 1x real time.
STEAL_WINDOW_S = 0.2

#: Lockstep layouts: (controllers composed in one process, realtime_priority of the chain nodes).
LAYOUTS: dict[str, tuple[bool, int]] = {
    "lockstep": (False, REALTIME_PRIORITY),
    "lockstep_normal_scheduling": (False, 0),
    "lockstep_composed": (True, REALTIME_PRIORITY),
}


def chain_timing(bag: Path, period: float) -> dict[str, Any]:
    """Receive times (recorder clock) of joint_states and valve_command per stamp → latency statistics."""
    sample: dict[int, int] = {}
    command: dict[int, int] = {}
    for topic, t_recv, msg in read_bag_decoded(bag, ["/" + topics.JOINT_STATES, "/" + topics.VALVE_COMMAND]):
        stamp = header_stamp_ns(msg.header)
        (sample if topic.endswith(topics.JOINT_STATES) else command).setdefault(stamp, t_recv)
    stamps = sorted(sample)
    if len(stamps) < 3:
        raise ValueError(f"bag {bag} holds only {len(stamps)} samples")
    latency = np.array([command[s] - sample[s] for s in stamps if s in command], dtype=float) * 1e-9
    period_ns = sample_stamp_ns(1, period)
    missed = sum(1 for s in stamps[:-1] if s not in command or command[s] > sample.get(s + period_ns, 2**62))
    wall = (sample[stamps[-1]] - sample[stamps[0]]) * 1e-9
    return {
        "samples": len(stamps),
        "achieved_rate_hz": (len(stamps) - 1) / wall if wall > 0 else float("nan"),
        "target_rate_hz": 1.0 / period,
        "chain_latency_p50_ms": float(np.percentile(latency, 50) * 1e3),
        "chain_latency_p99_ms": float(np.percentile(latency, 99) * 1e3),
        "chain_latency_max_ms": float(latency.max() * 1e3),
        "missed_periods": int(missed),
        "unanswered_samples": int(sum(1 for s in stamps if s not in command)),
    }


def lockstep_rate(bag: Path, period: float) -> dict[str, Any]:
    """Return how fast the running lockstep graph stepped, as the recorder saw it.

    That is simulated time over the wall time between the second and the last sample's ``joint_states``
    (recorder clock), and the wall time per period (p50/p90/p99/max).

    The first period is left to the start-up figure: it carries each node's first sample (bumpless starts,
    first calls into compiled code, the driver's re-sends until everyone answered).
    """
    first: dict[int, int] = {}
    for _topic, t_recv, msg in read_bag_decoded(bag, ["/" + topics.JOINT_STATES]):
        first.setdefault(header_stamp_ns(msg.header), t_recv)
    stamps = sorted(first)[1:]
    if len(stamps) < 3:
        raise ValueError(f"bag {bag} holds only {len(stamps) + 1} samples")
    steps = [round(s / sample_stamp_ns(1, period)) for s in stamps]
    timing = step_timing(steps, [first[s] for s in stamps], period)
    del timing["timed_periods"]
    return timing


def driver_timing(bag: Path) -> dict[str, Any]:
    """Return the step timing the driver reported on ``diagnostics`` when the scenario completed.

    It is on the driver's own clock (what a recorder that falls behind cannot distort), in
    :func:`hydro.base.timing.step_timing`'s form.
    """
    found: dict[str, str] = {}
    for _topic, _t, msg in read_bag_decoded(bag, ["/" + topics.DIAGNOSTICS]):
        for status in msg.status:
            values = {kv.key: kv.value for kv in status.values}
            if status.name == DRIVER_STATUS and "steady_real_time_factor" in values:
                found = values
    if not found:
        raise ValueError(f"bag {bag} holds no step timing from the driver (did the scenario complete?)")
    return timing_from_values(found)


def watchdog_trips(bag: Path) -> int | None:
    """The driver's count of watchdog trips after commands had flowed, from its last ``diagnostics``."""
    trips = None
    for _topic, _t, msg in read_bag_decoded(bag, ["/" + topics.DIAGNOSTICS]):
        for status in msg.status:
            if status.name == "hydro_sim: watchdog":
                values = {kv.key: kv.value for kv in status.values}
                if "trips" in values:
                    trips = int(values["trips"])
    return trips


class StealSampler:
    """Samples of ``/proc/stat``, every ``interval_s`` while the ``with`` block runs.

    Each sample is (monotonic ns, steal, total jiffies).
    """

    def __init__(self, interval_s: float = 0.01) -> None:
        self.interval_s = interval_s
        self.samples: list[tuple[int, int, int]] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="steal-sampler", daemon=True)

    def _run(self) -> None:
        while True:
            self.samples.append((time.monotonic_ns(), *cpu_times()))
            if self._stop.wait(self.interval_s):
                return

    def __enter__(self) -> StealSampler:
        self._thread.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self._stop.set()
        self._thread.join()

    def steal_percent(self) -> float:
        """Return the CPU steal between the first and the last sample [%] (0 with fewer than two)."""
        if len(self.samples) < 2:
            return 0.0
        (_, steal0, total0), (_, steal1, total1) = self.samples[0], self.samples[-1]
        return steal_percent((steal0, total0), (steal1, total1))


def bench_graph(
    scenario: Path,
    realtime_s: float = 60.0,
    lockstep_s: float = 10.0,
    realtime_period: float = REALTIME_PERIOD_S,
    runs: int = 3,
) -> dict[str, Any]:
    """Run the graph in lockstep and in realtime and return the figures of both.

    Lockstep ``runs`` times each, the median run reported with every run's steady factor, and one realtime
    run at ``realtime_period``.
    """
    period = load_scenario(scenario).control_period
    out: dict[str, Any] = {"scenario": str(scenario), "control_period_s": period}
    started = cpu_times()
    with tempfile.TemporaryDirectory(prefix="hydro-bench-") as tmp:
        folder = Path(tmp)
        short = write_copy(scenario, folder, lockstep_s)
        # the layouts take turns, run by run: the host's steal drifts over minutes, a ratio stays fair
        results: dict[str, list[dict[str, Any]]] = {key: [] for key in LAYOUTS}
        windows: dict[str, list[tuple[float, float]]] = {key: [] for key in LAYOUTS}
        for i in range(runs):
            for key, (compose, priority) in LAYOUTS.items():
                times = folder / f"{key}-{i}.steps.csv"
                with StealSampler() as sampler:
                    lock = run_graph(
                        short, "lockstep", bag=folder / f"{key}-{i}", compose=compose,
                        realtime_priority=priority, step_times=times,
                    )  # fmt: skip
                windows[key] += steal_windows(*read_step_times(times), sampler.samples, STEAL_WINDOW_S)
                results[key].append({
                    "simulated_s": lock.simulated_s,
                    "wall_s": round(lock.wall_s, 3),
                    "real_time_factor": round(lock.real_time_factor, 3),
                    **driver_timing(lock.bag),
                    "recorder_steady_real_time_factor":
                        lockstep_rate(lock.bag, period)["steady_real_time_factor"],
                    "processes": len(lock.exit_codes),
                    "realtime_priority": priority,
                    "bag_missing_samples": {t: len(ks) for t, ks in lock.missing.items()},
                    "cpu_steal_percent": sampler.steal_percent(),
                })  # fmt: skip
        for key, layout in results.items():
            layout.sort(key=lambda r: r["steady_real_time_factor"])
            out[key] = {
                **layout[len(layout) // 2],
                "runs_steady_real_time_factor": [r["steady_real_time_factor"] for r in layout],
                "runs_cpu_steal_percent": [r["cpu_steal_percent"] for r in layout],
                "steal_model": steal_model(windows[key], period),
                "note": f"median of {runs} runs; real_time_factor: wall time from launch to the end "
                "(start-up: imports, numba caches, discovery, first sample); steady_real_time_factor and "
                "wall_per_period_ms: second to last sample on the driver's clock "
                "(recorder_steady_real_time_factor: the same on the recorder's receive times); "
                f"steal_model: wall per period against the host's CPU steal in {STEAL_WINDOW_S} s windows "
                "of every run, a least-squares line",
            }
        out["fifo_speedup"] = round(
            out["lockstep"]["steady_real_time_factor"]
            / out["lockstep_normal_scheduling"]["steady_real_time_factor"], 2
        )  # fmt: skip
        out["realtime"] = realtime_run(scenario, realtime_s, realtime_period, folder)
    out["machine"] = machine()
    out["cpu_steal_percent"] = steal_percent(started, cpu_times())
    return out


def realtime_run(scenario: Path, seconds: float, period: float, folder: Path) -> dict[str, Any]:
    """Run the graph once in realtime for ``seconds`` at ``period`` and return its figures.

    Rate and chain latency as the recorder saw them (:func:`chain_timing`), and on the driver's own clock
    the chain's latency, missed periods and stalls
    with what the nodes were doing meanwhile (:func:`hydro.bench.stall_analysis.stall_report`), with the
    host's load and CPU steal over the run, and the moments a CPU ran none of the machine's threads
    (:mod:`hydro.bench.hostprobe`: ``host_probes``, and ``host cpuN`` among the stalls' causes).
    """
    copy = write_copy(scenario, folder, seconds, period)
    chain_times = folder / f"realtime-{seconds:g}s.chain.csv"
    with StealSampler() as sampler, HostProbes(folder) as probes:
        real = run_graph(copy, "realtime", bag=folder / f"realtime-{seconds:g}s", chain_times=chain_times)
    host, host_summary = probes.events()
    return {
        "control_period_s": period,
        "simulated_s": real.simulated_s,
        "watchdog_trips": watchdog_trips(real.bag),
        **chain_timing(real.bag, period),
        "driver_period_ms": driver_timing(real.bag)["wall_per_period_ms"],
        "driver_clock": stall_report(chain_times, real.log_dir, period, host=host, holders=probes.holders),
        "host_probes": host_summary,
        "cpu_steal_percent": sampler.steal_percent(),
        "load_average": round(os.getloadavg()[0], 2),
    }


def main_json(scenario: Path, realtime_s: float, lockstep_s: float, realtime_period: float, runs: int) -> str:
    """Return :func:`bench_graph`'s figures as indented JSON."""
    return json.dumps(bench_graph(scenario, realtime_s, lockstep_s, realtime_period, runs), indent=2)
