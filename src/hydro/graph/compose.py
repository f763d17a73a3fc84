"""A scenario (``hydro.scenario.spec.Scenario``) as the node processes of the graph (GRAPH.md).

:func:`graph_for` maps each part of the scenario onto the parameters of the node that owns it, so that the
graph computes what the in-process runner (``hydro.scenario.core``) computes (bit for bit in lockstep):

- plant, plate, plate events, seed → ``hydro_sim/driver`` (start joints: the runner's ``start_joints``);
- task → ``hydro_control/task`` (the profiles; the ``hold`` origin = FK of the start joints);
- modifier → ``hydro_control/modifier`` (``modifier`` = the name), or ``hydro_estimation/indirect_adaptive``
  / ``offline_identification`` (they also publish ``environment_estimate``);
- impedance → ``hydro_control/impedance_filter`` (M, C, K, form of ``Scenario.target_impedance``, joint
  limits on, as the runner's controller);
- controller → ``hydro_control/npi_controller`` (the law on every joint, gains of joints 1-2 with the
  overrides, joint 3 the extension set).

Plain PBIC that follows a moving (non-``hold``) position reference has no modifier in the runner
(``ImpedanceController(modifier=None)``): then there is no modifier node and the filter reads
``task_reference`` directly (a remap).
"""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING, Any

from hydro import topics
from hydro.graph.processes import NodeSpec

if TYPE_CHECKING:
    from hydro.scenario.spec import Scenario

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

#: Modifiers with their own executable (they publish environment_estimate).
ESTIMATION_NODES: dict[str, str] = {
    "indirect_adaptive": "indirect_adaptive",
    "offline_identification": "offline_identification",
}


#: What each executable subscribes to (topics of the chain, before remaps) — GRAPH.md.
_SUBSCRIBES: dict[str, tuple[str, ...]] = {
    "driver": (topics.VALVE_COMMAND,),
    "task": (topics.JOINT_STATES,),
    "modifier": (topics.TASK_REFERENCE, topics.POSITION_REFERENCE, topics.JOINT_STATES, topics.WRENCH),
    "impedance_filter": (topics.POSITION_REFERENCE, topics.JOINT_STATES, topics.WRENCH),
    "npi_controller": (topics.JOINT_STATES, topics.JOINT_SETPOINT),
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


def _plain(value: Any) -> Any:
    """Parameter value as a ROS parameter holds it (None → NaN, tuples → lists of float)."""
    if value is None:
        return math.nan
    if isinstance(value, bool | str):
        return value
    if isinstance(value, int | float):
        return float(value)
    return [float(v) for v in value]


def graph_for(
    scenario: Scenario, mode: str = "lockstep", realtime_priority: int = REALTIME_PRIORITY
) -> list[NodeSpec]:
    """The node processes (with parameters and remaps) that run ``scenario`` in clock ``mode``, each at
    SCHED_FIFO ``realtime_priority`` once started (0: the normal scheduler)."""
    from hydro.control.gains import GAIN_NAMES, load_gains
    from hydro.modifiers.registry import default_parameters
    from hydro.plant import load_params
    from hydro.plant.kinematics import forward_kinematics
    from hydro.scenario.core import start_joints

    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    period = scenario.control_period
    params = load_params(scenario.plant.params)
    plant_file = "" if scenario.plant.params is None else str(scenario.plant.params)
    q0 = start_joints(scenario, params.a2)
    if not 0 <= realtime_priority <= 99:
        raise ValueError(f"realtime_priority must be 0 (off) … 99, got {realtime_priority}")
    common = {"control_period": period}
    # realtime: every node records when it did not serve its inputs (hydro.graph.stalls), for the benchmark
    chain = {"realtime_priority": int(realtime_priority), "stall_report": mode == "realtime"}
    noise = params.sensor_noise if scenario.plant.sensor_noise is None else scenario.plant.sensor_noise

    driver = NodeSpec("hydro_sim", "driver", "hydro_sim", {
        **common, **chain, "mode": mode, "plant_params": plant_file, "seed": scenario.seed,
        "initial_position": [float(v) for v in q0],
        "plate_location": scenario.plate.x_e, "plate_stiffness": scenario.plate.k_e,
        "plate_damping": scenario.plate.c_e,
        "sensor_noise": noise,
        "plate_events": json.dumps([
            {"t": e.t, **{k: getattr(e, k) for k in ("x_e", "k_e", "c_e") if getattr(e, k) is not None}}
            for e in scenario.events
        ]),
    })  # fmt: skip

    force, position = scenario.task.force, scenario.task.position
    origin = forward_kinematics(q0, params.a2)
    task_priority = max(0, realtime_priority - TASK_PRIORITY_BELOW) if mode == "realtime" else 0
    task = NodeSpec("hydro_control", "task", "task", {
        **common, "realtime_priority": task_priority, "stall_report": mode == "realtime",
        "mode": "cartesian", "a2": params.a2,
        "force.profile": force.kind, "force.value": force.value, "force.amplitude": force.amplitude,
        "force.frequency": force.frequency, "force.start_time": force.start_time,
        "position.profile": position.kind, "position.origin": [float(v) for v in origin],
        "position.xyz": _plain(position.xyz or [math.nan] * 3),
        "position.center": _plain(position.center or [math.nan] * 3),
        "position.radius": position.radius, "position.period": position.period,
        "position.phase": position.phase, "position.start_time": position.start_time,
    })  # fmt: skip

    target = scenario.target_impedance()
    filter_remaps: dict[str, str] = {}
    nodes = [driver, task]
    name = scenario.modifier.name
    if name == "none" and position.kind != "hold":
        filter_remaps = {"position_reference": "task_reference"}
    else:
        overrides = {k: _plain(v) for k, v in scenario.modifier.parameters.items()}
        if "target_stiffness" in default_parameters(name) and "target_stiffness" not in overrides:
            overrides["target_stiffness"] = float(target.K[2])
        # a fresh graph has no other modifier to listen to before taking over (no discovery wait)
        modifier_params = {**common, **chain, "a2": params.a2, "takeover_wait": 0.0, **overrides}
        if name in ESTIMATION_NODES:
            nodes.append(NodeSpec("hydro_estimation", ESTIMATION_NODES[name], name, modifier_params))
        else:
            nodes.append(
                NodeSpec("hydro_control", "modifier", "modifier", {**modifier_params, "modifier": name})
            )

    nodes.append(NodeSpec("hydro_control", "impedance_filter", "impedance_filter", {
        **common, **chain, "a2": params.a2, "form": target.form, "damping": "C",
        "M": _plain(target.M), "C": _plain(target.C), "K": _plain(target.K),
        "clamp_to_joint_limits": True,
    }, filter_remaps))  # fmt: skip

    spec = scenario.controller
    gains = load_gains(spec.gains).with_(**spec.overrides)
    joint_gains = (gains, gains, load_gains("extension"))
    controller_params: dict[str, Any] = {
        **common, **chain, "plant_params": plant_file, "laws": [spec.law] * 3
    }
    for joint, g in zip(("joint_1", "joint_2", "joint_3"), joint_gains, strict=True):
        controller_params.update({f"{joint}.{n}": float(getattr(g, n)) for n in GAIN_NAMES})
    nodes.append(NodeSpec("hydro_control", "npi_controller", "npi_controller", controller_params))
    return nodes
