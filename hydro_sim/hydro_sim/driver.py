"""The simulated Unimate MK-II 2000 driver: the topic contract a hardware driver would speak (docs/driver.md).

Publishes ``joint_states``, ``force_torque_sensor_broadcaster/wrench``, ``actuator_states``,
``diagnostics``, ``safety_state`` (on change; and ``/clock`` in lockstep); subscribes to ``valve_command``
(from one publisher at a time: ``hydro.safety.valves.Commander``) and ``estop`` (from publishers of any QoS:
one reliable and one best-effort reader; per publisher: ``hydro.safety.valves.EStopSources``), each message
with the GID of its publisher (``hydro_bringup.attributed``); serves ``estop_reset`` (refused while the
cause of the stop is still there). The safety limits are read-only parameters, bounded at start
(``hydro.safety.limits.LIMITS``).

Clock modes:

- ``realtime``: a wall-clock timer steps the plant one control period at a time, applying the latest accepted
  command (like hardware: late commands are simply late; commands answering a sample published more than
  ``command_max_age`` ago, or one not yet published, are refused and counted).
- ``lockstep``: the driver publishes sample t_k (and ``/clock`` = t_k), then advances one period only when the
  ``valve_command`` stamped t_k has arrived. Until it does, sample t_k is re-sent every ``resend_period`` wall
  seconds (a late-joining node still gets it), and after ``stall_timeout`` the stall is reported on
  ``diagnostics``. Runs are deterministic and as fast as the graph allows. The protocol's rules are
  ``hydro_sim.lockstep``.

All physics is ``hydro.plant``; the valve-side safety rules are ``hydro.safety.valves``; what the driver
records for the benchmarks (step and chain times) is ``hydro_sim.bench_records``.
"""

from __future__ import annotations

import copy
import time
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hydro_bringup.attributed import AttributedReader, destroy_shadow_node
from hydro_bringup.checked import warn_throttled
from hydro_bringup.diagnostics import ERROR, OK, WARN, diagnostic, diagnostic_array
from hydro_bringup.messages import (
    actuator_state_msg,
    clock_msg,
    joint_state_msg,
    safety_state_msg,
    valve_command_from,
    wrench_msg,
)
from hydro_bringup.parameters import Param, Parameters
from hydro_bringup.qos import CHAIN_QOS, CHAIN_READER_QOS, SAFETY_QOS
from hydro_bringup.recorder_watch import RecorderWatch
from hydro_bringup.spinning import spin_node
from hydro_msgs.msg import ActuatorState, SafetyState, ValveCommand
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.duration import Duration
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from hydro import topics
from hydro.base.clock import CONTROL_PERIOD, PERIOD_RANGE, sample_at, sample_index, sample_stamp_ns
from hydro.plant import Plant, PlantParams, load_params
from hydro.safety.limits import LIMITS, SafetyConfig, config_from
from hydro.safety.valves import CommandAges, Safety, SafetyStatus
from hydro.scenario.events import events_from_json
from hydro_sim.bench_records import BenchRecords
from hydro_sim.lockstep import ACK_WINDOW, AHEAD, ANSWER, Lockstep, acknowledgements_due

#: The ``hardware_id`` of every status the driver sends on ``diagnostics``.
HARDWARE_ID = "hydro_sim: simulated Unimate MK-II 2000"
DIAGNOSTICS_PERIOD_S = 0.1  # simulated seconds between diagnostics messages
ACK_SLICE_S = 0.1  #: each wait for acknowledgements is this long, so signals are handled in between
#: Foreign commands are reported on diagnostics at most this often [s, wall] (a WARN status out of turn).
FOREIGN_REPORT_S = 1.0
#: How often the driver looks up the e-stop's publishers in the graph [s, wall]: a source gone from it no
#: longer blocks the reset (hydro.safety.valves.EStopSources.present).
ESTOP_GRAPH_S = 0.5
#: Wall time the realtime graph must have been ready before sample t_0 goes out [s]. Assumed: a driver
#: restarted beside a running graph meets its start gate at once, while its own discovery of the graph's
#: endpoints still runs; its t_0 then went unanswered and t_1 went out 113-281 ms later under load, and
#: the arm started 2-3 samples behind the filter and modifier (1152-1162 N against the in-process 1042 N;
#: docs/measurements.md, the restart rows). With 0.5 s: t_1 5 ms after t_0, 1071.2 N in 3 of 3.
START_SETTLE_S = 0.5

