"""Joint velocity estimated from encoder-quantised positions (the controller never sees the true velocity).

The thesis does not say how θ̇ was obtained. A plain first difference of an encoder at T = 2 ms is useless at
the speeds that matter here: one count (0.028°) per period reads 14 °/s, no count reads 0, so the rate-varying
factors (4.6)–(4.10) would flicker between "stuck" and "fast". This estimate is the edge-timing ("1/T")
method used with incremental encoders:

* it remembers the time and position of the last encoder edges (position changes);
* the velocity is the position change between the newest edge and the most recent edge at least ``window``
  seconds older (or the oldest remembered one), divided by their time difference: exact to the time stamp
  (one control period) at low speed, averaged over ``window`` at high speed;
* a reversal of direction discards the older edges (they belong to the other direction);
* while no new edge arrives, the magnitude is capped at ``resolution / (time since the last edge)``: had the
  joint moved faster, an edge would have been seen. The estimate therefore decays to zero as 1/t when the
  joint sticks, which is what the stiction detection (4.10) needs, and it is never a stale high value.

State per joint (float64): see the ``E_*`` indices; edge history in two (joints, ``N_EDGES``) arrays.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Edges remembered per joint; at 1 count per period the window of 10 periods needs 10.
N_EDGES = 32

E_Q_LAST = 0  #: last measured position
E_COUNT = 1  #: edges remembered (0..N_EDGES)
E_HEAD = 2  #: ring-buffer index of the newest edge
E_DIRECTION = 3  #: direction of the newest edge (-1, 0, +1)
E_T_PREVIOUS = 4  #: time of the edge before the newest (any direction), or of the first sample
E_STARTED = 5  #: 1 once the first sample has been seen
E_VELOCITY = 6  #: the latest estimate
E_SYNTHETIC = 7  #: 1 while the oldest remembered edge is the synthetic start-of-direction edge
N_ESTIMATOR_STATE = 8


def new_estimator_state(n_joints: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fresh (state, edge_times, edge_positions) for ``n_joints`` joints."""
    return (
        np.zeros((n_joints, N_ESTIMATOR_STATE)),
        np.zeros((n_joints, N_EDGES)),
        np.zeros((n_joints, N_EDGES)),
    )


@njit(cache=True, inline="always")
def estimate_velocity(
    state: np.ndarray,
    edge_t: np.ndarray,
    edge_q: np.ndarray,
    t: float,
    q: float,
    resolution: float,
    window: float,
) -> float:
    """Advance one joint's estimator with the sample (t, q); returns the velocity estimate (units of q per s).

    ``state``, ``edge_t``, ``edge_q`` are that joint's rows (updated in place).
    """
    if state[E_STARTED] == 0.0:
        state[E_STARTED] = 1.0
        state[E_Q_LAST] = q
        state[E_T_PREVIOUS] = t
        state[E_COUNT] = 0.0
        state[E_VELOCITY] = 0.0
        return 0.0
    count = int(state[E_COUNT])
    head = int(state[E_HEAD])
    if q != state[E_Q_LAST]:
        direction = 1.0 if q > state[E_Q_LAST] else -1.0
        if count > 0:
            state[E_T_PREVIOUS] = edge_t[head]
        if direction != state[E_DIRECTION]:
            # a new direction starts where the joint arrived at its last position: a synthetic edge, used as
            # reference only until a second real edge of this direction exists
            head = (head + 1) % N_EDGES
            edge_t[head] = state[E_T_PREVIOUS]
            edge_q[head] = state[E_Q_LAST]
            count = 1
            state[E_SYNTHETIC] = 1.0
        elif count == N_EDGES:
            state[E_SYNTHETIC] = 0.0  # the oldest entry is about to be overwritten by a real edge
        head = (head + 1) % N_EDGES
        edge_t[head] = t
        edge_q[head] = q
        count = min(count + 1, N_EDGES)
        state[E_DIRECTION] = direction
        state[E_Q_LAST] = q
        state[E_HEAD] = head
        state[E_COUNT] = count
    if count < 2:
        state[E_VELOCITY] = 0.0
        return 0.0
    t_new = edge_t[head]
    q_new = edge_q[head]
    usable = count - 1 if (state[E_SYNTHETIC] != 0.0 and count >= 3) else count
    ref = (head - usable + 1) % N_EDGES  # the oldest usable edge
    for back in range(1, usable):
        k = (head - back) % N_EDGES
        if t_new - edge_t[k] >= window:
            ref = k
            break
    dt_edges = t_new - edge_t[ref]
    velocity = (q_new - edge_q[ref]) / dt_edges if dt_edges > 0.0 else 0.0
    since = t - t_new
    if since > 0.0:
        cap = resolution / since
        if velocity > cap:
            velocity = cap
        elif velocity < -cap:
            velocity = -cap
    state[E_VELOCITY] = velocity
    return velocity
