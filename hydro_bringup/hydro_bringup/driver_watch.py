"""The driver watch: waits for a driver and times a run from its first sample.

The driver is any driver keeping docs/driver.md's contract.

``hydro run SCENARIO --graph --driver external`` starts the controllers, the recorder and this node, and no
driver: this node says, every ``notice_period`` wall seconds, which topics it is waiting on (in its
namespace); once ``joint_states`` and the wrench have both arrived it names the driver node and writes the
first sample (stamp, joint positions) to ``report_file``; it ends when the driver's stamps have advanced
``duration`` seconds past that first sample (the scenario's duration, counted on the driver's clock), or,
when no driver came within ``timeout`` wall seconds, ends with the reason in the report. The runner
(``hydro.graph.external``) reads the report. Readers: volatile, reliable — a default-QoS driver matches.

The run counts from the first sample the recorder has too: the recorder says on ``diagnostics`` which stamp
it records the driver's ``joint_states`` from (:data:`hydro_bringup.diagnostics.RECORDER_FIRST_SAMPLES`),
and when that is later than this node's own first sample — discovery between the recorder and a driver
started a moment ago can finish after this node's — the run starts there (``first_stamp_ns``; this node's
own is ``watch_first_stamp_ns``), so the bag holds the whole run.

While the run goes it writes a ``status`` line into the report once a second — the driver's newest stamp,
its samples over the last second against its declared period, the share answered by a ``valve_command``
of the same stamp, the force against the set-point, the safety state and the watchdog trips so far — which
the runner prints (:class:`hydro.graph.external.DriverWait`).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hydro_msgs.msg import CartesianReference, SafetyState, ValveCommand
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import JointState

from hydro import topics
from hydro_bringup.diagnostics import RECORDER_FIRST_SAMPLES
from hydro_bringup.messages import force_from, joint_sample_from, reference_from, valve_command_from
from hydro_bringup.parameters import Param, Parameters
from hydro_bringup.qos import CHAIN_QOS, CHAIN_READER_QOS, SAFETY_READER_QOS
from hydro_bringup.spinning import spin_node


class DriverWatch(Node):
    """The ``driver_watch`` node: waits for an external driver and reports its run."""

    def __init__(self) -> None:
        super().__init__("driver_watch")
        specs = [
            Param(
                "duration", 20.0, "run length after the first sample, on the driver's clock [s]", (0.0, 1e6)
            ),
            Param("timeout", 120.0, "wall time to wait for a driver before giving up [s]", (0.1, 1e6)),
            Param(
                "notice_period", 5.0, "wall time between 'waiting for a driver' messages [s]", (0.1, 600.0)
            ),
            Param("report_file", "", "JSON file the first sample and the end are written to", read_only=True),
            Param("control_period", 0.005, "the driver's declared control period [s]", (1e-4, 0.1)),
            Param(
                "expected_subscribers",
                0,
                "joint_states readers (the controllers', the recorder's, this one's) to wait for before "
                "asking for the driver: the graph is up, a driver started now is heard from its first sample",
                (0, 1000),
                read_only=True,
            ),
        ]
        self.params = Parameters(self, specs, lambda _values: None)
        self.finished = False
        self._started = time.monotonic()
        self._first: dict[str, Any] = {}  #: input → (stamp, value) of its first message
        self._report: dict[str, Any] = {"state": "starting"}
        self._newest = -1
        self._samples = 0
        self.create_subscription(JointState, topics.JOINT_STATES, self._on_joints, CHAIN_READER_QOS, raw=True)
        self.create_subscription(WrenchStamped, topics.WRENCH, self._on_wrench, CHAIN_READER_QOS, raw=True)
        self._recorder_first: int | None = None  #: the stamp the recorder records joint_states from [ns]
        # transient-local: the recorder's status even when said before this reader matched; a volatile
        # (default-QoS) driver's diagnostics do not match it, quietly
        quiet = SubscriptionEventCallbacks(incompatible_qos=lambda _event: None)
        self.create_subscription(
            DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics, CHAIN_QOS, event_callbacks=quiet
        )
        #: the last second's tally: joint_states stamps, answered stamps, the newest force and set-point
        self._window: set[int] = set()
        self._answered: set[int] = set()
        self._force = math.nan
        self._f_r = math.nan
        self._safety = "no state heard"
        self._trips = 0
        self._last_cause = -1
        self._states_seen: set[tuple[int, int, int, bool]] = set()
        self.create_subscription(
            ValveCommand, topics.VALVE_COMMAND, self._on_command, CHAIN_READER_QOS, raw=True
        )
        self.create_subscription(
            CartesianReference, topics.TASK_REFERENCE, self._on_task, CHAIN_READER_QOS, raw=True
        )
        for profile in SAFETY_READER_QOS:
            self.create_subscription(SafetyState, topics.SAFETY_STATE, self._on_safety, profile)
        self.create_timer(1.0, self._status)
        self.create_timer(float(self.params.values["notice_period"]), self._notice)
        self.create_timer(0.1, self._check_timeout)
        self._notice()

    def _topics(self) -> str:
        ns = self.get_namespace()
        return ", ".join(self.resolve_topic_name(t) for t in (topics.JOINT_STATES, topics.WRENCH)) + (
            "" if ns == "/" else f" (namespace {ns})"
        )

    def _ready(self) -> bool:
        """The controllers are up (every expected joint_states reader is there); says so once."""
        if self._report["state"] != "starting":
            return True
        wanted = int(self.params.values["expected_subscribers"])
        if self.count_subscribers(topics.JOINT_STATES) < wanted:
            return False
        self._report["state"] = "waiting"
        self._started = time.monotonic()  # the driver's timeout counts from here
        self._write()
        self._notice()
        return True

    def _notice(self) -> None:
        if "first_stamp_ns" in self._report:
            return
        if self._report["state"] == "starting":
            have = self.count_subscribers(topics.JOINT_STATES)
            wanted = int(self.params.values["expected_subscribers"])
            self.get_logger().info(f"starting the controllers: {have} of {wanted} joint_states readers up")
            return
        waited = time.monotonic() - self._started
        limit = float(self.params.values["timeout"])
        self.get_logger().info(
            f"waiting for a driver on {self._topics()}: start it now ({waited:.0f} s of {limit:.0f} s)"
        )

    def _check_timeout(self) -> None:
        if "first_stamp_ns" in self._report or self.finished or not self._ready():
            return
        limit = float(self.params.values["timeout"])
        if time.monotonic() - self._started > limit:
            missing = [t for t in (topics.JOINT_STATES, topics.WRENCH) if t not in self._first]
            self._end(
                "timeout",
                f"no driver within {limit:g} s: nothing heard on {', '.join(missing)} "
                f"({self._topics()}); is the driver running, in this ROS_DOMAIN_ID and namespace?",
            )

    def _on_joints(self, data: bytes) -> None:
        sample = joint_sample_from(self, data)
        if sample is None:
            return
        t_ns, joints = sample
        if not self._ready():
            return  # a sample before the graph is up is not the run's first
        self._first.setdefault(topics.JOINT_STATES, (t_ns, [float(v) for v in joints.q]))
        if "first_stamp_ns" not in self._report:
            self._found()
            if "first_stamp_ns" not in self._report:
                return
        self._samples += 1
        self._window.add(t_ns)
        self._newest = max(self._newest, t_ns)
        first = int(self._report["first_stamp_ns"])
        if self._newest - first >= round(float(self.params.values["duration"]) * 1e9) and not self.finished:
            self._report.update(last_stamp_ns=self._newest, samples=self._samples)
            self._end("done", "")

    def _on_command(self, data: bytes) -> None:
        command = valve_command_from(self, data)
        if command is not None:
            self._answered.add(command[0])

    def _on_task(self, data: bytes) -> None:
        got = reference_from(self, data, topics.TASK_REFERENCE)
        if got is not None:
            self._f_r = -float(got[1].force[2])  # the force axis x = -z: compression positive

    def _on_safety(self, msg: SafetyState) -> None:
        # each state arrives through both readers (transient-local and volatile): once per (stamp, cause)
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec, int(msg.cause), bool(msg.latched))
        if key in self._states_seen:
            return
        self._states_seen.add(key)
        if msg.cause == SafetyState.CAUSE_WATCHDOG and self._last_cause != SafetyState.CAUSE_WATCHDOG:
            self._trips += 1
        self._last_cause = int(msg.cause)
        self._safety = "running" if not msg.valves_closed else f"valves closed: {msg.reason}"

    def _status(self) -> None:
        """Write the last second's status line into the report (module docstring)."""
        if self._report.get("state") != "running" or self.finished:
            return
        period = float(self.params.values["control_period"])
        heard, answered = len(self._window), len(self._window & self._answered)
        share = f"{answered / heard:.1%}" if heard else "—"
        rate = heard * period  # samples in one wall second against 1/T
        self._report["status"] = (
            f"t = {(self._newest - int(self._report['first_stamp_ns'])) * 1e-9:.1f} s: "
            f"{heard} samples in 1 s ({rate:.0%} of 1/T), {share} answered, "
            f"f = {self._force:.0f} N (f_r {self._f_r:.0f} N), safety {self._safety}, "
            f"{self._trips} watchdog trip(s)"
        )
        self._window, self._answered = set(), {s for s in self._answered if s > self._newest}
        self._write()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        if self._recorder_first is not None:
            return
        wanted = self.resolve_topic_name(topics.JOINT_STATES)
        for status in msg.status:
            if status.name != RECORDER_FIRST_SAMPLES:
                continue
            for kv in status.values:
                if kv.key == wanted and kv.value.lstrip("-").isdigit():
                    self._recorder_first = int(kv.value)
                    self._start_at_the_recorder()
                    return

    def _start_at_the_recorder(self) -> None:
        """The run starts at the recorder's first sample when that is the later one (module docstring)."""
        first, recorder = self._report.get("first_stamp_ns"), self._recorder_first
        if first is None or recorder is None or recorder <= int(first) or self.finished:
            return
        self._report.update(first_stamp_ns=recorder, recorder_first_stamp_ns=recorder)
        self._write()
        self.get_logger().info(
            f"the recorder records the driver from t = {recorder * 1e-9:.3f} s "
            f"({(recorder - int(self._report['watch_first_stamp_ns'])) * 1e-9:.3f} s after the first sample "
            "heard here): the run counts from there"
        )

    def _on_wrench(self, data: bytes) -> None:
        reading = force_from(self, data)
        if reading is not None:
            self._force = reading[1]
        if reading is not None and topics.WRENCH not in self._first and self._ready():
            self._first[topics.WRENCH] = reading
            self._found()

    def _found(self) -> None:
        if topics.JOINT_STATES not in self._first or topics.WRENCH not in self._first:
            return
        t_ns, q = self._first[topics.JOINT_STATES]
        self._report.update(
            state="running", first_stamp_ns=t_ns, watch_first_stamp_ns=t_ns, first_position=q,
            driver=self._drivers(),
        )  # fmt: skip
        self._write()
        self._start_at_the_recorder()
        self.get_logger().info(
            f"driver found: first sample t = {t_ns * 1e-9:.3f} s, joints {q}; "
            f"running {float(self.params.values['duration']):g} s from it"
        )

    def _drivers(self) -> list[str]:
        """The nodes publishing ``joint_states`` (as far as discovery has told their names yet)."""
        infos = self.get_publishers_info_by_topic(self.resolve_topic_name(topics.JOINT_STATES))
        return sorted(
            f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos if "_UNKNOWN_" not in i.node_name
        )

    def _end(self, state: str, error: str) -> None:
        self._report.update(state=state, error=error)
        if state == "done":
            self._report["driver"] = self._drivers()  # discovery has told the names by now
        self._write()
        if error:
            self.get_logger().error(error)
        self.finished = True

    def _write(self) -> None:
        path = str(self.params.values["report_file"])
        if path:
            tmp = Path(path + ".tmp")
            tmp.write_text(json.dumps(self._report))
            tmp.replace(path)


def main(args: list[str] | None = None) -> None:
    """Run the driver watch until the run ends or no driver came."""
    spin_node(DriverWatch, args)


if __name__ == "__main__":
    main()
