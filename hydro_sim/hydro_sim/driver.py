"""The simulated Unimate MK-II 2000 driver: the topic contract a hardware driver would speak (README.md).

Publishes ``joint_states``, ``force_torque_sensor_broadcaster/wrench``, ``actuator_states``,
``diagnostics`` (and ``/clock`` in lockstep); subscribes to ``valve_command`` and ``estop``; serves
``estop_reset``.

Clock modes:

- ``realtime``: a wall-clock timer steps the plant one control period at a time, applying the latest command
  (like hardware: late commands are simply late).
- ``lockstep``: the driver publishes sample t_k (and ``/clock`` = t_k), then advances one period only when the
  ``valve_command`` stamped t_k has arrived. Until it does, sample t_k is re-sent every ``resend_period`` wall
  seconds (a late-joining node still gets it), and after ``stall_timeout`` the stall is reported on
  ``diagnostics``. Runs are deterministic and as fast as the graph allows.

All physics is ``hydro.plant``; the valve-side safety rules are ``hydro.safety``.
"""

from __future__ import annotations

import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hydro_bringup.messages import (
    actuator_state_msg,
    clock_msg,
    joint_state_msg,
    valve_command_from,
    wrench_msg,
)
from hydro_bringup.plumbing import (
    CHAIN_QOS,
    CHAIN_READER_QOS,
    ERROR,
    OK,
    WARN,
    Param,
    Parameters,
    diagnostic,
    diagnostic_array,
    spin_node,
)
from hydro_bringup.recorder_watch import RecorderWatch
from hydro_msgs.msg import ActuatorState, ValveCommand
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from hydro import topics
from hydro.base.clock import CONTROL_PERIOD, PERIOD_RANGE, sample_at, sample_stamp_ns
from hydro.base.timing import step_timing, timing_values, write_step_times
from hydro.plant import Plant, load_params
from hydro.safety import Safety, SafetyConfig
from hydro.scenario.events import events_from_json

DIAGNOSTICS_PERIOD_S = 0.1  # simulated seconds between diagnostics messages
TIMED_STEPS = 100_000  # samples whose publication time the driver keeps for its step timing (200 s at 2 ms)
#: Lockstep: samples between two waits for every reader's acknowledgements (driver parameter ``ack_window``).
#: A fifth of the writers' history (hydro_bringup.plumbing.CHAIN_DEPTH = 10 000): a reader can never fall more
#: than ~2 000 samples behind, while a wait costs at most a heartbeat period (0.1 s, hydro's Fast DDS profile)
#: per 2 000 samples (4 s simulated).
ACK_WINDOW = 2000
ACK_SLICE_S = 0.1  #: each wait for acknowledgements is this long, so signals are handled in between


