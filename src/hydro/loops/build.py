"""Run a :class:`~hydro.scenario.spec.Scenario` in process: plant + NPI positioners + PBIC outer loop.

The blocks are built from the scenario's :class:`~hydro.scenario.wiring.Wiring` (the one resolution the
graph reads too). The loop is the in-process runner's (:func:`hydro.loops.runner.run`) with the impedance
controller of Fig. 4.1 as the set-point source (:class:`hydro.loops.outer.ImpedanceSetpointSource`), or
the same computation fused (:func:`hydro.loops.force.run_force_loop`). Within one control period every
block works on the sample stamped t_k (docs/graph.md).
"""

from __future__ import annotations

import numpy as np

from hydro.control.controller import JointControllers
from hydro.impedance.force_axis import AXIS, SIGN
from hydro.loops.force import run_force_loop
from hydro.loops.outer import ImpedanceController, ImpedanceSetpointSource
from hydro.loops.runner import run
from hydro.plant.kinematics import forward_kinematics_rows
from hydro.plant.unimate import Plant
from hydro.scenario.result import ScenarioResult
from hydro.scenario.spec import Scenario
from hydro.scenario.wiring import Wiring, resolve

ENGINES: tuple[str, ...] = ("fused", "runner")


def build(scenario: Scenario | Wiring) -> tuple[Plant, JointControllers, ImpedanceSetpointSource]:
    """Plant (reset at the start), joint controllers and the set-point source of ``scenario``."""
    wiring = scenario if isinstance(scenario, Wiring) else resolve(scenario)
    params, period = wiring.params, wiring.period
    plant = Plant(params, seed=wiring.seed)
    plate = wiring.plate
    plant.set_environment(x_e=plate.x_e, k_e=plate.k_e, c_e=plate.c_e)
    plant.reset(np.array(wiring.start_joints, dtype=np.float64))
    controllers = JointControllers(
        list(wiring.laws), period, list(wiring.gains),
        resolution=np.asarray(params.encoder_resolution, dtype=np.float64),
    )  # fmt: skip
    modifier = None if wiring.modifier is None else wiring.modifier.make(period)
    controller = ImpedanceController(wiring.target, modifier, params.a2, period, wiring.joint_limits)
    source = ImpedanceSetpointSource(
        controller, wiring.force_setpoints(), wiring.references(),
        moving=wiring.moving, plant=plant, events=wiring.events,
    )  # fmt: skip
    return plant, controllers, source


def run_scenario(scenario: Scenario | Wiring, engine: str = "fused") -> ScenarioResult:
    """Run ``scenario`` for its duration and return the time series.

    ``engine``: ``"fused"`` (:func:`hydro.loops.force.run_force_loop`, two compiled calls per period) or
    ``"runner"`` (:func:`hydro.loops.runner.run` with the impedance controller as the set-point source);
    both compute the same numbers.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be 'fused' or 'runner', got {engine!r}")
    wiring = scenario if isinstance(scenario, Wiring) else resolve(scenario)
    plant, controllers, source = build(wiring)
    if engine == "runner":
        joints = run(plant, controllers, source, wiring.n_samples, wiring.period)
    else:
        joints = run_force_loop(plant, controllers, source, wiring.period)
    rec = source.record
    a2 = wiring.params.a2
    p = forward_kinematics_rows(np.ascontiguousarray(joints.q_true), a2)
    assert source.references is not None
    return ScenarioResult(
        t=joints.t, f=rec.f, f_r=source.f_r, f_ref=rec.f_ref, x=SIGN * p[:, AXIS], x_r=rec.x_r, x_d=rec.x_d,
        p=p, reference=source.references, q=joints.q, q_d=joints.q_d, u=joints.u,
        x_e_hat=rec.x_e_hat, k_e_hat=rec.k_e_hat, status=rec.status,
        x_e=wiring.final_plate.x_e, k_e=wiring.final_plate.k_e, sensor_noise=wiring.sensor_noise,
        settle_from=wiring.settle_from,
    )  # fmt: skip
