"""A scenario (``hydro.scenario.spec.Scenario``) as the node processes of the graph (docs/graph.md).

:func:`graph_for` maps each part of the scenario's :class:`~hydro.scenario.wiring.Wiring` — the one
resolution the in-process build (``hydro.loops.build``) reads too — onto the parameters of the node that
owns it, so that the graph computes what the in-process runner computes (bit for bit in lockstep):

- plant, plate, plate events (on the sample grid), seed, start joints → ``hydro_sim/driver``;
- task → ``hydro_control/task`` (the profiles; the ``hold`` origin = FK of the start joints);
- modifier block → ``hydro_control/modifier`` (``modifier`` = the name, every parameter of the block), or
  ``hydro_estimation/indirect_adaptive`` / ``offline_identification`` (they also publish
  ``environment_estimate``);
- impedance → ``hydro_control/impedance_filter`` (M, C, K, form of the target, joint limits on, as the
  runner's controller);
- controller → ``hydro_control/npi_controller`` (the law and gains of each joint).

Without a modifier block (plain PBIC following a moving position reference) there is no modifier node and
the filter reads ``task_reference`` directly (a remap).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import replace
from typing import Any

from hydro import topics
from hydro.control.gains import GAIN_NAMES
from hydro.graph.processes import NodeSpec
from hydro.scenario.events import events_to_json
from hydro.scenario.spec import Scenario
from hydro.scenario.wiring import resolve

MODES: tuple[str, ...] = ("lockstep", "realtime")
#: SCHED_FIFO priority the runner gives the nodes on the chain's critical path — driver, modifier,
#: impedance filter, NPI controller (their ``realtime_priority``; 0: normal scheduling). The recorder keeps
#: the normal scheduler, and so does the task (it sends each reference a sample ahead) in lockstep; in
#: realtime it runs below the chain (:data:`TASK_PRIORITY_BELOW`). At the chain's priority they would take
#: the CPU the next hop needs.
#: Measured on the 2-core VM (lockstep, benchmark, 10 s, steal ~20 %, 3 interleaved runs each): 0.79-0.97x
#: real time; task at FIFO too 0.64-0.76x; all normal 0.56-0.62x.
REALTIME_PRIORITY = 20
#: How far below the chain the task runs at SCHED_FIFO in realtime mode (when the chain does): above every
#: normal process, so a loaded machine cannot starve it — at normal scheduling it waited up to 0.8 s for a
#: CPU under the test suite's busy loops, and the realtime chain, which needs its reference for every
#: sample, stalled with it (hydro.bench.stall_analysis: 134 stalls over 10 ms in 60 s, the longest 988 ms,
#: every one during a wait of the task) — and below the chain, so it never takes the CPU the next hop
#: needs. In lockstep it stays normal: there a late task only slows the chain, and with the chain flat out
#: at FIFO a FIFO task left too little of the second core for a node starting next to the graph (the
#: modifier swap test's new modifier did not get through its start-up in 60 s).
TASK_PRIORITY_BELOW = 10
#: How far above its own process a node's middleware threads run at SCHED_FIFO (their
#: ``middleware_priority``; when the chain runs at FIFO). Two lockstep graphs flat out at FIFO take both CPUs
#: of the two-core machine, and a process at normal scheduling then waited seconds for one: its participant
#: missed four announcements, and the others dropped it from the graph while it was alive (measured,
#: test_namespaces with cold compile caches: both recorders "left the graph" in 3 of 3 runs, and one graph
#: stalled for good in 1 of 3 — a reader never matched again). The middleware's threads only announce,
#: acknowledge and queue what arrives. The chain's own (driver, modifier, filter, NPI) run this far above
#: the chain; every process off the chain (:func:`off_chain_middleware_priority`) this far above itself and
#: always below the chain.
MIDDLEWARE_ABOVE = 5


def middleware_priority(realtime_priority: int) -> int:
    """The ``middleware_priority`` of the chain's nodes when the chain runs at ``realtime_priority``."""
    return min(99, realtime_priority + MIDDLEWARE_ABOVE) if realtime_priority > 0 else 0


