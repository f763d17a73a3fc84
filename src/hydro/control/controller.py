"""Joint position controllers as a block: explicit state, explicit parameters, one ``step`` per period.

:class:`JointControllers` holds one law per joint (any mix of the laws of ch. 4.2), the encoder-edge
velocity estimate of each joint, and their state. ``step`` is a single compiled call
(:func:`controller_tick`) so the same block runs in the in-process runner, in a ROS node and in a test.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import NamedTuple

import numpy as np
from numba import njit

from hydro.control.gains import LAWS, Gains, gains_vector, law_id, load_gains, load_velocity_window
from hydro.control.laws import N_GAINS, N_LAW_STATE, S_INTEGRAL, S_N_FIRED, law_step
from hydro.control.velocity import N_EDGES, N_ESTIMATOR_STATE, estimate_velocity

#: Encoder resolutions of the Unimate (thesis ch. 3): 0.028°, 0.028°, 0.105 mm. The plant's parameter file
#: is the source of truth when a plant is present; this default serves plant-free use and tests.
DEFAULT_RESOLUTION = np.array([np.deg2rad(0.028), np.deg2rad(0.028), 0.105e-3])


#: Columns of the per-joint configuration array: the gains, then the encoder resolution and velocity window.
C_RESOLUTION = N_GAINS
C_WINDOW = N_GAINS + 1
N_CONFIG = N_GAINS + 2
#: Columns of the per-joint state array: law state, estimator state, edge times, edge positions.
X_ESTIMATOR = N_LAW_STATE
X_EDGE_T = X_ESTIMATOR + N_ESTIMATOR_STATE
X_EDGE_Q = X_EDGE_T + N_EDGES
N_STATE = X_EDGE_Q + N_EDGES


@njit(cache=True, inline="always")
def controller_tick(
    laws: np.ndarray,
    config: np.ndarray,
    state: np.ndarray,
    t: float,
    dt: float,
    q: np.ndarray,
    q_d: np.ndarray,
    qd_d: np.ndarray,
    qdd_d: np.ndarray,
    out: np.ndarray,
) -> None:
    """One control period for every joint: velocity estimate from ``q`` (encoder), then the law's output.

    ``config`` (joints, N_CONFIG) and ``state`` (joints, N_STATE) hold one row per joint (column layout:
    ``C_*`` and ``X_*``); ``out`` (2, joints) receives u (V) and the velocity estimate.
    """
    for j in range(laws.shape[0]):
        row = state[j]
        qd_est = estimate_velocity(
            row[X_ESTIMATOR:X_EDGE_T], row[X_EDGE_T:X_EDGE_Q], row[X_EDGE_Q:N_STATE], t, q[j],
            config[j, C_RESOLUTION], config[j, C_WINDOW],
        )  # fmt: skip
        out[1, j] = qd_est
        out[0, j] = law_step(
            laws[j], config[j, :N_GAINS], row[:N_LAW_STATE], q_d[j] - q[j], qd_est, qd_d[j], qdd_d[j], dt
        )


#: Columns of a log row written by :func:`controller_tick_logged`, each a block of ``joints`` values.
LOG_FIELDS: tuple[str, ...] = ("q_d", "qd_d", "q", "u", "qd_est", "integral", "n_fired")


@njit(cache=True, inline="always")
def controller_tick_logged(
    laws: np.ndarray,
    config: np.ndarray,
    state: np.ndarray,
    t: float,
    dt: float,
    q: np.ndarray,
    q_d: np.ndarray,
    qd_d: np.ndarray,
    qdd_d: np.ndarray,
    out: np.ndarray,
    log_row: np.ndarray,
) -> None:
    """Run :func:`controller_tick`, then log the period's inputs, outputs and law state.

    They go into ``log_row`` (blocks of :data:`LOG_FIELDS`).
    """
    controller_tick(laws, config, state, t, dt, q, q_d, qd_d, qdd_d, out)
    n = laws.shape[0]
    for j in range(n):
        log_row[j] = q_d[j]
        log_row[n + j] = qd_d[j]
        log_row[2 * n + j] = q[j]
        log_row[3 * n + j] = out[0, j]
        log_row[4 * n + j] = out[1, j]
        log_row[5 * n + j] = state[j, S_INTEGRAL]
        log_row[6 * n + j] = state[j, S_N_FIRED]


class KernelArrays(NamedTuple):
    """The arrays of :class:`JointControllers` that the compiled ticks read and write.

    Read and written by :func:`controller_tick` and the fused loops (:mod:`hydro.loops.position`,
    :mod:`hydro.loops.force`), in their argument order.
    """

    law_ids: np.ndarray  #: (joints,) int64: each joint's law (:func:`hydro.control.gains.law_id`)
    config: np.ndarray  #: (joints, N_CONFIG): gains, encoder resolution, velocity window
    state: np.ndarray  #: (joints, N_STATE): advanced in place by every tick
    out: np.ndarray  #: (2, joints): the tick's valve voltages and velocity estimates, written in place


class JointControllers:
    """Per-joint position controllers (thesis ch. 4.2).

    Parameters
    ----------
    laws : one law name for all joints, or one per joint (names in :data:`hydro.control.gains.LAWS`)
    dt : control period Δt (s)
    gains : one :class:`Gains` for all joints or one per joint (default: the thesis's simulation set)
    resolution : encoder resolution per joint (rad or m); default :data:`DEFAULT_RESOLUTION`
    window : velocity-estimate window (s); default from ``gains.yaml``
    n_joints : number of joints (3 for the Unimate)
    """

    def __init__(
        self,
        laws: str | Sequence[str],
        dt: float,
        gains: Gains | Sequence[Gains] | None = None,
        resolution: np.ndarray | None = None,
        window: float | None = None,
        n_joints: int = 3,
    ) -> None:
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0, got {dt}")
        names = [laws] * n_joints if isinstance(laws, str) else list(laws)
        if len(names) != n_joints:
            raise ValueError(f"laws must name {n_joints} laws (one per joint), got {len(names)}")
        self.laws: tuple[str, ...] = tuple(names)
        self._law_ids = np.array([law_id(name) for name in names], dtype=np.int64)
        if gains is None:
            gains = load_gains("simulation")
        gain_list = [gains] * n_joints if isinstance(gains, Gains) else list(gains)
        if len(gain_list) != n_joints:
            raise ValueError(f"gains must be given for {n_joints} joints, got {len(gain_list)}")
        self.gains: tuple[Gains, ...] = tuple(gain_list)
        res = DEFAULT_RESOLUTION[:n_joints] if resolution is None else np.asarray(resolution, float)
        if res.shape != (n_joints,) or not np.all(res > 0.0):
            raise ValueError(f"resolution must be {n_joints} positive values, got {res}")
        self.resolution = res.copy()
        self.window = load_velocity_window() if window is None else float(window)
        if not self.window > 0.0:
            raise ValueError(f"window must be > 0, got {self.window}")
        self.dt = float(dt)
        self.n_joints = n_joints
        self._config = np.zeros((n_joints, N_CONFIG))
        for j, g in enumerate(gain_list):
            self._config[j, :N_GAINS] = gains_vector(g)
        self._config[:, C_RESOLUTION] = self.resolution
        self._config[:, C_WINDOW] = self.window
        self._out = np.zeros((2, n_joints))
        self.reset()

    def reset(self) -> None:
        """Zero integrals, augmentation and velocity history."""
        self.state = np.zeros((self.n_joints, N_STATE))

    def step(
        self,
        t: float,
        q: np.ndarray,
        q_d: np.ndarray,
        qd_d: np.ndarray,
        qdd_d: np.ndarray,
    ) -> np.ndarray:
        """Valve voltages (V, saturated) for the measured (encoder) positions ``q`` at time ``t``.

        ``q_d``, ``qd_d``, ``qdd_d``: joint set-point, its velocity and acceleration (SI). Returns a copy.
        """
        f = np.float64
        controller_tick(
            self._law_ids, self._config, self.state, float(t), self.dt,
            np.asarray(q, f), np.asarray(q_d, f), np.asarray(qd_d, f), np.asarray(qdd_d, f), self._out,
        )  # fmt: skip
        u: np.ndarray = self._out[0].copy()
        return u

    def step_logged(
        self,
        t: float,
        q: np.ndarray,
        q_d: np.ndarray,
        qd_d: np.ndarray,
        qdd_d: np.ndarray,
        log_row: np.ndarray,
    ) -> np.ndarray:
        """Run :meth:`step`, also filling ``log_row`` (blocks of :data:`LOG_FIELDS`): the runner's fast path.

        Returns u as a view of the internal output (valid until the next step).
        """
        f = np.float64
        controller_tick_logged(
            self._law_ids, self._config, self.state, float(t), self.dt,
            np.asarray(q, f), np.asarray(q_d, f), np.asarray(qd_d, f), np.asarray(qdd_d, f),
            self._out, log_row,
        )  # fmt: skip
        u: np.ndarray = self._out[0]
        return u

    @contextmanager
    def trial(self) -> Iterator[None]:
        """Run steps inside as usual, then undo them.

        The state (integrals, augmentations, velocity history) is as before on leaving. The joint
        controllers' answer while the driver applies no command yet
        (``hydro.safety.hold.Freeze.held_unpowered``): the voltages a step would give now, with nothing
        integrated against an arm that cannot move.
        """
        kept = self.snapshot()
        try:
            yield
        finally:
            self.restore(kept)

    def snapshot(self) -> np.ndarray:
        """A copy of the state (integrals, augmentations, velocity history), for :meth:`restore`."""
        return self.state.copy()

    def restore(self, kept: np.ndarray) -> None:
        """The state as it was at :meth:`snapshot` (``hydro.safety.hold.Freeze`` undoing steps)."""
        self.state[:] = kept

    @property
    def law_state(self) -> np.ndarray:
        """View of the laws' state, (joints, N_LAW_STATE), columns ``hydro.control.laws.S_*``."""
        view: np.ndarray = self.state[:, :N_LAW_STATE]
        return view

    @property
    def kernel_arrays(self) -> KernelArrays:
        """The live arrays a compiled loop ticks the controllers with.

        No copies: the loop advances ``state`` and writes ``out`` in place; the others it only reads.
        Read-only as attributes: a reset replaces ``state``, so take them afresh for every run.
        """
        return KernelArrays(self._law_ids, self._config, self.state, self._out)

    @property
    def velocity_estimate(self) -> np.ndarray:
        """The joint velocities estimated at the last ``step`` (rad/s or m/s)."""
        velocity: np.ndarray = self._out[1].copy()
        return velocity


__all__ = ["LAWS", "JointControllers", "KernelArrays", "controller_tick"]
