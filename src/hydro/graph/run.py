"""``hydro run SCENARIO --graph``: the scenario through the real node graph, one process per node.

The graph is started from the scenario (:func:`hydro.graph.compose.graph_for`), every topic is recorded to a
rosbag2 (MCAP) bag by the recorder node, and the run ends when the driver reports the scenario's duration
reached. The metrics are then computed from the bag — what crossed the middleware — with the same
definitions as the in-process run (:meth:`hydro.scenario.result.ScenarioResult.metrics`).
"""

from __future__ import annotations

import json
import subprocess
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from hydro import topics
from hydro.bag import header_stamp_ns, raw_stamp_ns, read_bag, read_bag_decoded
from hydro.base.clock import sample_index, sample_stamp_ns, sample_time
from hydro.base.paths import REPOSITORY
from hydro.graph import external
from hydro.graph.compose import (
    MODES,
    REALTIME_PRIORITY,
    graph_chain_priority,
    graph_for,
    kept_readers,
    off_chain_middleware_priority,
    start_gate,
)
from hydro.graph.processes import ComposedSpec, Graph, NodeSpec, composed
from hydro.plant.kinematics import forward_kinematics
from hydro.scenario.result import ScenarioResult
from hydro.scenario.spec import Scenario, load_scenario
from hydro.scenario.wiring import resolve

DRIVER_NAME = "hydro_sim"
RECORDER_NAME = "recorder"
ROBOT_STATE_NAME = "robot_state"
LIVE_NAME = "live"
#: where ``hydro run --graph --live`` serves by default (the page on the port after it; docs/live.md)
LIVE_DEFAULT = "127.0.0.1:8765"


def live_address(text: str) -> tuple[str, int]:
    """``HOST:PORT`` (or ``PORT``, or ``HOST``) → (host, port); ValueError naming the form."""
    default_host, default_port = LIVE_DEFAULT.split(":")
    host, _, port = text.rpartition(":") if ":" in text else ("", "", text)
    if not port.isdigit():
        host, port = text, default_port
    if not 0 < int(port) < 65535:
        raise ValueError(f"--live: HOST:PORT with a port in 1-65534 (the page takes the next), got {text!r}")
    return host or default_host, int(port)


def robot_state_node(scenario: Scenario, nodes: list[NodeSpec]) -> NodeSpec:
    """Return the node that turns ``joint_states`` into ``tf`` and publishes the URDF.

    It is hydro_bringup robot_state with the scenario's plant file and start plate; at normal scheduling,
    its middleware off the chain of ``nodes`` (:func:`hydro.graph.compose.off_chain_middleware_priority`)
    like the recorder's.
    """
    w = resolve(scenario)
    plant_file = "" if w.plant_file is None else str(w.plant_file)
    middleware = off_chain_middleware_priority(graph_chain_priority(nodes))
    return NodeSpec("hydro_bringup", "robot_state", ROBOT_STATE_NAME, {
        "plant_params": plant_file, "plate_location": w.plate.x_e, "middleware_priority": middleware,
    })  # fmt: skip


def live_node(address: str) -> NodeSpec:
    """The live view's server (hydro_bringup live) on ``address`` (``HOST:PORT``): normal scheduling."""
    host, port = live_address(address)
    return NodeSpec("hydro_bringup", "live", LIVE_NAME, {"host": host, "port": port})


@dataclass(frozen=True)
class GraphRun:
    """What a graph run produced: its bag, the nodes' exit codes, wall and simulated time, the logs."""

    bag: Path
    exit_codes: dict[str, int]
    wall_s: float
    simulated_s: float
    log_dir: Path
    #: lockstep: per-sample topics whose bag lacks samples the graph computed → those samples k (empty: none)
    missing: dict[str, list[int]] = field(default_factory=dict)
    #: the namespace the graph ran in ('' = the root)
    namespace: str = ""
    #: an external driver: what the watch saw (first sample, the driver's node, samples heard); else None
    driver: external.DriverReport | None = None

    @property
    def real_time_factor(self) -> float:
        """The simulated time per wall time (nan when no wall time passed)."""
        return self.simulated_s / self.wall_s if self.wall_s > 0 else float("nan")


def git_commit(cwd: Path | None = None) -> str:
    """Return the commit checked out in ``cwd`` ("none: not a git checkout" when git cannot tell)."""
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=cwd, capture_output=True, text=True, check=True, timeout=10
        )
        return out.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "none: not a git checkout"


