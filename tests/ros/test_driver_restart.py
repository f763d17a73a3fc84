"""The driver restarts, the graph resumes (docs/graph.md, "Driver restart").

The ``driver_restart`` case of ``hydro bench faults`` (hydro_bringup.fault_restart), as the bench runs it: a
realtime benchmark graph at the realtime bench's T = 5 ms, hydro_sim SIGKILLed in regulation and started
again 1 s later. The restarted driver's start gate opens on the readers the graph keeps, every controller
takes its first sample as a new start (hold where the arm is, nothing stored applied) and says so, the valves
apply commands again, and the force rises as a fresh start's — no more than the late-NPI start allows
(hydro.bench.faults.START_MARGIN_N) — with no latched stop, then hunts within the scenario's band.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]


def test_a_restarted_driver_is_a_new_start_and_the_graph_resumes(
    tmp_path: Path, record_property: Callable[[str, object], None]
) -> None:
    """With the re-initialisation disabled (the nodes detect the restart and keep their state), the
    controllers ignore the new driver's stamps until they pass the old ones, then resume from the stored
    integrators and references: no applied command within the deadline (a TimeoutError), or a peak far
    beyond a fresh start's (1435 N in the issue); with the start gate counting the filter's joint states
    (dropped after its first sample), the new driver never starts."""
    from hydro_bringup.fault_restart import driver_restart_case

    from hydro.bench.graph import REALTIME_PERIOD_S
    from hydro.scenario.spec import write_copy

    scenario = write_copy(ROOT / "scenarios" / "benchmark.yaml", tmp_path, 600.0, REALTIME_PERIOD_S)
    case = driver_restart_case(scenario, tmp_path)
    for key in ("peak_force_after_restart_n", "in_process_start_peak_n", "resume_after_restart_s",
                "first_sample_to_first_command_s", "hunting_after_restart_n"):  # fmt: skip
        record_property(key, case[key])
    assert case["stops_latched"] == [], case
    # every controller took the new driver's first sample as a new start, and said why
    assert case["controllers_restarted"] and all(case["controllers_restarted"].values()), case
    bound = case["in_process_start_peak_n"] + case["start_margin_n"]
    assert case["peak_force_after_restart_n"] <= bound, case
    assert case["hunting_after_restart_n"] <= case["hunting_band_n"], case
    assert case["handled"], case
