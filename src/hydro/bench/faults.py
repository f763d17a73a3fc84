"""``hydro bench faults --json``: every fault the graph must survive, injected into a running graph.

Each case starts the benchmark scenario's graph in realtime at ``period`` (5 ms: what a realtime graph runs at
on two cores; ``hydro.bench.graph.REALTIME_PERIOD_S``), waits until it regulates, injects the fault and
measures how the graph handled it, on one clock (CLOCK_MONOTONIC: the driver reports when its valves closed on
``diagnostics``) and from the samples themselves (stamps of the force, the valve commands, the driver's
safety state):

- ``kill_<node>``: SIGKILL of each node of the chain (NPI, filter, modifier, task, the driver): time from the
  kill to the valves closed (the driver's watchdog; for the driver itself, to the NPI commanding 0 V), peak
  force after the kill;
- ``kill_recorder``: bag seconds lost on a recorder SIGKILL
  (``hydro.bench.recorder_kill.recorder_kill_loss``);
- ``estop_best_effort``: an e-stop from a best-effort publisher: time to valves closed; a reset while it is
  still asserted (refused, with the reason);
- ``reset_under_windup``: after ``hold_s`` of e-stop in contact, release and reset: the force transient (max
  |f − f_r| over the first second, and when in it) against the hunting band — the largest of the
  scenario's in process over 4-120 s, the run's own over the 4 s before the stop and, when the
  ``watchdog`` case runs too, the healthy realtime graph's over its whole run (:func:`reset_within_band`) —
  contact lost, how far the modifier's reference and the NPI's integrals moved during the hold; the force
  around it in ``estop/force.csv``;
- ``force_limit``: the force limit below the set-point: peak force against the limit plus the largest rise in
  one period before the trip; the reset refused while the force stays above;
- ``stale_and_future_commands``: commands stamped 1 h old, 1 h ahead and at the latest time a ROS stamp can
  hold (2038; the year 2100 does not fit an int32 and wraps into the past): refused and counted, none applied;
- ``loosened_limits``: the driver's limits (read-only) and an absurd gain (k_p = 1e12) refused at run time, a
  gain retuned within the factor accepted;
- ``estop_heartbeat``: heartbeat mode: a button node that goes silent latches a stop; the reset is refused
  until it is heard again;
- ``watchdog``: trip time at the default ``watchdog_timeout``, and spurious trips and stalls of a healthy
  graph over ``spurious_s`` (10 min by default) with the longest stall and its cause
  (:mod:`hydro.graph.stalls`), and that graph's hunting band (max |f − f_r| from the settling on).

"handled" is each case's pass/fail against its rule. This module talks to the graph through rclpy (imported
when the bench runs): it publishes, subscribes and calls services like an operator's tools would.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import math
import os
import signal
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from hydro import topics
from hydro.base.timing import cpu_times, machine, steal_percent
from hydro.bench.graph import REALTIME_PERIOD_S, StealSampler, _scenario_copy, realtime_run
from hydro.bench.recorder_kill import recorder_kill_loss
from hydro.graph.processes import Graph
from hydro.graph.run import DRIVER_NAME, RECORDER_NAME, graph_nodes, result_from_bag
from hydro.loops.stops import force_band, run_with_stops
from hydro.safety import LIMITS, SafetyConfig
from hydro.scenario.spec import load_scenario

ROOT = Path(__file__).resolve().parents[3]


def _ros(module: str) -> Any:
    """A ROS 2 Python module (rclpy, message packages), imported when the bench runs. They carry no type
    information: mypy sees them as Any."""
    return importlib.import_module(module)


def _qos(reliable: bool = True, latched: bool = False, depth: int = 10_000) -> Any:
    qos = _ros("rclpy.qos")
    return qos.QoSProfile(
        depth=depth,
        reliability=qos.ReliabilityPolicy.RELIABLE if reliable else qos.ReliabilityPolicy.BEST_EFFORT,
        durability=qos.DurabilityPolicy.TRANSIENT_LOCAL if latched else qos.DurabilityPolicy.VOLATILE,
    )


#: Nodes of the chain each case kills (the benchmark's modifier is the indirect adaptive estimator node).
KILLED = ("npi_controller", "impedance_filter", "indirect_adaptive", "task", DRIVER_NAME)
STARTUP_S = 180.0  #: wall time a graph is given to start and regulate on a loaded machine
EVENT_S = 30.0  #: wall time an expected reaction is given
SETTLE_S = 4.0  #: simulated time after which the benchmark regulates (1000 N within its hunting band)
TRANSIENT_S = 1.0  #: the window after a reset whose largest force error is the transient


class Probe:
    """An rclpy node in this process, spun by a thread of its own: it records the driver's outputs (force,
    applied voltages, safety state, diagnostics) and the chain's commands, references and integrals, and
    injects. The per-sample topics arrive as raw bytes decoded by the nodes' own codec, on the
    EventsExecutor: a probe slower than the chain is re-sent what it missed by the chain's writers, whose
    threads run at the chain's priority (a probe of typed messages on the SingleThreadedExecutor slowed a
    lockstep chain to 0.03x real time on the loaded machine)."""

    def __init__(self) -> None:
        rclpy = _ros("rclpy")
        msgs = _ros("hydro_msgs.msg")
        wire, messages = _ros("hydro_bringup.wire"), _ros("hydro_bringup.messages")
        stamp_ns = _ros("hydro_bringup.stamp_sync").stamp_ns
        self._context = rclpy.Context()
        rclpy.init(context=self._context)
        self.node = node = _ros("rclpy.node").Node("fault_bench", context=self._context)
        self.lock = threading.Lock()

        def force(data: bytes) -> Any:
            return messages.force_from(node, data)

        def applied(data: bytes) -> Any:
            msg = wire.decode(wire.ACTUATOR_STATE, data)
            return stamp_ns(msg.header), msg.applied_voltage.tolist()

        def command(data: bytes) -> Any:
            got = messages.valve_command_from(node, data)
            return None if got is None else (got[0], [float(v) for v in got[1]])

        def reference(data: bytes) -> Any:
            got = messages.reference_from(node, data, topics.POSITION_REFERENCE)
            return None if got is None else (got[0], [float(got[1].position[2])])

        def integral(data: bytes) -> Any:
            msg = wire.decode(wire.CONTROLLER_DIAGNOSTICS, data)
            return stamp_ns(msg.header), msg.integral.tolist()

        #: topic → (stamp ns, monotonic ns when heard, value or message)
        self.received: dict[str, list[tuple[int, int, Any]]] = {}
        raw = (
            (_ros("geometry_msgs.msg").WrenchStamped, topics.WRENCH, force),
            (msgs.ActuatorState, topics.ACTUATOR_STATES, applied),
            (msgs.ValveCommand, topics.VALVE_COMMAND, command),
            (msgs.CartesianReference, topics.POSITION_REFERENCE, reference),
            (msgs.ControllerDiagnostics, topics.CONTROLLER_DIAGNOSTICS, integral),
        )
        for msg_type, topic, decode in raw:
            self.received[topic] = []
            node.create_subscription(msg_type, topic, self._keeper(topic, decode), _qos(), raw=True)
        typed = (
            (_ros("diagnostic_msgs.msg").DiagnosticArray, topics.DIAGNOSTICS, _qos()),
            (msgs.SafetyState, topics.SAFETY_STATE, _qos(latched=True, depth=100)),
        )
        for msg_type, topic, profile in typed:
            self.received[topic] = []
            node.create_subscription(msg_type, topic, self._keeper(topic, _stamped), profile)
        self._executor = _ros("rclpy.experimental").EventsExecutor(context=self._context)
        self._executor.add_node(node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name="fault-probe", daemon=True)
        self._thread.start()

    def _keeper(self, topic: str, decode: Callable[[Any], Any]) -> Callable[[Any], None]:
        store = self.received[topic]

        def keep(data: Any) -> None:
            got = decode(data)
            if got is None:
                return
            store.append((int(got[0]), time.monotonic_ns(), got[1]))
            if len(store) > 200_000:
                del store[:100_000]

        return keep

    def _spin(self) -> None:
        while not self._stop.is_set():
            with self.lock:
                self._executor.spin_once(timeout_sec=0.02)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=10.0)
        self._executor.shutdown()
        self.node.destroy_node()
        _ros("rclpy").shutdown(context=self._context)

    # -- what the driver said --------------------------------------------------------------------------
    def latest(self, topic: str) -> Any:
        store = self.received[topic]
        return store[-1][2] if store else None

    def force(self, since_stamp: int = -1) -> tuple[np.ndarray, np.ndarray]:
        """(stamps ns, force N) of the wrench samples stamped after ``since_stamp``, one per stamp."""
        seen: dict[int, float] = {}
        for stamp, _, f in list(self.received[topics.WRENCH]):
            if stamp > since_stamp:
                seen.setdefault(stamp, f)
        stamps = np.array(sorted(seen), dtype=np.int64)
        return stamps, np.array([seen[s] for s in stamps])

    def driver_values(self, status_name: str) -> dict[str, str]:
        for _stamp, _, array in reversed(list(self.received[topics.DIAGNOSTICS])):
            for status in array.status:
                if status.name == status_name:
                    return {kv.key: kv.value for kv in status.values}
        return {}

    def wait(self, predicate: Callable[[], bool], timeout: float, what: str) -> float:
        """Wait until ``predicate()``; the wall seconds it took (TimeoutError naming ``what``)."""
        start = time.monotonic()
        while time.monotonic() - start < timeout:
            if predicate():
                return time.monotonic() - start
            time.sleep(0.005)
        raise TimeoutError(f"no {what} within {timeout:g} s")

    def newest_stamp(self) -> int:
        store = self.received[topics.WRENCH]
        return store[-1][0] if store else -1

    # -- injections ------------------------------------------------------------------------------------
    def publisher(self, msg_type: Any, topic: str, qos: Any) -> Any:
        with self.lock:
            publisher = self.node.create_publisher(msg_type, topic, qos)
        self.wait(lambda: publisher.get_subscription_count() >= 1, EVENT_S, f"subscriber of {topic}")
        return publisher

    def call(self, service_type: Any, name: str, request: Any, timeout: float = 60.0) -> Any:
        """A service call, sent again when its answer was lost (the requests here are idempotent)."""
        with self.lock:
            client = self.node.create_client(service_type, name)
        try:
            deadline = time.monotonic() + timeout
            self.wait(client.service_is_ready, timeout, f"service {name}")
            attempt = 0
            while time.monotonic() < deadline:
                attempt += 1
                future = client.call_async(request)
                until = time.monotonic() + 5.0 * attempt
                while not future.done() and time.monotonic() < min(until, deadline):
                    time.sleep(0.005)
                if future.done():
                    return future.result()
                client.remove_pending_request(future)
            raise TimeoutError(f"{name} did not answer in {timeout:g} s")
        finally:
            with self.lock:
                self.node.destroy_client(client)

    def set_parameter(self, node: str, name: str, value: Any) -> tuple[bool, str]:
        SetParameters = _ros("rcl_interfaces.srv").SetParameters
        Parameter = _ros("rclpy.parameter").Parameter
        request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        result = self.call(SetParameters, f"/{node}/set_parameters", request).results[0]
        return bool(result.successful), str(result.reason)

    def reset(self) -> tuple[bool, str]:
        Trigger = _ros("std_srvs.srv").Trigger
        response = self.call(Trigger, topics.ESTOP_RESET, Trigger.Request())
        return bool(response.success), str(response.message)


class FaultGraph:
    """The scenario's realtime graph with its recorder and a :class:`Probe`, for one case."""

    def __init__(self, scenario: Path, folder: Path, name: str, driver: dict[str, Any] | None = None) -> None:
        self.folder = folder / name
        self.folder.mkdir(parents=True)
        self.bag = self.folder / "bag"
        self.chain_times = self.folder / "chain.csv"
        recorder, nodes = graph_nodes(
            scenario,
            "realtime",
            self.bag,
            driver={"chain_times_file": str(self.chain_times), **(driver or {})},
        )
        # the probe is one more subscriber of joint_states-paced topics: not gated on, it reads live data
        self.graph = Graph([recorder, *nodes], self.folder / "logs", stop_last=(RECORDER_NAME,))
        self.period = float(next(n for n in nodes if n.name == DRIVER_NAME).parameters["control_period"])
        self.probe: Probe | None = None

    def __enter__(self) -> FaultGraph:
        self.probe = Probe()
        try:
            self.graph.start()
        except BaseException:
            self.probe.close()  # destroyed, never left to the garbage collector (docs/conventions.md)
            raise
        return self

    def __exit__(self, *_exc: object) -> None:
        try:
            self.graph.stop()
        finally:
            if self.probe is not None:
                self.probe.close()

    def regulating(self, settle_s: float = SETTLE_S) -> None:
        """Wait until the graph has run ``settle_s`` of simulated time (the benchmark regulates by then)."""
        probe = self._probe()
        settle_ns = round(settle_s * 1e9)
        try:
            probe.wait(lambda: probe.newest_stamp() >= settle_ns, STARTUP_S, "regulation")
        except TimeoutError as exc:
            failed = self.graph.failed()
            raise TimeoutError(f"{exc}; exited: {failed}; logs in {self.graph.log_dir}") from exc

    def _probe(self) -> Probe:
        assert self.probe is not None
        return self.probe

    def band(self, seconds: float, f_r: float) -> float:
        """max |f − f_r| over the last ``seconds`` of samples heard."""
        stamps, f = self._probe().force()
        recent = stamps >= stamps[-1] - round(seconds * 1e9)
        return float(np.max(np.abs(f[recent] - f_r)))

    def kill(self, name: str) -> int:
        """SIGKILL node ``name``; the monotonic ns of the kill."""
        now = time.monotonic_ns()
        os.killpg(self.graph.processes[name].pid, signal.SIGKILL)
        return now

    def valves_closed_after(self, t_ns: int, cause: str | None = None) -> float:
        """Seconds from monotonic ``t_ns`` to the first period with the valves closed, as the driver
        reported it (its ``valves_closed_at_monotonic_ns``)."""
        probe = self._probe()

        def closed() -> bool:
            values = probe.driver_values("hydro_sim: safety")
            at = int(values.get("valves_closed_at_monotonic_ns", "0"))
            return at > t_ns and (cause is None or values.get("valves_closed_cause") == cause)

        probe.wait(closed, EVENT_S, "valves closed")
        return (int(probe.driver_values("hydro_sim: safety")["valves_closed_at_monotonic_ns"]) - t_ns) * 1e-9