def run_graph(
    scenario_path: Path,
    mode: str = "lockstep",
    bag: Path | None = None,
    log_dir: Path | None = None,
    timeout: float | None = None,
    progress: Callable[[str], None] | None = None,
    compose: bool = False,
    realtime_priority: int | None = None,
    step_times: Path | None = None,
    driver_parameters: dict[str, Any] | None = None,
    chain_times: Path | None = None,
    driver: str = "sim",
    namespace: str = "",
    driver_timeout: float = external.DRIVER_TIMEOUT_S,
    encoder_resolution: list[float] | None = None,
    live: str | None = None,
) -> GraphRun:
    """Start the graph of ``scenario_path``, wait for the driver to finish, stop it all, return the bag.

    ``compose``: the controller nodes share one process (the driver and the recorder keep their own).
    ``realtime_priority``: SCHED_FIFO priority of the driver and controllers (0: off; default
    :data:`hydro.graph.compose.REALTIME_PRIORITY`).
    ``step_times``: CSV the driver writes its step times to (its ``step_times_file``; default: none).
    ``driver_parameters``: more parameters of the driver node (e.g. ``ack_window``).
    ``chain_times``: CSV the driver writes per sample when it went out and was answered (its
    ``chain_times_file``, :mod:`hydro.bench.stall_analysis`; default: none).
    ``driver``: ``sim`` (hydro_sim, started here) or ``external`` (no driver started: the run waits up to
    ``driver_timeout`` wall seconds for one and lasts the scenario's duration from its first sample;
    :mod:`hydro.graph.external`; ``encoder_resolution``: the driver's, for the NPI controller).
    ``namespace``: every node (and the lockstep ``clock``) in this ROS namespace.
    ``live``: ``HOST:PORT`` the live view serves the graph on (hydro_bringup live: Foxglove's WebSocket
    protocol, the page on PORT + 1; docs/live.md); None: no live view.
    """
    if mode not in MODES:
        raise ValueError(f"mode must be 'lockstep' or 'realtime', got {mode!r}")
    if driver not in external.DRIVERS:
        raise ValueError(f"driver must be one of {external.DRIVERS}, got {driver!r}")
    namespace = external.check_namespace(namespace)
    scenario = load_scenario(scenario_path)
    if bag is None:  # a folder of its own, kept: the caller is handed the bag in it
        bag = Path(tempfile.mkdtemp(prefix="hydro-run-")) / "bag"
    if bag.exists():
        raise ValueError(f"bag path {bag} exists already; refusing to overwrite a recording")
    # the logs (and the parameter files the nodes were started with) next to the bag they explain
    log_dir = log_dir if log_dir is not None else bag.parent / f"{bag.name}.logs"
    say = progress or (lambda _text: None)
    report = log_dir / "driver.json"
    if driver == "sim":
        recorder, nodes = graph_nodes(
            scenario_path, mode, bag, realtime_priority,
            {
                **(driver_parameters or {}),
                "step_times_file": "" if step_times is None else str(step_times),
                "chain_times_file": "" if chain_times is None else str(chain_times),
            },
        )  # fmt: skip
        ends = DRIVER_NAME
    else:
        log_dir.mkdir(parents=True, exist_ok=True)
        recorder, nodes = external_graph_nodes(
            scenario_path, mode, bag, realtime_priority, encoder_resolution, driver_timeout, report
        )
        ends = external.WATCH_NAME
    if live is not None:  # a reader beside the graph: the driver waits for no subscriber of it
        nodes = [*nodes, live_node(live)]
    recorder, nodes = in_namespace([recorder, *nodes], namespace, mode)
    limit = timeout if timeout is not None else 120.0 + 20.0 * scenario.duration
    if driver == "external":
        limit += driver_timeout
    started = time.monotonic()
    keep_apart = (DRIVER_NAME, external.WATCH_NAME)
    processes: list[NodeSpec | ComposedSpec] = (
        composed(nodes, "controllers", keep_apart) if compose else list(nodes)
    )
    graph = Graph([recorder, *processes], log_dir, stop_last=(RECORDER_NAME,))
    wait = external.DriverWait(report, external.contract_topics(namespace), driver_timeout, say)
    with graph:
        end = graph.processes[ends]
        while end.poll() is None:
            failed = {k: v for k, v in graph.failed().items() if k != ends}
            if failed:
                raise RuntimeError(
                    f"node(s) exited early {failed}; logs in {log_dir}: {_tails(graph, failed)}"
                )
            if driver == "external":
                wait.poll()
            if time.monotonic() - started > limit:
                raise TimeoutError(
                    f"the graph did not finish within {limit:.0f} s; logs in {log_dir}: "
                    f"{_tails(graph, dict.fromkeys(graph.processes, 0))}"
                )
            time.sleep(0.1)
        wall = time.monotonic() - started
        codes = graph.stop()
    seen = wait.poll() if driver == "external" else None
    if codes.get(ends) != 0:
        raise RuntimeError(f"{ends} exited with {codes.get(ends)}: {_tails(graph, {ends: 1})}")
    if codes.get(RECORDER_NAME) != 0:
        raise RuntimeError(
            f"recorder exited with {codes.get(RECORDER_NAME)}: the bag {bag} may be incomplete; "
            f"{_tails(graph, {RECORDER_NAME: 1})}"
        )
    gaps: dict[str, list[int]] = {}
    if mode == "lockstep" and driver == "sim":
        period = scenario.control_period
        gaps = missing_samples(bag, scenario.n_steps, period, namespace)
    say(f"graph finished in {wall:.1f} s wall; bag {bag}")
    if gaps:
        say(f"WARNING: the bag lacks samples the graph computed (topic: samples k): {_brief(gaps)}")
    return GraphRun(
        bag=bag, exit_codes=codes, wall_s=wall, simulated_s=scenario.duration, log_dir=log_dir, missing=gaps,
        namespace=namespace, driver=seen,
    )  # fmt: skip


