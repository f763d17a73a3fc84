"""Fault injection into real graphs: each fault is handled (hydro bench faults measures the same cases).

- a lockstep benchmark graph: an e-stop from a best-effort publisher holds every controller at the values in
  force (reference and integrals do not move), a reset is refused while the e-stop is still asserted, and
  after the reset the graph computes what the in-process loop with the same stops computes (the same blocks,
  bit for bit: hydro.loops.stops, whose tests show that loop resumes within the hunting band);
- SIGKILL of each node of a realtime chain (the NPI's is tests/ros/test_graph_faults.py, with the bag; the
  recorder's is tests/ros/test_recorder_kill.py): the driver's watchdog closes the valves and the controllers
  still alive hold; a killed driver leaves the NPI commanding 0 V;
- heartbeat mode: a silent e-stop button latches a stop, refused a reset until it is heard again;
- bad start-up parameters: one line naming the parameter and the rule, exit 2, no traceback.
"""

from __future__ import annotations

import signal
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import (
    Spinner,
    call_service,
    observed,
    probe_qos,
    ros_run_path,
    shutdown_rclpy,
    wait_matched,
    wait_until,
)

from hydro.bench import faults

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
STARTUP_S = 120.0  #: six processes load their numba caches on two shared cores
EVENT_S = 60.0  #: a reaction of a loaded graph (a deadline, not a measurement)
T_NS = 2_000_000


class Probe:
    """Records the driver's force, applied voltages and safety state and the chain's references and
    integrals per stamp, spun by a thread of its own; publishes e-stops and calls estop_reset."""

    def __init__(self, name: str, chain: bool = True) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from geometry_msgs.msg import WrenchStamped
        from hydro_bringup import wire
        from hydro_bringup.messages import force_from, reference_from
        from hydro_bringup.stamp_sync import stamp_ns
        from hydro_msgs.msg import ActuatorState, CartesianReference, ControllerDiagnostics, SafetyState
        from rclpy.node import Node
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        from hydro import topics

        rclpy.init()
        self.node = Node(name)
        self.force: dict[int, float] = {}
        self.reference: dict[int, float] = {}
        self.integral: dict[int, tuple[float, ...]] = {}
        self.applied: dict[int, list[float]] = {}
        self.safety: list[Any] = []
        #: every controller's ``<node>: hold`` status: node, WARN, message, stamp (its last sample answered)
        self.holds: list[tuple[str, bool, str, int]] = []

        def on_status(msg: Any) -> None:
            for status in msg.status:
                if status.name.endswith(": hold"):
                    name, warn = status.name.removesuffix(": hold"), status.level != b"\x00"
                    self.holds.append((name, warn, status.message, stamp_ns(msg.header)))

        def on_wrench(data: bytes) -> None:
            if (got := force_from(self.node, data)) is not None:
                self.force.setdefault(got[0], got[1])

        def on_reference(data: bytes) -> None:
            if (got := reference_from(self.node, data, topics.POSITION_REFERENCE)) is not None:
                self.reference.setdefault(got[0], float(got[1].position[2]))

        def on_diagnostics(data: bytes) -> None:
            msg = wire.decode(wire.CONTROLLER_DIAGNOSTICS, data)
            self.integral.setdefault(stamp_ns(msg.header), tuple(msg.integral.tolist()))

        def on_actuator(data: bytes) -> None:
            msg = wire.decode(wire.ACTUATOR_STATE, data)
            self.applied.setdefault(stamp_ns(msg.header), msg.applied_voltage.tolist())

        latched = QoSProfile(
            depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
        )
        n = self.node
        n.create_subscription(WrenchStamped, topics.WRENCH, on_wrench, probe_qos(), raw=True)
        n.create_subscription(SafetyState, topics.SAFETY_STATE, self.safety.append, latched)
        n.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, on_status, latched)
        if chain:  # more per-sample topics than a probe takes from a lockstep chain that holds (kHz)
            n.create_subscription(
                CartesianReference, topics.POSITION_REFERENCE, on_reference, probe_qos(), raw=True
            )
            n.create_subscription(
                ControllerDiagnostics, topics.CONTROLLER_DIAGNOSTICS, on_diagnostics, probe_qos(), raw=True
            )
            n.create_subscription(ActuatorState, topics.ACTUATOR_STATES, on_actuator, probe_qos(), raw=True)
        # raw bytes and the EventsExecutor, as the nodes: a probe slower than the chain is re-sent what it
        # missed by the chain's writers, whose threads run at the chain's priority — a SingleThreadedExecutor
        # probe of typed messages slowed a lockstep chain to 0.03x real time on the loaded machine
        self.spinner = Spinner(self.node, events=True).start()
        self.closed = False

    spin = staticmethod(Spinner.wait)

    def newest(self) -> int:
        return max(self.force, default=-1)

    def state(self, field: str) -> bool:
        return bool(self.safety) and bool(getattr(self.safety[-1], field))

    def stamp_of_last_state(self) -> int:
        header = self.safety[-1].header
        return int(header.stamp.sec * 1_000_000_000 + header.stamp.nanosec)

    def reset(self) -> Any:
        from std_srvs.srv import Trigger

        from hydro import topics

        return call_service(self.node, Trigger, topics.ESTOP_RESET, Trigger.Request())

    def close(self) -> None:
        """Stop spinning, destroy the node, shut the context down (once; before the graph stops)."""
        if self.closed:
            return
        self.closed = True
        self.spinner.stop()
        self.node.destroy_node()
        shutdown_rclpy()


