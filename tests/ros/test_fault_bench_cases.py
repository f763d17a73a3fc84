"""The cases ``hydro bench faults`` added for issue 23, each on a real realtime graph as the bench runs it
(hydro_bringup.fault_rogues, hydro_bringup.fault_cases.sigstop_case): intruders on the DDS domain — a
second commander, reordered commands, a second node clearing the operator's e-stop, a second set-point
source — and a SIGSTOP of a controller and of the driver, 0.3 s and 5 s.

Each asserts what its protection guarantees, never how fast: a rogue's command is never applied and every
one is counted (``hydro.safety.valves.Commander``), an older command after a newer is never applied
(``hydro.safety.valves.CommandAges``), a second source's false and reset leave the button's stop latched
and the valves closed (``hydro.safety.valves.EStopSources``), a stopped controller's commands missing
close the valves (the driver's watchdog) and a stopped driver's inputs going stale make the NPI command 0 V.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]


def _scenario(folder: Path) -> Path:
    """The benchmark at the bench's realtime period, long enough to run until stopped."""
    from hydro.bench.graph import REALTIME_PERIOD_S
    from hydro.scenario.spec import write_copy

    return write_copy(ROOT / "scenarios" / "benchmark.yaml", folder, 600.0, REALTIME_PERIOD_S)


@pytest.fixture(scope="module")
def intruders(tmp_path_factory: pytest.TempPathFactory) -> dict[str, dict[str, Any]]:
    """The intruder cases but the set-point's, on one regulating graph (as the bench runs them)."""
    from hydro_bringup.fault_rogues import rogue_cases

    folder = tmp_path_factory.mktemp("intruders")
    only = ("rogue_commander", "reordered_commands", "rogue_estop_clear")
    return rogue_cases(_scenario(folder), folder, only)


def test_a_second_commanders_commands_are_refused_counted_and_never_applied(
    intruders: dict[str, dict[str, Any]],
) -> None:
    """Issue 23: a second publisher's correctly stamped commands at ~400 Hz were applied in 92-98 % of the
    samples (+1.5 V on joint 2: 1006 N → 2213 N in 1 s)."""
    case = intruders["rogue_commander"]
    assert "error" not in case, case
    assert case["sent"] > 0 and case["samples_heard"] > 0, case
    assert case["applied_foreign_samples"] == 0, case
    assert case["refused_foreign"] >= case["sent"], case  # reliable: every one arrived and was counted
    assert "rogue_commander" in case["foreign_publishers"], case
    assert "npi_controller" in case["commander"], case
    assert case["handled"], case


def test_a_commanders_older_command_after_a_newer_is_refused_and_never_applied(
    intruders: dict[str, dict[str, Any]],
) -> None:
    """Issue 23: an older command arriving after a newer one was applied (290 of 290 samples)."""
    case = intruders["reordered_commands"]
    assert "error" not in case, case
    assert case["sent_older"] > 0 and case["samples_heard"] > 0, case
    assert case["applied_older_samples"] == 0, case
    # each refused as reordered, or as old with its pair when the loaded probe sent the pair late
    assert case["refused_reordered"] > 0, case
    assert case["refused_reordered"] + case["refused_old"] >= case["sent_older"], case
    assert "npi_controller" in case["commander_after"], case  # the continued NPI took its claim back
    assert case["handled"], case


def test_a_second_node_cannot_clear_the_buttons_estop(intruders: dict[str, dict[str, Any]]) -> None:
    """Issue 23: a second node's false and estop_reset cleared the stop, valves open in 402 of 466 samples
    while the button was still pressed."""
    case = intruders["rogue_estop_clear"]
    assert "error" not in case, case
    assert not case["reset_by_the_rogue"]["accepted"], case
    assert "fault_bench" in case["reset_by_the_rogue"]["reason"], case  # names the asserting button
    assert case["samples_heard_while_pressed"] > 0, case
    assert case["samples_with_valves_open_while_pressed"] == 0, case
    assert case["stop_held_after_the_rogue"], case
    assert case["reset_after_the_button_released"]["accepted"], case
    assert case["handled"], case


def test_a_second_set_point_source_is_not_obeyed(tmp_path: Path) -> None:
    """Issue 23: a rogue task_reference at 2 x f_r pushed the force to 2579 N; only the force limit stopped
    it. Obeyed means the force leaves twice the band the graph hunts in, or a stop latches; the modifier's
    pin refuses and counts every one (without the pin: 2578 N, a force-limit stop).

    The band is the larger of the one it hunted in over the 2 s before and the scenario's own
    (hydro.bench.faults.scenario_band, 59.3 N at 5 ms): the hunting comes in bursts, and with the pin the
    error reached 55.5 and 59.5 N against a 2 s band before of 24.4 and 26.9 N under the stress script's
    busy loops (docs/measurements.md); obeyed, the rogue's 2 x f_r is a 1000 N error.
    """
    from hydro_bringup.fault_rogues import rogue_cases

    from hydro.bench.faults import scenario_band
    from hydro.bench.graph import REALTIME_PERIOD_S

    scenario = _scenario(tmp_path)
    case = rogue_cases(scenario, tmp_path, ("rogue_setpoint",))["rogue_setpoint"]
    assert "error" not in case, case
    assert case["sent"] > 0, case
    assert not case["stop_latched"], case
    band = max(case["hunting_band_before_n"], scenario_band(scenario, REALTIME_PERIOD_S))
    assert case["max_force_error_n"] <= 2.0 * band, (band, case)
    assert sum(case["refused_foreign_by_status"].values()) > 0, case


@pytest.mark.parametrize("node", ["npi_controller", "hydro_sim"])
def test_a_stopped_node_is_handled_as_a_killed_one_and_the_graph_commands_again(
    node: str, tmp_path: Path
) -> None:
    """SIGSTOP for 0.3 s and 5 s: a stopped NPI's missing commands trip the driver's watchdog within its
    timeout (one driver tick and the chain's latency added, as for a kill); a stopped driver's samples
    missing for 5 s make the NPI command 0 V (its inputs stale after 0.5 s); the force stays under the
    limit, and once continued the graph applies voltages again."""
    from hydro_bringup.fault_cases import sigstop_case

    case = sigstop_case(_scenario(tmp_path), tmp_path, node)
    for seconds, stop in case["stops"].items():
        assert stop["peak_force_n"] <= case["force_limit_n"], (seconds, stop)
        assert stop["commanding_again_after_continue_s"] >= 0.0, (seconds, stop)
        if node == "hydro_sim":
            if seconds == "5_s":
                assert stop["npi_commanded_0_v_after_s"] is not None, stop
        else:
            assert stop["handled"], (seconds, stop)