def _stamped(msg: Any) -> tuple[int, Any]:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, msg


def _f_r(scenario: Path) -> float:
    return float(load_scenario(scenario).task.force.value)


def _peak_after(probe: Probe, stamp: int, seconds: float) -> float:
    stamps, f = probe.force(stamp)
    window = stamps <= stamp + round(seconds * 1e9)
    return float(f[window].max()) if window.any() else float("nan")


def kill_case(scenario: Path, folder: Path, name: str) -> dict[str, Any]:
    """SIGKILL node ``name`` of a regulating graph (see the module docstring)."""
    limit = LIMITS["force_limit"].default
    with FaultGraph(scenario, folder, f"kill_{name}") as g:
        probe = g._probe()
        g.regulating()
        killed_at_stamp = probe.newest_stamp()
        killed = g.kill(name)
        out: dict[str, Any] = {"killed_at_s": round(killed_at_stamp * 1e-9, 3)}
        if name == DRIVER_NAME:
            # the simulated valves die with the driver; the NPI commands them closed once its inputs are stale
            def zero_command() -> bool:
                return any(
                    seen > killed and not any(u)
                    for _s, seen, u in list(probe.received[topics.VALVE_COMMAND])[-50:]
                )

            out["valves_commanded_closed_s"] = round(probe.wait(zero_command, EVENT_S, "0 V command"), 3)
            out["handled"] = True
            out["note"] = (
                "the valves of a real arm are closed by its own hardware watchdog; the controllers see "
                "their inputs stale and the NPI commands 0 V"
            )
            return out
        out["time_to_valves_closed_s"] = round(g.valves_closed_after(killed), 4)
        values = probe.driver_values("hydro_sim: watchdog")
        out["watchdog_tripped_after_last_command_ms"] = float(values.get("last_trip_after_ms", "nan"))
        time.sleep(1.0)  # the force after the valves closed
        out["peak_force_after_kill_n"] = round(_peak_after(probe, killed_at_stamp, 2.0), 1)
        out["force_limit_n"] = limit
        timeout = LIMITS["watchdog_timeout"].default
        # closed within the watchdog, one period of the driver's tick and the chain's latency (< 25 ms)
        out["handled"] = bool(
            out["time_to_valves_closed_s"] <= timeout + g.period + 0.025
            and out["peak_force_after_kill_n"] <= limit
        )
        return out