def off_chain_middleware_priority(chain_priority: int, own_priority: int = 0) -> int:
    """Return the ``middleware_priority`` of a process off the chain.

    The process (recorder, task, the external driver's watch) runs at ``own_priority`` (0: normal) beside a
    chain at ``chain_priority``; its middleware goes :data:`MIDDLEWARE_ABOVE` above itself, above every
    normal thread of the machine (so a loaded machine does not drop it from the graph), and never at or
    above the chain (0 with the chain at normal scheduling).

    Issue 23: with every recorder's middleware at the chain's + 5 (25), a 10-minute healthy realtime run
    beside other graphs tripped the watchdog 477 times, the longest command gap 15.96 s, and the CPU in the
    19 s around it went to ``recorder/dds.ev.0`` (12.9 s): a thread off the chain above it can hold the
    chain off both CPUs for as long as it has work. Below the chain the worst it does is wait.
    """
    if chain_priority <= 0:
        return 0
    return max(1, min(own_priority + MIDDLEWARE_ABOVE, chain_priority - 1))


def graph_chain_priority(nodes: Iterable[NodeSpec]) -> int:
    """The chain's SCHED_FIFO priority in the graph ``nodes`` (the highest ``realtime_priority``; 0: off)."""
    return max((int(n.parameters.get("realtime_priority", 0)) for n in nodes), default=0)


#: Modifiers with their own executable (they publish environment_estimate).
ESTIMATION_NODES: dict[str, str] = {
    "indirect_adaptive": "indirect_adaptive",
    "offline_identification": "offline_identification",
}


#: What each executable subscribes to (topics of the chain, before remaps) — docs/graph.md.
_SUBSCRIBES: dict[str, tuple[str, ...]] = {
    "driver": (topics.VALVE_COMMAND,),
    "task": (topics.JOINT_STATES,),
    "modifier": (topics.TASK_REFERENCE, topics.POSITION_REFERENCE, topics.JOINT_STATES, topics.WRENCH),
    "impedance_filter": (topics.POSITION_REFERENCE, topics.JOINT_STATES, topics.WRENCH),
    "npi_controller": (topics.JOINT_STATES, topics.JOINT_SETPOINT),
    "robot_state": (topics.JOINT_STATES, topics.WRENCH),  # the arm for a viewer (tf), best effort
}
_SUBSCRIBES["indirect_adaptive"] = _SUBSCRIBES["offline_identification"] = _SUBSCRIBES["modifier"]
#: Readers a node keeps only until its first sample (docs/graph.md: the filter's joint states for its
#: bumpless start, a modifier's ear for the reference in force): not counted by a start gate — a driver
#: restarted after the graph ran would wait for them for ever (hydro_sim's gate waited for 5 joint_states
#: readers where 4 were left).
_AT_START_ONLY: dict[str, tuple[str, ...]] = {
    "impedance_filter": (topics.JOINT_STATES,),
    "modifier": (topics.POSITION_REFERENCE,),
}
_AT_START_ONLY["indirect_adaptive"] = _AT_START_ONLY["offline_identification"] = _AT_START_ONLY["modifier"]
#: The ``safety_state`` readers of every controller (transient-local and volatile:
#: ``hydro_bringup.qos.SAFETY_READER_QOS``), counted by the driver's gate: a controller that hears no state
#: holds from the margin on (``hydro.safety.hold.Freeze``), so in lockstep every one must have heard the state
#: before the first sample, or the graph would leave the in-process run it reproduces bit for bit.
SAFETY_READERS = 2
#: The executables that hold on the driver's safety state (``hydro_bringup.inputs.subscribe_safety``).
_READS_SAFETY = frozenset(
    {"task", "modifier", "indirect_adaptive", "offline_identification", "impedance_filter", "npi_controller"}
)
#: What each executable publishes per sample (diagnostics left out: many publishers, not a chain signal).
_PUBLISHES: dict[str, tuple[str, ...]] = {
    "driver": (topics.JOINT_STATES, topics.WRENCH, topics.ACTUATOR_STATES, topics.SAFETY_STATE),
    "task": (topics.TASK_REFERENCE,),
    "modifier": (topics.POSITION_REFERENCE,),
    "indirect_adaptive": (topics.POSITION_REFERENCE, topics.ENVIRONMENT_ESTIMATE),
    "offline_identification": (topics.POSITION_REFERENCE, topics.ENVIRONMENT_ESTIMATE),
    "impedance_filter": (topics.JOINT_SETPOINT,),
    "npi_controller": (topics.VALVE_COMMAND, topics.CONTROLLER_DIAGNOSTICS),
}


