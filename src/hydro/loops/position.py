"""The position loop (plant + joint controllers + precomputed set-points) fused into one compiled call.

:func:`run_position_loop` gives the same :class:`~hydro.loops.runner.RunResult`, bit for bit, as
:func:`hydro.loops.runner.run` with a :class:`~hydro.loops.runner.Trajectory` source (a test checks
it), without the runner's per-period Python work (measurement objects, argument checks, copies), which is
most of a period's cost. Per period, as the runner: sample the plant (encoder reading at t_k), one
:func:`~hydro.control.controller.controller_tick_logged`, then hold u for the control period.

It reaches into ``hydro.plant.Plant``'s packed arrays (the plant's own compiled step and output kernels
work on them); any other plant, and a plant with force-sensor noise (drawn in Python by ``measure``, so
the fused loop would leave the plant's random stream elsewhere), fall back to the runner.

numba's on-disk cache does not notice changes in the plant kernels compiled into this one: with the
default cache location :func:`hydro.plant._jit.drop_stale_cache` deletes it when a compiled-in file
changed; with ``NUMBA_CACHE_DIR`` set, use ``scripts/env.sh`` (a directory per source hash) or wipe it
after changes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numba import njit

from hydro.control.controller import LOG_FIELDS, JointControllers, controller_tick_logged
from hydro.loops.runner import PlantLike, RunResult, Trajectory, run
from hydro.plant._jit import drop_stale_cache
from hydro.plant.simulator import S_Q, advance_steps, outputs
from hydro.plant.unimate import Plant


def _kernel_sources() -> list[Path]:
    """Every file compiled into :func:`position_loop` (numba notices changes of this one only)."""
    package = Path(__file__).parent.parent
    control, plant = package / "control", package / "plant"
    return (
        [Path(__file__)]
        + [control / n for n in ("controller.py", "laws.py", "velocity.py")]
        + [
            plant / n
            for n in (
                "simulator.py",
                "friction.py",
                "hydraulics.py",
                "kinematics.py",
                "dynamics.py",
                "_jit.py",
            )
        ]
    )


drop_stale_cache(Path(__file__), _kernel_sources())


@njit(cache=True)
def position_loop(
    state: np.ndarray,
    g: np.ndarray,
    jp: np.ndarray,
    links: np.ndarray,
    work: np.ndarray,
    n_sub: int,
    laws: np.ndarray,
    config: np.ndarray,
    joint_state: np.ndarray,
    out: np.ndarray,
    dt: float,
    q_d: np.ndarray,
    qd_d: np.ndarray,
    qdd_d: np.ndarray,
    t: np.ndarray,
    q_true: np.ndarray,
    log: np.ndarray,
) -> int:
    """Close the loop for ``q_d.shape[0]`` periods; return the number done.

    Fewer are done only if u went non-finite, which the caller reports.
    """
    n_joints = laws.shape[0]
    for k in range(q_d.shape[0]):
        rows = outputs(state, g, jp)
        t_k = k * dt  # t_k = k·T as the runner (and a graph node, from its stamp): not the plant clock
        controller_tick_logged(
            laws, config, joint_state, t_k, dt, rows[0], q_d[k], qd_d[k], qdd_d[k], out, log[k]
        )
        t[k] = t_k
        for j in range(n_joints):
            q_true[k, j] = state[S_Q + j]
        if not advance_steps(state, out[0], n_sub, g, jp, links, work):
            return k
    done: int = q_d.shape[0]
    return done


def fusable(plant: PlantLike) -> bool:
    """Whether :func:`run_position_loop` can run ``plant`` fused (a noise-free ``hydro.plant.Plant``)."""
    return isinstance(plant, Plant) and bool(plant.params.sensor_noise == 0.0)


def run_position_loop(
    plant: PlantLike, controllers: JointControllers, source: Trajectory, dt: float
) -> RunResult:
    """Close the loop for ``len(source)`` periods of ``dt`` from the plant's current state.

    The loop is fused when :func:`fusable`, else it is :func:`hydro.loops.runner.run`.
    """
    if not isinstance(plant, Plant) or not fusable(plant) or controllers.n_joints != 3:
        return run(plant, controllers, source, len(source), dt)
    if abs(controllers.dt - dt) > 1e-15:
        raise ValueError(f"controllers.dt must equal dt = {dt}, got {controllers.dt}")
    n_sub = round(dt / plant.params.dt)
    if n_sub < 1 or abs(dt / plant.params.dt - n_sub) > 1e-6:
        raise ValueError(f"dt must be a whole number of plant steps ({plant.params.dt} s), got {dt}")
    n = len(source)
    joints = controllers.n_joints
    t = np.empty(n)
    q_true = np.empty((n, joints))
    log = np.empty((n, len(LOG_FIELDS) * joints))
    out = controllers.kernel_arrays.out
    done: int = position_loop(
        *plant.kernel_arrays, n_sub, *controllers.kernel_arrays, dt,
        source.q_d, source.qd_d, source.qdd_d, t, q_true, log,
    )  # fmt: skip
    if done < n:
        raise ValueError(f"u must be 3 finite numbers, got {out[0].tolist()} at period {done}")
    blocks = {name: log[:, i * joints : (i + 1) * joints].copy() for i, name in enumerate(LOG_FIELDS)}
    return RunResult(t=t, q_true=q_true, **blocks)


__all__ = ["fusable", "position_loop", "run_position_loop"]
