"""``hydro bench live``: does the live view change a realtime graph?

The same realtime run (default 30 s at T = 5 ms) without a live view and with it and two Foxglove clients
subscribed to every topic, interleaved, ``runs`` times each: missed periods and the chain's latency on the
driver's own clock (:func:`hydro.bench.stall_analysis.chain_stalls`), what each client received, the
host's load and CPU steal; the medians per setting (docs/live.md).
"""

from __future__ import annotations

import asyncio
import json
import os
import socket
import struct
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from hydro.base.stalls import read_chain_times
from hydro.base.timing import machine
from hydro.bench.graph import REALTIME_PERIOD_S, StealSampler
from hydro.bench.stall_analysis import chain_stalls
from hydro.graph.run import run_graph
from hydro.scenario.spec import write_copy

#: the settings compared: live clients connected (0: no live view at all)
CLIENTS = (0, 2)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


async def _client(url: str, stop: threading.Event, counts: dict[str, int]) -> None:
    """A Foxglove client: subscribes to every channel advertised, counts the messages until ``stop``."""
    import websockets

    while not stop.is_set():
        try:
            protocols: Any = ["foxglove.sdk.v1"]
            ws = await websockets.connect(url, subprotocols=protocols, max_size=None)
            break
        except OSError:
            await asyncio.sleep(0.1)
    else:
        return
    next_id = 1
    try:
        while not stop.is_set():
            try:
                frame = await asyncio.wait_for(ws.recv(), 0.2)
            except TimeoutError:
                continue
            if isinstance(frame, str):
                message = json.loads(frame)
                if message["op"] == "advertise":
                    wanted = []
                    for channel in message["channels"]:
                        wanted.append({"id": next_id, "channelId": channel["id"]})
                        next_id += 1
                    await ws.send(json.dumps({"op": "subscribe", "subscriptions": wanted}))
            elif frame[0] == 1:
                counts["messages"] = counts.get("messages", 0) + 1
                counts["bytes"] = counts.get("bytes", 0) + len(frame)
                counts["last_log_time_ns"] = struct.unpack_from("<Q", frame, 5)[0]
    except websockets.ConnectionClosed:
        pass
    finally:
        await ws.close()


def live_run(scenario: Path, seconds: float, period: float, folder: Path, clients: int) -> dict[str, Any]:
    """One realtime run with ``clients`` Foxglove clients on its live view (0: no live view)."""
    copy = write_copy(scenario, folder, seconds, period)
    name = f"realtime-{clients}clients-{time.monotonic_ns()}"
    chain_times = folder / f"{name}.chain.csv"
    port = _free_port()
    stop = threading.Event()
    counts: list[dict[str, int]] = [{} for _ in range(clients)]
    threads = [
        threading.Thread(target=asyncio.run, args=(_client(f"ws://127.0.0.1:{port}", stop, c),), daemon=True)
        for c in counts
    ]
    for t in threads:
        t.start()
    load_before = os.getloadavg()[0]
    try:
        with StealSampler() as sampler:
            run = run_graph(
                copy, "realtime", bag=folder / name, chain_times=chain_times,
                live=f"127.0.0.1:{port}" if clients else None,
            )  # fmt: skip
    finally:
        stop.set()
        for t in threads:
            t.join(timeout=30)
    k, published, answered = read_chain_times(chain_times)
    figures, _ = chain_stalls(k, published, answered, period)
    return {
        "clients": clients,
        "missed_periods": figures["missed_periods"],
        "samples": figures["samples"],
        "chain_latency_ms": figures["chain_latency_ms"],
        "longest_stall_ms": figures["longest_stall_ms"],
        "received_per_client": [c.get("messages", 0) for c in counts],
        "wall_s": round(run.wall_s, 1),
        "load_average": round((load_before + os.getloadavg()[0]) / 2.0, 2),
        "cpu_steal_percent": sampler.steal_percent(),
    }


def bench_live(
    scenario: Path, seconds: float = 30.0, period: float = REALTIME_PERIOD_S, runs: int = 3
) -> dict[str, Any]:
    """``runs`` realtime runs per setting of :data:`CLIENTS`, the settings taking turns; medians."""
    folder = Path(tempfile.mkdtemp(prefix="hydro-bench-live-"))
    results: list[dict[str, Any]] = []
    for _ in range(runs):
        for clients in CLIENTS:
            results.append(live_run(scenario, seconds, period, folder, clients))
    summary = {}
    for clients in CLIENTS:
        mine = [r for r in results if r["clients"] == clients]
        summary[f"{clients}_clients"] = {
            "missed_periods_median": float(np.median([r["missed_periods"] for r in mine])),
            "missed_periods": [r["missed_periods"] for r in mine],
            "latency_p99_ms_median": float(
                np.median([r["chain_latency_ms"].get("p99", np.nan) for r in mine])
            ),
            "load_average": [r["load_average"] for r in mine],
            "cpu_steal_percent": [r["cpu_steal_percent"] for r in mine],
        }
    return {"scenario": str(scenario), "seconds": seconds, "control_period_s": period, "runs": runs,
            "machine": machine(), "summary": summary, "results": results, "folder": str(folder)}  # fmt: skip