def subscribed(executable: str) -> tuple[str, ...]:
    """The chain topics ``executable`` subscribes to (before remaps; docs/graph.md)."""
    return _SUBSCRIBES.get(executable, ())


def kept_readers(nodes: Iterable[NodeSpec]) -> dict[str, int]:
    """Return the readers the graph ``nodes`` keep while they run, by topic (remaps applied).

    They are what a start gate counts — a reader a node drops after its first sample
    (:data:`_AT_START_ONLY`) is not there for a restarted driver.
    """
    counts: dict[str, int] = {}
    for node in nodes:
        remap = dict(node.remaps)
        dropped = _AT_START_ONLY.get(node.executable, ())
        for topic in _SUBSCRIBES.get(node.executable, ()):
            if topic not in dropped:
                topic = remap.get(topic, topic)
                counts[topic] = counts.get(topic, 0) + 1
        if node.executable in _READS_SAFETY:
            safety = remap.get(topics.SAFETY_STATE, topics.SAFETY_STATE)
            counts[safety] = counts.get(safety, 0) + SAFETY_READERS
    return counts


def start_gate(nodes: list[NodeSpec], mode: str, recorder: bool = True) -> list[str]:
    """Return the driver's ``start_gate`` for the graph ``nodes``.

    Every topic they publish per sample with the number of the readers the graph keeps on it (the nodes',
    remaps applied, plus the recorder's: :func:`kept_readers`), as 'topic=count'.

    Without it the first samples of a topic whose recorder subscription is not matched yet would be
    missing from the bag (the driver otherwise waits only for the subscribers of ``joint_states``). A reader
    that a node keeps only until its first sample is not counted: a driver restarted after the graph ran
    would never see it (docs/graph.md, "Driver restart"); the node is started all the same (in lockstep the
    driver re-sends t_0 until it is answered, in realtime the node starts at the first sample it holds).
    """
    published: set[str] = set()
    for node in nodes:
        remap = dict(node.remaps)
        for topic in _PUBLISHES.get(node.executable, ()):
            published.add(remap.get(topic, topic))
    counts = kept_readers(nodes)
    if mode == "lockstep":
        published.add(topics.CLOCK)
    return [f"{t}={counts.get(t, 0) + int(recorder)}" for t in sorted(published)]


#: A ROS parameter value as the node's parameter file holds it.
ParamValue = bool | str | float | list[float]


def _plain(value: object) -> ParamValue:
    """A value as a ROS parameter holds it (None → NaN, numbers → float, sequences → lists of float)."""
    if value is None:
        return math.nan
    if isinstance(value, bool | str):
        return value
    if isinstance(value, int | float):
        return float(value)
    assert isinstance(value, Iterable)
    return [float(v) for v in value]


