"""The ``driver_restart`` case of ``hydro bench faults``.

hydro_sim SIGKILLed while the graph regulates and started again :data:`DOWN_S` later (issue 23,
deliverable 3; docs/graph.md, "Driver restart").

The restarted driver is a new start: its clock from t_0 = 0 and the simulated arm at the scenario's start
posture, off the plate. Its start gate opens on the readers the graph keeps; every controller takes its
first sample as a new start (hold where the arm is, nothing stored applied) and says so in its log
("the driver restarted"); the valves apply commands again and the force rises as a fresh start's. Judged
(:data:`hydro.bench.faults.START_MARGIN_N`, the late-NPI test's rule): no stop latched, every controller
restarted, the peak over :data:`hydro.bench.faults.START_S` after the first applied command at most the
in-process start's peak plus the margin, and the hunting once settled within the scenario's band
(:func:`hydro.bench.faults.scenario_band`) or the band the graph hunted in before the kill, whichever is
larger. Reported: time from the restart to the first applied command (wall) and from the new driver's
first sample to it (simulated), the peaks, the bands.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from hydro import topics
from hydro.bench.faults import SETTLE_S, START_MARGIN_N, START_S, scenario_band
from hydro.graph.run import DRIVER_NAME
from hydro.loops.build import run_scenario
from hydro.scenario.spec import load_scenario
from hydro_bringup.fault_cases import FaultGraph
from hydro_bringup.fault_probe import EVENT_S, Probe

#: Wall seconds the driver is down between the kill and the restart (the issue's 1 s).
DOWN_S = 1.0
#: Simulated seconds of regulation after the settling over which the restarted graph's hunting is taken.
BAND_WINDOW_S = 2.0
#: What each controller logs when it takes a new driver's first sample as a new start (hydro_bringup.restart).
RESTART_LOG = "the driver restarted"


def _after(probe: Probe, topic: str, since_ns: int) -> list[tuple[int, Any]]:
    """Return (stamp, value) of ``topic`` heard after monotonic ``since_ns``.

    The new driver's samples only (the old one is dead by then), one per stamp, in stamp order.
    """
    seen: dict[int, Any] = {}
    for stamp, heard, value in list(probe.received[topic]):
        if heard > since_ns:
            seen.setdefault(stamp, value)
    return sorted(seen.items())


def driver_restart_case(scenario: Path, folder: Path) -> dict[str, Any]:
    """SIGKILL the driver of a regulating graph, start it again :data:`DOWN_S` later (module docstring)."""
    wiring = load_scenario(scenario)
    f_r, period = float(wiring.task.force.value), float(wiring.control_period)
    with FaultGraph(scenario, folder, "driver_restart") as g:
        probe = g._probe()
        g.regulating()
        band_before = g.band(2.0, f_r)
        killed_stamp = probe.newest_stamp()
        g.kill(DRIVER_NAME)
        g.graph.processes[DRIVER_NAME].wait(timeout=EVENT_S)
        time.sleep(DOWN_S)  # the fault itself: the driver down this long
        restarted = time.monotonic_ns()
        g.graph.start_node(g.node(DRIVER_NAME))  # the same driver again: t_0 = 0, the arm at its start

        def first_applied() -> tuple[int, int] | None:
            for stamp, heard, u in list(probe.received[topics.ACTUATOR_STATES]):
                if heard > restarted and any(u):
                    return stamp, heard
            return None

        probe.wait(lambda: first_applied() is not None, EVENT_S * 4, "voltages applied after the restart")
        applied = first_applied()
        assert applied is not None
        settled = applied[0] + round(SETTLE_S * 1e9)
        end = settled + round(BAND_WINDOW_S * 1e9)
        probe.wait(lambda: probe.newest_stamp() >= end, EVENT_S * 4, "regulation after the restart")
        said = {
            name: RESTART_LOG in g.graph.log_text(name)
            for name in g.graph.processes
            if name in g.controllers()
        }
        force = _after(probe, topics.WRENCH, restarted)
        latched = [s.reason for _stamp, s in _after(probe, topics.SAFETY_STATE, restarted) if s.latched]
    stamps = np.array([s for s, _ in force], dtype=np.int64)
    f = np.array([v for _, v in force])
    start = (stamps >= applied[0]) & (stamps <= applied[0] + round(START_S * 1e9))
    hunting = (stamps >= settled) & (stamps <= end)
    loop = run_scenario(wiring.with_(duration=START_S))
    peak, loop_peak = float(f[start].max()), float(np.max(loop.f))
    band_after = float(np.max(np.abs(f[hunting] - f_r)))
    band = max(scenario_band(scenario, period), band_before)
    out: dict[str, Any] = {
        "killed_at_s": round(killed_stamp * 1e-9, 3),
        "down_s": DOWN_S,
        "resume_after_restart_s": round((applied[1] - restarted) * 1e-9, 3),  # wall: restart → applied
        "first_sample_to_first_command_s": round((applied[0] - int(stamps[0])) * 1e-9, 3),  # simulated
        "peak_force_after_restart_n": round(peak, 1),
        "in_process_start_peak_n": round(loop_peak, 1),
        "start_margin_n": START_MARGIN_N,
        "hunting_after_restart_n": round(band_after, 1),
        "hunting_band_n": round(band, 1),
        "hunting_band_before_the_kill_n": round(band_before, 1),
        "stops_latched": latched,
        "controllers_restarted": said,
    }
    out["handled"] = bool(
        not latched
        and said
        and all(said.values())
        and peak <= loop_peak + START_MARGIN_N
        and band_after <= band
    )
    return out