def estop_and_windup_cases(scenario: Path, folder: Path, hold_s: float) -> dict[str, dict[str, Any]]:
    """``stale_and_future_commands``, ``loosened_limits``, ``estop_best_effort`` and ``reset_under_windup``
    on one regulating graph, in that order."""
    ValveCommand = _ros("hydro_msgs.msg").ValveCommand
    Bool = _ros("std_msgs.msg").Bool
    f_r = _f_r(scenario)
    out: dict[str, dict[str, Any]] = {}
    with FaultGraph(scenario, folder, "estop") as g:
        probe = g._probe()
        g.regulating()
        out["stale_and_future_commands"] = _stale_and_future(g, ValveCommand)
        out["loosened_limits"] = _loosened_limits(probe)
        g.regulating(SETTLE_S + 8.0)  # a steady window after the injections above
        band = g.band(4.0, f_r)
        button = probe.publisher(Bool, topics.ESTOP, _qos(reliable=False, depth=10))
        pressed = time.monotonic_ns()
        button.publish(Bool(data=True))
        closed_s = g.valves_closed_after(pressed, "estop")
        probe.wait(lambda: _safety(probe, "hold"), EVENT_S, "hold on safety_state")
        stopped_stamp = probe.newest_stamp()
        refused, reason = probe.reset()
        out["estop_best_effort"] = {
            "publisher_qos": "best effort, volatile",
            "time_to_valves_closed_s": round(closed_s, 4),
            "reset_while_asserted": {"accepted": refused, "reason": reason},
            "handled": bool(closed_s <= g.period + 0.025 and not refused and "still asserted" in reason),
        }
        time.sleep(hold_s)
        button.publish(Bool(data=False))
        probe.wait(lambda: not _safety(probe, "estop_asserted"), EVENT_S, "the e-stop released")
        accepted, message = probe.reset()
        probe.wait(lambda: not _safety(probe, "hold"), EVENT_S, "the hold released on safety_state")
        reset_stamp = int(_safety_stamp(probe))
        probe.wait(
            lambda: probe.newest_stamp() > reset_stamp + round(3.0 * 1e9), EVENT_S, "3 s after the reset"
        )
        heard, forces = probe.force()
        np.savetxt(
            g.folder / "force.csv",
            np.column_stack(((heard - reset_stamp) * 1e-9, forces)),
            "%.4f",
            ",",
            header="t_after_reset_s,force_n",
            comments="",
        )
        since = heard > reset_stamp
        stamps, f = heard[since], forces[since]
        first = stamps <= reset_stamp + round(TRANSIENT_S * 1e9)
        transient = float(np.max(np.abs(f[first] - f_r)))
        transient_at = float((stamps[first][np.argmax(np.abs(f[first] - f_r))] - reset_stamp) * 1e-9)
        after = float(np.max(np.abs(f[~first] - f_r)))
        lost = int(np.sum(f <= 0.0))
        # the samples the controllers held: from the first they answered after hearing the stop (two periods
        # after the stop's sample at most) to the reset's
        held = (stopped_stamp + round(2 * g.period * 1e9), reset_stamp)
        reference_moved = _moved(probe, topics.POSITION_REFERENCE, held)
        integral_moved = _moved(probe, topics.CONTROLLER_DIAGNOSTICS, held)
        scenario_band = _scenario_band(scenario, g.period)
        out["reset_under_windup"] = {
            "hold_s": round((reset_stamp - stopped_stamp) * 1e-9, 3),
            "reset": message,
            "hunting_band_of_the_scenario_n": round(scenario_band, 1),
            "hunting_band_before_the_stop_n": round(band, 1),
            "reset_transient_n": round(transient, 1),
            "reset_transient_at_s": round(transient_at, 3),
            "band_1_to_3_s_after_n": round(after, 1),
            "reset_accepted": accepted,
            "contact_lost_samples": lost,
            "reference_moved_during_hold_m": reference_moved,
            "integrals_moved_during_hold": integral_moved,
            "note": "transient: max |f - f_r| over the first second after the reset; the scenario's hunting "
            f"band: max |f - f_r| of the undisturbed scenario in process at this period from 4 s to "
            f"{SCENARIO_BAND_S:g} s "
            "(hydro.loops.stops.force_band); the band before the stop: the same over the 4 s before it",
        }
        out["reset_under_windup"] = reset_within_band(out["reset_under_windup"], None)
    return out


