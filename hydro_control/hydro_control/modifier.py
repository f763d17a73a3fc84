"""A force-reference modifier (thesis ch. 5) as a node: ``task_reference`` → ``position_reference``.

One executable for every modifier of ``hydro.modifiers.MODIFIERS``, chosen by the read-only ``modifier``
parameter: they share one tick contract (``hydro.modifiers.base.Modifier``), so one node class serves them
all, and swapping schemes is stopping this process and starting it again with another name. The
modifier's own parameters (``modifiers.yaml``: value, unit, source) become ROS parameters of the same
names; a YAML ``null`` is a NaN parameter.

Sample t_k of ``task_reference`` (X_r nominal, F_r), ``joint_states`` and the wrench → the modifier half
of the in-process controller's tick (``hydro.modifiers.tick.modifier_step``) → ``position_reference``
stamped t_k (X_r with the force axis replaced, F_r = the f_ref the filter must use).

Bumpless start (docs/graph.md): the first sample resets the modifier from the tool state and force of that
sample and from the last ``position_reference`` heard on the topic before it (another modifier's output),
so the first output equals the reference in force where the law has a free initial condition. Swapping
is make-before-break: a modifier started while another one still publishes ``position_reference`` only
listens (for ``takeover_wait`` after its start, and while the other's publisher is known or it spoke
within ``stale_timeout``); when the other one is stopped, it takes over at the next sample (in lockstep
the driver re-sends the sample the stopped one left unanswered). A parameter change rebuilds the
modifier and resets it the same way from the last sample and output.

While the driver's ``safety_state`` says a stop holds, the modifier does not step: its reference and
adaptation stay at the values in force and every sample is answered with the reference in force
(``hydro.safety.hold.Freeze``); after the reset it steps on from there. A restarted driver
(``hydro_bringup.restart``) is a new start: the modifier is built again and reset from the new driver's
first sample, with no reference in force (its own output is the only one on the topic).
"""

from __future__ import annotations

import copy
import math
import time
from functools import partial
from typing import Any, NamedTuple

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hydro_bringup.inputs import Restarts, Staleness, stale_timeout_param, subscribe_safety, subscribe_to_sync
from hydro_bringup.messages import (
    JointSample,
    force_from,
    joint_sample_from,
    reference_from,
    reference_msg,
)
from hydro_bringup.parameters import Param, Parameters
from hydro_bringup.qos import CHAIN_QOS, CHAIN_READER_QOS
from hydro_bringup.spinning import spin_node
from hydro_bringup.stamp_sync import Outputs, StampSync
from hydro_msgs.msg import CartesianReference
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from hydro import topics
from hydro.base.clock import CONTROL_PERIOD, PERIOD_RANGE
from hydro.impedance.force_axis import AXIS, SIGN, force_axis_state
from hydro.modifiers import MODIFIERS, make_modifier
from hydro.modifiers.base import Modifier
from hydro.modifiers.registry import location_keys, parameter_entries, relocated
from hydro.modifiers.tick import modifier_step, reset_modifier
from hydro.plant import load_params
from hydro.safety.hold import Freeze

#: Modifier parameters that must be positive (the core's rule; the range shows it to ``ros2 param``).
_POSITIVE = {
    "gamma", "gamma_1", "gamma_2", "k_e", "k_e_hat", "k_e_hat_0", "target_stiffness", "phase_duration",
    "average_window", "omega_p", "omega_v", "alpha", "alpha_1", "alpha_2", "beta_1", "beta_2",
    "lambda_1", "lambda_2", "identification_force", "rate_stiffness",
}  # fmt: skip
#: Modifier parameters that are gains (adaptation rates, filter constants): retuned at run time only within
#: hydro.control.gains.RETUNE_FACTOR of their start value. Environment knowledge (k_e, x_e, initial estimates)
#: and procedure settings may change freely within their ranges.
_GAINS = {
    "gamma", "gamma_1", "gamma_2", "omega_p", "omega_v", "alpha", "alpha_1", "alpha_2", "beta_1", "beta_2",
    "lambda_1", "lambda_2",
}  # fmt: skip


