"""The impedance filter (thesis eq. 4.1) and inverse kinematics to joint set-points, as a node.

``position_reference`` (X_r and the F_r the filter regulates against) + the wrench, both stamped t_k →
``joint_setpoint`` stamped t_k (θ_d, θ̇_d, θ̈_d); ``joint_states`` only for the first sample, which starts
the target at the arm's tool state (bumpless) — then the node unsubscribes, one fewer wake-up per period.
The math is the filter half of the in-process controller's tick (``hydro.impedance.pbic.filter_step``).
A parameter change keeps the filter state (the target at x_d, ẋ_d). While the driver's ``safety_state`` says
a stop holds, the filter does not step: its state stays at the values in force and every sample is answered
with the set-point in force (``hydro.safety.hold.Freeze``). A restarted driver (``hydro_bringup.restart``)
is a new start: the filter is built again and reads ``joint_states`` again for its new first sample.

The target must have K > 0 on every axis: with K = 0 nothing pulls x_d back to the reference (on a free
axis the set-point no longer follows X_r at all; along the force axis it integrates every force error), so
the node refuses it at start and while running. M, C, zeta and K are retuned at run time only within
``hydro.control.gains.RETUNE_FACTOR`` of their start values.
"""

from __future__ import annotations

import copy
from functools import partial
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hydro_bringup.checked import warn_throttled
from hydro_bringup.inputs import Restarts, Staleness, stale_timeout_param, subscribe_safety, subscribe_to_sync
from hydro_bringup.messages import force_from, joint_sample_from, reference_from, setpoint_msg
from hydro_bringup.parameters import Param, Parameters
from hydro_bringup.qos import CHAIN_QOS
from hydro_bringup.spinning import spin_node
from hydro_bringup.stamp_sync import Outputs, StampSync
from hydro_msgs.msg import CartesianReference, JointSetpoint
from rclpy.node import Node
from sensor_msgs.msg import JointState

from hydro import topics
from hydro.base.clock import CONTROL_PERIOD, PERIOD_RANGE
from hydro.impedance.filter import ImpedanceFilter
from hydro.impedance.force_axis import AXIS, SIGN
from hydro.impedance.joint_setpoint import JOINT_LIMIT, UNREACHABLE, JointSetpoints
from hydro.impedance.joint_setpoint import JointSetpoint as SetpointSample
from hydro.impedance.pbic import filter_step, reset_filter
from hydro.impedance.target import FORMS, TargetImpedance
from hydro.impedance.targets import study_target
from hydro.plant import load_params
from hydro.safety.hold import Freeze


