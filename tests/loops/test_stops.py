"""Stops in the in-process loop (hydro.loops.stops): the controllers hold at the values in force while a
stop holds, so the arm resumes from where it stopped; without stops the loop is the core run bit for bit.

The benchmark (indirect adaptive, 1000 N on 70 000 N/m) hunts by about ±45 N: one joint-2 encoder count is
0.63 mm at the tool, 44 N on this plate (docs/design.md). Its hunting band is measured on the undisturbed run
(max |f − f_r| from 2 s, when it regulates, to the end); a reset transient is max |f − f_r| over the first
second after the reset (without the hold, the slam peaks within 0.1 s of the reset).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hydro.loops.stops import StopInput, contact_lost, force_band, run_with_stops
from hydro.safety.limits import SafetyConfig

ROOT = Path(__file__).resolve().parents[2]
DURATION = 24.0
TRANSIENT_S = 1.0


@pytest.fixture(scope="module")
def scenario():  # type: ignore[no-untyped-def]
    from hydro.scenario.spec import load_scenario

    return load_scenario(ROOT / "scenarios" / "benchmark.yaml").with_(duration=DURATION)


@pytest.fixture(scope="module")
def hunting_band(scenario) -> float:  # type: ignore[no-untyped-def]
    band = force_band(run_with_stops(scenario), 2.0, DURATION)
    assert 30.0 < band < 60.0  # about one encoder count of force
    return band


def test_without_stops_the_loop_is_the_core_run_bit_for_bit(scenario) -> None:  # type: ignore[no-untyped-def]
    from hydro.loops.build import run_scenario

    short = scenario.with_(duration=3.0)
    core, run = run_scenario(short), run_with_stops(short)
    assert (
        np.array_equal(core.f, run.f) and np.array_equal(core.u, run.u) and np.array_equal(core.x_r, run.x_r)
    )
    assert not run.valves_closed[1:].any() and not run.holding.any()


def _estop_10_s(scenario, freeze: bool):  # type: ignore[no-untyped-def]
    inputs = [StopInput(8.0, "estop"), StopInput(8.5, "release"), StopInput(18.0, "reset")]
    return run_with_stops(scenario, inputs, freeze=freeze)


def test_a_10_s_estop_in_contact_resets_without_a_transient_beyond_the_hunting_band(
    scenario, hunting_band: float
) -> None:  # type: ignore[no-untyped-def]
    run = _estop_10_s(scenario, freeze=True)
    T = scenario.control_period
    # the valves close over the period the e-stop came in; the controllers hold from the next sample on (as
    # in the graph: they hear the driver's safety_state at the sample boundary), the reset likewise
    closed, held = run.window(8.0, 18.0), run.window(8.0 + T, 18.0 + T)
    assert run.valves_closed[closed].all() and not run.applied[closed].any() and run.applied[held].any()
    assert run.holding[held].all() and not run.holding[~held].any()
    # the values in force: integrators and the modifier's reference did not move during the hold
    assert np.array_equal(run.integral[held], np.repeat(run.integral[held][:1], held.sum(), axis=0))
    assert np.ptp(run.x_r[held]) == 0.0
    assert force_band(run, 18.0, 18.0 + TRANSIENT_S) <= hunting_band
    assert contact_lost(run, 18.0, DURATION) == 0
    assert ("reset" in [a for _, a, _ in run.log]) and run.log[-1][2] == "cleared: e-stop input"


def test_without_the_hold_the_same_reset_slams_the_arm(scenario, hunting_band: float) -> None:  # type: ignore[no-untyped-def]
    """What the hold is for (the issue: wind-up to -3 V, the reference 0.84 mm into the plate, 0 → 2324 N)."""
    run = _estop_10_s(scenario, freeze=False)
    held = run.window(8.0, 18.0)
    assert abs(run.x_r[held][-1] - run.x_r[held][0]) > 1e-4  # the reference wandered 0.1 mm and more
    assert force_band(run, 18.0, 18.0 + TRANSIENT_S) > 10 * hunting_band


def test_lost_commands_close_the_valves_within_the_watchdog_and_resume_bumplessly(
    scenario, hunting_band: float
) -> None:  # type: ignore[no-untyped-def]
    config = SafetyConfig()
    run = run_with_stops(scenario, [StopInput(6.0, "commands_lost"), StopInput(8.0, "commands_back")], config)
    closed = run.t[run.valves_closed & (run.t >= 6.0)]
    assert closed[0] - 6.0 <= config.watchdog_timeout + scenario.control_period
    assert run.holding[run.window(closed[0] + scenario.control_period, 8.0)].all()
    assert not run.valves_closed[run.window(8.0, DURATION)].any()
    assert force_band(run, 8.0, 8.0 + TRANSIENT_S) <= hunting_band
    assert contact_lost(run, 8.0, DURATION) == 0


def test_the_force_limit_trips_within_one_period_and_the_peak_stays_within_one_periods_rise(scenario) -> None:  # type: ignore[no-untyped-def]
    limit = 800.0  # below the benchmark's 1000 N set-point: it must trip while loading
    config, short = SafetyConfig(force_limit=limit), scenario.with_(duration=2.0)
    run = run_with_stops(short, [StopInput(1.5, "reset")], config)
    k = int(np.argmax(run.f > limit))
    assert run.valves_closed[k] and not run.valves_closed[k - 1]  # closed over the very period it was seen
    rise = float(np.max(np.diff(run.f[: k + 1])))  # the largest force rise per period until then
    assert run.f[k:].max() <= limit + rise
    # a reset while the force is still above the limit is refused (the period after the trip; the force
    # then relaxes below the limit with the valves closed, 797.5 N, and the reset at 1.5 s clears — the
    # loop, pushing on towards 1000 N, trips the limit again)
    assert run.f[k + 1] > limit
    early = run_with_stops(short, [StopInput(float(run.t[k + 1]), "reset")], config)
    assert "still above the limit 800 N" in early.log[-1][2], early.log
    assert early.valves_closed[k:].all()
    assert run.log[-1][2].startswith("cleared") and run.f[run.t <= 1.5][-1] <= limit
    after = run.t > 1.5
    assert (~run.valves_closed & after).any() and run.valves_closed[-1]  # reopened, then tripped again
