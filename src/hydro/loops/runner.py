"""In-process closed loop: plant + per-joint position controllers + a set-point source, at the control period.

One control period k (t_k = k·T), as on the thesis's single control computer:

1. ``measurement = plant.measure()`` — the sample stamped t_k (encoder-quantised positions);
2. ``q_d, qd_d, qdd_d = setpoints(k, t_k, measurement)`` — joint set-points with velocity and acceleration.
   A :class:`Trajectory` (precomputed arrays) is the simplest source; an outer loop (the impedance filter of
   ch. 4.1) is any callable with this signature, computing the set-point from the same sample;
3. ``u = controllers.step(t_k, measurement.q, q_d, qd_d, qdd_d)``;
4. ``plant.advance(u, T)`` — hold u for one period.

The runner records every period and returns a :class:`RunResult`, which writes itself to ``.npz`` or CSV.
"""

from __future__ import annotations

import csv
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Protocol

import numpy as np

from hydro.base.clock import CONTROL_PERIOD, sample_time
from hydro.control.controller import LOG_FIELDS, JointControllers


class Measurement(Protocol):
    """What the loops read of a plant's sample k (``hydro.plant.unimate.Measurement``)."""

    @property
    def t(self) -> float:
        """The sample time t_k [s]."""
        ...
    @property
    def q(self) -> np.ndarray:
        """The measured (encoder-quantised) joint positions."""
        ...
    @property
    def qd(self) -> np.ndarray:
        """The measured joint velocities."""
        ...
    @property
    def force(self) -> float:
        """The measured contact force [N]."""
        ...


class PlantLike(Protocol):
    """The part of ``hydro.plant.Plant`` the runner uses."""

    def advance(self, u: np.ndarray, duration: float) -> None:
        """Hold the valve command ``u`` for ``duration`` [s]."""
        ...
    def measure(self) -> Measurement:
        """Return the sample at the plant's current time."""
        ...
    @property
    def true_state(self) -> np.ndarray:
        """The plant's full true state vector."""
        ...


#: ``setpoints(k, t_k, measurement) -> (θ_d, θ̇_d, θ̈_d)``: the set-points of period k from its sample.
SetpointSource = Callable[[int, float, Measurement], tuple[np.ndarray, np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Trajectory:
    """Precomputed joint set-points, one row per control period (shape (n, joints) each, SI)."""

    q_d: np.ndarray
    qd_d: np.ndarray
    qdd_d: np.ndarray

    def __post_init__(self) -> None:
        if not (self.q_d.shape == self.qd_d.shape == self.qdd_d.shape) or self.q_d.ndim != 2:
            raise ValueError(f"q_d, qd_d, qdd_d must have one shape (n, joints), got {self.q_d.shape}")
        for name in ("q_d", "qd_d", "qdd_d"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise ValueError(f"{name} must be finite")

    def __len__(self) -> int:
        return int(self.q_d.shape[0])

    def __call__(
        self, k: int, t: float, measurement: Measurement
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return row ``k`` of the set-points (q_d, qd_d, qdd_d)."""
        return self.q_d[k], self.qd_d[k], self.qdd_d[k]

    @classmethod
    def hold_except(
        cls, q0: np.ndarray, joint: int, q_d: np.ndarray, qd_d: np.ndarray, qdd_d: np.ndarray
    ) -> Trajectory:
        """Every joint held at ``q0`` except ``joint``, which follows ``q0[joint] + q_d`` (relative)."""
        n = len(q_d)
        rows = np.tile(np.asarray(q0, dtype=np.float64), (n, 1))
        rows[:, joint] += q_d
        vel = np.zeros_like(rows)
        acc = np.zeros_like(rows)
        vel[:, joint] = qd_d
        acc[:, joint] = qdd_d
        return cls(rows, vel, acc)


@dataclass(frozen=True)
class RunResult:
    """Time series of one closed-loop run, one row per control period (sample t_k and the command for it)."""

    t: np.ndarray  #: (n,) s
    q_d: np.ndarray  #: (n, J) set-point
    qd_d: np.ndarray  #: (n, J) set-point velocity
    q: np.ndarray  #: (n, J) measured (encoder) position
    q_true: np.ndarray  #: (n, J) true position
    qd_est: np.ndarray  #: (n, J) the controllers' velocity estimate
    u: np.ndarray  #: (n, J) valve command, V (saturated)
    integral: np.ndarray  #: (n, J) each law's integral state after the step
    n_fired: np.ndarray  #: (n, J) NPI augmentations so far

    def save_npz(self, path: str | Path) -> Path:
        """Write every field to a compressed ``.npz`` at ``path``; return the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(path, **{f.name: getattr(self, f.name) for f in fields(self)})
        return path

    def save_csv(self, path: str | Path) -> Path:
        """One row per period; joint columns suffixed _1.._J."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        names = [f.name for f in fields(self) if f.name != "t"]
        n_joints = self.q.shape[1]
        header = ["t"] + [f"{name}_{j + 1}" for name in names for j in range(n_joints)]
        table = np.column_stack([self.t] + [getattr(self, name) for name in names])
        with open(path, "w", newline="", encoding="utf-8") as stream:
            writer = csv.writer(stream)
            writer.writerow(header)
            writer.writerows(table.tolist())
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> RunResult:
        """Read a result written by :meth:`save_npz`."""
        with np.load(path) as data:
            return cls(**{f.name: data[f.name] for f in fields(cls)})


def run(
    plant: PlantLike,
    controllers: JointControllers,
    setpoints: SetpointSource,
    n_steps: int,
    dt: float = CONTROL_PERIOD,
    joints_true: Callable[[np.ndarray], np.ndarray] | None = None,
) -> RunResult:
    """Close the loop for ``n_steps`` control periods of ``dt`` starting from the plant's current state.

    ``joints_true`` maps ``plant.true_state`` to the true joint positions (default: its first J entries).
    """
    if n_steps < 1:
        raise ValueError(f"n_steps must be >= 1, got {n_steps}")
    if abs(controllers.dt - dt) > 1e-15:
        raise ValueError(f"controllers.dt must equal dt = {dt}, got {controllers.dt}")
    J = controllers.n_joints
    t = np.empty(n_steps)
    q_true = np.empty((n_steps, J))
    log = np.empty((n_steps, len(LOG_FIELDS) * J))
    true_of = joints_true or (lambda state: state[:J])
    for k in range(n_steps):
        m = plant.measure()
        t_k = sample_time(k, dt)  # what a node forms from the stamp (docs/graph.md); not the plant clock
        target, velocity, acceleration = setpoints(k, t_k, m)
        u_k = controllers.step_logged(t_k, m.q, target, velocity, acceleration, log[k])
        t[k] = t_k
        q_true[k] = true_of(plant.true_state)
        plant.advance(u_k, dt)
    blocks = {name: log[:, i * J : (i + 1) * J].copy() for i, name in enumerate(LOG_FIELDS)}
    return RunResult(t=t, q_true=q_true, **blocks)
