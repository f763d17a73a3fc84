"""Stall analysis of a realtime chain (hydro.base.stalls, hydro.bench.stall_analysis) on hand-made chain times
and node events."""

from __future__ import annotations

import json
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np

from hydro.base.stalls import StallEvent, parse_events, read_chain_times, write_chain_times
from hydro.bench.hostprobe import (
    HOLDER_MIN_NS,
    HostProbes,
    holders_during,
    host_events,
    read_holders,
    sample_holders,
)
from hydro.bench.stall_analysis import Stall, attribute, beyond_host, chain_stalls, stall_report

T = 0.005
MS = 1_000_000


def _chain(n: int, latency_ms: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    k = np.arange(n)
    published = 10_000 * MS + k * 5 * MS
    return k, published, published + round(latency_ms * MS)


def test_a_steady_chain_has_no_stall_and_its_latency_and_gaps_are_the_periods() -> None:
    figures, stalls = chain_stalls(*_chain(1000), T)
    assert stalls == [] and figures["missed_periods"] == 0 and figures["answered"] == 1000
    assert figures["chain_latency_ms"]["max"] == 1.0 and figures["command_gap_ms"]["max"] == 5.0


def test_a_late_answer_is_a_stall_of_its_gap_beyond_the_period_and_misses_periods() -> None:
    k, published, answered = _chain(1000)
    answered[500:560] = -1  # 60 samples unanswered (the first-sample load of a node)
    answered[560] = published[560] + 2 * MS
    figures, stalls = chain_stalls(k, published, answered, T)
    assert len(stalls) == 1 and figures["missed_periods"] == 60
    assert stalls[0].gap_ms == (560 - 499) * 5.0 + 1.0  # from answer 499 to answer 560
    assert figures["longest_stall_ms"] == stalls[0].stall_ms == stalls[0].gap_ms - 5.0


def test_chain_times_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "chain.csv"
    k, published, answered = _chain(10)
    answered[3] = -1
    write_chain_times(path, zip(k.tolist(), published.tolist(), answered.tolist(), strict=True))
    back = read_chain_times(path)
    assert all(np.array_equal(a, b) for a, b in zip(back, (k, published, answered), strict=True))


def test_a_stall_is_attributed_to_the_node_events_that_overlap_it() -> None:
    gc = StallEvent("indirect_adaptive", "gc", 100 * MS, 40.0, "generation 2, 5 objects collected")
    wait = StallEvent("task", "cpu_wait", 300 * MS, 3.0, "runnable but waiting for a CPU")
    line = gc.line()
    assert parse_events("indirect_adaptive", f"[INFO] [1.0] [indirect_adaptive]: {line}") == [gc]
    stall = Stall(90 * MS, 150 * MS, 5.0)
    assert attribute(stall, [gc, wait]).startswith("indirect_adaptive: gc 40.0 ms")
    assert "no node recorded" in attribute(Stall(200 * MS, 250 * MS, 5.0), [gc, wait])


def test_a_stall_during_a_host_gap_is_attributed_to_that_cpu(tmp_path: Path) -> None:
    # a probe's file as hydro.bench.hostprobe writes it: a 14 ms late wake-up on cpu1 with 10 ms of steal
    path = tmp_path / "hostprobe-cpu1.json"
    path.write_text(
        json.dumps({"cpu": 1, "fifo": True, "wakes": 5000, "gaps": [[100 * MS, 14 * MS, 10 * MS]]})
    )
    events, summary = host_events([path])
    assert summary == {
        "cpu1": {"fifo": True, "wakes": 5000, "gaps_over_ms": 2.0, "gaps": 1, "longest_gap_ms": 14.0}
    }
    cause = attribute(Stall(98 * MS, 118 * MS, 5.0), events)
    assert cause.startswith("host cpu1: host 14.0 ms (a SCHED_FIFO 90 probe pinned to cpu1 woke late")
    assert cause.endswith("steal 10 ms around it)")
    assert "no node recorded" in attribute(Stall(200 * MS, 250 * MS, 5.0), events)


def test_the_host_probe_process_records_until_it_is_stopped(tmp_path: Path) -> None:
    with HostProbes(tmp_path) as probes:
        # wait for every probe to pin itself (its last start-up step, after its stop handler) and for the
        # holders' sampler to catch SIGTERM (its handler in place, /proc/PID/status SigCgt): events
        deadline = time.monotonic() + 60.0
        pinned: dict[int, int] = {}
        pinned_sampler = False
        while time.monotonic() < deadline and (len(pinned) < len(probes.files) or not pinned_sampler):
            pinned = {p.pid: _scheduler(p) for p in probes._processes if _pinned(p)}
            pinned_sampler = _catches_sigterm(probes._processes[-1])
            time.sleep(0.01)
    assert len(pinned) == len(probes.files), "the probes did not start within 60 s"
    events, summary = probes.events()
    assert sorted(summary) == [f"cpu{c}" for c in sorted(os.sched_getaffinity(0))]
    for figures in summary.values():
        assert isinstance(figures, dict) and figures["wakes"] >= 1  # a pinned probe has entered its loop
        # it says whether it had real-time scheduling, as the kernel gave it
        assert figures["fifo"] == all(policy == os.SCHED_FIFO for policy in pinned.values())
    assert all(e.kind == "host" and e.node.startswith("host cpu") for e in events)
    holders = probes.holders  # the sampler was stopped after its handler was in place: it wrote its file
    assert holders is not None and pinned_sampler
    data = json.loads(holders.read_text())
    assert data["samples"] and all(end >= start for end, start, _ in data["samples"])


def _pinned(process: subprocess.Popen[bytes]) -> bool:
    try:
        return len(os.sched_getaffinity(process.pid)) == 1
    except OSError:
        return False


def _scheduler(process: subprocess.Popen[bytes]) -> int:
    return os.sched_getscheduler(process.pid)


def _catches_sigterm(process: subprocess.Popen[bytes]) -> bool:
    try:
        status = Path(f"/proc/{process.pid}/status").read_text()
    except OSError:
        return False
    caught = next(int(line.split()[1], 16) for line in status.splitlines() if line.startswith("SigCgt:"))
    return bool(caught >> (15 - 1) & 1)  # SIGTERM is signal 15: bit 14


def test_the_holders_sampler_counts_the_cpu_time_of_a_thread_that_ran(tmp_path: Path) -> None:
    """A thread that burns 300 ms of CPU between the sampler's first reading and its last is counted
    with its whole time (the kernel's schedstat, the same clock as the thread's own CPU time), less at
    most the two partial samples under HOLDER_MIN_NS that are not kept. (It lives on past the last
    reading: a thread that exits between two readings takes its last interval with it.)"""
    out = tmp_path / "holders.json"
    started, done, release = threading.Event(), threading.Event(), threading.Event()
    burned: dict[str, float] = {}

    def burn() -> None:
        started.wait()
        burned["tid"] = threading.get_native_id()
        begin = time.thread_time()
        while time.thread_time() - begin < 0.3:
            pass
        burned["s"] = time.thread_time()
        done.set()
        release.wait(120.0)

    sampler = threading.Thread(
        target=sample_holders, args=(out, lambda: not done.is_set(), 0.05, started.set)
    )
    spinner = threading.Thread(target=burn)
    spinner.start()
    sampler.start()
    sampler.join(120.0)
    release.set()
    spinner.join(120.0)
    assert not sampler.is_alive() and not spinner.is_alive()
    data = json.loads(out.read_text())
    tid = str(burned["tid"])
    counted = sum(gained.get(tid, 0) for _, _, gained in data["samples"]) / 1e9
    assert burned["s"] - 2 * HOLDER_MIN_NS / 1e9 <= counted <= burned["s"] + 0.01
    assert data["names"][tid].startswith(Path(f"/proc/{os.getpid()}/comm").read_text().strip())


def test_a_stall_names_the_threads_that_held_the_cpus_meanwhile(tmp_path: Path) -> None:
    path = tmp_path / "cpu-holders.json"
    samples = [  # three 100 ms samples; the stall at 150-260 ms overlaps the last two
        [100 * MS, 0, {"11": 30 * MS, "12": 5 * MS}],
        [200 * MS, 100 * MS, {"11": 90 * MS, "13": 40 * MS}],
        [300 * MS, 200 * MS, {"11": 80 * MS, "12": 60 * MS}],
    ]
    names = {"11": "driver/dds.recv", "12": "npi_controller", "13": "task"}
    path.write_text(json.dumps({"interval_s": 0.1, "names": names, "samples": samples}))
    said = holders_during(read_holders(path), 150 * MS, 260 * MS)
    assert (
        said
        == "the CPUs ran in the 0.20 s around it: driver/dds.recv 170 ms, npi_controller 60 ms, task 40 ms"
    )
    assert holders_during(read_holders(path), 400 * MS, 500 * MS) == ""
    k, published, answered = _chain(100)
    answered[30:] += 100 * MS  # a 100 ms stall right after the answer to sample 29
    chain = tmp_path / "chain.csv"
    write_chain_times(chain, zip(k.tolist(), published.tolist(), answered.tolist(), strict=True))
    shift = int(answered[29]) - 150 * MS  # put the samples around the stall
    for sample in samples:
        sample[0], sample[1] = int(sample[0]) + shift, int(sample[1]) + shift
    path.write_text(json.dumps({"interval_s": 0.1, "names": names, "samples": samples}))
    (cause,) = (s["cause"] for s in stall_report(chain, tmp_path, T, holders=path)["longest"])
    assert cause.startswith("no node recorded") and cause.endswith("npi_controller 60 ms, task 40 ms")


def test_a_stall_beyond_the_host_is_what_the_host_gap_beside_it_does_not_explain(tmp_path: Path) -> None:
    # three stalls on a 5 ms chain: 11 ms during an 11.7 ms pause of the machine, 12 ms beside a 2.5 ms
    # one, 4 ms with none; the chain's own are 0, 9.5 and 4 ms
    k, published, answered = _chain(1000)
    for at, stall in ((200, 11), (500, 12), (800, 4)):
        answered[at:] += stall * MS
    chain = tmp_path / "chain.csv"
    write_chain_times(chain, zip(k.tolist(), published.tolist(), answered.tolist(), strict=True))
    start = int(answered[199])
    host = [
        StallEvent("host cpu0", "host", start + 2 * MS, 11.7, "paused"),
        StallEvent("host cpu1", "host", int(answered[499]) + 1 * MS, 2.5, "paused"),
    ]
    stalls = sorted(chain_stalls(k, published, answered, T, 0.0)[1], key=lambda s: s.start_ns)
    assert [round(s.stall_ms, 6) for s in stalls] == [11.0, 12.0, 4.0]
    assert [round(beyond_host(s, host), 6) for s in stalls] == [0.0, 9.5, 4.0]
    report = stall_report(chain, tmp_path, T, host=host)
    assert report["stalls"] == 2 and report["longest_stall_ms"] == 12.0
    assert report["stalls_beyond_host"] == 0 and report["longest_stall_beyond_host_ms"] == 9.5
    assert "longest_stall_beyond_host_ms" not in stall_report(chain, tmp_path, T)  # no probes: not known