def graph_for(
    scenario: Scenario, mode: str = "lockstep", realtime_priority: int = REALTIME_PRIORITY
) -> list[NodeSpec]:
    """Return the node processes (with parameters and remaps) that run ``scenario`` in clock ``mode``.

    Each runs at SCHED_FIFO ``realtime_priority`` once started (0: the normal scheduler).
    """
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if not 0 <= realtime_priority <= 99:
        raise ValueError(f"realtime_priority must be 0 (off) … 99, got {realtime_priority}")
    w = resolve(scenario)
    period, a2 = w.period, w.params.a2
    plant_file = "" if w.plant_file is None else str(w.plant_file)
    common: dict[str, Any] = {"control_period": period}
    # realtime: every node records when it did not serve its inputs (for hydro.bench.stall_analysis and
    # the benchmark)
    chain = {"realtime_priority": int(realtime_priority), "stall_report": mode == "realtime"}
    common["middleware_priority"] = middleware_priority(realtime_priority)

    driver = NodeSpec("hydro_sim", "driver", "hydro_sim", {
        **common, **chain, "mode": mode, "plant_params": plant_file, "seed": w.seed,
        "initial_position": _plain(w.start_joints),
        "plate_location": w.plate.x_e, "plate_stiffness": w.plate.k_e, "plate_damping": w.plate.c_e,
        "sensor_noise": w.sensor_noise,
        "plate_events": events_to_json(w.events, period),
    })  # fmt: skip

    force, position = w.force, w.position
    task_priority = max(0, realtime_priority - TASK_PRIORITY_BELOW) if mode == "realtime" else 0
    task = NodeSpec("hydro_control", "task", "task", {
        **common, "realtime_priority": task_priority, "stall_report": mode == "realtime",
        "middleware_priority": off_chain_middleware_priority(realtime_priority, task_priority),
        "mode": "cartesian", "a2": a2,
        "force.profile": force.kind, "force.value": force.value, "force.amplitude": force.amplitude,
        "force.frequency": force.frequency, "force.start_time": force.start_time,
        "position.profile": position.kind, "position.origin": _plain(w.origin),
        "position.xyz": _plain(position.xyz or [math.nan] * 3),
        "position.center": _plain(position.center or [math.nan] * 3),
        "position.radius": position.radius, "position.period": position.period,
        "position.phase": position.phase, "position.start_time": position.start_time,
    })  # fmt: skip

    filter_remaps: dict[str, str] = {}
    nodes = [driver, task]
    if w.modifier is None:
        filter_remaps = {"position_reference": "task_reference"}
    else:
        name = w.modifier.name
        parameters = {k: _plain(v) for k, v in w.modifier.parameters.items()}
        # a fresh graph has no other modifier to listen to before taking over (no discovery wait)
        modifier_params = {**common, **chain, "a2": a2, "takeover_wait": 0.0, **parameters}
        if name in ESTIMATION_NODES:
            nodes.append(NodeSpec("hydro_estimation", ESTIMATION_NODES[name], name, modifier_params))
        else:
            nodes.append(
                NodeSpec("hydro_control", "modifier", "modifier", {**modifier_params, "modifier": name})
            )

    target = w.target
    nodes.append(NodeSpec("hydro_control", "impedance_filter", "impedance_filter", {
        **common, **chain, "a2": a2, "form": target.form, "damping": "C",
        "M": _plain(target.M), "C": _plain(target.C), "K": _plain(target.K),
        "clamp_to_joint_limits": True,
    }, filter_remaps))  # fmt: skip

    # in lockstep no 0 V while an input is stale: the driver does not advance without the answer, and a 0 V
    # stamped with a sample whose answer it missed would be taken for it (NpiController._hold_safe)
    controller_params: dict[str, Any] = {
        **common, **chain, "plant_params": plant_file, "laws": list(w.laws), "stale_hold": mode == "realtime",
    }  # fmt: skip
    for joint, g in zip(topics.JOINT_NAMES, w.gains, strict=True):
        controller_params.update({f"{joint}.{n}": float(getattr(g, n)) for n in GAIN_NAMES})
    nodes.append(NodeSpec("hydro_control", "npi_controller", "npi_controller", controller_params))
    if mode == "lockstep":  # t_0 once every reader is there, the safety states' included (SAFETY_READERS)
        gate = {"start_gate": start_gate(nodes, mode, recorder=False)}
        nodes[0] = replace(driver, parameters={**driver.parameters, **gate})
    return nodes
