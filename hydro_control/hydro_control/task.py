"""The set-point / task node: the scenario's references as a function of the sample time t_k only.

Triggered by ``joint_states`` stamped t_k (docs/graph.md), it publishes the references for t_k+1 ahead of that
sample (and for t_k too when it was not sent ahead: the first sample, or after a gap), so that the
reference of a sample is waiting downstream when the sample arrives and the task is not a hop of the
chain's critical path. The references are

- ``mode = cartesian``: ``task_reference`` — the nominal tool position X_r(t_k) of the position profile
  and the force set-point F_r = f_r(t_k) pressing down along the force axis (x = −z), both from the
  scenario's profile functions (``hydro.scenario.profiles``), evaluated at t_k = k·T with k = round(t/T),
  as the in-process runner evaluates them. ``position.profile = hold`` holds ``position.origin`` (the
  runner's: FK of the true start joints, which ``hydro.graph.compose`` passes), or, when that is NaN, the
  tool position of the first sample;
- ``mode = joint``: ``joint_setpoint`` — the joint vector of the first sample, with joint ``joint``
  following the ch. 4.2 benchmark ``benchmark`` (``hydro.control.setpoints``) relative to its start, as the
  in-process position study drives it (held at its last value after the end).

While the driver's ``safety_state`` says a stop holds, the task's clock stands still (``hydro.safety.
HoldClock``): it sends the references in force, and after the reset the profiles go on from where they
stopped, not from where the clock has gone meanwhile. Without stops the task's index is the sample's own.

A restarted driver (``hydro_bringup.restart``) is a new start: the task takes its next sample as its first
(the start posture, the clock, the hold origin when it is the first sample's).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from hydro_bringup.any_driver import time_base_param
from hydro_bringup.inputs import Restarts, Staleness, stale_timeout_param, subscribe_safety, subscribe_to_sync
from hydro_bringup.messages import JointSample, joint_sample_from, reference_msg, setpoint_msg
from hydro_bringup.parameters import Param, Parameters
from hydro_bringup.qos import CHAIN_QOS
from hydro_bringup.spinning import spin_node
from hydro_bringup.stamp_sync import Outputs, StampSync
from hydro_msgs.msg import CartesianReference, JointSetpoint
from rclpy.node import Node
from sensor_msgs.msg import JointState

from hydro import topics
from hydro.base.clock import CONTROL_PERIOD, PERIOD_RANGE, StampClock, sample_time
from hydro.control.setpoints import INPUTS, Benchmark, benchmark
from hydro.impedance.force_axis import AXIS, SIGN, tool_state
from hydro.plant import load_params
from hydro.safety.hold import Freeze, HoldClock
from hydro.scenario.profiles import (
    FORCE_PROFILES,
    POSITION_PROFILES,
    ForceProfile,
    PositionProfile,
    check_force_profile,
    force_setpoint,
    position_reference,
    relocated_profile,
)


def profile_params() -> list[Param]:
    """The task's profiles (``hydro.scenario.profiles``) as ROS parameters ``force.*``, ``position.*``."""
    f, p, nan3 = ForceProfile(), PositionProfile(), [math.nan] * 3
    return [
        Param("force.profile", f.kind, f"force set-point profile, one of {', '.join(FORCE_PROFILES)}"),
        Param("force.value", f.value, "f_r before/without the change [N] (> 0 presses down)", (-1e5, 1e5)),
        Param("force.amplitude", f.amplitude, "step height or sine amplitude [N]", (-1e5, 1e5)),
        Param("force.frequency", f.frequency, "sine frequency [Hz]", (0.0, 1e3)),
        Param("force.start_time", f.start_time, "time of the step / sine start [s]", (0.0, 1e6)),
        Param("position.profile", p.kind, f"free-axes reference, one of {', '.join(POSITION_PROFILES)}"),
        Param("position.origin", nan3, "hold: the start tool position [m] (NaN: the first sample's)"),
        Param("position.xyz", nan3, "fixed: the reference position, base frame [m]"),
        Param("position.center", nan3, "circle: centre in the vertical XZ plane, base frame [m]"),
        Param("position.radius", p.radius, "circle: radius [m]", (0.0, 10.0)),
        Param("position.period", p.period, "circle: time per revolution [s]", (1e-3, 1e6)),
        Param("position.phase", p.phase, "circle: start angle [rad] (0 = +x, pi/2 = top)", (-10.0, 10.0)),
        Param("position.start_time", p.start_time, "circle: start time [s]", (0.0, 1e6)),
    ]


def _triple(values: dict[str, Any], key: str) -> tuple[float, float, float] | None:
    v = [float(x) for x in values[key]]
    if len(v) != 3:
        raise ValueError(f"{key} must be [x, y, z], got {v}")
    if any(math.isnan(x) for x in v):
        return None
    if not all(math.isfinite(x) for x in v):
        raise ValueError(f"{key} must be finite, got {v}")
    return (v[0], v[1], v[2])