#: The e-stop readers: any publisher must reach the driver. A best-effort reader matches every publisher
#: (reliable or best effort, volatile or transient-local; a reliable one does not match a best-effort
#: publisher: such an e-stop never arrived); the reliable reader next to it gets a reliable publisher's
#: messages re-sent when lost (such a message is heard twice: latching is idempotent).
ESTOP_QOS = (
    QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE),
    QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE),
)


def _limit_param(name: str) -> Param:
    """A safety limit of ``hydro.safety.limits.LIMITS`` as a read-only parameter (bounded at start)."""
    limit = LIMITS[name]
    text = f"{limit.why} [{limit.unit}] (read-only: a safety limit cannot be changed while running)"
    return Param(name, limit.default, text, (limit.low, limit.high), read_only=True)


def declare_resolution(node: Node, resolution: Any) -> None:
    """Declare the contract's ``encoder_resolution`` parameter (read-only).

    What one count of each joint's encoder is, as ``joint_states`` quantises it — the plant file's; a
    different value given refuses the start.
    """
    plant = [float(v) for v in resolution]
    descriptor = ParameterDescriptor(
        description="encoder resolution of joint_1..3 in joint_states [rad, rad, m] (the plant file's: "
        "set it there)",
        read_only=True,
    )
    given = [float(v) for v in node.declare_parameter("encoder_resolution", plant, descriptor).value]
    if not np.allclose(given, plant, rtol=1e-12, atol=0.0):
        raise ValueError(f"encoder_resolution is the plant file's {plant}, got {given}: change plant_params")


def _parameters(plant_params: PlantParams) -> list[Param]:
    """The driver's parameters; the plant's defaults from ``plant_params`` (the packaged plant file)."""
    return [
        Param(
            "mode",
            "lockstep",
            "clock mode: lockstep (simulated time on /clock) or realtime (wall clock)",
            read_only=True,
        ),
        Param("control_period", CONTROL_PERIOD, "control period T [s]", PERIOD_RANGE, read_only=True),
        Param("plant_params", "", "plant parameter YAML ('' = the packaged unimate.yaml)", read_only=True),
        Param("initial_position", [0.0, 0.17, 1.3], "joint positions at t = 0 [rad, rad, m]", read_only=True),
        Param("seed", 0, "seed of the force-sensor noise", (0, 2**31 - 1), read_only=True),
        Param(
            "sensor_noise",
            plant_params.sensor_noise,
            "force-sensor noise amplitude [N] (uniform, seeded)",
            (0.0, 1e4),
            read_only=True,
        ),
        Param("plate_location", plant_params.x_e, "plate surface x_e along the force axis [m]", (-3.0, 3.0)),
        Param("plate_stiffness", plant_params.k_e, "plate stiffness k_e [N/m]", (0.0, 1e8)),
        Param("plate_damping", plant_params.c_e, "plate damping c_e [N s/m]", (0.0, 1e6)),
        Param(
            "plate_events",
            "[]",
            "JSON list of plate changes in simulated time, [{t, x_e?, k_e?, c_e?}, ...] (the scenario's "
            "events): applied when the plant is advanced from the first sample at or after t",
            read_only=True,
        ),
        *(_limit_param(name) for name in LIMITS),
        Param(
            "start_settle",
            START_SETTLE_S,
            "realtime: wall time the graph must have been ready (start_gate, expected_subscribers) before "
            "sample t_0 goes out [s]",
            (0.0, 60.0),
            read_only=True,
        ),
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
            "chain_times_file",
            "",
            "CSV the driver writes when the scenario completes or the node stops: each sample k with the "
            "CLOCK_MONOTONIC times [ns] it went out and its first accepted command arrived (-1: none) — "
            "the chain's latency and stalls on the driver's clock (hydro.bench.stall_analysis; "
            "'' = none)",
            read_only=True,
        ),
        Param(
            "stall_timeout",
            5.0,
            "lockstep: wall time without a command before a stall is reported [s]",
            (0.01, 600.0),
        ),
    ]