def _stamp(state: Any) -> int:
    return int(state.header.stamp.sec * 1_000_000_000 + state.header.stamp.nanosec)


@pytest.fixture
def benchmark() -> Any:
    from hydro.scenario.spec import load_scenario

    return load_scenario(ROOT / "scenarios" / "benchmark.yaml")


def _graph(scenario: Any, mode: str, folder: Path, driver: dict[str, Any] | None = None) -> Any:
    from dataclasses import replace

    from hydro.graph.compose import graph_for
    from hydro.graph.processes import Graph

    nodes = [
        replace(n, parameters={**n.parameters, **(driver or {})}) if n.name == "hydro_sim" else n
        for n in graph_for(scenario, mode)
    ]
    return Graph(nodes, folder)


@pytest.fixture
def probe() -> Iterator[Probe]:
    p = Probe("fault_probe")
    yield p
    p.close()


def test_estop_from_best_effort_holds_every_controller_and_the_reset_resumes_as_the_loop(
    benchmark: Any, tmp_path: Path
) -> None:
    """The graph's force, sample by sample, is the loop's with the e-stop and the reset at the samples the
    driver reported them on safety_state: the valves closed over the stop, every controller held at the
    values in force (a reference or an integral that moved would change the force after the reset) and
    resumed from them (hydro.loops.stops' tests: within the hunting band, no contact lost)."""
    probe = Probe("estop_probe", chain=False)
    try:
        _estop_and_reset(benchmark, probe, tmp_path)
    finally:
        probe.close()


def _estop_and_reset(benchmark: Any, probe: Probe, tmp_path: Path) -> None:
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Bool

    from hydro import topics
    from hydro.loops.stops import StopInput, contact_lost, run_with_stops

    button = probe.node.create_publisher(
        Bool, topics.ESTOP, QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    )
    graph = _graph(benchmark, "lockstep", tmp_path)
    with observed(graph, probe.close):
        assert wait_until(lambda: probe.newest() >= 2_000_000_000, STARTUP_S, probe.spin), graph.failed()
        wait_matched(button, 1, EVENT_S, probe.spin)
        button.publish(Bool(data=True))
        assert wait_until(lambda: probe.state("hold"), EVENT_S, probe.spin), "no hold on safety_state"
        stopped = probe.stamp_of_last_state()
        assert probe.safety[-1].cause == probe.safety[-1].CAUSE_ESTOP and probe.safety[-1].latched
        refused = probe.reset()
        assert not refused.success and "still asserted" in refused.message
        # the lockstep chain steps on while held: two simulated seconds of it
        assert wait_until(lambda: probe.newest() >= stopped + 2_000_000_000, EVENT_S, probe.spin)
        button.publish(Bool(data=False))
        assert wait_until(lambda: not probe.state("estop_asserted"), EVENT_S, probe.spin)
        cleared = probe.reset()
        assert cleared.success and "e-stop" in cleared.message
        assert wait_until(lambda: not probe.state("hold"), EVENT_S, probe.spin)
        resumed = probe.stamp_of_last_state()
        end = resumed + 1_500_000_000
        missing = lambda: [s for s in range(0, end, T_NS) if s not in probe.force]  # noqa: E731
        assert wait_until(lambda: not missing(), EVENT_S, probe.spin), (missing()[:5], probe.newest(), end)
    # the graph computed what the in-process loop computes with the same stops
    t_stop, t_reset = stopped * 1e-9, resumed * 1e-9
    inputs = [StopInput(t_stop, "estop"), StopInput(t_reset, "release"), StopInput(t_reset, "reset")]
    loop = run_with_stops(benchmark.with_(duration=round(end * 1e-9, 3)), inputs)
    graph_force = np.array([probe.force[s] for s in range(0, end, T_NS)])
    assert np.max(np.abs(graph_force - loop.f[: len(graph_force)])) <= 1e-6
    assert contact_lost(loop, resumed * 1e-9, end * 1e-9) == 0


