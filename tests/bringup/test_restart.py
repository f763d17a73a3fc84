"""Is this a new start? What counts as a restarted driver (``hydro_bringup.restart.DriverEpoch``,
docs/graph.md "Driver restart"), and a StampSync taking the new driver's stamps after one.

Pure protocol logic: no ROS needed (as tests/bringup/test_stamp_sync.py).
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

_SPEC = importlib.util.find_spec("hydro_bringup")
if _SPEC is None or _SPEC.origin is None:
    sys.path.append(str(Path(__file__).resolve().parents[2] / "hydro_bringup"))

from hydro_bringup.restart import BACK_PERIODS, OLD, RESTART, SAME, DriverEpoch  # noqa: E402
from hydro_bringup.stamp_sync import StampSync  # noqa: E402

from hydro.safety.valves import SafetyStatus  # noqa: E402

T = 5_000_000  #: the realtime bench's period [ns]
NO_COMMAND = SafetyStatus()  #: a driver's first state: valves closed, no command applied yet
RUNNING = SafetyStatus(valves_closed=False, cause="", reason="")
WATCHDOG = SafetyStatus(hold=True, cause="watchdog", reason="no valve command for 0.05 s", stops=1)


def _run(epoch: DriverEpoch, stamps: range) -> list[str]:
    return [epoch.sample(name, k * T)[0] for k in stamps for name in ("wrench", "joint_states")]


def test_one_driver_is_never_a_restart_re_sends_and_gaps_included() -> None:
    epoch = DriverEpoch(T)
    assert set(_run(epoch, range(0, 50))) == {SAME}
    assert epoch.sample("joint_states", 49 * T)[0] == SAME  # a lockstep re-send of the same stamp
    assert epoch.sample("joint_states", 49 * T - BACK_PERIODS * T)[0] == SAME  # a clock stepped back a little
    assert set(_run(epoch, range(400, 410))) == {SAME}  # a gap (a stalled driver) goes forward
    assert epoch.restarts == 0


def test_a_realtime_node_behind_the_driver_is_not_a_restart() -> None:
    """Each input is in order; the older stamps a node behind holds are other inputs' (an upstream
    reference, StampSync's history), and those are not the driver's."""
    epoch = DriverEpoch(T)
    for k in range(100):
        assert epoch.sample("joint_states", k * T)[0] == SAME
    for k in range(36, 100):  # the wrench's reader 64 samples behind the joint states'
        assert epoch.sample("wrench", k * T)[0] == SAME
    assert epoch.restarts == 0


def test_stamps_that_go_back_are_a_new_driver_once_for_all_its_inputs() -> None:
    epoch = DriverEpoch(T)
    _run(epoch, range(0, 1800))  # 9 s
    assert epoch.sample("joint_states", 0)[0] == RESTART  # a restarted hydro_sim: t_0 = 0 again
    assert "went back" in epoch.reason
    assert epoch.sample("wrench", 0)[0] == SAME  # the same restart, seen on the other input
    assert set(_run(epoch, range(1, 2000))) == {SAME}  # and on past where the driver before stopped
    assert epoch.restarts == 1


def test_a_late_message_of_the_driver_before_a_restart_is_dropped() -> None:
    epoch = DriverEpoch(T)
    _run(epoch, range(0, 1800))
    assert epoch.sample("wrench", 0)[0] == RESTART
    assert epoch.sample("joint_states", 1799 * T)[0] == OLD  # in flight from the killed driver
    assert epoch.sample("joint_states", 0)[0] == SAME
    assert epoch.state(1799 * T, WATCHDOG) == (False, [])  # its watchdog hold, late: not the new one's
    assert epoch.restarts == 1


def test_the_new_drivers_first_state_heard_before_its_samples_is_applied_at_the_restart() -> None:
    """hydro_sim publishes its state (stamped 0) before its start gate opens: older than the last state
    of the driver before, refused then — and the new driver's state from its first sample on."""
    epoch = DriverEpoch(T)
    assert epoch.state(0, NO_COMMAND) == (False, [(0, NO_COMMAND)])
    assert epoch.state(T, RUNNING) == (False, [(T, RUNNING)])
    _run(epoch, range(0, 1800))
    assert epoch.state(1790 * T, WATCHDOG) == (False, [(1790 * T, WATCHDOG)])  # the kill: its watchdog
    assert epoch.state(0, NO_COMMAND) == (False, [])  # the new driver's, refused as older
    assert epoch.sample("joint_states", 0) == (RESTART, [(0, NO_COMMAND)])
    assert epoch.state(0, NO_COMMAND) == (False, [])  # its copy through the second reader: once
    assert epoch.state(3 * T, RUNNING) == (False, [(3 * T, RUNNING)])


def test_a_driver_on_its_own_clock_that_starts_over_shows_it_in_its_safety_state() -> None:
    """A driver on ROS time: its stamps go on after a restart, its state says no command applied yet."""
    epoch = DriverEpoch(T)
    t0 = 1_766_000_000_000_000_000
    assert epoch.state(t0, NO_COMMAND) == (False, [(t0, NO_COMMAND)])  # before the first command: a start
    assert epoch.sample("joint_states", t0)[0] == SAME
    assert epoch.state(t0 + T, RUNNING)[0] is False
    assert epoch.sample("joint_states", t0 + 2 * T)[0] == SAME
    later = t0 + 10 * 10**9
    restart, states = epoch.state(later, NO_COMMAND)
    assert restart and states == [(later, NO_COMMAND)] and "no command was applied yet" in epoch.reason
    assert epoch.sample("joint_states", later + T)[0] == SAME  # stamps forward: nothing dropped
    # a watchdog trip of a running driver is no new start, nor its first state heard twice
    assert epoch.state(later + 2 * T, RUNNING)[0] is False
    assert epoch.state(later + 3 * T, WATCHDOG)[0] is False
    assert epoch.state(later, NO_COMMAND) == (False, [])
    assert epoch.restarts == 1


def test_a_stamp_sync_after_restart_computes_the_new_drivers_stamps_from_the_first() -> None:
    computed: list[int] = []
    sync = StampSync(("joint_states", "wrench"), lambda t, _v: computed.append(t) or ())
    for k in range(100):
        sync.offer("wrench", k * T, 0.0)
        sync.offer("joint_states", k * T, 0.0)
    sync.retire("joint_states")
    sync.offer("wrench", 0, 0.0)
    assert computed[-1] == 99 * T  # stamps older than the last computed one: dropped (the 10.5 s)
    sync.restart(("joint_states", "wrench"))
    assert sync.done_ns == -1 and sync.newest == {}
    sync.offer("wrench", 0, 0.0)
    assert computed[-1] == 99 * T  # waits for the retired input again
    sync.offer("joint_states", 0, 0.0)
    assert computed[-1] == 0 and sync.computed == 101