class ImpedanceFilterNode(Node):
    """The impedance filter and inverse kinematics node ``impedance_filter``: references → set-points."""

    def __init__(self) -> None:
        super().__init__("impedance_filter")
        base = study_target("force_regulation")
        self.filter: ImpedanceFilter | None = None
        self.joint_setpoints: JointSetpoints | None = None
        plant = load_params(None)
        specs = [
            Param("form", base.form, f"target impedance form, one of {FORMS} (thesis 2.4a/b/c)"),
            Param("M", base.M.tolist(), "target mass per base-frame axis [kg], > 0", retune=True),
            Param("damping", "C", "which of C and zeta sets the damping: 'C' or 'zeta'"),
            Param(
                "C",
                base.C.tolist(),
                "target damping per axis [N s/m], > 0 (used when damping = 'C')",
                retune=True,
            ),
            Param(
                "zeta", base.zeta.tolist(), "damping ratio per axis, C = 2 zeta sqrt(M K), > 0", retune=True
            ),
            Param(
                "K",
                base.K.tolist(),
                "target stiffness per axis [N/m], > 0 (K = 0 leaves nothing pulling x_d back to the "
                "reference)",
                retune=True,
            ),
            Param("control_period", CONTROL_PERIOD, "control period T [s]", PERIOD_RANGE, read_only=True),
            Param("a2", plant.a2, "shoulder offset a2 of the arm [m] (plant parameter)", (0.0, 2.0)),
            Param(
                "clamp_to_joint_limits", True, "clamp set-points into the plant joint ranges (as the runner)"
            ),
            stale_timeout_param(),
        ]
        self._joint_limits = np.column_stack((plant.q_min, plant.q_max))
        self.freeze: Freeze[SetpointSample] = Freeze()
        self.params = Parameters(self, specs, self._configure)
        self._warm_up()
        self._pub = self.create_publisher(JointSetpoint, topics.JOINT_SETPOINT, CHAIN_QOS)
        diagnostics = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, CHAIN_QOS)
        self.sync = StampSync(("position_reference", "joint_states", "wrench"), self._compute)
        position_reference = partial(reference_from, topic=topics.POSITION_REFERENCE)
        subscribe_to_sync(
            self, self.sync, "position_reference", CartesianReference, topics.POSITION_REFERENCE,
            position_reference, pin_silence=lambda: float(self.params.values["stale_timeout"]),
        )  # fmt: skip
        period = float(self.params.values["control_period"])
        #: a restarted driver is a new start (docs/graph.md, "Driver restart"): shown by the wrench's stamps
        #: or the safety state once the joint states are unsubscribed
        self.restarts = Restarts(self, period, self._restart)
        self._joint_states_sub: Any = None
        self._subscribe_joint_states()
        subscribe_to_sync(self, self.sync, "wrench", WrenchStamped, topics.WRENCH, force_from, self.restarts)
        self.staleness = Staleness(
            self,
            self.sync,
            lambda: float(self.params.values["stale_timeout"]),
            diagnostics,
            freeze=self.freeze,
            restarts=self.restarts,
        )
        subscribe_safety(self, self.freeze, period, restarts=self.restarts)
        target = self.filter.target if self.filter is not None else None
        self.get_logger().info(f"impedance filter form {target.form if target else '?'}")

    def _subscribe_joint_states(self) -> None:
        """The joint states are needed only for the bumpless start (first sample); then unsubscribed."""
        self._joint_states_sub = subscribe_to_sync(
            self, self.sync, "joint_states", JointState, topics.JOINT_STATES, joint_sample_from, self.restarts
        )

    def _restart(self) -> None:
        """Start again for a restarted driver, as at the first sample.

        The target from the new driver's joint states (read again for it), no filter state kept.
        """
        self.sync.restart(("position_reference", "joint_states", "wrench"))
        self.freeze.restart()
        self.filter = self.joint_setpoints = None  # built again from the parameters in force: state NaN
        self._configure(self.params.values)
        if self._joint_states_sub is None:
            self._subscribe_joint_states()

    def _configure(self, values: dict[str, Any]) -> None:
        damping = values["damping"]
        if damping not in ("C", "zeta"):
            raise ValueError(f"damping must be 'C' or 'zeta', got {damping!r}")
        mapping = {"form": values["form"], "M": values["M"], "K": values["K"], damping: values[damping]}
        target = TargetImpedance.from_mapping(mapping)
        if np.any(target.K <= 0.0):
            raise ValueError(
                f"K must be > 0 on every axis (K = 0 leaves nothing pulling x_d back to the reference), "
                f"got {target.K.tolist()}"
            )
        limits = self._joint_limits if values["clamp_to_joint_limits"] else None
        impedance_filter = ImpedanceFilter(target, float(values["control_period"]))
        joint_setpoints = JointSetpoints(float(values["a2"]), limits)
        old, old_js = self.filter, self.joint_setpoints
        if old is not None and old_js is not None and not np.isnan(old.state[0, 0]):
            state = old.state  # the running target continues under the new impedance
            impedance_filter.reset(state[0], state[1], None if np.isnan(state[2, 0]) else state[2])
            joint_setpoints.theta1, joint_setpoints.clamp_count = old_js.theta1, old_js.clamp_count
        self.filter, self.joint_setpoints = impedance_filter, joint_setpoints

    def _warm_up(self) -> None:
        """Run one tick on scratch copies at the middle of the joint ranges.

        The first call of each compiled kernel loads it (≈ 0.3 s here), which would otherwise land on the
        run's first sample.
        """
        scratch, scratch_js = copy.deepcopy(self.filter), copy.deepcopy(self.joint_setpoints)
        assert scratch is not None and scratch_js is not None
        q = self._joint_limits.mean(axis=1)
        reset_filter(scratch, scratch_js, q, np.zeros(3))
        filter_step(scratch, scratch_js, scratch.state[0].copy(), 0.0, 0.0)

    def _compute(self, t_ns: int, inputs: dict[str, Any]) -> Outputs:
        impedance_filter, joint_setpoints = self.filter, self.joint_setpoints
        assert impedance_filter is not None and joint_setpoints is not None
        reference = inputs["position_reference"]
        if np.isnan(impedance_filter.state[0, 0]):
            joints = inputs["joint_states"]
            reset_filter(impedance_filter, joint_setpoints, joints.q, joints.qd)
            self.sync.retire("joint_states")
            self.destroy_subscription(self._joint_states_sub)
            self._joint_states_sub = None
        f_ref = SIGN * float(reference.force[AXIS])
        # while a stop holds: the set-point in force, the filter state untouched (hydro.safety.hold.Freeze)
        setpoint = self.freeze(
            lambda: filter_step(
                impedance_filter, joint_setpoints, reference.position, f_ref, inputs["wrench"]
            )[0],
            t_ns,
        )
        if setpoint.status & (UNREACHABLE | JOINT_LIMIT):
            warn_throttled(
                self,
                "clamped",
                lambda: (
                    f"set-point clamped (status {setpoint.status}, "
                    f"{joint_setpoints.clamp_count} ticks so far)"
                ),
            )
        msg = setpoint_msg(t_ns, setpoint.theta, setpoint.theta_dot, setpoint.theta_ddot)
        return ((self._pub, msg),)


def main(args: list[str] | None = None) -> None:
    """Run the impedance filter node until shutdown."""
    spin_node(ImpedanceFilterNode, args)


if __name__ == "__main__":
    main()