def in_namespace(nodes: list[NodeSpec], namespace: str, mode: str) -> tuple[NodeSpec, list[NodeSpec]]:
    """Return ``nodes`` (the recorder first) in ROS ``namespace``.

    Each node's relative topics resolve inside it, the lockstep ``/clock`` becomes ``<namespace>/clock`` (two
    graphs side by side each keep their own clock), and the recorder records only its own namespace's topics.
    """
    if not namespace:
        return nodes[0], nodes[1:]
    placed = []
    for node in nodes:
        remaps = dict(node.remaps)
        if mode == "lockstep":
            remaps[topics.CLOCK] = f"{namespace}{topics.CLOCK}"
        parameters = dict(node.parameters)
        if node.name == RECORDER_NAME:
            parameters["namespace_only"] = True
        if node.name == DRIVER_NAME and "start_gate" in parameters:  # counted without remaps: say it whole
            gate = [str(e) for e in parameters["start_gate"]]
            parameters["start_gate"] = [_resolved(e, namespace) if e.startswith("/") else e for e in gate]
        placed.append(replace(node, namespace=namespace, remaps=remaps, parameters=parameters))
    return placed[0], placed[1:]


def external_graph_nodes(
    scenario_path: Path,
    mode: str,
    bag: Path,
    realtime_priority: int | None,
    encoder_resolution: list[float] | None,
    driver_timeout: float,
    report: Path,
) -> tuple[NodeSpec, list[NodeSpec]]:
    """Return the recorder and the nodes of the scenario's graph for an external driver.

    The nodes include the watch that waits for it and ends the run (:mod:`hydro.graph.external`).
    """
    scenario = load_scenario(scenario_path)
    priority = REALTIME_PRIORITY if realtime_priority is None else realtime_priority
    nodes = external.controller_nodes(scenario, mode, priority, encoder_resolution)
    nodes.append(robot_state_node(scenario, nodes))
    nodes.append(external.watch_node(scenario.duration, driver_timeout, report, nodes))
    recorder = _recorder(scenario_path, mode, bag, nodes, {"driver": "external"})
    recorder = replace(recorder, parameters={**recorder.parameters, **external.RECORDER_PARAMETERS})
    return recorder, nodes


def graph_nodes(
    scenario_path: Path,
    mode: str,
    bag: Path,
    realtime_priority: int | None = None,
    driver: dict[str, Any] | None = None,
) -> tuple[NodeSpec, list[NodeSpec]]:
    """Return the recorder (writing ``bag``) and the nodes of the scenario's graph.

    The driver waits for the graph to be connected and ends with the scenario; ``driver`` parameters go on
    top of its own (the bag's custom data names every node's parameters).
    """
    scenario = load_scenario(scenario_path)
    priority = REALTIME_PRIORITY if realtime_priority is None else realtime_priority
    nodes = graph_for(scenario, mode, priority)
    nodes.append(robot_state_node(scenario, nodes))
    names = [n.name for n in nodes]
    if DRIVER_NAME not in names:
        raise ValueError(f"the composed graph has no driver node named {DRIVER_NAME!r}: {names}")
    # the joint_states readers the graph keeps (not the filter's, dropped after its first sample: a
    # restarted driver would wait for it for ever), and the recorder's
    readers = kept_readers(nodes).get(topics.JOINT_STATES, 0) + 1
    gate = start_gate(nodes, mode)  # the recorder hears every topic from the first sample on
    driver_parameters = {
        "expected_subscribers": readers, "duration": scenario.duration, "start_gate": gate,
        **(driver or {}),
    }  # fmt: skip
    nodes = [
        replace(n, parameters={**n.parameters, **driver_parameters}) if n.name == DRIVER_NAME else n
        for n in nodes
    ]
    return _recorder(scenario_path, mode, bag, nodes, {"driver": "sim"}), nodes


