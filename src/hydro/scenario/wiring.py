"""A scenario resolved into the wired diagram of thesis Fig. 4.1: what every block gets, decided once.

:func:`resolve` turns a :class:`~hydro.scenario.spec.Scenario` into a frozen :class:`Wiring`. Everything
that runs a scenario reads it, so they cannot disagree: the in-process build
(``hydro.loops.build.build``), the graph's node parameters (``hydro.graph.compose.graph_for``), the result
read back from a bag (``hydro.graph.run.result_from_bag``); the simulated driver applies the plate
events it is handed with the same rules (``hydro.scenario.events``). The rules decided here:

- plant parameters: the scenario's file (or the packaged ``unimate.yaml``) with the scenario's sensor
  noise when it names one; the control period a whole number of the plant's integrator steps;
- start joints: given, or the inverse kinematics (3.9) of the named start / the tool position; the
  ``hold`` reference of the task is the tool position there, FK (3.8) of the start joints;
- the modifier block, or none (plain PBIC following a moving reference: :meth:`Scenario.modifier_parameters`);
- gains: the scenario's set with its overrides on joints 1–2, the ``extension`` set on joint 3;
- plate events on the sample grid (:func:`hydro.scenario.events.on_samples`), and the plate the run
  ends on.
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hydro.control.gains import Gains, load_gains
from hydro.impedance.target import TargetImpedance
from hydro.modifiers.base import Modifier
from hydro.modifiers.registry import make_modifier, regulation_start
from hydro.plant.kinematics import forward_kinematics, inverse_kinematics
from hydro.plant.params import PlantParams, load_params
from hydro.scenario.events import PlateEvent, on_samples
from hydro.scenario.profiles import ForceProfile, PositionProfile, force_series, position_series
from hydro.scenario.spec import STARTS, ParameterValue, Scenario

Triple = tuple[float, float, float]


@dataclass(frozen=True)
class Plate:
    """The plate (5.1): surface x_e [m] on the force axis, stiffness k_e [N/m], damping c_e [N s/m]."""

    x_e: float
    k_e: float
    c_e: float

    def changed(self, changes: Mapping[str, float]) -> Plate:
        """The plate after an event's ``changes``."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class ModifierBlock:
    """The force-reference modifier of the diagram: its name and complete parameters."""

    name: str
    parameters: Mapping[str, ParameterValue]

    def make(self, period: float) -> Modifier:
        """A fresh modifier at control period ``period`` [s]."""
        return make_modifier(self.name, dict(self.parameters), period=period)


@dataclass(frozen=True, eq=False)
class Wiring:
    """A scenario as the diagram runs it; SI units (``period`` in s, joints in rad, rad, m)."""

    name: str
    period: float  #: control period T [s]
    n_samples: int  #: samples k = 0 … n − 1 of the run
    seed: int  #: seed of the force-sensor noise
    plant_file: Path | None  #: the plant parameter file (None: the packaged unimate.yaml)
    params: PlantParams  #: the plant's parameters, sensor noise included
    start_joints: Triple  #: joint positions at t = 0
    origin: Triple  #: tool position at t = 0 (FK of the start joints): the ``hold`` reference
    plate: Plate  #: the plate at t = 0
    target: TargetImpedance  #: the impedance filter's target (per-axis M, C, K, form)
    modifier: ModifierBlock | None  #: the modifier block, or None (the filter follows the reference)
    laws: tuple[str, str, str]  #: position-control law per joint
    gains: tuple[Gains, Gains, Gains]  #: gains per joint
    force: ForceProfile  #: the task's force set-point f_r(t)
    position: PositionProfile  #: the task's reference of the free axes
    events: tuple[PlateEvent, ...]  #: plate changes as (sample, changes), in order
    final_plate: Plate  #: the plate the run ends on
    settle_from: float  #: time the last set-point change starts (step/sine start, else 0) [s]

    @property
    def duration(self) -> float:
        """The run's duration [s]: samples × period."""
        return self.n_samples * self.period

    @property
    def sensor_noise(self) -> float:
        """Amplitude of the uniform force-sensor noise [N]."""
        return float(self.params.sensor_noise)

    @property
    def moving(self) -> bool:
        """Whether the position reference changes with time (else row 0 holds for the whole run)."""
        return self.position.kind == "circle"

    @property
    def joint_limits(self) -> np.ndarray:
        """(3, 2) joint ranges the set-points are clamped to."""
        return np.column_stack([self.params.q_min, self.params.q_max])

    def force_setpoints(self) -> np.ndarray:
        """f_r(t_k) for every sample [N]."""
        return force_series(self.force, self.n_samples, self.period)

    def references(self) -> np.ndarray:
        """(n, 3) base-frame position reference of the free axes at every sample [m]."""
        return position_series(self.position, self.origin, self.n_samples, self.period)