@pytest.mark.parametrize("killed", ["impedance_filter", "indirect_adaptive", "task"])
def test_a_killed_controller_closes_the_valves_and_the_others_hold(
    benchmark: Any, probe: Probe, tmp_path: Path, killed: str
) -> None:
    graph = _graph(benchmark.with_(duration=600.0), "realtime", tmp_path)
    with observed(graph, probe.close):
        assert wait_until(
            lambda: any(np.any(v) for v in probe.applied.copy().values()), STARTUP_S, probe.spin
        )
        # killed in regulation, one second after the first command (the benchmark within 45 N of 1000 N,
        # commands of at most 1.3 V): the driver applies the last command until its watchdog trips. The CI
        # failures of 9ed09fe here (a force-limit stop at 2513 N instead of the watchdog) were the start,
        # not the kill: this graph has no start gate, the NPI came up last and its set-point had wound up
        # meanwhile (test_a_late_joint_controller_starts_the_arm_as_from_rest)
        started = min(s for s, v in probe.applied.copy().items() if np.any(v))
        assert wait_until(lambda: probe.newest() >= started + 1_000_000_000, EVENT_S, probe.spin)
        graph.processes[killed].send_signal(signal.SIGKILL)
        killed_at = probe.newest()

        def final_hold() -> Any:
            """The state in force if it is a watchdog hold stamped at or after the newest sample heard at
            the kill (the driver is at that sample or later). Under load the watchdog also trips on CPU
            stalls and reopens with the next fresh command (97 per 10 min at load 15-30; about one a second
            in CI at load 8 with a 83 ms chain latency): such a trip just before the kill, stamped after the
            probe's newest sample, is followed by a running state — only the last hold is the kill's."""
            states = list(probe.safety)
            last = states[-1] if states else None
            if last is None or not (last.hold and last.cause == last.CAUSE_WATCHDOG):
                return None
            return last if _stamp(last) >= killed_at else None

        def held_half_a_second() -> bool:
            hold = final_hold()
            return hold is not None and probe.newest() >= _stamp(hold) + 500_000_000

        states = lambda: [(s.cause, s.hold, _stamp(s)) for s in list(probe.safety)[-6:]]  # noqa: E731
        assert wait_until(held_half_a_second, EVENT_S, probe.spin), (killed_at, states())
        hold = final_hold()
        assert hold is not None, (killed_at, states())  # no state after the kill's hold
        held_from = _stamp(hold)
        # the probe hears each topic at its own pace under load: wait for the applied voltages too
        late = lambda: [s for s in probe.applied.copy() if s > held_from + T_NS]  # noqa: E731
        heard = lambda: max(probe.applied.copy(), default=None)  # noqa: E731
        assert wait_until(lambda: bool(late()), EVENT_S, probe.spin), (held_from, heard())
        assert not any(np.any(probe.applied[s]) for s in late())  # the valves stay closed
        assert held_from > killed_at - 500_000_000
        if killed == "impedance_filter":  # the modifier still runs: it holds its reference
            # heard at the reference's own pace too (under the stress script's busy loops none had come yet)
            held = lambda: [v for s, v in probe.reference.copy().items() if s > held_from + 2 * T_NS]  # noqa: E731
            assert wait_until(lambda: bool(held()), EVENT_S, probe.spin), (held_from, max(probe.reference))
            assert len(set(held())) == 1, sorted(set(held()))[:5]
        assert graph.failed() == {killed: -signal.SIGKILL}


#: Simulated seconds the driver runs with the modifier and the filter up but no joint controller.
LATE_S = 3.0
#: Simulated seconds compared after the first applied command, and the margin over the in-process peak
#: (hydro.bench.faults: the bench's driver restart is judged by the same rule).
START_S, START_MARGIN_N = faults.START_S, faults.START_MARGIN_N


