"""What a killed recorder loses (``hydro bench recorder-kill``).

:func:`recorder_kill_loss` SIGKILLs the recorder of a running graph at random moments, repairs each bag and
measures what it lost (``hydro bench faults`` reports the same figure).
"""

from __future__ import annotations

import json
import os
import random
import signal
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hydro import topics
from hydro.bag import raw_stamp_ns, read_bag, repair_bag
from hydro.base.paths import SCENARIOS
from hydro.base.timing import cpu_times, machine, steal_percent
from hydro.bench.graph import REALTIME_PERIOD_S
from hydro.graph.compose import graph_for
from hydro.graph.processes import Graph, NodeSpec
from hydro.scenario.spec import load_scenario, write_copy

RECORDER = "recorder"
REFERENCE = "reference_recorder"
#: Wall time the graph runs on after a kill, so the reference recorder holds every sample up to it [s].
AFTER_KILL_S = 1.5


def _started(bag: Path) -> bool:
    """The recorder has flushed messages (its file is past the header and custom data)."""
    files = list(bag.glob("*.mcap")) if bag.is_dir() else []
    return bool(files) and files[0].stat().st_size > 16_384


def kill_once(
    scenario: Path, folder: Path, kill_after_s: float, mode: str = "realtime", startup_timeout: float = 180.0
) -> dict[str, Any]:
    """Run one graph with two recorders, kill one, repair its bag and compare it with the other's.

    ``recorder`` (all topics) is SIGKILLed ``kill_after_s`` after it first flushed messages;
    ``reference_recorder`` (joint_states only) records on and is stopped normally. Then the killed bag is
    repaired and compared with the reference:

    - ``lost_written_s``: kill time − receive time of the newest message the repaired bag holds (what the
      recorder had written and the kill took: at most a flush period plus scheduling);
    - ``lost_published_s``: kill time − the reference's receive time of the first joint_states sample the
      repaired bag lacks (0 if it lacks none received before the kill): that plus whatever the killed
      recorder had not yet taken from the middleware (its lag behind the graph);
    - ``holes``: joint_states samples missing *before* the newest one the bag holds (must be 0).
    """
    bag, reference = folder / "bag", folder / "reference"
    nodes = graph_for(load_scenario(scenario), mode)
    specs = [
        NodeSpec("hydro_bringup", "recorder", RECORDER, {"output": str(bag)}),
        NodeSpec("hydro_bringup", "recorder", REFERENCE,
                 {"output": str(reference), "topics": ["/" + topics.JOINT_STATES]}),
        *nodes,
    ]  # fmt: skip
    graph = Graph(specs, folder / "logs", stop_last=(REFERENCE,))
    with graph:
        deadline = time.monotonic() + startup_timeout
        while not _started(bag):
            if graph.failed() or time.monotonic() > deadline:
                raise RuntimeError(
                    f"the graph did not start recording (logs in {folder / 'logs'}): {graph.failed()}"
                )
            time.sleep(0.05)
        time.sleep(kill_after_s)
        kill_ns = time.time_ns()  # the clock of the bags' receive times
        os.killpg(graph.processes[RECORDER].pid, signal.SIGKILL)
        graph.processes[RECORDER].wait()
        time.sleep(AFTER_KILL_S)
        codes = graph.stop()
    if codes.get(REFERENCE) != 0:
        raise RuntimeError(
            f"the reference recorder exited with {codes.get(REFERENCE)}: {graph.log_text(REFERENCE)[-2000:]}"
        )
    repaired = repair_bag(bag)
    joint = "/" + topics.JOINT_STATES
    newest = 0
    held: set[int] = set()
    for m in read_bag(bag):
        newest = max(newest, m.timestamp_ns)
        if m.topic == joint:
            held.add(raw_stamp_ns(m.raw))
    seen: dict[int, int] = {}
    for m in read_bag(reference, [joint]):
        seen.setdefault(raw_stamp_ns(m.raw), m.timestamp_ns)
    before_kill = sorted((t, s) for s, t in seen.items() if t < kill_ns)
    missing = [(t, s) for t, s in before_kill if s not in held]
    top = max(held, default=-1)
    return {
        "kill_after_s": round(kill_after_s, 3),
        "lost_written_s": round((kill_ns - newest) / 1e9, 3),
        "lost_published_s": round((kill_ns - missing[0][0]) / 1e9, 3) if missing else 0.0,
        "samples_missing_before_kill": len(missing),
        "holes": sum(1 for s in seen if s < top and s not in held),
        "messages_recovered": repaired.messages,
        "repair": repaired.action,
        "dropped_bytes": repaired.dropped_bytes,
    }


def recorder_kill_loss(
    scenario: Path = SCENARIOS / "benchmark.yaml", kills: int = 5, mode: str = "realtime",
    period: float = REALTIME_PERIOD_S, seed: int | None = None, window_s: tuple[float, float] = (1.0, 6.0),
    folder: Path | None = None, progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Return the bag seconds lost on a recorder SIGKILL: median and worst of :func:`kill_once`'s figures.

    ``kills`` graphs, each recorder killed at a moment drawn uniformly from ``window_s`` after it started
    writing. realtime mode at ``period`` (5 ms: what a realtime graph runs at on two cores); lockstep is
    accepted too (there the chain can outrun the niced recorder, so ``lost_published_s`` includes its
    backlog).
    """
    if kills < 1:
        raise ValueError(f"kills must be >= 1, got {kills}")
    rng = random.Random(seed)
    root = Path(tempfile.mkdtemp(prefix="hydro-recorder-kill-", dir=folder))
    duration = 600.0 if mode == "realtime" else 60.0
    runs = []
    before = cpu_times()
    for i in range(kills):
        run_dir = root / f"kill-{i}"
        run_dir.mkdir()
        copy = write_copy(scenario, run_dir, duration, period if mode == "realtime" else None)
        runs.append(kill_once(copy, run_dir, rng.uniform(*window_s), mode))
        if progress:
            progress(f"kill {i + 1}/{kills}: {json.dumps(runs[-1])}")
    steal = steal_percent(before, cpu_times())

    def summary(key: str) -> dict[str, float]:
        values = [r[key] for r in runs]
        return {"median": round(statistics.median(values), 3), "max": round(max(values), 3)}

    return {
        "mode": mode,
        "control_period_s": period if mode == "realtime" else load_scenario(scenario).control_period,
        "kills": kills,
        "lost_written_s": summary("lost_written_s"),
        "lost_published_s": summary("lost_published_s"),
        "holes": sum(r["holes"] for r in runs),
        "runs": runs,
        "folder": str(root),
        "machine": machine(),
        "cpu_steal_percent": round(steal, 1),
        "note": "lost_written_s: kill time - newest message in the repaired bag (what the kill took of what "
        "the recorder had written); lost_published_s: kill time - first joint_states sample a second "
        "recorder got before the kill and the repaired bag lacks (adds the recorder's lag); holes: samples "
        "missing before the bag's newest one",
    }
