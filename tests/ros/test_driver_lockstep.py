"""Driver conformance, simulated time: lockstep advances exactly one period per command stamped t_k.

A separate module from the realtime checks so that no other driver shares the ROS domain while it runs.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import DEADLINE_S, release
from driver_probe import DriverProbe, stamp_ns
from test_driver_conformance import LOCKSTEP, STARTUP_TIMEOUT, T, _driver

pytestmark = pytest.mark.ros


@pytest.mark.skipif(
    not LOCKSTEP, reason="HYDRO_DRIVER_LOCKSTEP=0: the driver under test has no simulated time"
)
def test_lockstep_advances_one_period_per_command_stamped_for_the_current_sample(
    rclpy_session: None, tmp_path: Path
) -> None:
    from rclpy.node import Node

    with _driver("lockstep", tmp_path) as graph:
        node = Node("conformance_lockstep")
        probe = DriverProbe(node, graph)
        try:
            probe.wait_for(lambda: bool(probe.joint), STARTUP_TIMEOUT, "the first lockstep sample")
            probe.wait_inputs_matched(STARTUP_TIMEOUT)
            probe.spin(0.5)  # the driver re-sends sample t_0 while it waits; time must not move
            assert {stamp_ns(m) for m in probe.joint} == {0}
            assert {m.clock.sec * 10**9 + m.clock.nanosec for m in probe.clock} == {0}
            probe.command([0.0, 0.0, 0.0], t_ns=round(5 * T * 1e9))  # stamped for a future sample: ignored
            probe.spin(0.3)
            assert {stamp_ns(m) for m in probe.joint} == {0}
            for k in range(20):
                t_k = round(k * T * 1e9)
                probe.wait_for(lambda t_k=t_k: stamp_ns(probe.joint[-1]) == t_k, DEADLINE_S, f"sample {k}")
                probe.command([0.0, 0.2, 0.0], t_ns=t_k)
            probe.wait_for(lambda: stamp_ns(probe.joint[-1]) == round(20 * T * 1e9), DEADLINE_S, "sample 20")
            probe.wait_for(
                lambda: (
                    probe.clock[-1].clock.sec * 10**9 + probe.clock[-1].clock.nanosec == round(20 * T * 1e9)
                ),
                DEADLINE_S,
                "/clock at sample 20",
            )
            probe.wait_for(
                lambda: stamp_ns(probe.actuator[-1]) == round(20 * T * 1e9), DEADLINE_S, "actuator sample 20"
            )
            assert list(probe.actuator[-1].applied_voltage) == [0.0, 0.2, 0.0]
        finally:
            release(node)
    assert graph.stop() == {"driver_under_test": 0}, graph.log_text("driver_under_test")
