"""Joint position controllers (thesis ch. 4.2, the NPI law by default) as a node.

Sample t_k of ``joint_states`` + the ``joint_setpoint`` stamped t_k → ``valve_command`` and
``controller_diagnostics`` stamped t_k (``hydro.control.controller.JointControllers``). While the set-point
or the joint states are stale it publishes 0 V (valves closed), stamped with the last sample it answered
(see :meth:`NpiController._hold_safe`).

While the driver's ``safety_state`` says a stop holds, the controllers do not step: the integrators and the
output stay at the values in force (hydro.safety.hold.Freeze) and every sample is answered with the command
in force, so after the reset the arm resumes from where it stopped. While it says the valves are closed
because no command was applied yet (``Freeze.held_unpowered``), every sample is answered with a trial step
(``JointControllers.trial``: the integrators untouched): the filter before them holds its set-point, their
first applied command opens the valves, and every block steps on from the sample after the state that says
so — the arm starts as the in-process run's from rest. A restarted driver (``hydro_bringup.restart``) is
a new start: the controllers are built again (no integrals, no velocity estimate) and its first sample is
their first.

Parameters: ``laws`` (one per joint), ``joint_N.<gain>`` for every gain of ``hydro.control.gains.Gains``
(SI; defaults: the thesis simulation set on joints 1-2, the extension set on joint 3), the encoder
``velocity_window``; a gain change keeps the controllers' state (integrals), a law change resets it. Gains are
bounded by physics at start (``hydro.control.gains.gain_bounds``: k_p at most u_max per encoder count, …) and
while running may move only within ``hydro.control.gains.RETUNE_FACTOR`` of their start value.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from hydro_bringup.any_driver import time_base_param
from hydro_bringup.inputs import Restarts, Staleness, stale_timeout_param, subscribe_safety, subscribe_to_sync
from hydro_bringup.messages import (
    controller_diagnostics_msg,
    diagnostics_layout,
    joint_sample_from,
    setpoint_from,
    valve_command_msg,
)
from hydro_bringup.parameters import Param, Parameters
from hydro_bringup.qos import CHAIN_QOS
from hydro_bringup.spinning import spin_node
from hydro_bringup.stamp_sync import Outputs, StampSync
from hydro_msgs.msg import ControllerDiagnostics, JointSetpoint, ValveCommand
from rclpy.node import Node
from sensor_msgs.msg import JointState

from hydro import topics
from hydro.base.clock import CONTROL_PERIOD, PERIOD_RANGE, StampClock
from hydro.control.controller import JointControllers
from hydro.control.gains import (
    GAIN_NAMES,
    LAWS,
    Gains,
    gain_bounds,
    gain_rule,
    load_gains,
    load_velocity_window,
)
from hydro.control.laws import S_INTEGRAL, S_N_FIRED
from hydro.plant import load_params
from hydro.safety.hold import Freeze
from hydro.safety.limits import check_encoder_resolution

#: Gain set each joint's defaults come from (as the ch. 4 study holds joints 1 and 3).
DEFAULT_GAIN_SETS = ("simulation", "simulation", "extension")
_GAIN_TEXT = {
    "k_p": "proportional gain [V/rad or V/m]",
    "k_i": "integral gain of the nonlinear laws (4.6)-(4.12) [V/(rad s)]",
    "k_i_pi": "integral gain of the linear PI law [V/(rad s)]",
    "k_t": "tracking anti-wind-up gain of (4.5) [1/s]",
    "alpha_morse": "alpha of Morse's rate-varying factor (4.7) [(rad/s)^2]",
    "alpha": "fixed alpha of the modified factor (4.8) [(rad/s)^2]",
    "alpha_max": "alpha_max of (4.9) [(rad/s)^2]",
    "theta_dot_max": "tuning velocity of (4.9) [rad/s]",
    "gamma": "gamma of (4.9): alpha at rest = gamma alpha_max [-]",
    "beta": "selectivity of the stiction-induced velocity-error estimate (4.10) [-]",
    "e_dot_min": "detection threshold of (4.11) [rad/s]",
    "u_lower": "U_lower of (4.11) [V]",
    "u_upper": "U_upper of (4.11) [V]",
    "k_a": "braking-acceleration gain of (4.12) [s^2]",
    "u_min": "U_min of the deadband augmentation [V]",
    "u_0": "U_0 of the deadband augmentation [V]",
    "u_sat": "output saturation [V]",
}


#: What one step of the controllers gives: u, position error, velocity estimate, integrals, augmentations.
_Step = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]

#: Upper bound of the gains without a physical one in ``hydro.control.gains.gain_bounds`` (the run-time retune
#: factor bounds them while running).
_UNBOUNDED = 1e9
#: The control period the ranges ``ros2 param describe`` shows are computed for (the default; the check at
#: start uses the node's own ``control_period``).
_DESCRIBED_PERIOD = CONTROL_PERIOD


def _gain_specs() -> list[Param]:
    specs = []
    resolution = load_params(None).encoder_resolution
    for j, (joint, gain_set) in enumerate(zip(topics.JOINT_NAMES, DEFAULT_GAIN_SETS, strict=True)):
        gains = load_gains(gain_set)
        unit = "m" if j == 2 else "rad"
        bounds = gain_bounds(float(resolution[j]), _DESCRIBED_PERIOD)
        for name in GAIN_NAMES:
            text = _GAIN_TEXT[name].replace("rad", unit) if j == 2 else _GAIN_TEXT[name]
            limit = bounds.get(name, (0.0, _UNBOUNDED))
            specs.append(
                Param(
                    f"{joint}.{name}", float(getattr(gains, name)), f"{joint} {text}, SI", limit, retune=True
                )
            )
    return specs


def check_gain_bounds(gains: list[Gains], resolution: np.ndarray, period: float) -> None:
    """ValueError naming the joint, the gain and the physical rule (``hydro.control.gains.gain_bounds``)."""
    for joint, g, count in zip(topics.JOINT_NAMES, gains, resolution, strict=True):
        for name, (low, high) in gain_bounds(float(count), period).items():
            value = float(getattr(g, name))
            if not low <= value <= high:
                raise ValueError(
                    f"{joint}.{name} must be within [{low:g}, {high:g}] (hydro.control.gains.gain_bounds: "
                    f"{gain_rule(name)}), got {value:g}"
                )


def resolution_from(given: list[float], plant_params: str) -> np.ndarray:
    """Return the encoder resolution the controllers work with.

    The driver's (``encoder_resolution``), or where that is NaN the plant parameter file's; ValueError
    unless 3 values > 0.
    """
    res = np.asarray(given, dtype=np.float64)
    if res.shape != (3,) or np.any(res <= 0.0) or np.any(np.isinf(res)):
        raise ValueError(f"encoder_resolution must be 3 values > 0 (NaN: plant_params'), got {res.tolist()}")
    if np.any(np.isnan(res)):
        plant = np.asarray(load_params(plant_params or None).encoder_resolution, dtype=np.float64)
        res = np.where(np.isnan(res), plant, res)
    return check_encoder_resolution("encoder_resolution", res)


class NpiController(Node):
    """The joint position controller node ``npi_controller``: set-points and joint states → valve commands."""

    def __init__(self) -> None:
        super().__init__("npi_controller")
        self.controllers: JointControllers | None = None
        specs = [
            Param("laws", list(("npi",) * 3), f"control law per joint, one of {', '.join(LAWS)}"),
            Param("control_period", CONTROL_PERIOD, "control period T [s]", PERIOD_RANGE, read_only=True),
            time_base_param(),
            Param(
                "plant_params",
                "",
                "plant parameter YAML for the encoder resolutions ('' = packaged)",
                read_only=True,
            ),
            Param(
                "encoder_resolution",
                [float("nan")] * 3,
                "the driver's encoder resolution per joint [rad, rad, m] (NaN: plant_params'): the velocity "
                "estimate's edges and the gain bounds",
                read_only=True,
            ),
            Param("velocity_window", load_velocity_window(), "encoder-edge velocity window [s]", (1e-4, 1.0)),
            stale_timeout_param(),
            Param(
                "stale_hold",
                True,
                "while an input is stale, publish 0 V stamped with the last sample answered (a realtime "
                "driver applies it: valves closed); false only under a lockstep driver, which never advances "
                "without the answer and would take the 0 V for the answer to a sample whose command it lost",
                read_only=True,
            ),
            *_gain_specs(),
        ]
        self._resolution: np.ndarray | None = None
        self.freeze: Freeze[_Step] = Freeze(keep=(self._snapshot, self._restore))
        self.params = Parameters(self, specs, self._configure)
        self.clock = StampClock(float(self.params.values["control_period"]), self.params.values["time_base"])
        # the first call of the compiled laws loads them: on a scratch copy now, not on the first sample
        self._warm_up()
        self._pub_command = self.create_publisher(ValveCommand, topics.VALVE_COMMAND, CHAIN_QOS)
        self._pub_diag = self.create_publisher(
            ControllerDiagnostics, topics.CONTROLLER_DIAGNOSTICS, CHAIN_QOS
        )
        diagnostics = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, CHAIN_QOS)
        self.sync = StampSync(("joint_states", "joint_setpoint"), self._compute)
        period = float(self.params.values["control_period"])
        #: a restarted driver is a new start (docs/graph.md, "Driver restart")
        self.restarts = Restarts(self, period, self._restart)
        subscribe_to_sync(
            self, self.sync, "joint_states", JointState, topics.JOINT_STATES, joint_sample_from, self.restarts
        )
        subscribe_to_sync(
            self, self.sync, "joint_setpoint", JointSetpoint, topics.JOINT_SETPOINT, setpoint_from,
            pin_silence=lambda: float(self.params.values["stale_timeout"]),
        )
        self.staleness = Staleness(
            self,
            self.sync,
            lambda: float(self.params.values["stale_timeout"]),
            diagnostics,
            self._hold_safe,
            freeze=self.freeze,
            restarts=self.restarts,
        )
        subscribe_safety(self, self.freeze, period, restarts=self.restarts)
        self.get_logger().info(f"joint controllers {self.params.values['laws']}")

    def _restart(self) -> None:
        """A restarted driver: as at the first sample — no integrals, no velocity estimate, a new clock."""
        self.sync.restart()
        self.freeze.restart()
        self.controllers = None  # built again from the parameters in force: a fresh state
        self._configure(self.params.values)
        self.clock = StampClock(float(self.params.values["control_period"]), self.params.values["time_base"])

    def _snapshot(self) -> np.ndarray:
        assert self.controllers is not None
        return self.controllers.snapshot()

    def _restore(self, kept: np.ndarray) -> None:
        assert self.controllers is not None
        self.controllers.restore(kept)

    def _warm_up(self) -> None:
        assert self.controllers is not None  # configured by Parameters (a bad value refused the start)
        copy.deepcopy(self.controllers).step(0.0, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))

    def _configure(self, values: dict[str, Any]) -> None:
        laws = [str(law) for law in values["laws"]]
        gains = [
            Gains(**{name: float(values[f"{joint}.{name}"]) for name in GAIN_NAMES})
            for joint in topics.JOINT_NAMES
        ]
        if self._resolution is None:
            self._resolution = resolution_from(values["encoder_resolution"], values["plant_params"])
        check_gain_bounds(gains, self._resolution, float(values["control_period"]))
        controllers = JointControllers(
            laws, float(values["control_period"]), gains, self._resolution, float(values["velocity_window"])
        )
        old = self.controllers
        if old is not None and old.laws == controllers.laws:
            controllers.state[:] = old.state  # a retuned law continues from its integrals
        self.controllers = controllers
        self._law_text = ",".join(controllers.laws)
        diagnostics_layout(self._law_text)  # built here, not on the first sample
        self._u_sat = np.array([g.u_sat for g in controllers.gains])

    def _compute(self, t_ns: int, inputs: dict[str, Any]) -> Outputs:
        controllers = self.controllers
        assert controllers is not None
        q = inputs["joint_states"].q
        sp = inputs["joint_setpoint"]

        def step() -> _Step:
            t_k = self.clock.time(t_ns)  # grid: t_k = k·T, as the in-process runner
            u = controllers.step(t_k, q, sp.theta, sp.theta_dot, sp.theta_ddot)
            state = controllers.law_state
            integral, fired = state[:, S_INTEGRAL].copy(), state[:, S_N_FIRED].copy()
            return u, sp.theta - q, controllers.velocity_estimate, integral, fired

        # while a stop holds: the command in force, the controllers' state untouched (hydro.safety.hold);
        # while the driver says its valves are closed before any command applied: a trial step, the state
        # untouched — the arm's joints against the held set-point, whose first applied command opens them
        if self.freeze.held_unpowered(t_ns):
            with controllers.trial():
                u, error, velocity, integral, fired = step()
        else:
            u, error, velocity, integral, fired = self.freeze(step, t_ns)

        def diagnostics() -> bytes:  # built right after the command went out, in this same callback
            return controller_diagnostics_msg(
                t_ns, self._law_text, error, velocity, integral, u, self._u_sat, fired
            )

        return ((self._pub_command, valve_command_msg(t_ns, u)), (self._pub_diag, diagnostics))

    def _hold_safe(self, stale: list[str]) -> None:
        """Valves closed while an input is stale, stamped with the last sample answered.

        A realtime driver applies whatever command arrived last, so the valves close; a lockstep driver
        waits for a newer stamp and ignores it (it reports the stall itself), so a slow graph in lockstep
        is never advanced with commands the in-process run would not have computed. Before the first
        command there is nothing to make safe (the driver's watchdog holds the valves closed).

        Off (``stale_hold`` false: the lockstep graph, ``hydro.graph.compose.graph_for``): a lockstep driver
        whose reader missed the answer to the waiting sample (its match with this publisher came late, as
        under load with two graphs discovering at once) takes the first command stamped with it — a 0 V
        here would advance the arm one period unpowered (62.5 N off the in-process run, measured); the
        driver's re-send of the sample gets the cached answer instead (``StampSync``).
        """
        if self.sync.done_ns >= 0 and self.params.values["stale_hold"]:
            self._pub_command.publish(valve_command_msg(self.sync.done_ns, np.zeros(3)))


def main(args: list[str] | None = None) -> None:
    """Run the NPI controller node until shutdown."""
    spin_node(NpiController, args)


if __name__ == "__main__":
    main()