def modifier_specs(name: str) -> tuple[list[Param], set[str]]:
    """Return the ROS parameter specs of modifier ``name`` and the names whose null is NaN.

    The specs come from ``modifiers.yaml`` (the core's defaults).
    """
    entries = parameter_entries(name)
    specs, nullable = [], set()
    for key, entry in entries.items():
        value, text = entry["value"], f"[{entry['unit']}] {entry['source']}"
        if value is None:
            nullable.add(key)
            specs.append(Param(key, math.nan, f"{text} (NaN = null)"))
        elif isinstance(value, bool):
            specs.append(Param(key, value, text))
        elif isinstance(value, list):
            specs.append(Param(key, [float(v) for v in value], text))
        else:
            limit = (0.0, 1e12) if key in _POSITIVE else (-1e3, 1e3)
            specs.append(Param(key, float(value), text, limit, retune=key in _GAINS))
    return specs, nullable


class Sample(NamedTuple):
    """What a reset needs of the last sample: joints, force, set-point and the force-axis x_r output."""

    joints: JointSample
    f: float
    f_r: float
    x_r: float | None


class ModifierNode(Node):
    """Modifier ``fixed`` (else the ``modifier`` parameter's) between the task and the filter.

    A node package that adds outputs per sample (hydro_estimation's environment estimate) overrides
    :meth:`extra_outputs` and, for what it builds per modifier, :meth:`install`.
    """

    def __init__(self, fixed: str | None = None, node_name: str = "modifier") -> None:
        super().__init__(node_name)
        if fixed is None:
            self.declare_parameter(
                "modifier",
                "none",
                ParameterDescriptor(
                    description=f"force-reference modifier, one of {', '.join(MODIFIERS)}", read_only=True
                ),
            )
            fixed = str(self.get_parameter("modifier").value)
        if fixed not in MODIFIERS:
            raise ValueError(f"modifier must be one of {', '.join(MODIFIERS)}, got {fixed!r}")
        self.modifier_name = fixed
        self.modifier: Modifier | None = None
        self.last: Sample | None = None
        self._heard_x_r: float | None = None
        self._a2 = 0.0
        self._heard_wall = -math.inf
        self._started_wall = time.monotonic()
        #: the arm's first force-axis tool position less the scenario's start (``frame_origin``) [m]: the
        #: offset every location parameter moves by (None: not known yet, or the locations are the arm's own)
        self._offset: float | None = None
        own_specs, self._nullable = modifier_specs(fixed)
        self._own = [s.name for s in own_specs]
        self.freeze: Freeze[tuple[np.ndarray, float]] = Freeze()
        specs = [
            Param("control_period", CONTROL_PERIOD, "control period T [s]", PERIOD_RANGE, read_only=True),
            Param(
                "a2", load_params(None).a2, "shoulder offset a2 of the arm [m] (plant parameter)", (0.0, 2.0)
            ),
            stale_timeout_param(),
            Param(
                "takeover_wait",
                3.0,  # discovery of the other modifier's publisher takes seconds on a loaded machine
                "wall time a starting modifier listens for another one on position_reference first [s]",
                (0.0, 60.0),
            ),
            Param(
                "frame_origin",
                math.nan,
                "an external driver's run: the scenario's start tool position along the force axis in the "
                "simulator's frame [m]; the modifier's locations (x_e_hat_0, x_e, x_ei, bounds) move by the "
                "arm's first sample less this (NaN: they are the arm's own)",
                read_only=True,
            ),
            *self.extra_params(),
            *own_specs,
        ]
        self.params = Parameters(self, specs, self._configure)
        self._warm_up()
        self._pub = self.create_publisher(CartesianReference, topics.POSITION_REFERENCE, CHAIN_QOS)
        self.create_extra_publishers()  # with the reference's: the graph is connected before its start
        diagnostics = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, CHAIN_QOS)
        self.sync = StampSync(("task_reference", "joint_states", "wrench"), self._compute)
        task_reference = partial(reference_from, topic=topics.TASK_REFERENCE)
        subscribe_to_sync(
            self, self.sync, "task_reference", CartesianReference, topics.TASK_REFERENCE, task_reference,
            pin_silence=lambda: float(self.params.values["stale_timeout"]),
        )
        self._in_force_sub: Any = self.create_subscription(
            CartesianReference,
            topics.POSITION_REFERENCE,
            self._on_reference_in_force,
            CHAIN_READER_QOS,
            raw=True,
        )
        period = float(self.params.values["control_period"])
        #: a restarted driver is a new start (docs/graph.md, "Driver restart")
        self.restarts = Restarts(self, period, self.restart)
        subscribe_to_sync(
            self, self.sync, "joint_states", JointState, topics.JOINT_STATES, joint_sample_from, self.restarts
        )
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
        self.get_logger().info(f"modifier {fixed}")

    def restart(self) -> None:
        """Start again for a restarted driver, as at the first sample.

        The modifier is built again from the parameters in force and reset from the new driver's first
        sample; no reference or adaptation kept, and none heard (position_reference is this node's own
        output now).
        """
        self.sync.restart()
        self.freeze.restart()
        self.last, self._heard_x_r, self._offset = None, None, None
        self.install(self.build(self.params.values))

    def _warm_up(self) -> None:
        """Run one tick on a scratch copy at the middle of the joint ranges.

        The first call of each compiled kernel (tool state, Jacobian) loads it — 0.3-0.6 s on this machine,
        which landed on the run's first sample: a realtime chain at 5 ms then went ~60 periods without a
        command (the "stall" of ``hydro bench graph``, measured on the driver's clock with
        hydro.bench.stall_analysis).
        """
        scratch = copy.deepcopy(self.modifier)
        assert scratch is not None
        plant = load_params(None)
        q = (np.asarray(plant.q_min, dtype=float) + np.asarray(plant.q_max, dtype=float)) / 2.0
        reset_modifier(scratch, q, np.zeros(3), 0.0, 0.0, self._a2)
        modifier_step(scratch, np.zeros(3), q, np.zeros(3), 0.0, 0.0, self._a2)

    def extra_params(self) -> list[Param]:
        """Parameters a subclass adds (declared before the modifier's own)."""
        return []

    # -- parameters --------------------------------------------------------------------------------------
    def build(self, values: dict[str, Any], overrides: dict[str, Any] | None = None) -> Modifier:
        """The modifier from parameter ``values`` (NaN → null), ``overrides`` on top; ValueError if bad."""
        chosen = {}
        for key in self._own:
            value = values[key]
            if key in self._nullable and isinstance(value, float) and math.isnan(value):
                value = None
            chosen[key] = list(value) if isinstance(value, list | tuple) else value
        if self._offset is not None:  # the scenario's locations where the arm is (not the overrides)
            chosen = relocated(self.modifier_name, chosen, self._offset)
        chosen.update(overrides or {})
        return make_modifier(self.modifier_name, chosen, period=float(values["control_period"]))

    def _configure(self, values: dict[str, Any]) -> None:
        self._a2 = float(values["a2"])
        self.install(self.build(values))

    def install(self, modifier: Modifier, sample: Sample | None = None) -> None:
        """Run ``modifier`` from now on.

        Mid-run it takes over bumplessly from ``sample`` (default: the last sample and output).
        """
        sample = sample or self.last
        if sample is not None:
            j = sample.joints
            reset_modifier(modifier, j.q, j.qd, sample.f, sample.f_r, self._a2, x_r=sample.x_r)
        self.modifier = modifier

    def in_force(self) -> float | None:
        """The force-axis x_r in force: our last output, or the one heard before our first sample."""
        return self.last.x_r if self.last is not None else self._heard_x_r

    # -- inputs ------------------------------------------------------------------------------------------
    def _on_reference_in_force(self, data: bytes) -> None:
        if self.last is not None:
            return  # our own output (a message in flight when the subscription was destroyed)
        stamped = reference_from(self, data, topics.POSITION_REFERENCE)
        if stamped is not None:
            reference = stamped[1]
            if self._heard_x_r is None:
                self.get_logger().info("hearing another modifier's position_reference: waiting to take over")
            self._heard_x_r = SIGN * float(reference.position[AXIS])
            self._heard_wall = time.monotonic()

    # -- one sample --------------------------------------------------------------------------------------
    def _other_modifier_active(self) -> bool:
        """Return whether another modifier may still be publishing position_reference.

        True while still discovering (``takeover_wait``), or while another publisher of position_reference
        is known or spoke within ``stale_timeout``.
        """
        now, values = time.monotonic(), self.params.values
        discovering = now - self._started_wall < float(values["takeover_wait"])
        recent = now - self._heard_wall < float(values["stale_timeout"])
        return discovering or recent or self.count_publishers(topics.POSITION_REFERENCE) > 1

    def _relocate(self, joints: JointSample) -> Modifier:
        """Move the modifier's locations to the arm at its first sample (given ``frame_origin``).

        An external driver's arm starts elsewhere than the simulator's: a plate estimate "2 cm below the
        start" must stay 2 cm below the arm's start, not go to the simulator's absolute 0.11 m (inside
        another arm's plate: 2565 N within 0.21 s, issue 24). Without ``frame_origin``, or when the node
        runs another modifier than its own (offline identification holding until requested), the
        modifier is returned as it is.
        """
        modifier = self.modifier
        assert modifier is not None
        origin = float(self.params.values["frame_origin"])
        if not math.isfinite(origin) or modifier.name != self.modifier_name:
            return modifier
        x_first = float(force_axis_state(joints.q, joints.qd, self._a2)[0])
        self._offset = x_first - origin
        moved = self.build(self.params.values)
        self.modifier = moved
        keys = ", ".join(location_keys(self.modifier_name)) or "none"
        self.get_logger().info(
            f"locations ({keys}) moved by {self._offset:+.4f} m: the arm's first tool position "
            f"{x_first:.4f} m less the scenario's start {origin:.4f} m"
        )
        return moved

    def set_point(self, t_ns: int, joints: JointSample, f: float, f_r: float) -> float:
        """Return the f_r the modifier is to see at sample t_k (default: the task's).

        Hook for subclasses, called before the step of sample t_k.
        """
        return f_r

    def _compute(self, t_ns: int, inputs: dict[str, Any]) -> Outputs | None:
        task, joints, f = inputs["task_reference"], inputs["joint_states"], inputs["wrench"]
        f_r = SIGN * float(task.force[AXIS])
        modifier = self.modifier
        assert modifier is not None
        if self.last is None and self._other_modifier_active():
            return None  # make-before-break swap: listen to the reference in force until it stops
        if self.last is None:
            heard = "none heard" if self._heard_x_r is None else f"{self._heard_x_r!r} m"
            self.get_logger().info(f"first sample t = {t_ns / 1e9:.3f} s; reference in force: {heard}")
            modifier = self._relocate(joints)
            reset_modifier(modifier, joints.q, joints.qd, f, f_r, self._a2, x_r=self._heard_x_r)
            # from now on position_reference is this node's own output: stop receiving it
            if self._in_force_sub is not None:  # (a restart's first sample: gone already)
                self.destroy_subscription(self._in_force_sub)
                self._in_force_sub = None

        def step() -> tuple[np.ndarray, float]:
            f_r_used = self.set_point(t_ns, joints, f, f_r)
            modifier = self.modifier  # the hook may have installed another one
            assert modifier is not None
            x_r, x_r_axis, f_ref = modifier_step(
                modifier, task.position, joints.q, joints.qd, f, f_r_used, self._a2
            )
            self.last = Sample(joints, f, f_r_used, x_r_axis)
            return x_r, f_ref

        # while a stop holds: the reference in force, the modifier's state untouched (hydro.safety.hold)
        x_r, f_ref = self.freeze(step, t_ns)
        force = np.zeros(3)
        force[AXIS] = SIGN * f_ref
        return [(self._pub, reference_msg(t_ns, x_r, force)), *self.extra_outputs(t_ns)]

    def create_extra_publishers(self) -> None:
        """Create the publishers of :meth:`extra_outputs` (a subclass's; called beside the reference's)."""

    def extra_outputs(self, t_ns: int) -> list[tuple[Any, Any]]:
        """Return the (publisher, message or builder) pairs a subclass publishes after the reference of t_k.

        A builder (a callable) is built after the reference went out (``hydro_bringup.stamp_sync``).
        """
        return []


def main(args: list[str] | None = None) -> None:
    """Run the modifier node until shutdown."""
    spin_node(ModifierNode, args)


if __name__ == "__main__":
    main()
