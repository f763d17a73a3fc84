"""Run a :class:`~hydro.scenario.spec.Scenario` in process: plant + NPI positioners + PBIC outer loop.

The loop is the in-process runner's (:func:`hydro.scenario.runner.run`); the set-point source here is
the impedance controller of Fig. 4.1 (:class:`hydro.impedance.pbic.ImpedanceController`) fed with the
scenario's profiles, which also records the force-axis signals and applies the plate events. Within one
control period every block works on the sample stamped t_k (COMMON.md).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from hydro.scenario.profiles import force_series, position_series
from hydro.scenario.spec import STARTS, Scenario

#: Index of z in the base frame and the sign of x = −z (COMMON.md force axis).
_Z = 2
#: Modifiers that report environment estimates (x̂_e, k̂_e).
ESTIMATORS: tuple[str, ...] = ("known_environment", "offline_identification", "indirect_adaptive")


@dataclass(frozen=True)
class ScenarioResult:
    """Time series of one scenario run, one row per control period k (sample t_k, set-points for it)."""

    t: np.ndarray  #: (n,) s
    f: np.ndarray  #: (n,) measured force, N (≥ 0 in compression)
    f_r: np.ndarray  #: (n,) force set-point of the task, N
    f_ref: np.ndarray  #: (n,) force set-point fed to the filter (pre-amplified / identification phases), N
    x: np.ndarray  #: (n,) true tool position on the force axis (x = −z), m
    x_r: np.ndarray  #: (n,) position reference on the force axis, m
    x_d: np.ndarray  #: (n,) filter output X_d on the force axis, m
    p: np.ndarray  #: (n, 3) true tool position, base frame, m
    reference: np.ndarray  #: (n, 3) position reference of the free axes, base frame, m
    q: np.ndarray  #: (n, 3) encoder joint positions
    q_d: np.ndarray  #: (n, 3) joint set-points
    u: np.ndarray  #: (n, 3) valve commands, V
    x_e_hat: np.ndarray  #: (n,) plate location estimate, m (NaN without one)
    k_e_hat: np.ndarray  #: (n,) plate stiffness estimate, N/m (NaN without one)
    status: np.ndarray  #: (n,) joint set-point status bits (clamping)
    x_e: float = 0.13  #: true plate location at the end, m
    k_e: float = 70_000.0  #: true plate stiffness at the end, N/m
    sensor_noise: float = 0.0  #: sensor noise amplitude, N
    settle_from: float = 0.0  #: time the last set-point change starts (step/sine start), s

    def save_npz(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, Any] = {f.name: np.asarray(getattr(self, f.name)) for f in fields(self)}
        np.savez_compressed(path, **arrays)
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> ScenarioResult:
        with np.load(path) as data:
            values: dict[str, Any] = {}
            for f in fields(cls):
                value = data[f.name]
                values[f.name] = float(value) if value.ndim == 0 else value
            return cls(**values)

    def metrics(self) -> dict[str, float | None]:
        """Force metrics of the run (:func:`hydro.scenario.metrics.force_metrics`)."""
        from hydro.scenario.metrics import force_metrics

        return force_metrics(self)


def start_joints(scenario: Scenario, a2: float) -> np.ndarray:
    """Start joint vector: explicit, or the IK (3.9) of the named start / tool position."""
    from hydro.plant.kinematics import inverse_kinematics

    plant = scenario.plant
    if plant.start == "q":
        assert plant.start_q is not None
        return np.array(plant.start_q, dtype=np.float64)
    if plant.start == "xyz":
        assert plant.start_xyz is not None
        p = np.array(plant.start_xyz, dtype=np.float64)
    else:
        x = scenario.plate.x_e + STARTS[plant.start]
        p = np.array([plant.reach, 0.0, -x])
    q, reachable = inverse_kinematics(p, a2, 0.0)
    if not reachable:
        raise ValueError(f"plant.start: tool position {p.tolist()} is not reachable")
    return np.asarray(q, dtype=np.float64)


class _Source:
    """The runner's set-point source: profiles → impedance controller, recording, plate events."""

    def __init__(self, controller: Any, plant: Any, scenario: Scenario, f_r: np.ndarray,
                 reference: np.ndarray, moving: bool) -> None:  # fmt: skip
        n = f_r.size
        self.controller, self.plant, self.f_r, self.reference = controller, plant, f_r, reference
        self.moving = moving
        self.events = list(scenario.events)
        self.period = scenario.control_period
        self.f = np.zeros(n)
        self.f_ref = np.zeros(n)
        self.x_r = np.zeros(n)
        self.x_d = np.zeros(n)
        self.x_e_hat = np.full(n, np.nan)
        self.k_e_hat = np.full(n, np.nan)
        self.status = np.zeros(n, dtype=np.int64)
        self.has_estimates = controller.modifier is not None and controller.modifier.name in ESTIMATORS
        self.plate = {"x_e": scenario.plate.x_e, "k_e": scenario.plate.k_e}

    def __call__(self, k: int, t: float, m: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        c = self.controller
        f = float(m.force)
        if k == 0:
            c.reset(m.q, m.qd, f, float(self.f_r[0]), self.reference[0])
        while self.events and self.events[0].t <= k * self.period + 1e-12:
            event = self.events.pop(0)
            self.plant.set_environment(x_e=event.x_e, k_e=event.k_e, c_e=event.c_e)
            self.plate.update({k: v for k, v in (("x_e", event.x_e), ("k_e", event.k_e)) if v is not None})
        sp = c.step(m.q, m.qd, f, float(self.f_r[k]), self.reference[k] if self.moving else None)
        self.f[k] = f
        self.f_ref[k] = c.f_ref
        self.x_r[k] = c.x_r
        self.x_d[k] = -c.x_d[_Z]
        if self.has_estimates:
            estimates = c.modifier.estimates()
            self.x_e_hat[k] = estimates.get("x_e_hat", np.nan)
            self.k_e_hat[k] = estimates.get("k_e_hat", np.nan)
        self.status[k] = sp.status
        return sp.theta, sp.theta_dot, sp.theta_ddot


def build(scenario: Scenario) -> tuple[Any, Any, _Source]:
    """Plant (reset at the start), joint controllers and the set-point source of ``scenario``."""
    from hydro.control.controller import JointControllers
    from hydro.control.gains import load_gains
    from hydro.impedance.pbic import ImpedanceController
    from hydro.modifiers import make_modifier
    from hydro.plant import Plant, load_params
    from hydro.plant.kinematics import forward_kinematics

    params = load_params(scenario.plant.params)
    if scenario.plant.sensor_noise is not None:
        params = params.replace(sensor_noise=scenario.plant.sensor_noise)
    plant = Plant(params, seed=scenario.seed)
    plate = scenario.plate
    plant.set_environment(x_e=plate.x_e, k_e=plate.k_e, c_e=plate.c_e)
    q0 = start_joints(scenario, params.a2)
    plant.reset(q0)

    spec = scenario.controller
    gains = load_gains(spec.gains).with_(**spec.overrides)
    controllers = JointControllers(
        [spec.law] * 3, scenario.control_period, [gains, gains, load_gains("extension")],
        resolution=np.asarray(params.encoder_resolution, dtype=np.float64),
    )  # fmt: skip

    target = scenario.target_impedance()
    position = scenario.task.position
    modifier = None
    if scenario.modifier.name != "none" or position.kind == "hold":
        modifier = make_modifier(
            scenario.modifier.name, dict(scenario.modifier.parameters),
            period=scenario.control_period, target_stiffness=float(target.K[_Z]),
        )  # fmt: skip
    elif scenario.modifier.parameters:
        raise ValueError("modifier.parameters: plain PBIC following a moving position reference takes none")
    limits = np.column_stack([params.q_min, params.q_max])
    controller = ImpedanceController(target, modifier, params.a2, scenario.control_period, limits)

    n = scenario.n_steps
    origin_array = forward_kinematics(q0, params.a2)
    origin = (float(origin_array[0]), float(origin_array[1]), float(origin_array[2]))
    f_r = force_series(scenario.task.force, n, scenario.control_period)
    reference = position_series(position, origin, n, scenario.control_period)
    source = _Source(controller, plant, scenario, f_r, reference, moving=position.kind == "circle")
    return plant, controllers, source


def run_scenario(scenario: Scenario, engine: str = "fused") -> ScenarioResult:
    """Run ``scenario`` for its duration and return the time series.

    ``engine``: ``"fused"`` (:func:`hydro.scenario.force_loop.run_force_loop`, two compiled calls per
    period) or ``"runner"`` (:func:`hydro.scenario.runner.run` with the impedance controller as the
    set-point source); both compute the same numbers.
    """
    import math

    from hydro.plant.kinematics import forward_kinematics
    from hydro.scenario.force_loop import run_force_loop
    from hydro.scenario.runner import run

    plant, controllers, source = build(scenario)
    a2 = plant.params.a2
    if engine == "runner":
        result = run(plant, controllers, source, scenario.n_steps, scenario.control_period)
        t, q_true, q, q_d, u = result.t, result.q_true, result.q, result.q_d, result.u
        f, f_ref, x_r, x_d = source.f, source.f_ref, source.x_r, source.x_d
        x_e_hat, k_e_hat, status = source.x_e_hat, source.k_e_hat, source.status
    elif engine == "fused":
        events = []
        for event in scenario.events:
            k = math.ceil(event.t / scenario.control_period - 1e-9)
            changes = {name: getattr(event, name) for name in ("x_e", "k_e", "c_e")}
            events.append((k, {name: value for name, value in changes.items() if value is not None}))
            source.plate.update({n: v for n, v in changes.items() if v is not None and n != "c_e"})
        rec = run_force_loop(
            plant, controllers, source.controller, source.f_r, source.reference, source.moving, events,
            scenario.control_period, source.has_estimates,
        )  # fmt: skip
        t, q_true, q, q_d, u = rec.t, rec.q_true, rec.block("q"), rec.block("q_d"), rec.block("u")
        f, f_ref, x_r, x_d = rec.f, rec.f_ref, rec.x_r, rec.x_d
        x_e_hat, k_e_hat, status = rec.x_e_hat, rec.k_e_hat, rec.status
    else:
        raise ValueError(f"engine must be 'fused' or 'runner', got {engine!r}")
    p = np.array([forward_kinematics(np.ascontiguousarray(row), a2) for row in q_true])
    force = scenario.task.force
    return ScenarioResult(
        t=t, f=f, f_r=source.f_r, f_ref=f_ref, x=-p[:, _Z], x_r=x_r, x_d=x_d, p=p,
        reference=source.reference, q=q, q_d=q_d, u=u, x_e_hat=x_e_hat, k_e_hat=k_e_hat, status=status,
        x_e=source.plate["x_e"], k_e=source.plate["k_e"], sensor_noise=float(plant.params.sensor_noise),
        settle_from=force.start_time if force.kind != "constant" else 0.0,
    )  # fmt: skip