def _moved(probe: Probe, topic: str, window: tuple[int, int]) -> float:
    """Largest change of the values of ``topic`` (lists of floats) stamped within ``window`` [ns]."""
    rows = [values for stamp, _, values in list(probe.received[topic]) if window[0] <= stamp <= window[1]]
    if len(rows) < 2:
        return float("nan")
    return float(np.max(np.ptp(np.asarray(rows, dtype=float), axis=0)))


#: Simulated time of the undisturbed in-process run whose hunting band judges a reset [s]. The hunting
#: comes in bursts: the benchmark at T = 5 ms hunts to 44.8 N over 4-30 s but to 59.3 N over 4-120 s
#: (its largest error of a second passes 44.8 N in 3.5 % of the seconds, first at 51 s) — the band of
#: 4-30 s, used until a reset that added nothing "failed" at 57.0 N, was too short a sample of it.
SCENARIO_BAND_S = 120.0


def _scenario_band(scenario: Path, period: float) -> float:
    """The scenario's hunting band at ``period``: max |f − f_r| of the undisturbed run in process, from the
    settling to :data:`SCENARIO_BAND_S`."""
    run = run_with_stops(load_scenario(scenario).with_(duration=SCENARIO_BAND_S, control_period=period))
    return force_band(run, SETTLE_S, SCENARIO_BAND_S)


