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
#: sample, stalled with it (hydro.graph.stalls: 134 stalls over 10 ms in 60 s, the longest 988 ms, every one
#: during a wait of the task) — and below the chain, so it never takes the CPU the next hop needs. In
#: lockstep it stays normal: there a late task only slows the chain, and with the chain flat out at FIFO a
#: FIFO task left too little of the second core for a node starting next to the graph (the modifier swap
#: test's new modifier did not get through its start-up in 60 s).
TASK_PRIORITY_BELOW = 10
#: How far above the chain every node's middleware threads run at SCHED_FIFO (their ``middleware_priority``;
#: when the chain does), the recorder's and the task's included. Two lockstep graphs flat out at FIFO take
#: both CPUs of the two-core machine, and a process at normal scheduling then waited seconds for one: its
#: participant missed four announcements, and the others dropped it from the graph while it was alive
#: (measured, test_namespaces with cold compile caches: both recorders "left the graph" in 3 of 3 runs, and
#: one graph stalled for good in 1 of 3 — a reader never matched again). The middleware's threads only
#: announce, acknowledge and queue what arrives: above the chain they take little of its CPU.
MIDDLEWARE_ABOVE = 5


def middleware_priority(realtime_priority: int) -> int:
    """The ``middleware_priority`` of every node of a graph whose chain runs at ``realtime_priority``."""
    return min(99, realtime_priority + MIDDLEWARE_ABOVE) if realtime_priority > 0 else 0


def graph_middleware_priority(nodes: Iterable[NodeSpec]) -> int:
    """The ``middleware_priority`` the graph's nodes run at, for a node beside them (recorder, watch)."""
    return max((int(n.parameters.get("middleware_priority", 0)) for n in nodes), default=0)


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
#: What each executable publishes per sample (diagnostics left out: many publishers, not a chain signal).
_PUBLISHES: dict[str, tuple[str, ...]] = {
    "driver": (topics.JOINT_STATES, topics.WRENCH, topics.ACTUATOR_STATES),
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


def start_gate(nodes: list[NodeSpec], mode: str, recorder: bool = True) -> list[str]:
    """The driver's ``start_gate`` for the graph ``nodes``: every topic they publish per sample with the
    number of its subscribers (the nodes', remaps applied, plus the recorder's), as 'topic=count'.

    Without it the first samples of a topic whose recorder subscription is not matched yet would be
    missing from the bag (the driver otherwise waits only for the subscribers of ``joint_states``).
    """
    published: set[str] = set()
    counts: dict[str, int] = {}
    for node in nodes:
        remap = dict(node.remaps)
        for topic in _PUBLISHES.get(node.executable, ()):
            published.add(remap.get(topic, topic))
        for topic in _SUBSCRIBES.get(node.executable, ()):
            topic = remap.get(topic, topic)
            counts[topic] = counts.get(topic, 0) + 1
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
    """The node processes (with parameters and remaps) that run ``scenario`` in clock ``mode``, each at
    SCHED_FIFO ``realtime_priority`` once started (0: the normal scheduler)."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    if not 0 <= realtime_priority <= 99:
        raise ValueError(f"realtime_priority must be 0 (off) … 99, got {realtime_priority}")
    w = resolve(scenario)
    period, a2 = w.period, w.params.a2
    plant_file = "" if w.plant_file is None else str(w.plant_file)
    common: dict[str, Any] = {"control_period": period}
    # realtime: every node records when it did not serve its inputs (hydro.graph.stalls), for the benchmark
    chain = {"realtime_priority": int(realtime_priority), "stall_report": mode == "realtime"}
    common["middleware_priority"] = middleware_priority(realtime_priority)  # the task's too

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

    controller_params: dict[str, Any] = {**common, **chain, "plant_params": plant_file, "laws": list(w.laws)}
    for joint, g in zip(topics.JOINT_NAMES, w.gains, strict=True):
        controller_params.update({f"{joint}.{n}": float(getattr(g, n)) for n in GAIN_NAMES})
    nodes.append(NodeSpec("hydro_control", "npi_controller", "npi_controller", controller_params))
    return nodes
