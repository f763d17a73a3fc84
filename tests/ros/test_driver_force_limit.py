"""Driver conformance, the force limit: a contact force above ``force_limit`` latches a stop within one
sample, the valves stay closed whatever is commanded, and the reset is refused while the force is above it.

Only the contract decides (docs/driver.md, the topic contract: the read-only ``force_limit`` parameter, which
``safety_state`` carries as the limit in force; the ``estop_reset`` row; CAUSE_FORCE_LIMIT of
hydro_msgs/msg/SafetyState). The force is produced the way it will be on the arm: this repository's
controllers (hydro.graph.external.controller_nodes: task, modifier, impedance filter, NPI) regulate a
set-point :data:`OVER` times the driver's limit from where the arm stands, on the driver's own environment,
at its declared period and encoder resolution. A driver whose arm cannot reach such a force (free space, a
limit above what its plate can give) fails with the force it reached.

Its own module: it needs a driver of its own (the limit latches for good: the force stays above it with the
valves closed), and no other driver may share the ROS domain while it runs. Run it against a driver started
with a limit the arm can safely exceed (e.g. ``-p force_limit:=800.0``; hydro_sim by default is started so).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import observed, release
from driver_probe import DriverProbe, stamp_ns
from test_driver_conformance import DEADLINE_S, STARTUP_TIMEOUT, _driver, declared

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
#: The controllers' set-point over the driver's limit: far enough that regulation noise cannot hover just
#: under it (the benchmark hunts within ±45 N of 1000 N: scenarios/benchmark.yaml, docs/graph.md).
OVER = 1.25
#: The limit hydro_sim is started with when no command line is given [N]: the controllers then push 1000 N,
#: the benchmark's set-point, on its 70 000 N/m plate.
SIM_LIMIT_N = 800.0
#: Wall time for the controllers to start (five processes load their numba caches) and push the force over
#: the limit on a loaded machine [s]: a deadline, not a measurement.
PUSH_S = 240.0


def _chain_scenario(folder: Path, period: float, limit: float) -> Path:
    data = yaml.safe_load((ROOT / "scenarios" / "benchmark.yaml").read_text())
    data.update(duration=3600.0, control_period=period)
    data["task"]["force"] = {"profile": "constant", "value": round(OVER * limit, 3)}
    path = folder / "push_over_the_limit.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_force_limit_latches_within_a_sample_and_holds_the_valves_closed(
    rclpy_session: None, tmp_path: Path, record_property: Callable[[str, object], None]
) -> None:
    from conftest import Spinner
    from geometry_msgs.msg import WrenchStamped
    from hydro_bringup import wire
    from hydro_bringup.messages import force_from
    from hydro_bringup.stamp_sync import stamp_ns as header_ns
    from hydro_msgs.msg import ActuatorState
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    from hydro import topics
    from hydro.graph.external import controller_nodes
    from hydro.graph.processes import Graph
    from hydro.scenario.spec import load_scenario

    # every sample of the force and the applied voltages, taken by a thread of its own (raw bytes, the
    # events executor): the probe is spun between the test's steps only, and its readers of every driver
    # topic at 500 Hz starved a reader of its own (it stopped 7 s behind). Volatile: a driver with ROS
    # default QoS offers nothing more.
    deep = QoSProfile(
        depth=100_000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
    )
    with _driver("realtime", tmp_path, {"force_limit": SIM_LIMIT_N}) as driver:
        node = Node("conformance_force_limit")
        probe = DriverProbe(node, driver)
        recorder = Node("conformance_force_limit_samples")
        force: dict[int, float] = {}
        applied: dict[int, list[float]] = {}

        def on_wrench(data: bytes) -> None:
            if (got := force_from(recorder, data)) is not None:
                force.setdefault(got[0], got[1])

        def on_actuator(data: bytes) -> None:
            msg = wire.decode(wire.ACTUATOR_STATE, data)
            applied.setdefault(header_ns(msg.header), [float(v) for v in msg.applied_voltage])

        recorder.create_subscription(WrenchStamped, topics.WRENCH, on_wrench, deep, raw=True)
        recorder.create_subscription(ActuatorState, topics.ACTUATOR_STATES, on_actuator, deep, raw=True)
        spinner = Spinner(recorder, events=True).start()
        closed: list[bool] = []

        def close_probes() -> None:  # before a graph they watch stops (docs/conventions.md, "Probes go …")
            if not closed:
                closed.append(True)
                spinner.stop()
                release(recorder, node)

        try:
            probe.wait_for(lambda: len(probe.joint) > 5, STARTUP_TIMEOUT, "joint_states from the driver")
            params = declared(probe)
            limit = float(params.get("force_limit", 0.0))  # type: ignore[arg-type]
            period = float(params.get("control_period", 0.0))  # type: ignore[arg-type]
            resolution = params.get("encoder_resolution")
            assert limit > 0.0, "the driver declares no force_limit (docs/driver.md: the topic contract)"
            assert period > 0.0, "the driver declares no control_period (docs/driver.md: the topic contract)"
            assert max(force.copy().values(), default=0.0) <= limit, (
                "the force is above the limit before the push"
            )
            record_property("force_limit_n", limit)
            scenario = load_scenario(_chain_scenario(tmp_path, period, limit))
            nodes = controller_nodes(scenario, "realtime", encoder_resolution=resolution)  # type: ignore[arg-type]
            with observed(Graph(nodes, tmp_path / "controllers"), close_probes) as chain:

                def latched() -> bool:
                    s = probe.safety[-1] if probe.safety else None
                    assert not chain.failed(), chain.failed()
                    return s is not None and s.latched and s.cause == s.CAUSE_FORCE_LIMIT

                over = lambda: [t for t, f in force.copy().items() if f > limit]  # noqa: E731
                try:
                    probe.wait_for(latched, PUSH_S, "a force-limit stop")
                except AssertionError:
                    reached = max(force.copy().values(), default=0.0)
                    raise AssertionError(
                        f"no force-limit stop within {PUSH_S} s: the controllers pushed for "
                        f"{OVER * limit:g} N, the force reached {reached:.1f} N against the limit "
                        f"{limit:g} N; driver's state: {probe.safety[-1].reason!r}"
                    ) from None
                state = probe.safety[-1]
                latched_at = stamp_ns(state)
                assert state.hold and state.valves_closed, "a latched stop closes the valves and holds"
                assert state.force_limit == limit, (state.force_limit, limit)  # the limit in force
                # the controllers go on answering every sample while they hold: nothing may open a valve
                probe.wait_for(
                    lambda: max(applied.copy(), default=0) >= latched_at + round(50 * period * 1e9),
                    DEADLINE_S,
                    "50 actuator_states samples after the stop",
                )
                probe.wait_for(lambda: bool(over()), DEADLINE_S, "the wrench sample above the limit")
                # the reset is refused while the force is above the limit (the valves closed hold the arm
                # in the plate; a driver whose force relaxes below it may accept the reset: not checked then)
                newest = force[max(force.copy())]
                record_property("force_at_reset_n", newest)
                if newest > limit:
                    probe.reset_estop(expect_success=False)
                    state = probe.safety[-1]
                    assert state.latched and state.cause == state.CAUSE_FORCE_LIMIT, "refused: kept"
            first_over = min(over())
            # the state's stamp is the newest sample published when it changed: the sample that first read
            # a force over the limit, or the one before it (a driver that latches before publishing it)
            delay = (latched_at - first_over) * 1e-9 / period
            record_property("first_force_over_limit_n", force[first_over])
            record_property("latched_after_samples", round(delay, 2))
            assert -1.5 <= delay <= 1.5, (
                f"latched {delay:.2f} samples after the first force over the limit "
                f"({force[first_over]:.1f} N at {first_over} ns): the contract latches within one sample"
            )
            after = {t: v for t, v in applied.copy().items() if t > latched_at + round(1.5 * period * 1e9)}
            opened = [t for t, v in after.items() if np.any(v)]
            record_property("samples_checked_closed", len(after))
            assert after and not opened, f"valves open after the force-limit stop at {opened[:5]} ns"
        finally:
            close_probes()
        assert not driver.failed(), driver.log_text("driver_under_test")