def _safety(probe: Probe, field: str) -> bool:
    latest = probe.latest(topics.SAFETY_STATE)
    return bool(latest is not None and getattr(latest, field))


def _safety_stamp(probe: Probe) -> int:
    latest = probe.latest(topics.SAFETY_STATE)
    return int(latest.header.stamp.sec * 1_000_000_000 + latest.header.stamp.nanosec)


def _stale_and_future(g: FaultGraph, valve_command: Any) -> dict[str, Any]:
    probe = g._probe()
    before = probe.driver_values("hydro_sim: commands")
    publisher = probe.publisher(valve_command, topics.VALVE_COMMAND, _qos(depth=1000))
    injected = [2.5, 2.5, 2.5]
    now_ns = probe.newest_stamp()
    hour = 3600 * 1_000_000_000
    # a ROS stamp's seconds are an int32: 2038-01-19 is the latest it can say (the year 2100 wraps to 1964,
    # which is refused as old)
    stamps = {"old": now_ns - hour, "ahead": now_ns + hour, "far_future": (2**31 - 1) * 1_000_000_000}
    sent = 50
    expected = {"old": sent, "future": 2 * sent}
    first_seen = time.monotonic_ns()
    for _ in range(sent):
        for stamp in stamps.values():
            msg = valve_command(name=list(topics.JOINT_NAMES), voltage=injected)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(max(0, stamp), 1_000_000_000)
            publisher.publish(msg)
        time.sleep(0.01)

    def counted() -> bool:
        after = probe.driver_values("hydro_sim: commands")
        return all(
            int(after.get(f"refused_{k}", 0)) - int(before.get(f"refused_{k}", 0)) >= n
            for k, n in expected.items()
        )

    with contextlib.suppress(TimeoutError):
        probe.wait(counted, EVENT_S, "the refusals counted")
    after = probe.driver_values("hydro_sim: commands")
    applied = [u for _s, seen, u in list(probe.received[topics.ACTUATOR_STATES]) if seen >= first_seen]
    hits = sum(1 for a in applied if a == injected)
    old = int(after.get("refused_old", 0)) - int(before.get("refused_old", 0))
    future = int(after.get("refused_future", 0)) - int(before.get("refused_future", 0))
    with g._probe().lock:
        probe.node.destroy_publisher(publisher)
    return {
        "sent_per_kind": sent,
        "stamps": {
            "old": "1 h before the newest sample", "ahead": "1 h after it",
            "far_future": "2038-01-19, the latest a ROS stamp can say",
        },
        "refused_old": old,
        "refused_future": future,
        "samples_with_the_injected_voltages_applied": hits,
        "handled": bool(old >= expected["old"] and future >= expected["future"] and hits == 0),
    }  # fmt: skip


