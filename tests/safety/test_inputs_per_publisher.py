"""One commander, reordered commands and an e-stop per source (hydro.safety), without ROS.

The rules of issue 23: a second ``valve_command`` publisher drove the arm (1006 N → 2213 N in 1 s), an
older command arriving after a newer one was applied, another node's ``false`` and ``estop_reset``
cleared the operator's e-stop while the button was pressed.
"""

from __future__ import annotations

import numpy as np

from hydro.safety.limits import SafetyConfig
from hydro.safety.valves import CommandAges, Commander, Safety

NPI, ROGUE, BUTTON, OTHER = (bytes([i]) * 16 for i in (1, 2, 3, 4))
WATCHDOG = 0.05  # s, the driver's default watchdog_timeout: the claim's silence
T = 0.005  # s, the realtime graph's period


def test_the_first_commander_holds_the_claim_and_another_publisher_is_refused_and_counted() -> None:
    commander = Commander(WATCHDOG)
    assert commander.check(NPI, 0.0) == ""
    commander.applied(NPI, 0.0, "/npi_controller")
    for k in range(1, 41):  # a rogue at 400 Hz next to the NPI at 200 Hz, for 0.1 s
        now = k * 0.0025
        refusal = commander.check(ROGUE, now, "/rogue")
        assert "/rogue" in refusal and "/npi_controller" in refusal, refusal
        if k % 2 == 0:
            assert commander.check(NPI, now) == ""
            commander.applied(NPI, now)
    assert commander.refused_foreign == 40 and commander.foreign == {ROGUE: 40}
    assert commander.claim == NPI and commander.claims == 1
    assert commander.foreign_labels() == [f"/rogue ({ROGUE.hex('.')}): 40"]


def test_the_claim_lapses_after_the_claimant_is_silent_for_the_watchdog_timeout() -> None:
    commander = Commander(WATCHDOG)
    commander.applied(NPI, 1.0)
    assert commander.check(ROGUE, 1.0 + WATCHDOG - 0.001) != ""  # silent for less than the timeout: held
    assert commander.check(ROGUE, 1.0 + WATCHDOG + 0.001) == ""  # a restarted controller takes over
    commander.applied(ROGUE, 1.051)
    assert commander.claim == ROGUE and commander.claims == 2
    assert commander.check(NPI, 1.06) != ""  # the old claimant is the foreign one now


def test_a_claimant_refused_for_other_reasons_keeps_its_claim_alive() -> None:
    commander = Commander(WATCHDOG)
    commander.applied(NPI, 0.0)
    for k in range(1, 30):  # the NPI's commands heard (e.g. refused as stale), none applied, for 145 ms
        assert commander.check(NPI, k * T) == ""
    assert commander.check(ROGUE, 29 * T + 0.01) != ""


def test_a_latched_stop_ends_the_claim() -> None:
    safety = Safety(SafetyConfig())
    safety.commander.applied(NPI, 0.0)
    safety.estop_input(True, 0.01, BUTTON)
    assert safety.commander.claim is None
    assert safety.commander.check(ROGUE, 0.02) == ""  # after the reset the first to command holds it


def test_a_command_older_than_the_newest_accepted_is_refused_and_counted() -> None:
    ages = CommandAges(max_age=0.02, period=T)
    stamps = [k * 5_000_000 for k in range(10)]
    for k, t_ns in enumerate(stamps):
        ages.published(t_ns, 10.0 + k * T)
    now = 10.0 + 9 * T + 0.001
    assert ages.check(stamps[8], now) == "" and ages.accepted(stamps[8])
    assert "before the newest command accepted" in ages.check(stamps[7], now)  # overtaken on the way
    assert ages.check(stamps[8], now) == "" and not ages.accepted(stamps[8])  # a repeat: applied, not fresh
    assert ages.check(stamps[9], now) == "" and ages.accepted(stamps[9])
    assert (ages.refused_reordered, ages.refused_old, ages.refused_future) == (1, 0, 0)


def test_a_false_from_one_source_never_clears_another_sources_true() -> None:
    safety = Safety(SafetyConfig())
    safety.command(np.array([0.0, 1.5, 0.0]), 0.0)
    safety.estop_input(True, 0.01, BUTTON, "/button")
    safety.estop_input(False, 0.02, OTHER, "/rogue")
    assert safety.status().estop_asserted and safety.status().latched
    cleared, message = safety.reset(0.03)
    assert not cleared and "/button" in message and "/rogue" not in message, message
    assert not safety.applied(0.03, 0.0).any()
    safety.estop_input(False, 0.04, BUTTON)  # its own button released: the reset is allowed
    assert not safety.status().estop_asserted
    assert safety.reset(0.05)[0]


def test_a_source_gone_while_asserting_keeps_the_stop_latched_until_a_reset() -> None:
    safety = Safety(SafetyConfig())
    safety.estop_input(True, 0.0, BUTTON)
    safety.estop_input(False, 0.0, OTHER)
    safety.estop_sources_present({BUTTON, OTHER}, 0.5)
    assert not safety.reset(0.5)[0]
    safety.estop_sources_present({OTHER}, 2.0)  # the button's node left the graph, asserting
    assert safety.status().latched and not safety.applied(2.0, 0.0).any()
    assert safety.estop_sources.forgotten_asserting == 1
    cleared, message = safety.reset(2.1)  # no remaining source asserts
    assert cleared, message


def test_a_source_heard_before_the_graph_lists_it_is_not_forgotten() -> None:
    safety = Safety(SafetyConfig())
    safety.estop_input(True, 1.0, BUTTON)
    safety.estop_sources_present(set(), 1.5)  # discovery lags its first message
    assert not safety.reset(1.5)[0]


def test_heartbeat_mode_each_source_heard_must_stay_heard() -> None:
    safety = Safety(SafetyConfig(estop_heartbeat=0.05), now=0.0)
    safety.estop_input(False, 0.01, BUTTON, "/button")
    assert safety.reset(0.02)[0]
    for k in range(1, 20):  # only another node's heartbeat goes on: the button's silence still latches
        safety.estop_input(False, 0.02 + k * 0.01, OTHER)
        safety.command(np.array([0.0, 1.0, 0.0]), 0.02 + k * 0.01)
        safety.applied(0.02 + k * 0.01, 0.0)
    assert safety.status().cause == "estop_heartbeat" and "/button" in safety.status().reason
    assert "/button" in safety.reset(0.22)[1]


def test_a_pinned_input_is_its_first_publishers_until_that_one_is_silent_for_the_stale_timeout() -> None:
    """A controller's upstream input (Commander.take): used as soon as accepted, so accepting is claiming;
    the refusal names the input and both publishers; the pin moves to another publisher only after the
    first was silent for the node's stale timeout (a killed modifier taken over by a new one)."""
    stale = 0.5
    pin = Commander(stale, topic="task_reference")
    assert pin.take(NPI, 0.0, "/task") == ""
    refusal = pin.take(ROGUE, 0.1, "/rogue")
    holder = f"/task ({NPI.hex('.')})"
    assert refusal == f"from /rogue ({ROGUE.hex('.')}): {holder} holds the claim on task_reference"
    assert pin.take(NPI, 0.2) == "" and pin.take(ROGUE, 0.2 + stale) != ""  # heard at 0.2: held to 0.7
    assert pin.take(ROGUE, 0.2 + stale + 0.001) == "" and pin.claim == ROGUE and pin.claims == 2
    assert pin.refused_foreign == 2 and pin.take(NPI, 0.8) != ""
