"""Joint position controllers as a block: explicit state, explicit parameters, one ``step`` per period.

:class:`JointControllers` holds one law per joint (any mix of the laws of ch. 4.2), the encoder-edge
velocity estimate of each joint, and their state. ``step`` is a single compiled call
(:func:`controller_tick`) so the same block runs in the in-process runner, in a ROS node and in a test.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numba import njit

from hydro.control.gains import LAWS, Gains, gains_vector, law_id, load_gains, load_velocity_window
from hydro.control.laws import N_LAW_STATE, law_step
from hydro.control.velocity import estimate_velocity, new_estimator_state

#: Encoder resolutions of the Unimate (thesis ch. 3): 0.028°, 0.028°, 0.105 mm. The plant's parameter file
#: is the source of truth when a plant is present; this default serves plant-free use and tests.
DEFAULT_RESOLUTION = np.array([np.deg2rad(0.028), np.deg2rad(0.028), 0.105e-3])


@njit(cache=True)
def controller_tick(
    laws: np.ndarray,
    gains: np.ndarray,
    law_state: np.ndarray,
    est_state: np.ndarray,
    edge_t: np.ndarray,
    edge_q: np.ndarray,
    resolution: np.ndarray,
    window: float,
    dt: float,
    t: float,
    q: np.ndarray,
    q_d: np.ndarray,
    qd_d: np.ndarray,
    qdd_d: np.ndarray,
    u_out: np.ndarray,
    qd_est_out: np.ndarray,
) -> None:
    """One control period for every joint: velocity estimate from ``q`` (encoder), then the law's output."""
    for j in range(laws.shape[0]):
        qd_est = estimate_velocity(est_state[j], edge_t[j], edge_q[j], t, q[j], resolution[j], window)
        qd_est_out[j] = qd_est
        u_out[j] = law_step(laws[j], gains[j], law_state[j], q_d[j] - q[j], qd_est, qd_d[j], qdd_d[j], dt)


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
        self._gains = np.array([gains_vector(g) for g in gain_list])
        res = DEFAULT_RESOLUTION[:n_joints] if resolution is None else np.asarray(resolution, float)
        if res.shape != (n_joints,) or not np.all(res > 0.0):
            raise ValueError(f"resolution must be {n_joints} positive values, got {res}")
        self.resolution = res.copy()
        self.window = load_velocity_window() if window is None else float(window)
        if not self.window > 0.0:
            raise ValueError(f"window must be > 0, got {self.window}")
        self.dt = float(dt)
        self.n_joints = n_joints
        self._u = np.zeros(n_joints)
        self._qd_est = np.zeros(n_joints)
        self.reset()

    def reset(self) -> None:
        """Zero integrals, augmentation and velocity history."""
        self.law_state = np.zeros((self.n_joints, N_LAW_STATE))
        self.est_state, self.edge_t, self.edge_q = new_estimator_state(self.n_joints)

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
        controller_tick(
            self._law_ids, self._gains, self.law_state, self.est_state, self.edge_t, self.edge_q,
            self.resolution, self.window, self.dt, float(t), np.ascontiguousarray(q, dtype=np.float64),
            np.ascontiguousarray(q_d, dtype=np.float64), np.ascontiguousarray(qd_d, dtype=np.float64),
            np.ascontiguousarray(qdd_d, dtype=np.float64), self._u, self._qd_est,
        )  # fmt: skip
        return self._u.copy()

    @property
    def velocity_estimate(self) -> np.ndarray:
        """The joint velocities estimated at the last ``step`` (rad/s or m/s)."""
        return self._qd_est.copy()


__all__ = ["LAWS", "JointControllers", "controller_tick"]