def _loosened_limits(probe: Probe) -> dict[str, Any]:
    attempts = {
        (DRIVER_NAME, "watchdog_timeout", 10.0): False,
        (DRIVER_NAME, "force_limit", 1e5): False,
        (DRIVER_NAME, "u_max", 5.0): False,
        (DRIVER_NAME, "command_max_age", 10.0): False,
        ("npi_controller", "joint_2.k_p", 1e12): False,
        ("npi_controller", "joint_2.k_p", 950.0 * 5): False,  # beyond the retune factor
        ("npi_controller", "joint_2.k_p", 1000.0): True,  # retuned within the factor: accepted
        ("npi_controller", "joint_2.k_p", 950.0): True,  # and back
    }
    results = []
    handled = True
    for (node, name, value), expect in attempts.items():
        accepted, reason = probe.set_parameter(node, name, value)
        results.append(
            {"node": node, "parameter": name, "value": value, "accepted": accepted, "reason": reason}
        )
        handled = handled and accepted == expect
    return {"attempts": results, "handled": handled}


def force_limit_case(scenario: Path, folder: Path, limit: float = 800.0) -> dict[str, Any]:
    """The benchmark's 1000 N set-point against a force limit of ``limit``: it trips while loading."""
    with FaultGraph(scenario, folder, "force_limit", {"force_limit": limit}) as g:
        probe = g._probe()
        probe.wait(lambda: _safety(probe, "latched"), STARTUP_S, "the force-limit stop")
        probe.wait(
            lambda: probe.newest_stamp() > _safety_stamp(probe) + round(2.0 * 1e9), EVENT_S, "2 s more"
        )
        stamps, f = probe.force()
        k = int(np.argmax(f > limit))
        contiguous = np.diff(stamps[: k + 1]) == round(g.period * 1e9)
        rises = np.diff(f[: k + 1])[contiguous]
        rise = float(rises.max()) if rises.size else float("nan")
        peak = float(f[k:].max())
        accepted, reason = probe.reset()
        cause = probe.latest(topics.SAFETY_STATE).reason
        return {
            "force_limit_n": limit,
            "set_point_n": _f_r(scenario),
            "stop": cause,
            "first_sample_over_n": round(float(f[k]), 1),
            "peak_force_n": round(peak, 1),
            "largest_rise_per_period_n": round(rise, 1),
            "peak_over_limit_n": round(peak - limit, 1),
            "reset_while_above": {"accepted": accepted, "reason": reason},
            "handled": bool(peak <= limit + rise and not accepted and "still above" in reason),
        }


