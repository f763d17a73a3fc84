"""A scenario in process with the driver's safety layer and scripted stops.

The stops: e-stop, release, reset, lost commands (the watchdog), the force limit.

The blocks are the ones of the graph: :class:`hydro.safety.valves.Safety` decides what reaches the valves
(as the driver node), :class:`hydro.safety.hold.Freeze` keeps the impedance controller (modifier + filter)
and the joint controllers at the values in force while a stop holds, and
:class:`hydro.safety.hold.HoldClock` stops the task's profiles meanwhile (as the controller and task nodes).
One control period k, t_k = k·T:

1. the controllers learn the safety state the last period ended with (the driver publishes
   ``safety_state`` at the sample boundary, before sample k goes out);
2. ``m = plant.measure()``; plate events due; the set-point and command for sample k — or, while a stop
   holds, the ones in force;
3. the scripted inputs due at t_k (an e-stop, a reset, …) reach the safety layer: as in the lockstep graph,
   where an input that arrives while the chain computes sample k acts on the valves over period k and on
   the controllers from sample k+1;
4. the command reaches the safety layer (unless the commands are "lost"), which decides the applied
   voltages from it, the clock (the simulated time here) and the measured force;
5. ``plant.advance(applied, T)``.

Without stops the loop computes what :func:`hydro.loops.build.run_scenario` computes, bit for bit (the
same block calls in the same order; the safety layer's ±u_max clip leaves a saturated command unchanged).
``freeze=False`` runs the controllers on through the stop, as the graph did before they knew of stops: the
reset then slams the arm (what the freeze is for).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hydro.control.laws import S_INTEGRAL
from hydro.loops.build import build
from hydro.plant.kinematics import forward_kinematics
from hydro.safety.hold import Freeze, HoldClock
from hydro.safety.limits import SafetyConfig
from hydro.safety.valves import Safety
from hydro.scenario.metrics import ForceSeries
from hydro.scenario.spec import Scenario
from hydro.scenario.wiring import Wiring, resolve

#: What a scripted stop input does (:class:`StopInput`).
ACTIONS: tuple[str, ...] = ("estop", "release", "reset", "commands_lost", "commands_back")


@dataclass(frozen=True)
class StopInput:
    """A scripted stop input ``action`` at simulated time ``t`` [s].

    The actions: ``estop`` (the e-stop input says true), ``release`` (false), ``reset`` (estop_reset),
    ``commands_lost`` / ``commands_back`` (the valve commands stop / start reaching the safety layer: the
    watchdog).
    """

    t: float
    action: str

    def __post_init__(self) -> None:
        if self.action not in ACTIONS:
            raise ValueError(f"action must be one of {ACTIONS}, got {self.action!r}")
        if not (np.isfinite(self.t) and self.t >= 0.0):
            raise ValueError(f"t must be finite and >= 0, got {self.t}")


@dataclass(frozen=True)
class StopRun:
    """One row per control period k: sample t_k, the command computed for it and what was applied."""

    t: np.ndarray  #: (n,) s
    f: np.ndarray  #: (n,) measured force [N]
    f_r: np.ndarray  #: (n,) the task's force set-point as applied (its clock stands still in a hold) [N]
    x: np.ndarray  #: (n,) true tool position on the force axis [m]
    x_r: np.ndarray  #: (n,) the modifier's reference on the force axis [m]
    integral: np.ndarray  #: (n, 3) the joint controllers' integral states
    u: np.ndarray  #: (n, 3) commanded valve voltages [V]
    applied: np.ndarray  #: (n, 3) applied valve voltages [V]
    holding: np.ndarray  #: (n,) bool, the controllers held sample k
    valves_closed: np.ndarray  #: (n,) bool
    log: list[tuple[float, str, str]] = field(default_factory=list)  #: (t, action, outcome)

    def window(self, t0: float, t1: float) -> np.ndarray:
        """Boolean mask of the samples with t0 ≤ t < t1."""
        return _window(self.t, t0, t1)


def _window(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    mask: np.ndarray = (t >= t0 - 1e-12) & (t < t1 - 1e-12)
    return mask


def force_band(run: ForceSeries, t0: float, t1: float) -> float:
    """Return max |f − f_r| over t0 ≤ t < t1 [N]: the hunting band of a steady window, or a transient."""
    mask = _window(run.t, t0, t1)
    return float(np.max(np.abs(run.f[mask] - run.f_r[mask]))) if mask.any() else float("nan")


def contact_lost(run: StopRun, t0: float, t1: float) -> int:
    """Samples without contact force (f ≤ 0) over t0 ≤ t < t1."""
    return int(np.sum(run.f[run.window(t0, t1)] <= 0.0))


def run_with_stops(
    scenario: Scenario | Wiring,
    inputs: Sequence[StopInput] = (),
    config: SafetyConfig | None = None,
    freeze: bool = True,
) -> StopRun:
    """Run ``scenario`` for its duration with the scripted ``inputs`` (see the module docstring)."""
    wiring = scenario if isinstance(scenario, Wiring) else resolve(scenario)
    period = wiring.period
    plant, controllers, source = build(wiring)
    a2 = plant.params.a2
    controller: Any = source.controller
    f_r, reference, moving = source.f_r, source.references, source.moving
    events = list(wiring.events)
    safety = Safety((config or SafetyConfig()).with_period(period), now=0.0)
    hold: Freeze[tuple[Any, np.ndarray, float]] = Freeze()
    clock = HoldClock()
    pending = sorted(inputs, key=lambda i: i.t)
    n = wiring.n_samples
    rows = {
        "t": np.empty(n), "f": np.empty(n), "f_r": np.empty(n), "x": np.empty(n), "x_r": np.empty(n),
        "integral": np.empty((n, 3)), "u": np.empty((n, 3)), "applied": np.empty((n, 3)),
        "holding": np.zeros(n, dtype=bool), "valves_closed": np.zeros(n, dtype=bool),
    }  # fmt: skip
    log: list[tuple[float, str, str]] = []
    delivered = True
    for k in range(n):
        t_k = k * period  # t_k = k·T, as the runner and the nodes form it
        hold.update(safety.status())
        m = plant.measure()
        f = float(m.force)
        if k == 0:
            controller.reset(m.q, m.qd, f, float(f_r[0]), None if reference is None else reference[0])
        while events and events[0].sample <= k:
            event = events.pop(0)
            plant.set_environment(x_e=event.x_e, k_e=event.k_e, c_e=event.c_e)
        j = clock.index(k, hold.holding)

        def step(j: int = j, m: Any = m, f: float = f, t_k: float = t_k) -> tuple[Any, np.ndarray, float]:
            sp = controller.step(
                m.q, m.qd, f, float(f_r[j]), reference[j] if moving and reference is not None else None
            )
            u = controllers.step(t_k, m.q, sp.theta, sp.theta_dot, sp.theta_ddot)
            return sp, u, float(controller.x_r)

        _, u, x_r = hold(step) if freeze else step()
        while pending and pending[0].t <= t_k + 1e-12:
            action = pending.pop(0).action
            outcome = ""
            if action in ("estop", "release"):
                safety.estop_input(action == "estop", t_k)
            elif action == "reset":
                outcome = safety.reset(t_k)[1]
            else:
                delivered = action == "commands_back"
            log.append((t_k, action, outcome))
        if delivered:
            safety.command(u, t_k)
        applied = safety.applied(t_k, f)
        status = safety.status()
        rows["t"][k], rows["f"][k], rows["f_r"][k], rows["x_r"][k] = t_k, f, f_r[j], x_r
        rows["x"][k] = -float(forward_kinematics(np.ascontiguousarray(plant.true_state[:3]), a2)[2])
        rows["integral"][k] = controllers.law_state[:, S_INTEGRAL]
        rows["u"][k], rows["applied"][k] = u, applied
        rows["holding"][k], rows["valves_closed"][k] = hold.holding and freeze, status.valves_closed
        plant.advance(applied, period)
    return StopRun(**rows, log=log)