class Driver(Node):
    def __init__(self) -> None:
        super().__init__("hydro_sim")
        self._plant: Plant | None = None
        plant_params = load_params(None)
        specs = [
            Param(
                "mode",
                "lockstep",
                "clock mode: lockstep (simulated time on /clock) or realtime (wall clock)",
                read_only=True,
            ),
            Param("control_period", CONTROL_PERIOD, "control period T [s]", PERIOD_RANGE, read_only=True),
            Param(
                "plant_params", "", "plant parameter YAML ('' = the packaged unimate.yaml)", read_only=True
            ),
            Param(
                "initial_position", [0.0, 0.17, 1.3], "joint positions at t = 0 [rad, rad, m]", read_only=True
            ),
            Param("seed", 0, "seed of the force-sensor noise", (0, 2**31 - 1), read_only=True),
            Param(
                "sensor_noise",
                plant_params.sensor_noise,
                "force-sensor noise amplitude [N] (uniform, seeded)",
                (0.0, 1e4),
                read_only=True,
            ),
            Param(
                "plate_location", plant_params.x_e, "plate surface x_e along the force axis [m]", (-3.0, 3.0)
            ),
            Param("plate_stiffness", plant_params.k_e, "plate stiffness k_e [N/m]", (0.0, 1e8)),
            Param("plate_damping", plant_params.c_e, "plate damping c_e [N s/m]", (0.0, 1e6)),
            Param(
                "plate_events",
                "[]",
                "JSON list of plate changes in simulated time, [{t, x_e?, k_e?, c_e?}, ...] (the scenario's "
                "events): applied when the plant is advanced from the first sample at or after t",
                read_only=True,
            ),
            Param("watchdog_timeout", 0.05, "missing-command time before the valves close [s]", (1e-3, 10.0)),
            Param("force_limit", 2500.0, "contact force that latches a safe stop [N]", (1.0, 1e5)),
            Param(
                "resend_period",
                0.2,
                "lockstep: wall time between re-sends of a waiting sample [s]",
                (1e-3, 10.0),
            ),
            Param(
                "duration",
                0.0,
                "simulated time after which the driver publishes its last sample and exits [s] (0: run on)",
                (0.0, 1e6),
                read_only=True,
            ),
            Param(
                "expected_subscribers",
                0,
                "hold sample t_0 (and the realtime clock) until joint_states has this many subscribers",
                (0, 1000),
                read_only=True,
            ),
            Param(
                "start_gate",
                [""],
                "hold sample t_0 (and the realtime clock) until each 'topic=count' has that many subscribers "
                "(the graph connected: the recorder hears every topic from the first sample)",
                read_only=True,
            ),
            Param(
                "step_times_file",
                "",
                "CSV the driver writes when the scenario completes: each sample k >= 1 with the "
                "CLOCK_MONOTONIC time [ns] it went out ('' = none; the benchmark relates the pace to the "
                "host's CPU steal)",
                read_only=True,
            ),
            Param(
                "ack_window",
                ACK_WINDOW,
                "lockstep: every this many samples the driver waits until every reliable reader (the "
                "recorder, a probe) has acknowledged everything it published, so CPU load only slows a run: "
                "a reader more than the writers' 10 000-sample history behind loses samples (0: never wait)",
                (0, 5000),
                read_only=True,
            ),
            Param(
                "ack_timeout",
                30.0,
                "lockstep: longest wait for those acknowledgements before going on with a warning [s]",
                (0.1, 600.0),
                read_only=True,
            ),
            Param(
                "stall_timeout",
                5.0,
                "lockstep: wall time without a command before a stall is reported [s]",
                (0.01, 600.0),
            ),
        ]
        self.params = Parameters(self, specs, self._configure)
        p = self.params.values
        self.mode = p["mode"]
        self.period = float(p["control_period"])
        params = load_params(p["plant_params"] or None).replace(sensor_noise=float(p["sensor_noise"]))
        self._plant = Plant(params, seed=int(p["seed"]))
        self._apply_environment(p)  # before reset: the initial pressures hold any contact force
        self._plant.reset(np.asarray(p["initial_position"], dtype=float))
        self._step = 0  # sample index k; t_k = k * period
        self._measurement = self._plant.measure()
        self._pending_command: np.ndarray | None = None
        self._last_publish_wall = 0.0
        self._waiting_since = time.monotonic()
        self._stalled = False
        self._dropped = 0
        self._ack_waits, self._ack_wait_s, self._ack_wait_max_s = 0, 0.0, 0.0
        self.finished = False  # spin_node stops spinning once set
        self._last_step = round(float(p["duration"]) / self.period) if p["duration"] > 0.0 else -1
        #: (k, monotonic ns) when sample k ≥ 1 went out: the driver's own step timing (see _timing)
        self._stepped: deque[tuple[int, int]] = deque(maxlen=TIMED_STEPS)
        #: the completed scenario's step timing as diagnostic values (empty while running)
        self._timing_values: dict[str, object] = {}

        qos = CHAIN_QOS
        self._pub_joint = self.create_publisher(JointState, topics.JOINT_STATES, qos)
        self._pub_wrench = self.create_publisher(WrenchStamped, topics.WRENCH, qos)
        self._pub_actuator = self.create_publisher(ActuatorState, topics.ACTUATOR_STATES, qos)
        self._pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos)
        self._pub_clock = self.create_publisher(Clock, topics.CLOCK, qos) if self.mode == "lockstep" else None
        self.create_subscription(
            ValveCommand, topics.VALVE_COMMAND, self._on_command, CHAIN_READER_QOS, raw=True
        )
        self.create_subscription(Bool, topics.ESTOP, self._on_estop, CHAIN_READER_QOS)
        self.create_service(Trigger, topics.ESTOP_RESET, self._on_reset)
        # the recorder's absence on diagnostics (a killed recorder says nothing itself)
        self._recorder_watch = RecorderWatch(self, self._pub_diag, self._t_ns)
        self._gate = _start_gate(p["start_gate"])
        self._started = self._graph_ready()
        if self.mode == "lockstep":
            self.create_timer(min(0.01, p["resend_period"]), self._lockstep_poll)
        else:
            self.create_timer(self.period, self._realtime_tick)
        if self._started:
            self._publish()
        self.get_logger().info(f"{self.mode} driver, T = {self.period} s")

    # -- parameters ----------------------------------------------------------------------------------
    def _configure(self, values: dict[str, Any]) -> None:
        period = float(values["control_period"])  # each event from the sample it acts at (scenario rules)
        self._events = [(sample_at(t, period), c) for t, c in _plate_events(values["plate_events"])]
        _start_gate(values["start_gate"])
        if values["mode"] not in ("lockstep", "realtime"):
            raise ValueError(f"mode must be 'lockstep' or 'realtime', got {values['mode']!r}")
        if len(values["initial_position"]) != 3:
            raise ValueError("initial_position must have 3 entries [theta1, theta2, d3]")
        config = SafetyConfig(watchdog_timeout=values["watchdog_timeout"], force_limit=values["force_limit"])
        if self._plant is not None:
            self._apply_environment(values)  # validates and applies atomically
        if hasattr(self, "safety"):
            self.safety.config = config  # keeps latched stops and the last command
        else:
            self.safety = Safety(config)

    def _apply_environment(self, values: dict[str, Any]) -> None:
        assert self._plant is not None
        self._plant.set_environment(
            x_e=values["plate_location"], k_e=values["plate_stiffness"], c_e=values["plate_damping"]
        )

    # -- inputs ----------------------------------------------------------------------------------------
    def _on_command(self, data: bytes) -> None:
        command = valve_command_from(self, data)
        if command is None:
            self._dropped += 1
            return
        t_ns, u = command
        if self.mode == "lockstep":
            if t_ns == self._t_ns():
                self._pending_command = u
                self._lockstep_poll()
            return
        self.safety.command(u, self._plant_time())

    def _on_estop(self, msg: Bool) -> None:
        if msg.data:
            self.safety.estop("e-stop input")
            self.get_logger().error("e-stop: valves closed until estop_reset")

    def _on_reset(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        reason = self.safety.reset()
        response.success = True
        response.message = f"cleared: {reason}" if reason else "nothing was latched"
        self.get_logger().info(response.message)
        return response

    # -- stepping -------------------------------------------------------------------------------------
    def _lockstep_poll(self) -> None:
        if not self._started:
            if not self._graph_ready():
                return
            self._started = True
            self._publish()
            return
        if self._pending_command is not None:
            u, self._pending_command = self._pending_command, None
            self.safety.command(u, self._plant_time())
            self._advance()
            self._waiting_since = time.monotonic()
            self._stalled = False
            return
        now = time.monotonic()
        if now - self._last_publish_wall >= self.params.values["resend_period"]:
            self._publish()
        if not self._stalled and now - self._waiting_since > self.params.values["stall_timeout"]:
            self._stalled = True
            self.get_logger().error(
                f"lockstep stalled: no valve_command stamped t = {self._plant_time():.4f} s"
            )
            self._publish_diagnostics()

    def _graph_ready(self) -> bool:
        if self._pub_joint.get_subscription_count() < self.params.values["expected_subscribers"]:
            return False
        return all(self.count_subscribers(topic) >= count for topic, count in self._gate)

    def _realtime_tick(self) -> None:
        if not self._started:  # the clock starts once the graph is subscribed
            self._started = self._graph_ready()
            if not self._started:
                return
        self._advance()

    def _advance(self) -> None:
        assert self._plant is not None
        if self.finished:
            return
        u = self.safety.applied(self._plant_time(), self._measurement.force)
        self._plate_events_due()
        self._plant.advance(u, self.period)
        self._step += 1
        self._measurement = self._plant.measure()
        window = int(self.params.values["ack_window"])
        if self.mode == "lockstep" and window > 0 and self._step % window == 0:
            self._await_acknowledgements()
        self._publish()
        self._stepped.append((self._step, time.monotonic_ns()))
        if self._step == self._last_step:
            timing = self._timing()
            self._timing_values = timing_values(timing)
            self._write_step_times()
            self.get_logger().info(
                f"scenario complete at t = {self._plant_time():.4f} s"
                + (f"; stepping {timing['steady_real_time_factor']}x real time" if timing else "")
            )
            self._publish_diagnostics()
            self.finished = True

    def _await_acknowledgements(self) -> None:
        """Lockstep back-pressure: before sample k goes out, wait until every reliable reader has
        acknowledged samples up to k − 1 (a dead reader is dropped by the middleware after 2 s). The time
        waited is reported on diagnostics (``ack_waits``, ``ack_wait_s``)."""
        started = time.monotonic()
        deadline = started + float(self.params.values["ack_timeout"])
        slice_ = Duration(nanoseconds=int(ACK_SLICE_S * 1e9))
        waiting = list(self.publishers)
        while waiting and time.monotonic() < deadline:
            waiting = [p for p in waiting if not p.wait_for_all_acked(slice_)]
        waited = time.monotonic() - started
        self._ack_waits += 1
        self._ack_wait_s += waited
        self._ack_wait_max_s = max(self._ack_wait_max_s, waited)
        if waiting:
            self.get_logger().warning(
                f"t = {self._plant_time():.4f} s: {', '.join(p.topic_name for p in waiting)} not "
                f"acknowledged by every reader within {waited:.1f} s: a reader that far behind may lose "
                "samples"
            )

    def _write_step_times(self) -> None:
        path = str(self.params.values["step_times_file"])
        if not path:
            return
        try:
            write_step_times(Path(path), self._stepped)
        except OSError as exc:
            self.get_logger().warning(f"step_times_file {path!r} not written: {exc}")

    def _timing(self) -> dict[str, Any]:
        """Real-time factor and wall time per period over the last samples stepped (from sample 1: sample 0
        waits for the graph to start), on this driver's clock — independent of any subscriber."""
        if len(self._stepped) < 3:
            return {}
        steps, wall = zip(*self._stepped, strict=True)
        return step_timing(steps, wall, self.period)

    def _plate_events_due(self) -> None:
        """Apply the plate events due at t_k (as the in-process runner: before advancing from sample k); the
        plate parameters then show the new plate."""
        changes: dict[str, float] = {}
        while self._events and self._events[0][0] <= self._step:
            changes.update(self._events.pop(0)[1])
        if changes:
            self.get_logger().info(f"plate event at t = {self._plant_time():.4f} s: {changes}")
            self.set_parameters([Parameter(_PLATE_PARAMS[k], value=float(v)) for k, v in changes.items()])

    def _plant_time(self) -> float:
        return self._step * self.period

    def _t_ns(self) -> int:
        return sample_stamp_ns(self._step, self.period)

    # -- outputs --------------------------------------------------------------------------------------
    def _publish(self) -> None:
        m, t_ns = self._measurement, self._t_ns()
        self._last_publish_wall = time.monotonic()
        # what the chain waits for first (the controllers fire on joint_states), the rest after it
        self._pub_wrench.publish(wrench_msg(t_ns, m.force))
        self._pub_joint.publish(joint_state_msg(t_ns, m.q, m.qd, m.effort))
        if self._pub_clock is not None:
            self._pub_clock.publish(clock_msg(t_ns))
        self._pub_actuator.publish(actuator_state_msg(t_ns, m.p_a, m.p_b, m.p_s, m.x_sp, m.u_applied))
        if self._step % max(1, round(DIAGNOSTICS_PERIOD_S / self.period)) == 0:
            self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        s, m = self.safety.state, self._measurement
        assert self._plant is not None
        sensor_range = self._plant.params.sensor_range
        statuses = [
            diagnostic(
                "hydro_sim: driver",
                ERROR if self._stalled else OK,
                "lockstep stalled" if self._stalled else f"{self.mode} running",
                {
                    "t": f"{self._plant_time():.4f}",
                    "dropped_commands": self._dropped,
                    "ack_waits": self._ack_waits,
                    "ack_wait_s": f"{self._ack_wait_s:.3f}",
                    "ack_wait_max_s": f"{self._ack_wait_max_s:.3f}",
                    **self._timing_values,
                },
            ),
            diagnostic("hydro_sim: safety", ERROR if s.latched else OK, s.latched or "not latched"),
            diagnostic(
                "hydro_sim: watchdog",
                WARN if s.watchdog_tripped else OK,
                "no fresh valve command: valves closed" if s.watchdog_tripped else "commands fresh",
            ),
            diagnostic(
                "hydro_sim: saturation",
                WARN if s.saturated.any() else OK,
                "saturated: "
                + ",".join(n for n, sat in zip(topics.JOINT_NAMES, s.saturated, strict=True) if sat)
                if s.saturated.any()
                else "within ±3 V",
            ),
            diagnostic(
                "hydro_sim: force sensor",
                WARN if m.force >= sensor_range else OK,
                "over range" if m.force >= sensor_range else "in range",
                {"force_n": f"{m.force:.2f}", "range_n": sensor_range},
            ),
        ]
        self._pub_diag.publish(diagnostic_array(statuses, self._t_ns()))


def _start_gate(entries: list[str]) -> list[tuple[str, int]]:
    """``start_gate`` entries 'topic=count' → [(topic, count)] (ValueError: why not)."""
    gate = []
    for entry in (e for e in entries if e):
        topic, _, count = entry.rpartition("=")
        if not topic or not count.isdigit():
            raise ValueError(f"start_gate entries must be 'topic=count', got {entry!r}")
        gate.append((topic, int(count)))
    return gate


_PLATE_PARAMS = {"x_e": "plate_location", "k_e": "plate_stiffness", "c_e": "plate_damping"}


def _plate_events(text: str) -> list[tuple[float, dict[str, float]]]:
    """The ``plate_events`` parameter → [(t, {x_e|k_e|c_e: value})] in time order, by the scenario's event
    rules (``hydro.scenario.events``; ValueError: why not)."""
    return [(event.t, event.changes) for event in events_from_json(text, "plate_events")]


def main(args: list[str] | None = None) -> None:
    spin_node(Driver, args)


if __name__ == "__main__":
    main()