class ShortRunWarning(UserWarning):
    """A run that ends before its modifier can regulate the force."""


def short_run(scenario: Scenario) -> str | None:
    """Return why ``scenario`` ends before its modifier can regulate, or None when it does not."""
    start = regulation_start(scenario.modifier.name, scenario.modifier_parameters())
    if start > 0.0 and scenario.duration <= start:
        return (
            f"scenario {scenario.name!r}: the run ends at {scenario.duration:g} s, before "
            f"{scenario.modifier.name} regulates (from {start:g} s: its identification steps): "
            "it regulates nothing"
        )
    return None


def resolve(scenario: Scenario) -> Wiring:
    """The wiring of ``scenario`` (ValueError naming the key when it cannot be wired).

    A run that ends before its modifier regulates is wired, with a :class:`ShortRunWarning`.
    """
    reason = short_run(scenario)
    if reason is not None:
        warnings.warn(reason, ShortRunWarning, stacklevel=2)
    params = load_params(scenario.plant.params)
    if scenario.plant.sensor_noise is not None:
        params = params.replace(sensor_noise=scenario.plant.sensor_noise)
    period = scenario.control_period
    params.steps_in(period, "control_period")
    q0 = start_joints(scenario, params.a2)
    p0 = forward_kinematics(np.array(q0, dtype=np.float64), params.a2)
    target = scenario.target_impedance()
    parameters = scenario.modifier_parameters()
    spec = scenario.controller
    gains = load_gains(spec.gains).with_(**spec.overrides)
    plate = Plate(scenario.plate.x_e, scenario.plate.k_e, scenario.plate.c_e)
    events = on_samples(scenario.events, period)
    final = plate
    for event in events:
        final = final.changed(event.changes)
    force = scenario.task.force
    return Wiring(
        name=scenario.name,
        period=period,
        n_samples=scenario.n_steps,
        seed=scenario.seed,
        plant_file=scenario.plant.params,
        params=params,
        start_joints=q0,
        origin=(float(p0[0]), float(p0[1]), float(p0[2])),
        plate=plate,
        target=target,
        modifier=None if parameters is None else ModifierBlock(scenario.modifier.name, parameters),
        laws=(spec.law, spec.law, spec.law),
        gains=(gains, gains, load_gains("extension")),
        force=force,
        position=scenario.task.position,
        events=events,
        final_plate=final,
        settle_from=force.start_time if force.kind != "constant" else 0.0,
    )


def start_joints(scenario: Scenario, a2: float) -> Triple:
    """Return the start joint vector: explicit, or from the IK (3.9).

    The IK is of the named start / the gap above the plate / the tool position.
    """
    plant = scenario.plant
    if plant.start == "q":
        assert plant.start_q is not None
        return plant.start_q
    if plant.start == "xyz":
        assert plant.start_xyz is not None
        p = np.array(plant.start_xyz, dtype=np.float64)
    else:
        if plant.start == "gap":
            assert plant.start_gap is not None
            x = scenario.plate.x_e - plant.start_gap  # x positive into the plate: above it is x < x_e
        else:
            x = scenario.plate.x_e + STARTS[plant.start]
        p = np.array([plant.reach, 0.0, -x])
    q, reachable = inverse_kinematics(p, a2, 0.0)
    if not reachable:
        raise ValueError(f"plant.start: tool position {p.tolist()} is not reachable")
    return (float(q[0]), float(q[1]), float(q[2]))
