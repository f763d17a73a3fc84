"""The driver's valve safety (hydro.safety.valves): saturation, watchdog, stops, resets, without ROS."""

from __future__ import annotations

import numpy as np

from hydro.base.clock import CONTROL_PERIOD
from hydro.safety.limits import SafetyConfig
from hydro.safety.valves import CAUSES, CommandAges, Safety

T = CONTROL_PERIOD
U = np.array([0.5, -1.0, 4.0])


def test_commands_are_saturated_at_the_voltage_limit() -> None:
    safety = Safety(SafetyConfig(u_max=2.0))
    safety.command(U, 0.0)
    assert safety.applied(0.0, 0.0).tolist() == [0.5, -1.0, 2.0]
    assert safety.state.saturated.tolist() == [False, False, True]


def test_the_watchdog_runs_on_the_loop_clock_and_a_fresh_command_reopens() -> None:
    safety = Safety(SafetyConfig(watchdog_timeout=0.05))
    assert not safety.applied(0.0, 0.0).any() and safety.status().cause == "no_command"
    assert not safety.status().hold  # nothing to hold before the first command
    safety.command(U, 1.0)
    assert safety.applied(1.049, 0.0).any()  # 49 ms old: still fresh
    assert not safety.applied(1.0501, 0.0).any()  # older: closed
    status = safety.status()
    assert status.cause == "watchdog" and status.hold and status.valves_closed and not status.latched
    assert safety.state.watchdog_trips == 1
    safety.command(U, 1.2)
    assert safety.applied(1.2, 0.0).any() and not safety.status().hold


def test_a_command_repeating_its_last_sample_is_applied_but_does_not_feed_the_watchdog() -> None:
    """The NPI repeats 0 V stamped with its last answered sample while its inputs are stale: the valves
    stay closed through the watchdog instead of the state flickering between hold and running."""
    safety = Safety(SafetyConfig(watchdog_timeout=0.05))
    safety.command(U, 1.0)
    for now in np.arange(1.01, 1.2, 0.01):  # a repeat every 10 ms, none fresh
        safety.command(np.zeros(3), float(now), fresh=False)
        applied = safety.applied(float(now), 0.0)
        assert not applied.any()  # the repeat's 0 V, then the watchdog's
        assert safety.status().hold == (now - 1.0 > 0.05), now  # tripped 50 ms after the last fresh one
    assert safety.state.watchdog_trips == 1  # one trip, no flicker
    safety.command(U, 1.2)  # a fresh command reopens
    assert safety.applied(1.2, 0.0).any() and not safety.status().hold


def test_force_above_the_limit_latches_and_a_reset_is_refused_while_it_lasts() -> None:
    safety = Safety(SafetyConfig(force_limit=2500.0))
    safety.command(U, 0.0)
    assert not safety.applied(0.0, 2501.0).any()
    assert safety.status().cause == "force_limit" and safety.status().latched
    safety.command(U, 0.001)
    assert not safety.applied(0.001, 2400.0).any()  # latched: a lower force does not reopen
    safety.applied(0.002, 2600.0)
    cleared, message = safety.reset(0.002)
    assert not cleared and "2600 N is still above the limit 2500 N" in message
    safety.applied(0.003, 2000.0)
    assert safety.reset(0.003)[0]
    safety.command(U, 0.003)
    assert safety.applied(0.003, 2000.0).any()


def test_estop_reset_is_refused_while_the_input_is_asserted() -> None:
    safety = Safety(SafetyConfig())
    safety.estop_input(True, 0.0)
    assert safety.status().cause == "estop" and safety.status().estop_asserted
    cleared, message = safety.reset(0.1)
    assert not cleared and "still asserted" in message
    safety.estop_input(False, 0.2)
    assert safety.status().latched  # releasing the button does not un-latch
    assert safety.reset(0.3) == (True, "cleared: e-stop input")


def test_heartbeat_mode_latches_when_the_input_goes_silent_and_before_it_is_heard() -> None:
    safety = Safety(SafetyConfig(estop_heartbeat=0.05), now=0.0)
    assert safety.status().cause == "estop_heartbeat"  # fail closed until the button is heard
    assert "silent" in safety.reset(0.01)[1]
    safety.estop_input(False, 0.02)
    assert safety.reset(0.03)[0]
    safety.command(U, 0.04)
    assert safety.applied(0.06, 0.0).any()  # heard 40 ms ago: alive
    safety.command(U, 0.075)
    assert not safety.applied(0.08, 0.0).any()  # 60 ms of silence
    assert safety.status().cause == "estop_heartbeat" and "heartbeat lost" in safety.status().reason
    assert "silent" in safety.reset(0.08)[1]
    safety.estop_input(True, 0.09)  # a press within the last period refuses a reset too
    safety.estop_input(False, 0.1)
    assert "said true within" in safety.reset(0.11)[1]
    safety.estop_input(False, 0.14)
    assert safety.reset(0.15)[0]


def test_realtime_commands_older_than_the_age_or_stamped_ahead_are_refused_and_counted() -> None:
    ages = CommandAges(max_age=0.02, period=T)
    assert "no sample" in ages.check(0, 0.0)
    for k in range(100):
        ages.published(k * 2_000_000, 10.0 + k * T)
    now = 10.0 + 99 * T + 0.001
    assert ages.check(99 * 2_000_000, now) == ""  # the newest sample, 1 ms ago
    assert ages.check(95 * 2_000_000, now) == ""  # 9 ms ago
    assert "published 21.0 ms ago" in ages.check(89 * 2_000_000, now)
    hour_old = 99 * 2_000_000 - 3600 * 1_000_000_000
    assert "before the samples kept" in ages.check(hour_old, now)
    year_2100 = (2100 - 1970) * 365 * 86_400 * 1_000_000_000
    assert "ahead of the newest sample" in ages.check(year_2100, now)
    assert (ages.refused_old, ages.refused_future) == (2, 2)


def test_the_causes_match_the_message_constants() -> None:
    from pathlib import Path

    msg = (Path(__file__).resolve().parents[2] / "hydro_msgs" / "msg" / "SafetyState.msg").read_text()
    constants = [
        line.split("=")[0].split()[-1] for line in msg.splitlines() if line.startswith("uint8 CAUSE_")
    ]
    values = [int(line.split("=")[1]) for line in msg.splitlines() if line.startswith("uint8 CAUSE_")]
    assert values == list(range(len(CAUSES)))
    assert [c.removeprefix("CAUSE_").lower() for c in constants] == [c or "none" for c in CAUSES]