def test_a_late_joint_controller_starts_the_arm_as_from_rest(
    benchmark: Any, probe: Probe, tmp_path: Path, record_property: Callable[[str, object], None]
) -> None:
    """Realtime, the driver's clock runs before the NPI controller is up (a hardware driver runs on its
    own; the nodes start in any order): the filter and the modifier must not integrate meanwhile, nor the
    NPI while its first commands are not yet applied. Once the NPI commands, the force rises as the
    in-process run's from its start, not from a wound-up set-point.

    At the realtime bench's T = 5 ms (hydro.bench.graph.REALTIME_PERIOD_S): at 2 ms the chain with its
    middleware threads reaches the kernel's real-time budget under load (docs/graph.md), every process of
    it stopped for up to 50 ms and this test failed on the watchdog's stops, not on the start."""
    from hydro.bench.graph import REALTIME_PERIOD_S
    from hydro.graph.compose import graph_for
    from hydro.graph.processes import Graph
    from hydro.loops.build import run_scenario

    scenario = benchmark.with_(duration=600.0, control_period=REALTIME_PERIOD_S)
    period_ns = round(REALTIME_PERIOD_S * 1e9)
    nodes = graph_for(scenario, "realtime")
    first = [n for n in nodes if n.name != "npi_controller"]
    npi = [n for n in nodes if n.name == "npi_controller"]
    with observed(Graph(first, tmp_path / "first"), probe.close):
        assert wait_until(lambda: probe.reference, STARTUP_S, probe.spin), "no position_reference"
        since = min(probe.reference.copy())
        assert wait_until(lambda: probe.newest() >= since + round(LATE_S * 1e9), EVENT_S, probe.spin)
        held = probe.reference[max(probe.reference.copy())]
        # each controller says so on diagnostics (its "<node>: hold" status, WARN with the reason)
        controllers = {n.name for n in first} - {"hydro_sim", "recorder"}
        said = lambda warn, text: {n for n, w, m, _ in list(probe.holds) if w == warn and text in m}  # noqa: E731
        assert wait_until(lambda: said(True, "held unpowered") >= controllers, EVENT_S, probe.spin), (
            controllers,
            probe.holds[-10:],
        )
        with observed(Graph(npi, tmp_path / "npi"), probe.close) as late:
            applied = lambda: [s for s, v in probe.applied.copy().items() if np.any(v)]  # noqa: E731
            assert wait_until(lambda: bool(applied()), STARTUP_S, probe.spin), late.failed()
            started = min(applied())
            end = started + round(START_S * 1e9)
            assert wait_until(lambda: probe.newest() >= end, EVENT_S, probe.spin)
            # and that they step again once the valves apply commands
            everyone = controllers | {"npi_controller"}
            assert wait_until(
                lambda: said(False, "stepping (valves open") >= everyone, EVENT_S, probe.spin
            ), probe.holds[-10:]
    force = [f for s, f in probe.force.copy().items() if started <= s <= end]
    stops = [s.reason for s in list(probe.safety) if s.latched]
    loop = run_scenario(benchmark.with_(duration=START_S, control_period=REALTIME_PERIOD_S))
    peak, loop_peak = max(force), float(np.max(loop.f))
    record_property("peak_force_n", round(peak, 1))
    record_property("in_process_peak_force_n", round(loop_peak, 1))
    assert stops == [], stops
    # the modifier held its reference while nothing was commanded: one value from its first "held
    # unpowered" status on (stamped with the last sample it had answered; a node can hear samples before
    # the driver's state, and steps on them) through the stamp of the driver's state that says its valves
    # apply commands (in force from the sample after it: hydro.safety.hold.Freeze.in_force)
    modifier = next(iter(controllers - {"task", "impedance_filter"}))
    holding_from = min(
        t for n, warn, m, t in list(probe.holds) if n == modifier and warn and "held unpowered" in m
    )
    opened = min(_stamp(s) for s in list(probe.safety) if not s.valves_closed)
    waited = [x for s, x in probe.reference.copy().items() if holding_from < s <= opened]
    assert waited and len(set(waited)) == 1 and waited[-1] == held, sorted(set(waited))[:5]

    def timeline() -> str:  # the driver's applied volts, the reference, the force: at the opening, the peak
        at_peak = next(s for s, f in probe.force.copy().items() if started <= s <= end and f == peak)
        lines = []
        for around in (opened, at_peak):
            for s in range(around - 3 * period_ns, around + 12 * period_ns, period_ns):
                volts = probe.applied.get(s)
                shown = "-" if volts is None else " ".join(f"{v:+.3f}" for v in volts)
                x_r, f = probe.reference.get(s), probe.force.get(s)
                lines.append(f"{s / 1e9:.3f} s  applied [{shown}] V  x_r {x_r}  f {f}")
            lines.append("")
        return "\n".join(lines)

    assert peak <= loop_peak + START_MARGIN_N, f"peak {peak:.1f} N, in process {loop_peak:.1f}\n{timeline()}"