def heartbeat_case(scenario: Path, folder: Path, heartbeat: float = 0.1) -> dict[str, Any]:
    """Heartbeat mode: a button node sends ``false`` every ``heartbeat``/4 s, then goes silent."""
    Bool = _ros("std_msgs.msg").Bool
    with FaultGraph(scenario, folder, "estop_heartbeat", {"estop_heartbeat": heartbeat}) as g:
        probe = g._probe()
        button = probe.publisher(Bool, topics.ESTOP, _qos(depth=10))
        beating = threading.Event()
        beating.set()
        stop = threading.Event()

        def beat() -> None:
            while not stop.is_set():
                if beating.is_set():
                    button.publish(Bool(data=False))
                time.sleep(heartbeat / 4.0)

        thread = threading.Thread(target=beat, daemon=True)
        thread.start()
        try:
            probe.wait(lambda: probe.latest(topics.SAFETY_STATE) is not None, STARTUP_S, "safety_state")
            first, message = _reset_until(probe, True)  # the stop latched until the button was first heard
            g.regulating()
            beating.clear()
            silent = time.monotonic_ns()
            closed_s = g.valves_closed_after(silent, "estop_heartbeat")
            refused, reason = probe.reset()
            beating.set()
            accepted, again = _reset_until(probe, True)
        finally:
            stop.set()
            thread.join()
        return {
            "estop_heartbeat_s": heartbeat,
            "start": message,
            "time_to_valves_closed_after_the_last_beat_s": round(closed_s, 4),
            "reset_while_silent": {"accepted": refused, "reason": reason},
            "reset_after_heard_again": again,
            "handled": bool(first and closed_s <= heartbeat + g.period + 0.05 and not refused and accepted),
        }


def _reset_until(probe: Probe, accepted: bool, timeout: float = EVENT_S) -> tuple[bool, str]:
    """Call estop_reset until its answer is ``accepted`` (the input must be heard first)."""
    deadline = time.monotonic() + timeout
    while True:
        ok, message = probe.reset()
        if ok == accepted or time.monotonic() > deadline:
            return ok, message
        time.sleep(0.1)


def watchdog_case(scenario: Path, folder: Path, seconds: float, kill_npi: dict[str, Any]) -> dict[str, Any]:
    """Spurious trips and stalls of a healthy realtime graph over ``seconds``, at the default timeout."""
    run_folder = folder / "healthy"
    run_folder.mkdir()
    healthy = realtime_run(scenario, seconds, REALTIME_PERIOD_S, run_folder)
    trips = healthy.get("watchdog_trips")
    clock = healthy["driver_clock"]
    run = result_from_bag(
        run_folder / f"realtime-{seconds:g}s",
        load_scenario(scenario).with_(duration=seconds, control_period=REALTIME_PERIOD_S),
    )
    band = force_band(run, SETTLE_S, math.inf)
    return {
        "watchdog_timeout_s": LIMITS["watchdog_timeout"].default,
        "trip_after_kill_s": kill_npi.get("time_to_valves_closed_s"),
        "healthy_run_s": seconds,
        "spurious_trips": trips,
        "spurious_trips_per_10_min": None if trips is None else round(trips * 600.0 / seconds, 2),
        "command_gap_ms": clock["command_gap_ms"],
        "chain_latency_ms": clock["chain_latency_ms"],
        "longest_stall_ms": clock["longest_stall_ms"],
        "stalls_over_10_ms": clock["stalls"],
        "longest_stalls": clock["longest"],
        "longest_stall_beyond_host_ms": clock.get("longest_stall_beyond_host_ms"),
        "stalls_beyond_host": clock.get("stalls_beyond_host"),
        "host_probes": healthy.get("host_probes"),
        "cpu_steal_percent": healthy["cpu_steal_percent"],
        "load_average": healthy["load_average"],
        "hunting_band_n": round(band, 1),
        "handled": bool(trips == 0),
    }


def reset_within_band(reset: dict[str, Any], healthy_band: float | None) -> dict[str, Any]:
    """The ``reset_under_windup`` case judged against the hunting band (``hunting_band_n``): the largest of
    the scenario's in process (:data:`SCENARIO_BAND_S`), the run's own over the 4 s before the stop and,
    given ``healthy_band``, the healthy realtime graph's over its whole run — the same scenario, whose
    timing jitter moves the bursts of its hunting: in three healthy 120 s runs at T = 5 ms its largest
    |f − f_r| was 56.7, 59.3 and 64.1 N (in process 59.3 N), with no stop or reset at all."""
    bands = [reset["hunting_band_of_the_scenario_n"], reset["hunting_band_before_the_stop_n"]]
    if healthy_band is not None and math.isfinite(healthy_band):
        reset = {**reset, "hunting_band_of_the_healthy_realtime_graph_n": healthy_band}
        bands.append(healthy_band)
    band = max(bands)
    handled = bool(
        reset["reset_accepted"]
        and reset["reset_transient_n"] <= band
        and reset["contact_lost_samples"] == 0
        and reset["reference_moved_during_hold_m"] == 0.0
        and reset["integrals_moved_during_hold"] == 0.0
    )
    return {**reset, "hunting_band_n": band, "handled": handled}