class Driver(Node):
    """The simulated driver node ``hydro_sim``: the plant behind the driver's topic contract."""

    def __init__(self) -> None:
        super().__init__("hydro_sim")
        self._plant: Plant | None = None
        plant_params = load_params(None)
        specs = _parameters(plant_params)
        self.params = Parameters(self, specs, self._configure)
        p = self.params.values
        self.mode = p["mode"]
        self.period = float(p["control_period"])
        self.safety = Safety(self._safety_config, now=time.monotonic())
        self._ages = CommandAges(self._safety_config.command_max_age, self.period)
        self._foreign_reported = -1e9  #: when foreign commands were last reported out of turn [monotonic s]
        self._published_status: SafetyStatus | None = None
        #: (cause, monotonic ns) of the last time the valves closed, and of the stop's latch / trip
        self._closed_at: tuple[str, int] | None = None
        self._closed_cause = ""  #: the cause the valves are closed for ("" while they are open)
        params = load_params(p["plant_params"] or None).replace(sensor_noise=float(p["sensor_noise"]))
        declare_resolution(self, params.encoder_resolution)
        self._plant = Plant(params, seed=int(p["seed"]))
        self._apply_environment(p)  # before reset: the initial pressures hold any contact force
        self._plant.reset(np.asarray(p["initial_position"], dtype=float))
        self._step = 0  # sample index k; t_k = k * period
        self._measurement = self._plant.measure()
        # the first advance loads the compiled integrator from numba's cache (19 ms of CPU here): on a
        # scratch copy now, not on the realtime clock's first tick (which then stepped on late commands)
        copy.deepcopy(self._plant).advance(np.zeros(3), self.period)
        self._last_publish_wall = 0.0
        self._lockstep = Lockstep(time.monotonic())  #: the waiting sample's command, re-sends and stall
        self._dropped = 0
        self._ack_waits, self._ack_wait_s, self._ack_wait_max_s = 0, 0.0, 0.0
        self.finished = False  # spin_node stops spinning once set
        self._last_step = round(float(p["duration"]) / self.period) if p["duration"] > 0.0 else -1
        #: the step and chain times the benchmarks read (step_times_file, chain_times_file)
        self._records = BenchRecords(
            self.period, self._last_step, str(p["step_times_file"]), str(p["chain_times_file"]),
            self.get_logger().warning,
        )  # fmt: skip

        qos = CHAIN_QOS
        self._pub_joint = self.create_publisher(JointState, topics.JOINT_STATES, qos)
        self._pub_wrench = self.create_publisher(WrenchStamped, topics.WRENCH, qos)
        self._pub_actuator = self.create_publisher(ActuatorState, topics.ACTUATOR_STATES, qos)
        self._pub_diag = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, qos)
        self._pub_clock = self.create_publisher(Clock, topics.CLOCK, qos) if self.mode == "lockstep" else None
        # every command and e-stop message with its publisher's GID: one commander, e-stop per source
        self._commands = AttributedReader(
            self, ValveCommand, topics.VALVE_COMMAND, CHAIN_READER_QOS, self._on_command
        )
        self._pub_safety = self.create_publisher(SafetyState, topics.SAFETY_STATE, SAFETY_QOS)
        # the reliable e-stop reader does not match a best-effort publisher, the best-effort one does: quiet
        quiet = SubscriptionEventCallbacks(incompatible_qos=lambda _event: None)
        self._estops = [
            AttributedReader(
                self, Bool, topics.ESTOP, qos, self._on_estop, self._on_estop_bell, event_callbacks=events
            )
            for qos, events in zip(ESTOP_QOS, (quiet, None), strict=True)
        ]
        self.create_timer(ESTOP_GRAPH_S, self._estop_graph)
        self.create_service(Trigger, topics.ESTOP_RESET, self._on_reset)
        self._publish_safety()
        # the recorder's absence on diagnostics (a killed recorder says nothing itself)
        self._recorder_watch = RecorderWatch(self, self._pub_diag, self._t_ns, hardware_id=HARDWARE_ID)
        self._gate = _start_gate(p["start_gate"])
        self._ready_since: float | None = None  #: realtime: since when the graph has been ready [monotonic s]
        self._started = self.mode == "lockstep" and self._graph_ready()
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
        # read-only: validated once, at start (bounds and against the control period)
        self._safety_config: SafetyConfig = config_from(values).with_period(float(values["control_period"]))
        if self._plant is not None:
            self._apply_environment(values)  # validates and applies atomically

    def _apply_environment(self, values: dict[str, Any]) -> None:
        assert self._plant is not None
        self._plant.set_environment(
            x_e=values["plate_location"], k_e=values["plate_stiffness"], c_e=values["plate_damping"]
        )

    # -- inputs ----------------------------------------------------------------------------------------
    def _on_command(self, data: bytes, gid: bytes) -> None:
        now = time.monotonic()
        commander = self.safety.commander
        name = self._commands.name_of(gid)
        foreign = commander.check(gid, now, name)
        if foreign:  # before anything else: a rogue's command is never applied, whatever its stamp
            self._report_foreign(foreign, now)
            return
        command = valve_command_from(self, data)
        if command is None:
            self._dropped += 1
            return
        t_ns, u = command
        if self.mode == "lockstep":
            answer = self._lockstep.answer(t_ns, self._t_ns(), u)
            if answer == ANSWER:
                commander.applied(gid, now, name)
                self._records.answered(self._step)
                self._lockstep_poll()
            elif answer == AHEAD:
                self._ages.check(t_ns, now)  # counted as stamped ahead
            return
        refused = self._ages.check(t_ns, now)
        if refused:
            warn_throttled(
                self, "refused command", lambda: f"refused valve_command t = {t_ns * 1e-9:.4f} s: {refused}"
            )
            return
        # only a command answering a newer sample than the last feeds the watchdog (hydro.safety)
        self.safety.command(u, now, self._ages.accepted(t_ns))
        commander.applied(gid, now, name)
        self._records.answered(sample_index(t_ns, self.period))

    def _report_foreign(self, refusal: str, now: float) -> None:
        """Report a refused command from a foreign publisher.

        Logged and reported on diagnostics (WARN) at most once per :data:`FOREIGN_REPORT_S`.
        """
        warn_throttled(self, "foreign command", lambda: f"refused valve_command {refusal}")
        if now - self._foreign_reported >= FOREIGN_REPORT_S:
            self._foreign_reported = now
            self._publish_diagnostics()

    def _on_estop(self, data: bytes, gid: bytes) -> None:
        # a reliable publisher's message arrives through both readers: latching is idempotent, and each
        # reader delivers in order, so each source's state is its last message either way
        name = self._estops[0].name_of(gid) or self._estops[1].name_of(gid)
        # the valves close at the next period
        self.safety.estop_input(_asserted(data), time.monotonic(), gid, name)

    def _on_estop_bell(self, data: bytes) -> None:
        """Latch the stop on an asserted e-stop message the doorbell heard.

        Every e-stop message as the doorbell heard it, attributed or not: a true latches the stop even when
        its attributed copy is missing (the twin reader not matched with that publisher yet).
        """
        if _asserted(data):
            self.safety.estop("e-stop input")

    def _estop_graph(self) -> None:
        """The e-stop's publishers in the graph: a source gone from it no longer blocks the reset."""
        present: dict[bytes, str] = {}
        for reader in self._estops:
            present.update(reader.publishers())
        self.safety.estop_sources.names(present)
        self.safety.estop_sources_present(present, time.monotonic())

    def _on_reset(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        for reader in self._estops:
            reader.drain()  # every e-stop message heard so far counts
        self._estop_graph()
        response.success, response.message = self.safety.reset(time.monotonic())
        if response.success:
            self.get_logger().info(f"estop_reset {response.message}")
        else:
            self.get_logger().warning(f"estop_reset {response.message}")
        return response

    # -- stepping -------------------------------------------------------------------------------------
    def _lockstep_poll(self) -> None:
        if not self._started:
            if not self._graph_ready():
                return
            self._started = True
            self._publish()
            return
        self._commands.drain()  # a command whose doorbell rang before its sample reached the shadow
        lockstep, values = self._lockstep, self.params.values
        u = lockstep.take()
        if u is not None:
            self.safety.command(u, time.monotonic())
            self._advance()
            lockstep.advanced(time.monotonic())
            return
        now = time.monotonic()
        if lockstep.resend_due(now, self._last_publish_wall, values["resend_period"]):
            self._publish()
        if lockstep.stall_begins(now, values["stall_timeout"]):
            self.get_logger().error(
                f"lockstep stalled: no valve_command stamped t = {self._plant_time():.4f} s"
            )
            self._publish_diagnostics()

    def _graph_ready(self) -> bool:
        if self._pub_joint.get_subscription_count() < self.params.values["expected_subscribers"]:
            return False
        return all(self.count_subscribers(topic) >= count for topic, count in self._gate)

    def _settled(self) -> bool:
        """Return whether the graph has been ready for ``start_settle`` seconds (the realtime start)."""
        if not self._graph_ready():
            self._ready_since = None
            return False
        now = time.monotonic()
        if self._ready_since is None:
            self._ready_since = now
        return now - self._ready_since >= float(self.params.values["start_settle"])

    def _realtime_tick(self) -> None:
        self._commands.drain()  # the commands to decide this period with (see hydro_bringup.attributed)
        for reader in self._estops:
            reader.drain()
        if not self._started:  # the clock starts once the graph is subscribed, with sample 0
            self._started = self._settled()
            if self._started:
                self._publish()  # (before, the first tick stepped to sample 1: no bag had sample 0)
            return
        self._advance()

    def _advance(self) -> None:
        assert self._plant is not None
        if self.finished:
            return
        now = time.monotonic()
        u = self.safety.applied(now, self._measurement.force)
        status = self.safety.status()
        cause = status.cause if status.valves_closed else ""
        if cause not in ("", "no_command", self._closed_cause):
            # the first period the valves are closed for this cause (an e-stop while the watchdog has them
            # closed already counts: its own stop starts here)
            self._closed_at = (cause, int(now * 1e9))
        self._closed_cause = cause
        # at the sample boundary, before the next sample goes out: every controller holds (or resumes) from
        # the same sample on, and the in-process loop with the same stops computes the same floats
        self._publish_safety()
        self._plate_events_due()
        self._plant.advance(u, self.period)
        self._step += 1
        self._measurement = self._plant.measure()
        window = int(self.params.values["ack_window"])
        if self.mode == "lockstep" and acknowledgements_due(self._step, window):
            self._await_acknowledgements()
        self._publish()
        self._records.stepped(self._step)
        if self._step == self._last_step:
            timing = self._records.complete(self._step)
            self.get_logger().info(
                f"scenario complete at t = {self._plant_time():.4f} s"
                + (f"; stepping {timing['steady_real_time_factor']}x real time" if timing else "")
            )
            self._publish_diagnostics()
            self.finished = True

    def _await_acknowledgements(self) -> None:
        """Wait until every reliable reader has acknowledged the samples sent so far (lockstep back-pressure).

        Before sample k goes out, wait until every reliable reader has acknowledged samples up to k − 1 (a
        dead reader is dropped by the middleware after 2 s). The time waited is reported on diagnostics
        (``ack_waits``, ``ack_wait_s``).
        """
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

    def close(self) -> None:
        """Write what remains and release the readers on the way out (spin_node calls it).

        Writes the chain times of a run stopped before it completed; destroys the publisher-attributed
        readers and their hidden node.
        """
        self._records.write_chain_times(self._step)
        for reader in (self._commands, *self._estops):
            reader.destroy()
        destroy_shadow_node(self)

    def _plate_events_due(self) -> None:
        """Apply the plate events due at t_k.

        As the in-process runner does: before advancing from sample k; the plate parameters then show the
        new plate.
        """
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
        self._records.sent(self._step)  # the first time sample k goes out
        # what the chain waits for first (the controllers fire on joint_states), the rest after it
        self._pub_wrench.publish(wrench_msg(t_ns, m.force))
        self._pub_joint.publish(joint_state_msg(t_ns, m.q, m.qd, m.effort))
        self._ages.published(t_ns, self._last_publish_wall)
        if self._pub_clock is not None:
            self._pub_clock.publish(clock_msg(t_ns))
        self._pub_actuator.publish(actuator_state_msg(t_ns, m.p_a, m.p_b, m.p_s, m.x_sp, m.u_applied))
        if self._step % max(1, round(DIAGNOSTICS_PERIOD_S / self.period)) == 0:
            self._publish_diagnostics()

    def _publish_safety(self) -> bool:
        """Publish ``safety_state`` if it changed since last published; True if it did."""
        status = self.safety.status()
        if status == self._published_status:
            return False
        was = self._published_status
        self._published_status = status
        self._pub_safety.publish(safety_state_msg(self._t_ns(), status, self.safety.config))
        if was is not None and status.cause != was.cause:
            if status.latched:
                self.get_logger().error(f"safety: {status.reason}: valves closed until estop_reset")
            else:  # watchdog trips and recoveries can come in bursts on a loaded machine
                warn_throttled(self, "safety", f"safety: {status.reason}")
        return True

    def _publish_diagnostics(self) -> None:
        s, m, c = self.safety.state, self._measurement, self.safety.config
        assert self._plant is not None
        sensor_range = self._plant.params.sensor_range
        status = self.safety.status()
        closed = {} if self._closed_at is None else {
            "valves_closed_cause": self._closed_at[0], "valves_closed_at_monotonic_ns": self._closed_at[1],
        }  # fmt: skip
        ages, commander = self._ages, self.safety.commander
        asserting = self.safety.estop_sources.asserting()
        statuses = [
            diagnostic(
                "hydro_sim: driver",
                ERROR if self._lockstep.stalled else OK,
                "lockstep stalled" if self._lockstep.stalled else f"{self.mode} running",
                {
                    "t": f"{self._plant_time():.4f}",
                    "dropped_commands": self._dropped,
                    "ack_waits": self._ack_waits,
                    "ack_wait_s": f"{self._ack_wait_s:.3f}",
                    "ack_wait_max_s": f"{self._ack_wait_max_s:.3f}",
                    **self._records.timing_values,
                },
            ),
            diagnostic(
                "hydro_sim: safety",
                ERROR if s.latched else OK,
                s.reason if s.latched else "not latched",
                {"stops": s.stops, "force_limit_n": c.force_limit, "voltage_limit_v": c.u_max, **closed},
            ),
            diagnostic(
                "hydro_sim: watchdog",
                WARN if s.watchdog_tripped else OK,
                "no fresh valve command: valves closed" if s.watchdog_tripped else "commands fresh",
                {
                    "watchdog_timeout_s": c.watchdog_timeout,
                    "trips": s.watchdog_trips,
                    "last_trip_after_ms": round(s.last_trip_after * 1e3, 3),
                },
            ),
            diagnostic(
                "hydro_sim: commands",
                WARN
                if ages.refused_old or ages.refused_future or ages.refused_reordered or commander.foreign
                else OK,
                f"refused {ages.refused_old} too old, {ages.refused_future} stamped ahead, "
                f"{ages.refused_reordered} reordered, {commander.refused_foreign} from other publishers"
                + (f" ({'; '.join(commander.foreign_labels())})" if commander.foreign else ""),
                {
                    "refused_old": ages.refused_old,
                    "refused_future": ages.refused_future,
                    "refused_reordered": ages.refused_reordered,
                    "refused_foreign": commander.refused_foreign,
                    "foreign_publishers": "; ".join(commander.foreign_labels()),
                    "commander": commander.claim_label(),
                    "claims": commander.claims,
                    "command_max_age_s": c.command_max_age,
                    "last_refused_stamp_ns": ages.newest_refused_ns,
                },
            ),
            diagnostic(
                "hydro_sim: e-stop",
                ERROR if status.estop_asserted or status.cause == "estop_heartbeat" else OK,
                ("asserted" if status.estop_asserted else "released")
                + (f"; heartbeat every {c.estop_heartbeat * 1e3:g} ms" if c.estop_heartbeat else ""),
                {
                    "publishers": self.count_publishers(topics.ESTOP),
                    "asserting": "; ".join(asserting),
                    "forgotten_asserting": self.safety.estop_sources.forgotten_asserting,
                },
            ),
            diagnostic(
                "hydro_sim: saturation",
                WARN if s.saturated.any() else OK,
                "saturated: "
                + ",".join(n for n, sat in zip(topics.JOINT_NAMES, s.saturated, strict=True) if sat)
                if s.saturated.any()
                else f"within ±{c.u_max:g} V",
            ),
            diagnostic(
                "hydro_sim: force sensor",
                WARN if m.force >= sensor_range else OK,
                "over range" if m.force >= sensor_range else "in range",
                {"force_n": f"{m.force:.2f}", "range_n": sensor_range},
            ),
        ]
        for status in statuses:  # every status names the hardware (docs/driver.md: the topic contract)
            status.hardware_id = HARDWARE_ID
        self._pub_diag.publish(diagnostic_array(statuses, self._t_ns()))


def _asserted(data: bytes) -> bool:
    """An e-stop message's value; a message that is not a Bool asserts (fail closed)."""
    try:
        return bool(deserialize_message(data, Bool).data)
    except Exception:
        return True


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
    """Parse the ``plate_events`` parameter into [(t, {x_e|k_e|c_e: value})] in time order.

    By the scenario's event rules (``hydro.scenario.events``; ValueError: why not).
    """
    return [(event.t, event.changes) for event in events_from_json(text, "plate_events")]


def main(args: list[str] | None = None) -> None:
    """Run the simulated driver node until shutdown or until its scenario completes."""
    spin_node(Driver, args)


if __name__ == "__main__":
    main()