def profiles_from(values: dict[str, Any]) -> tuple[ForceProfile, PositionProfile]:
    """The profiles of the parameter ``values``; ValueError naming the parameter when one is unusable."""
    force = ForceProfile(
        kind=str(values["force.profile"]), value=float(values["force.value"]),
        amplitude=float(values["force.amplitude"]), frequency=float(values["force.frequency"]),
        start_time=float(values["force.start_time"]),
    )  # fmt: skip
    if force.kind not in FORCE_PROFILES:
        raise ValueError(f"force.profile must be one of {FORCE_PROFILES}, got {force.kind!r}")
    check_force_profile(force, "force.")
    kind = str(values["position.profile"])
    if kind not in POSITION_PROFILES:
        raise ValueError(f"position.profile must be one of {POSITION_PROFILES}, got {kind!r}")
    xyz, center = _triple(values, "position.xyz"), _triple(values, "position.center")
    if kind == "fixed" and xyz is None:
        raise ValueError("position.xyz must be given (finite) for position.profile = fixed")
    if kind == "circle" and center is None:
        raise ValueError("position.center must be given (finite) for position.profile = circle")
    position = PositionProfile(
        kind=kind, xyz=xyz, center=center, radius=float(values["position.radius"]),
        period=float(values["position.period"]), phase=float(values["position.phase"]),
        start_time=float(values["position.start_time"]),
    )  # fmt: skip
    return force, position


