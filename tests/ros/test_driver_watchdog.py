"""hydro_sim's watchdog in real time: only a command answering a newer sample feeds it.

A controller that stopped answering new samples — the NPI with a stale input repeats 0 V stamped with the
last sample it answered — must not keep the watchdog from tripping: before, each repeat reset it, and the
driver's ``safety_state`` flickered between hold and running (controllers leaving their hold) every watchdog
period for as long as the repeats were younger than ``command_max_age``. Here the age rule is at its 1 s
maximum, so only the freshness rule can close the valves.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from conftest import DEADLINE_S, release
from driver_probe import DriverProbe, stamp_ns

from hydro.graph.processes import Graph, NodeSpec

pytestmark = pytest.mark.ros
T = 0.002
WATCHDOG = 0.05  #: s, the driver's default
VOLTS = [0.0, 0.5, 0.0]
AGE_LIMIT_S = 1.0  #: command_max_age at its maximum
REPEATS_S = 0.5  #: how long the repeats go on after the hold began, on the driver's clock [s]


@pytest.fixture
def probe(rclpy_session: None, tmp_path: Path) -> Iterator[DriverProbe]:
    from rclpy.node import Node

    params = {
        "mode": "realtime", "control_period": T, "watchdog_timeout": WATCHDOG, "command_max_age": AGE_LIMIT_S,
    }  # fmt: skip
    with Graph([NodeSpec("hydro_sim", "driver", "hydro_sim", params)], tmp_path):
        node = Node("watchdog_probe")
        try:
            p = DriverProbe(node)
            p.wait_for(lambda: len(p.joint) > 5, DEADLINE_S, "joint_states from the driver")
            p.wait_inputs_matched(DEADLINE_S)
            yield p
        finally:
            release(node)


def _applied(p: DriverProbe) -> list[float]:
    return [float(v) for v in p.actuator[-1].applied_voltage] if p.actuator else []


def test_a_command_repeating_its_last_sample_does_not_keep_the_valves_open(probe: DriverProbe) -> None:
    # fresh commands (each answering the newest sample) until the driver applies them
    deadline = time.monotonic() + DEADLINE_S
    while _applied(probe) != VOLTS:
        assert time.monotonic() < deadline, f"applied {_applied(probe)}, not {VOLTS}"
        probe.command(VOLTS)
        probe.spin(0.01)
    last = stamp_ns(probe.joint[-1])
    probe.command(VOLTS, last)
    states = len(probe.safety)

    def repeat() -> None:  # the same sample answered again every 10 ms, well within the 1 s age limit
        probe.command(VOLTS, last)
        probe.spin(0.01)

    deadline = time.monotonic() + DEADLINE_S
    while not any(s.hold and s.cause == s.CAUSE_WATCHDOG for s in probe.safety[states:]):
        assert time.monotonic() < deadline, "the repeated commands kept the watchdog from tripping"
        repeat()
    held = next(s for s in probe.safety[states:] if s.hold and s.cause == s.CAUSE_WATCHDOG)
    held_ns = stamp_ns(held)
    # the freshness rule, not the age rule: the repeats stay within the 1 s age limit for a whole second
    # (before, the watchdog tripped 1.04 s after the last fresh command, when the age rule refused them)
    assert held_ns - last < 0.5 * AGE_LIMIT_S * 1e9, (held_ns - last) * 1e-9
    deadline = time.monotonic() + DEADLINE_S
    while stamp_ns(probe.joint[-1]) < held_ns + round(REPEATS_S * 1e9):
        assert time.monotonic() < deadline, "the driver's samples did not go on"
        repeat()
    after = [s for s in probe.safety if stamp_ns(s) >= held_ns]
    assert all(s.hold for s in after), [(s.cause, s.hold, stamp_ns(s)) for s in after]  # no flicker
    closed = [m for m in probe.actuator if stamp_ns(m) > held_ns]
    assert closed and not any(any(m.applied_voltage) for m in closed)