def _recorder(
    scenario_path: Path, mode: str, bag: Path, nodes: list[NodeSpec], more: dict[str, str]
) -> NodeSpec:
    """The recorder writing ``bag``, its custom data naming the scenario, mode, commit and every node."""
    custom = {
        "scenario": scenario_path.read_text(),
        "scenario_path": str(scenario_path),
        "mode": mode,
        # the code that ran: hydro's own checkout, wherever the scenario file lives
        "git_commit": git_commit(REPOSITORY),
        "git_repository": str(REPOSITORY),
        "nodes": json.dumps(
            {
                n.name: {"package": n.package, "executable": n.executable, "parameters": dict(n.parameters)}
                for n in nodes
            },
            sort_keys=True,
            default=str,
        ),
        **more,
    }
    # its middleware at SCHED_FIFO above every normal thread, below the chain
    # (hydro.graph.compose.off_chain_middleware_priority): a recorder dropped from the graph while alive
    # misses what volatile writers sent meanwhile, and one above the chain starved it (issue 23)
    middleware = off_chain_middleware_priority(graph_chain_priority(nodes))
    return NodeSpec("hydro_bringup", "recorder", RECORDER_NAME, {
        "output": str(bag), "custom_data": json.dumps(custom), "middleware_priority": middleware,
    })  # fmt: skip


def _brief(gaps: dict[str, list[int]]) -> str:
    return "; ".join(f"{t}: {ks[:5]}{' …' if len(ks) > 5 else ''} ({len(ks)})" for t, ks in gaps.items())


#: Topics a lockstep graph publishes once per sample: the driver's and the chain's (diagnostics, rosout and
#: the e-stop are not per sample).
PER_SAMPLE_TOPICS = (
    topics.JOINT_STATES, topics.WRENCH, topics.ACTUATOR_STATES, topics.CLOCK, topics.TASK_REFERENCE,
    topics.POSITION_REFERENCE, topics.ENVIRONMENT_ESTIMATE, topics.JOINT_SETPOINT, topics.VALVE_COMMAND,
    topics.CONTROLLER_DIAGNOSTICS,
)  # fmt: skip


def _resolved(topic: str, namespace: str) -> str:
    """``topic`` as a graph in ``namespace`` names it (absolute ones, ``/clock``, moved into it too)."""
    return f"{namespace}/{topic.lstrip('/')}"


def missing_samples(bag: Path, n_periods: int, period: float, namespace: str = "") -> dict[str, list[int]]:
    """Return, per recorded per-sample topic, the samples k of t_0 … t_{n−1} the bag lacks.

    Only topics with a gap are given. What the graph does with the final sample t_n is a shutdown race and
    is not counted.
    """
    wanted = {_resolved(t, namespace) for t in PER_SAMPLE_TOPICS}
    stamps: dict[str, set[int]] = {}
    for m in read_bag(bag):
        if m.topic in wanted:  # every per-sample message starts with a stamp
            stamps.setdefault(m.topic, set()).add(raw_stamp_ns(m.raw))
    expected = {sample_stamp_ns(k, period): k for k in range(n_periods)}
    return {
        topic: sorted(expected[s] for s in set(expected) - seen)
        for topic, seen in sorted(stamps.items())
        if set(expected) - seen
    }


def _tails(graph: Graph, names: dict[str, int]) -> str:
    return "\n".join(f"--- {n}:\n" + "\n".join(graph.log_text(n).splitlines()[-15:]) for n in names)


def _by_stamp(messages: list[tuple[int, Any]]) -> dict[int, Any]:
    """One message per stamp (lockstep re-sends duplicates; they carry identical data)."""
    table: dict[int, Any] = {}
    for stamp, msg in messages:
        table.setdefault(stamp, msg)
    return table