def test_a_killed_driver_leaves_the_npi_commanding_closed_valves(
    benchmark: Any, probe: Probe, tmp_path: Path
) -> None:
    from hydro_bringup.messages import valve_command_from
    from hydro_msgs.msg import ValveCommand

    from hydro import topics

    commands: list[list[float]] = []

    def on_command(data: bytes) -> None:
        if (got := valve_command_from(probe.node, data)) is not None:
            commands.append([float(v) for v in got[1]])

    with probe.spinner.paused():
        probe.node.create_subscription(ValveCommand, topics.VALVE_COMMAND, on_command, probe_qos(), raw=True)
    graph = _graph(benchmark.with_(duration=600.0), "realtime", tmp_path)
    with observed(graph, probe.close):
        assert wait_until(lambda: any(np.any(c) for c in list(commands)), STARTUP_S, probe.spin)
        graph.processes["hydro_sim"].send_signal(signal.SIGKILL)
        before = len(commands)
        assert wait_until(lambda: any(not np.any(c) for c in commands[before:]), EVENT_S, probe.spin)


def test_heartbeat_mode_latches_on_a_silent_button_and_refuses_the_reset_until_it_beats(
    probe: Probe, tmp_path: Path
) -> None:
    import threading
    import time

    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Bool

    from hydro import topics
    from hydro.graph.processes import Graph, NodeSpec

    button = probe.node.create_publisher(
        Bool, topics.ESTOP, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    )
    beating, stop = threading.Event(), threading.Event()

    def beat() -> None:  # a button node: "not pressed" every 20 ms
        while not stop.is_set():
            if beating.is_set():
                button.publish(Bool(data=False))
            time.sleep(0.02)

    params = {"mode": "realtime", "estop_heartbeat": 0.2, "command_max_age": 1.0}
    thread = threading.Thread(target=beat, daemon=True)
    with observed(Graph([NodeSpec("hydro_sim", "driver", "hydro_sim", params)], tmp_path), probe.close):
        thread.start()
        try:
            assert wait_until(lambda: probe.state("latched"), STARTUP_S, probe.spin)
            assert probe.safety[-1].cause == probe.safety[-1].CAUSE_ESTOP_HEARTBEAT  # fail closed at start
            wait_matched(button, 1, EVENT_S, probe.spin)
            beating.set()
            assert wait_until(lambda: probe.reset().success, EVENT_S, probe.spin)  # heard: reset accepted
            assert wait_until(lambda: not probe.state("latched"), EVENT_S, probe.spin)
            beating.clear()  # the button goes silent
            assert wait_until(lambda: probe.state("latched"), EVENT_S, probe.spin)
            assert "heartbeat lost" in probe.safety[-1].reason
            refused = probe.reset()
            assert not refused.success and "heartbeat is silent" in refused.message
            beating.set()
            assert wait_until(lambda: probe.reset().success, EVENT_S, probe.spin)
        finally:
            stop.set()
            thread.join()


@pytest.mark.parametrize(
    ("executable", "argument", "message"),
    [
        ("hydro_sim/driver", "control_period:=5.0", "control_period must be within [0.0001, 0.1], got 5.0"),
        (
            "hydro_sim/driver",
            "control_period:=abc",
            "control_period must be a floating-point number, got 'abc'",
        ),
        (
            "hydro_sim/driver",
            "watchdog_timeout:=10.0",
            "watchdog_timeout must be within [0.004, 0.2], got 10.0",
        ),
        ("hydro_sim/driver", "force_limit:=100000.0", "force_limit must be within [1, 5000], got 100000.0"),
        (
            "hydro_control/npi_controller",
            "joint_2.k_p:=1000000000000.0",
            "joint_2.k_p must be within [0, 6138.83]",
        ),
        ("hydro_control/impedance_filter", "K:=[0.0,0.0,0.0]", "K must be > 0 on every axis (K = 0 leaves"),
        # issue 23: set-points and resolutions bounded physically (hydro.safety)
        ("hydro_control/task", "force.value:=6000.0", "force.value must be within ±5000 N, the force sensor"),
        (
            "hydro_control/npi_controller",
            "encoder_resolution:=[1.0e-300,4.887e-4,1.05e-4]",
            "encoder_resolution must be 3 values in [1e-09, 0.01] rad or m",
        ),
    ],
)
def test_a_bad_start_up_parameter_is_refused_in_one_line(
    executable: str, argument: str, message: str
) -> None:
    package, name = executable.split("/")
    proc = subprocess.run(
        [str(ros_run_path(package, name)), "--ros-args", "-p", argument],
        capture_output=True,
        text=True,
        timeout=120,
    )
    output = (proc.stdout + proc.stderr).strip()
    assert proc.returncode == 2, output
    assert "Traceback" not in output
    refusal = [line for line in output.splitlines() if "refusing to start" in line]
    assert len(refusal) == 1 and message in refusal[0], output