class Task(Node):
    """The set-point / task node ``task``: the scenario's references for each sample time t_k."""

    def __init__(self) -> None:
        super().__init__("task")
        self._force: ForceProfile | None = None
        self._position: PositionProfile | None = None
        self._origin: tuple[float, float, float] | None = None
        self._first_position = (0.0, 0.0, 0.0)
        self._bench: Benchmark | None = None
        specs = [
            Param(
                "mode", "cartesian", "cartesian (task_reference) or joint (joint_setpoint)", read_only=True
            ),
            Param("control_period", CONTROL_PERIOD, "control period T [s]", PERIOD_RANGE, read_only=True),
            time_base_param(),
            Param(
                "a2", load_params(None).a2, "shoulder offset a2 of the arm [m] (plant parameter)", (0.0, 2.0)
            ),
            *profile_params(),
            Param("benchmark", "large_step_ramp", f"joint: ch. 4.2 benchmark, one of {', '.join(INPUTS)}"),
            Param("joint", 1, "joint: index of the joint that follows the benchmark (0-2)", (0, 2)),
            stale_timeout_param(),
            Param(
                "frame_origin",
                [math.nan] * 3,
                "an external driver's run: the scenario's start tool position in the simulator's base "
                "frame [m]; a fixed or circle reference moves by the arm's first sample less this (NaN: "
                "its positions are the arm's own)",
                read_only=True,
            ),
        ]
        #: the arm's first tool position less the scenario's start (``frame_origin``) [m], once known
        self._offset: tuple[float, float, float] | None = None
        self.params = Parameters(self, specs, self._configure)
        # the first call of the compiled kinematics loads them (0.2-0.5 s here): now, not on the first
        # sample, which the whole chain waits for
        plant = load_params(None)
        tool_state((np.asarray(plant.q_min) + np.asarray(plant.q_max)) / 2.0, np.zeros(3), plant.a2)
        self.mode = self.params.values["mode"]
        self.clock = StampClock(float(self.params.values["control_period"]), self.params.values["time_base"])
        self._start: JointSample | None = None
        self._ahead_ns = -1  # the stamp already published ahead of its sample
        if self.mode == "cartesian":
            self._pub: Any = self.create_publisher(CartesianReference, topics.TASK_REFERENCE, CHAIN_QOS)
        else:
            self._pub = self.create_publisher(JointSetpoint, topics.JOINT_SETPOINT, CHAIN_QOS)
        diagnostics = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, CHAIN_QOS)
        # a re-sent sample (lockstep: a late joiner, a swapped modifier) gets its own reference again too
        self.sync = StampSync(("joint_states",), self._compute, self._resend)
        period = float(self.params.values["control_period"])
        #: a restarted driver is a new start (docs/graph.md, "Driver restart")
        self.restarts = Restarts(self, period, self._restart)
        subscribe_to_sync(
            self, self.sync, "joint_states", JointState, topics.JOINT_STATES, joint_sample_from, self.restarts
        )
        #: the driver's safety state (only its hold is used: the task has no state to freeze but its clock)
        self.stop: Freeze[None] = Freeze()
        self.staleness = Staleness(
            self,
            self.sync,
            lambda: float(self.params.values["stale_timeout"]),
            diagnostics,
            freeze=self.stop,
            restarts=self.restarts,
        )
        self._task_clock = HoldClock()
        subscribe_safety(self, self.stop, period, restarts=self.restarts)

    def _restart(self) -> None:
        """A restarted driver: as at the first sample — its joints the start, its stamps the clock's."""
        self.sync.restart()
        self.stop.restart()
        self._start, self._ahead_ns, self._task_clock = None, -1, HoldClock()
        self._offset = None  # the profile as the parameters give it, moved again at the new first sample
        self._configure(self.params.values)
        self.clock = StampClock(float(self.params.values["control_period"]), self.params.values["time_base"])

    def _configure(self, values: dict[str, Any]) -> None:
        if values["mode"] not in ("cartesian", "joint"):
            raise ValueError(f"mode must be 'cartesian' or 'joint', got {values['mode']!r}")
        force, position = profiles_from(values)
        bench = None
        if values["mode"] == "joint":
            bench = benchmark(values["benchmark"], float(values["control_period"]))
        origin = np.asarray(values["position.origin"], dtype=np.float64)
        if origin.shape != (3,):
            raise ValueError(
                f"position.origin must be [x, y, z] m (NaN: first sample), got {origin.tolist()}"
            )
        if self._offset is not None:  # a retune keeps the reference where the arm is
            position = relocated_profile(position, self._offset)
        self._force, self._position, self._bench = force, position, bench
        self._origin = (
            None if np.any(np.isnan(origin)) else (float(origin[0]), float(origin[1]), float(origin[2]))
        )

    def _compute(self, t_ns: int, inputs: dict[str, Any]) -> Outputs:
        """The references for t_k (unless already sent ahead) and, ahead of the sample, for t_k+1."""
        joints: JointSample = inputs["joint_states"]
        if self._start is None:
            self._start = joints
            p = tool_state(joints.q, joints.qd, float(self.params.values["a2"]))[0]
            self._first_position = (float(p[0]), float(p[1]), float(p[2]))
            self._relocate()
        outputs = [] if t_ns == self._ahead_ns else [(self._pub, self._reference(t_ns))]
        if self.clock.base != "grid":
            return outputs  # a driver's own clock: the next stamp is not known ahead
        self._ahead_ns = self.clock.stamp(self.clock.index(t_ns) + 1)
        outputs.append((self._pub, self._reference(self._ahead_ns)))
        return outputs

    def _relocate(self) -> None:
        """Move a fixed or circle reference to the arm at its first sample (given ``frame_origin``).

        On an external driver the scenario's base-frame positions are the simulator's: they keep their
        place relative to the start, so the reference is where the scenario puts it relative to the arm.
        """
        origin = [float(v) for v in self.params.values["frame_origin"]]
        if self.mode != "cartesian" or not all(math.isfinite(v) for v in origin):
            return
        assert self._position is not None
        first = self._first_position
        self._offset = (first[0] - origin[0], first[1] - origin[1], first[2] - origin[2])
        self._position = relocated_profile(self._position, self._offset)
        if self._position.kind != "hold":
            moved = ", ".join(f"{v:+.4f}" for v in self._offset)
            self.get_logger().info(f"position.{self._position.kind} moved by [{moved}] m to the arm's start")

    def _resend(self, t_ns: int) -> Outputs:
        if self._ahead_ns < 0:
            return [(self._pub, self._reference(t_ns))]
        return [(self._pub, self._reference(t_ns)), (self._pub, self._reference(self._ahead_ns))]

    def _reference(self, t_ns: int) -> bytes:
        if self.mode == "joint":
            return self._joint_setpoint(t_ns)
        assert self._force is not None and self._position is not None
        t_k = sample_time(self._k(t_ns), float(self.params.values["control_period"]))
        origin = self._origin if self._origin is not None else self._first_position
        position = np.array(position_reference(t_k, self._position, origin))
        force = np.zeros(3)
        force[AXIS] = SIGN * force_setpoint(t_k, self._force)
        return reference_msg(t_ns, position, force)

    def _k(self, t_ns: int) -> int:
        """The task's own sample index for stamp ``t_ns``: the sample's, less the samples held by stops."""
        return self._task_clock.index(self.clock.index(t_ns), self.stop.holds_at(t_ns))

    def _joint_setpoint(self, t_ns: int) -> bytes:
        assert self._bench is not None and self._start is not None
        bench, joint = self._bench, int(self.params.values["joint"])
        k = min(self._k(t_ns), len(bench.t) - 1)
        theta = self._start.q.copy()
        theta_dot, theta_ddot = np.zeros(3), np.zeros(3)
        theta[joint] += bench.q_d[k]
        if k < len(bench.t) - 1:
            theta_dot[joint], theta_ddot[joint] = bench.qd_d[k], bench.qdd_d[k]
        return setpoint_msg(t_ns, theta, theta_dot, theta_ddot)


def main(args: list[str] | None = None) -> None:
    """Run the task node until shutdown."""
    spin_node(Task, args)


if __name__ == "__main__":
    main()
