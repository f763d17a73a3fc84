"""How ``hydro bench faults`` judges a reset (hydro.bench.faults.reset_within_band): against the largest
hunting band it knows, never without the reset's other rules."""

from __future__ import annotations

from typing import Any

from hydro.bench.faults import reset_within_band


def _reset(transient: float, **changes: Any) -> dict[str, Any]:
    case = {
        "hunting_band_of_the_scenario_n": 44.8,  # the benchmark in process at T = 5 ms, 4-30 s
        "hunting_band_before_the_stop_n": 42.6,
        "reset_transient_n": transient,
        "reset_accepted": True,
        "contact_lost_samples": 0,
        "reference_moved_during_hold_m": 0.0,
        "integrals_moved_during_hold": 0.0,
    }
    return {**case, **changes}


def test_a_reset_within_the_largest_band_it_knows_is_handled_and_one_beyond_it_is_not() -> None:
    assert reset_within_band(_reset(44.8), None)["handled"]
    alone = reset_within_band(_reset(57.0), None)  # the bands of the scenario and the 4 s before only
    assert not alone["handled"] and alone["hunting_band_n"] == 44.8
    with_healthy = reset_within_band(_reset(57.0), 59.3)  # the healthy realtime graph hunted to 59.3 N
    assert with_healthy["handled"] and with_healthy["hunting_band_n"] == 59.3
    assert with_healthy["hunting_band_of_the_healthy_realtime_graph_n"] == 59.3
    assert not reset_within_band(_reset(59.4), 59.3)["handled"]
    assert not reset_within_band(_reset(2324.0), 59.3)["handled"]  # the slam the issue measured
    assert reset_within_band(_reset(57.0), float("nan"))["hunting_band_n"] == 44.8  # no band: not used


def test_a_reset_inside_the_band_still_fails_on_its_other_rules() -> None:
    for change in (
        {"reset_accepted": False},
        {"contact_lost_samples": 1},
        {"reference_moved_during_hold_m": 1e-6},
        {"integrals_moved_during_hold": 1e-9},
    ):
        assert not reset_within_band(_reset(10.0, **change), 59.3)["handled"], change
