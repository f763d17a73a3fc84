"""Driver conformance, heartbeat mode: with ``estop_heartbeat`` > 0 the e-stop input must be heard that
often — the driver starts latched until it is heard, a silent input latches a stop, and the reset is
refused while it is silent (docs/driver.md, the topic contract: ``estop``, ``estop_reset``;
CAUSE_ESTOP_HEARTBEAT of hydro_msgs/msg/SafetyState).

Its own module: it needs a driver of its own, started in heartbeat mode (a command line gets ``--ros-args
-p estop_heartbeat:=0.2`` after its own arguments; hydro_sim the parameter), and no other driver may share
the ROS domain while it runs.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import call_service, release
from driver_probe import DriverProbe, stamp_ns
from test_driver_conformance import (
    DEADLINE_S,
    STARTUP_TIMEOUT,
    _applied_while_commanding,
    _command_until,
    _driver,
    declared,
)

pytestmark = pytest.mark.ros
#: The heartbeat period the driver is started with [s]: ten beats of :data:`BEAT_S` fit in it, so a
#: loaded test process does not fall silent by accident.
HEARTBEAT_S = 0.2
#: How often the test's button says "not pressed" [s].
BEAT_S = 0.02


def _heartbeat_latched(probe: DriverProbe, when: str) -> Any:
    """Return the driver's newest safety_state, asserting that its cause is the silent heartbeat."""
    state = probe.safety[-1]
    assert state.cause == state.CAUSE_ESTOP_HEARTBEAT, (
        f"safety_state: cause {state.cause} {when}, not CAUSE_ESTOP_HEARTBEAT ({state.CAUSE_ESTOP_HEARTBEAT})"
    )
    return state


def test_heartbeat_mode_starts_latched_and_latches_when_the_input_falls_silent(
    rclpy_session: None, tmp_path: Path, record_property: Callable[[str, object], None]
) -> None:
    from rclpy.node import Node
    from std_msgs.msg import Bool
    from std_srvs.srv import Trigger

    from hydro import topics

    held = [0.0, 0.4, 0.0]
    with _driver("realtime", tmp_path, contract={"estop_heartbeat": HEARTBEAT_S}) as driver:
        node = Node("conformance_heartbeat")
        probe = DriverProbe(node, driver)
        beating, stop = threading.Event(), threading.Event()

        def beat() -> None:  # a button node: "not pressed" every BEAT_S while beating
            while not stop.is_set():
                if beating.is_set():
                    probe.estop_pub.publish(Bool(data=False))
                time.sleep(BEAT_S)

        def reset() -> Trigger.Response:
            return call_service(node, Trigger, topics.ESTOP_RESET, Trigger.Request())

        def latched() -> bool:
            return bool(probe.safety) and probe.safety[-1].latched

        thread = threading.Thread(target=beat, daemon=True)
        thread.start()
        try:
            probe.wait_for(lambda: len(probe.joint) > 5, STARTUP_TIMEOUT, "joint_states from the driver")
            probe.wait_inputs_matched(STARTUP_TIMEOUT)
            got = declared(probe).get("estop_heartbeat")
            assert got == HEARTBEAT_S, (
                f"parameter estop_heartbeat: the driver declares {got} when started with "
                f"estop_heartbeat:={HEARTBEAT_S} (rule: heartbeat mode, docs/driver.md)"
            )
            # 1. nothing heard yet: latched from the start, whatever is commanded; the reset refused
            # (commanding: a volatile safety_state writer's first state went before the probe matched it,
            # and the first command accepted is a change it publishes)
            _command_until(
                probe, held, [0.0, 0.0, 0.0], "safety_state latched at the start (no heartbeat heard yet)",
                until=latched,
            )  # fmt: skip
            state = _heartbeat_latched(probe, "at the start of heartbeat mode")
            applied = _applied_while_commanding(probe, lambda: probe.command(held))
            assert not np.any(applied), f"applied before any heartbeat was heard: {applied}"
            refused = reset()
            assert not refused.success, f"estop_reset accepted before any heartbeat: {refused.message}"
            # 2. the button beats: the reset is accepted and commands apply
            beating.set()
            deadline = time.monotonic() + DEADLINE_S
            while not (answer := reset()).success and time.monotonic() < deadline:
                probe.spin(0.05)
            assert answer.success, f"estop_reset refused while the heartbeat beats: {answer.message}"
            _command_until(
                probe, held, held, "commands applied once the heartbeat is heard and the stop reset",
                until=lambda: not latched(),
            )  # fmt: skip
            # 3. the button falls silent while commands flow: a latched stop, the valves closed
            beating.clear()
            silent_from = stamp_ns(probe.joint[-1])
            _command_until(
                probe, held, [0.0, 0.0, 0.0], "a silent heartbeat must latch a stop and close the valves",
                until=latched,
            )  # fmt: skip
            state = _heartbeat_latched(probe, "after the heartbeat fell silent")
            record_property("latched_after_s", (stamp_ns(state) - silent_from) * 1e-9)
            record_property("estop_heartbeat_s", HEARTBEAT_S)
            refused = reset()
            assert not refused.success, f"estop_reset accepted with the heartbeat silent: {refused.message}"
            closed = _applied_while_commanding(probe, lambda: probe.command(held), stamp_ns(state))
            assert not np.any(closed), f"applied after the heartbeat stop latched: {closed}"
        finally:
            stop.set()
            thread.join()
            release(node)
            assert not driver.failed(), probe.exited()