def result_from_bag(
    bag: Path, scenario: Scenario, namespace: str = "", first_stamp_ns: int | None = None
) -> ScenarioResult:
    """The bag's samples as a :class:`hydro.scenario.result.ScenarioResult` (rows = stamps of joint_states).

    Only what a graph observes is there: tool positions are the forward kinematics of the *encoder*
    positions (the in-process result uses the true ones), x_d that of the joint set-point.
    ``first_stamp_ns``: the samples are a driver's own clock (an external driver), the run's time counted
    from that stamp and its rows the samples of the scenario's duration from it; None: t_k = k·T.
    """
    wiring = resolve(scenario)
    wanted = (
        topics.JOINT_STATES, topics.WRENCH, topics.TASK_REFERENCE, topics.POSITION_REFERENCE,
        topics.JOINT_SETPOINT, topics.VALVE_COMMAND, topics.ENVIRONMENT_ESTIMATE,
    )  # fmt: skip
    store: dict[str, list[tuple[int, Any]]] = {_resolved(k, namespace): [] for k in wanted}
    for topic, _t, msg in read_bag_decoded(bag, list(store)):
        store[topic].append((header_stamp_ns(msg.header), msg))
    tables = {k: _by_stamp(v) for k, v in store.items()}
    joints = tables[_resolved(topics.JOINT_STATES, namespace)]
    commanded = tables[_resolved(topics.VALVE_COMMAND, namespace)]
    if first_stamp_ns is None:
        first, last = 0, sample_stamp_ns(wiring.n_samples - 1, wiring.period)
    else:
        first, last = first_stamp_ns, first_stamp_ns + sample_stamp_ns(wiring.n_samples - 1, wiring.period)
    wrench = tables[_resolved(topics.WRENCH, namespace)]
    # the samples the chain completed, k = 0 … N−1 as in process (the driver also shows sample N at the end);
    # a sample the bag has no force for is no row (a realtime recorder can miss one: the bag check counts)
    stamps = sorted(s for s in joints if s in commanded and s in wrench and first <= s <= last)
    if not stamps:
        raise ValueError(f"bag {bag} holds no sample with both joint_states and a valve_command")
    a2, period = wiring.params.a2, wiring.period
    nan = float("nan")

    def column(topic: str, get: Callable[[Any], float]) -> np.ndarray:
        table = tables[_resolved(topic, namespace)]
        return np.array([get(table[s]) if s in table else nan for s in stamps])

    def rows(topic: str, get: Callable[[Any], Any], width: int = 3) -> np.ndarray:
        table = tables[_resolved(topic, namespace)]
        return np.array(
            [np.asarray(get(table[s]), float) if s in table else np.full(width, nan) for s in stamps]
        )

    q = rows(topics.JOINT_STATES, lambda m: m.position)
    q_d = rows(topics.JOINT_SETPOINT, lambda m: m.position)
    p = np.array([forward_kinematics(np.ascontiguousarray(v), a2) for v in q])
    p_d = np.array(
        [forward_kinematics(np.ascontiguousarray(v), a2) if np.all(np.isfinite(v)) else v for v in q_d]
    )
    reference = rows(topics.POSITION_REFERENCE, lambda m: (m.position.x, m.position.y, m.position.z))
    return ScenarioResult(
        t=np.array(
            [sample_time(sample_index(s, period), period) for s in stamps]
            if first_stamp_ns is None
            else [(s - first_stamp_ns) * 1e-9 for s in stamps]
        ),
        f=column(topics.WRENCH, lambda m: m.wrench.force.z),
        f_r=column(topics.TASK_REFERENCE, lambda m: -m.force.z),
        f_ref=column(topics.POSITION_REFERENCE, lambda m: -m.force.z),
        x=-p[:, 2],
        x_r=-reference[:, 2],
        x_d=-p_d[:, 2],
        p=p,
        reference=reference,
        q=q,
        q_d=q_d,
        u=rows(topics.VALVE_COMMAND, lambda m: m.voltage),
        x_e_hat=column(topics.ENVIRONMENT_ESTIMATE, lambda m: m.location),
        k_e_hat=column(topics.ENVIRONMENT_ESTIMATE, lambda m: m.stiffness),
        status=np.zeros(len(stamps)),
        x_e=wiring.final_plate.x_e,
        k_e=wiring.final_plate.k_e,
        sensor_noise=wiring.sensor_noise,
        settle_from=wiring.settle_from,
    )