def bench_faults(
    scenario: Path = ROOT / "scenarios" / "benchmark.yaml",
    period: float = REALTIME_PERIOD_S,
    hold_s: float = 10.0,
    spurious_s: float = 600.0,
    recorder_kills: int = 3,
    only: tuple[str, ...] = (),
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Every case of the module docstring (``only``: those whose name starts with one of these)."""
    folder = Path(tempfile.mkdtemp(prefix="hydro-faults-"))
    copy = _scenario_copy(scenario, 600.0, folder, period)  # runs until stopped
    started = cpu_times()
    cases: dict[str, dict[str, Any]] = {}

    def wanted(name: str) -> bool:
        return not only or any(name.startswith(o) for o in only)

    def run(name: str, case: Callable[[], dict[str, Any]]) -> None:
        with StealSampler() as sampler:
            began = time.monotonic()
            try:
                result = case()
            except (TimeoutError, RuntimeError, ValueError) as exc:
                result = {"handled": False, "error": str(exc)}
        result["cpu_steal_percent"] = sampler.steal_percent()
        result["wall_s"] = round(time.monotonic() - began, 1)
        result["load_average"] = round(os.getloadavg()[0], 2)
        cases[name] = result
        if progress:
            progress(f"{name}: {json.dumps(result)}")

    for name in KILLED:
        if wanted(f"kill_{name}"):
            run(f"kill_{name}", lambda name=name: kill_case(copy, folder, name))  # type: ignore[misc]
    if wanted("kill_recorder"):
        run("kill_recorder", lambda: _recorder_kill(scenario, recorder_kills, period))
    if any(wanted(n) for n in ("stale", "loosened", "estop_best", "reset")):
        grouped: dict[str, dict[str, Any]] = {}

        def estop() -> dict[str, Any]:
            grouped.update(estop_and_windup_cases(copy, folder, hold_s))
            return {"handled": all(c.get("handled") for c in grouped.values())}

        run("estop_run", estop)
        shared = cases.pop("estop_run")
        for name, case in grouped.items():
            cases[name] = {**case, **{k: v for k, v in shared.items() if k != "handled"}}
        if not grouped:
            cases["estop_best_effort"] = shared
    if wanted("force_limit"):
        run("force_limit", lambda: force_limit_case(copy, folder))
    if wanted("estop_heartbeat"):
        run("estop_heartbeat", lambda: heartbeat_case(copy, folder))
    if wanted("watchdog"):
        kill_npi = cases.get("kill_npi_controller", {})
        run("watchdog", lambda: watchdog_case(scenario, folder, spurious_s, kill_npi))
        if "reset_under_windup" in cases and "hunting_band_n" in cases["watchdog"]:
            cases["reset_under_windup"] = reset_within_band(
                cases["reset_under_windup"], cases["watchdog"]["hunting_band_n"]
            )
    limits = SafetyConfig()
    return {
        "scenario": str(scenario),
        "mode": "realtime",
        "control_period_s": period,
        "limits": {name: getattr(limits, name) for name in LIMITS},
        "cases": cases,
        "all_handled": all(c.get("handled") for c in cases.values()),
        "machine": machine(),
        "cpu_steal_percent": steal_percent(started, cpu_times()),
        "folder": str(folder),
    }


def _recorder_kill(scenario: Path, kills: int, period: float) -> dict[str, Any]:
    loss = recorder_kill_loss(scenario, kills=kills, mode="realtime", period=period)
    worst = loss["lost_written_s"]["max"]
    return {
        **{k: v for k, v in loss.items() if k != "runs"},
        "handled": bool(worst <= 1.0 and loss["holes"] == 0),
    }


def run_bench(args: Any) -> int:
    """``hydro bench faults`` (registered by :mod:`hydro.bench.cli`)."""
    if args.period is None:
        args.period = REALTIME_PERIOD_S
    if not 0.0 < args.period <= 0.1 or args.hold_seconds <= 0 or args.spurious_seconds <= 0:
        raise ValueError("--period must be in (0, 0.1] s, --hold-seconds and --spurious-seconds > 0")
    if args.recorder_kills < 1:
        raise ValueError(f"--recorder-kills must be >= 1, got {args.recorder_kills}")
    result = bench_faults(
        args.scenario, args.period, args.hold_seconds, args.spurious_seconds, args.recorder_kills,
        tuple(args.only), progress=lambda line: print(line, file=sys.stderr, flush=True),
    )  # fmt: skip
    print(json.dumps(result, indent=2))
    return 0 if result["all_handled"] else 1


__all__ = ["bench_faults", "run_bench"]
