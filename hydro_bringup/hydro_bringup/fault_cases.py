"""The cases of ``hydro bench faults``: the graph they run on and one function per case.

:mod:`hydro_bringup.fault_bench` runs them; what each injects and measures is listed there. The graph is
the scenario's realtime graph with its recorder and a probe (:class:`FaultGraph`).
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
from hydro_msgs.msg import ValveCommand
from std_msgs.msg import Bool

from hydro import topics
from hydro.bench.faults import (
    SCENARIO_BAND_S,
    SETTLE_S,
    reset_within_band,
    scenario_band,
)
from hydro.bench.graph import REALTIME_PERIOD_S, realtime_run
from hydro.graph.processes import Graph, NodeSpec
from hydro.graph.run import DRIVER_NAME, RECORDER_NAME, ROBOT_STATE_NAME, graph_nodes, result_from_bag
from hydro.loops.stops import force_band
from hydro.safety.limits import LIMITS
from hydro.scenario.spec import load_scenario
from hydro_bringup.fault_probe import EVENT_S, Probe, qos

#: Nodes of the chain each case kills (the benchmark's modifier is the indirect adaptive estimator node).
KILLED = ("npi_controller", "impedance_filter", "indirect_adaptive", "task", DRIVER_NAME)
STARTUP_S = 180.0  #: wall time a graph is given to start and regulate on a loaded machine
TRANSIENT_S = 1.0  #: the window after a reset whose largest force error is the transient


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
        self.nodes = nodes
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
        # the probe goes first: its participant must not hear the graph's endpoints leave (Fast DDS 2.14
        # deadlocks a participant whose receive thread removes a departing writer while its event thread
        # checks a remote lease: eProsima/Fast-DDS#6502; docs/conventions.md, "Probes")
        try:
            if self.probe is not None:
                self.probe.close()
        finally:
            self.graph.stop()

    def regulating(self, settle_s: float = SETTLE_S) -> None:
        """Wait until the graph has run ``settle_s`` of simulated time (the benchmark regulates by then)."""
        probe = self._probe()
        settle_ns = round(settle_s * 1e9)
        try:
            probe.wait(lambda: probe.newest_stamp() >= settle_ns, STARTUP_S, "regulation")
        except TimeoutError as exc:
            failed = self.graph.failed()
            raise TimeoutError(f"{exc}; exited: {failed}; logs in {self.graph.log_dir}") from exc

    def node(self, name: str) -> NodeSpec:
        """The graph's node ``name`` as started (e.g. to start it again)."""
        return next(n for n in self.nodes if n.name == name)

    def controllers(self) -> list[str]:
        """The names of the controller nodes: the chain's but the driver (not the recorder, robot_state)."""
        return [n.name for n in self.nodes if n.name not in (DRIVER_NAME, ROBOT_STATE_NAME)]

    def _probe(self) -> Probe:
        assert self.probe is not None
        return self.probe

    def band(self, seconds: float, f_r: float) -> float:
        """Return max |f − f_r| over the last ``seconds`` of samples heard."""
        stamps, f = self._probe().force()
        recent = stamps >= stamps[-1] - round(seconds * 1e9)
        return float(np.max(np.abs(f[recent] - f_r)))

    def kill(self, name: str) -> int:
        """SIGKILL node ``name``; the monotonic ns of the kill."""
        now = time.monotonic_ns()
        os.killpg(self.graph.processes[name].pid, signal.SIGKILL)
        return now

    def valves_closed_after(self, t_ns: int, cause: str | None = None) -> float:
        """Return the seconds from monotonic ``t_ns`` to the first period with the valves closed.

        As the driver reported it (its ``valves_closed_at_monotonic_ns``).
        """
        probe = self._probe()

        def closed() -> bool:
            values = probe.driver_values("hydro_sim: safety")
            at = int(values.get("valves_closed_at_monotonic_ns", "0"))
            return at > t_ns and (cause is None or values.get("valves_closed_cause") == cause)

        probe.wait(closed, EVENT_S, "valves closed")
        return (int(probe.driver_values("hydro_sim: safety")["valves_closed_at_monotonic_ns"]) - t_ns) * 1e-9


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
    """Run the e-stop and wind-up cases on one regulating graph.

    ``stale_and_future_commands``, ``loosened_limits``, ``estop_best_effort`` and ``reset_under_windup``,
    in that order.
    """
    f_r = _f_r(scenario)
    out: dict[str, dict[str, Any]] = {}
    with FaultGraph(scenario, folder, "estop") as g:
        probe = g._probe()
        g.regulating()
        out["stale_and_future_commands"] = _stale_and_future(g, ValveCommand)
        out["loosened_limits"] = _loosened_limits(probe)
        g.regulating(SETTLE_S + 8.0)  # a steady window after the injections above
        band = g.band(4.0, f_r)
        button = probe.publisher(Bool, topics.ESTOP, qos(reliable=False, depth=10))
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
        band_of_the_scenario = scenario_band(scenario, g.period)
        out["reset_under_windup"] = {
            "hold_s": round((reset_stamp - stopped_stamp) * 1e-9, 3),
            "reset": message,
            "hunting_band_of_the_scenario_n": round(band_of_the_scenario, 1),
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


def _safety(probe: Probe, field: str) -> bool:
    latest = probe.latest(topics.SAFETY_STATE)
    return bool(latest is not None and getattr(latest, field))


def _safety_stamp(probe: Probe) -> int:
    latest = probe.latest(topics.SAFETY_STATE)
    return int(latest.header.stamp.sec * 1_000_000_000 + latest.header.stamp.nanosec)


def _stale_and_future(g: FaultGraph, valve_command: type[Any]) -> dict[str, Any]:
    probe = g._probe()
    before = probe.driver_values("hydro_sim: commands")
    publisher = probe.publisher(valve_command, topics.VALVE_COMMAND, qos(depth=1000))
    injected = [2.5, 2.5, 2.5]
    now_ns = probe.newest_stamp()
    hour = 3600 * 1_000_000_000
    # a ROS stamp's seconds are an int32: 2038-01-19 is the latest it can say (the year 2100 wraps to 1964,
    # which is refused as old)
    stamps = {"old": now_ns - hour, "ahead": now_ns + hour, "far_future": (2**31 - 1) * 1_000_000_000}
    sent = 50
    # the probe is not the commander (the NPI is): its commands are refused as foreign before their stamps
    # are looked at (hydro.safety.valves.Commander); the age rules on the commander's own commands are
    # checked by `hydro conformance` (refused_old, refused_future), where the probe is the only commander
    kinds = ("old", "future", "foreign")
    refused_all = 3 * sent
    first_seen = time.monotonic_ns()
    for _ in range(sent):
        for stamp in stamps.values():
            msg = valve_command(name=list(topics.JOINT_NAMES), voltage=injected)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(max(0, stamp), 1_000_000_000)
            publisher.publish(msg)
        time.sleep(0.01)

    def refused(values: dict[str, Any]) -> dict[str, int]:
        return {k: int(values.get(f"refused_{k}", 0)) - int(before.get(f"refused_{k}", 0)) for k in kinds}

    def counted() -> bool:
        return sum(refused(probe.driver_values("hydro_sim: commands")).values()) >= refused_all

    with contextlib.suppress(TimeoutError):
        probe.wait(counted, EVENT_S, "the refusals counted")
    after = probe.driver_values("hydro_sim: commands")
    applied = [u for _s, seen, u in list(probe.received[topics.ACTUATOR_STATES]) if seen >= first_seen]
    hits = sum(1 for a in applied if a == injected)
    counts = refused(after)
    with g._probe().lock:
        probe.node.destroy_publisher(publisher)
    return {
        "sent_per_kind": sent,
        "stamps": {
            "old": "1 h before the newest sample", "ahead": "1 h after it",
            "far_future": "2038-01-19, the latest a ROS stamp can say",
        },
        "publisher": "a second one (the NPI commands): refused as foreign before its stamps are read",
        **{f"refused_{k}": n for k, n in counts.items()},
        "samples_with_the_injected_voltages_applied": hits,
        "handled": bool(sum(counts.values()) >= refused_all and hits == 0),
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
            # latched on the first sample over, the valves closed from the next: the force may rise one
            # more period at most (bounded by the limit + a rise it was when the first sample over could be
            # a whole rise above the limit: 933.0 N after a first 885.9 N against 800 + 125.6 N)
            "handled": bool(peak <= float(f[k]) + rise and not accepted and "still above" in reason),
        }


def heartbeat_case(scenario: Path, folder: Path, heartbeat: float = 0.1) -> dict[str, Any]:
    """Heartbeat mode: a button node sends ``false`` every ``heartbeat``/4 s, then goes silent."""
    with FaultGraph(scenario, folder, "estop_heartbeat", {"estop_heartbeat": heartbeat}) as g:
        probe = g._probe()
        button = probe.publisher(Bool, topics.ESTOP, qos(depth=10))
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


#: How long each SIGSTOP holds a node [s]: shorter than a node's ``stale_timeout`` (0.5 s) and far longer.
STOP_DURATIONS_S = (0.3, 5.0)


def sigstop_case(
    scenario: Path, folder: Path, name: str, durations: tuple[float, ...] = STOP_DURATIONS_S
) -> dict[str, Any]:
    """SIGSTOP node ``name`` of a regulating graph for each of ``durations`` in turn, then SIGCONT.

    A controller stopped is handled as a kill (the driver's watchdog closes the valves within its timeout, the
    force stays under the limit), and once continued the graph commands again; a stopped driver freezes the
    simulated arm with it (a real arm's hardware watchdog closes its valves) and the NPI commands 0 V once
    its inputs are stale. Per stop: time to valves closed, time from SIGCONT to voltages applied again, the
    peak force, and the largest |f − f_r| over the second after the graph commanded again against the band
    it hunted in before.
    """
    f_r = _f_r(scenario)
    limit = LIMITS["force_limit"].default
    timeout = LIMITS["watchdog_timeout"].default
    stops: dict[str, dict[str, Any]] = {}
    with FaultGraph(scenario, folder, f"sigstop_{name}") as g:
        probe = g._probe()
        g.regulating()
        for seconds in durations:
            g.regulating((probe.newest_stamp() + round(2e9)) * 1e-9)  # 2 s of regulation before each stop
            band = g.band(2.0, f_r)
            stopped_stamp = probe.newest_stamp()
            pid = g.graph.processes[name].pid
            stopped = time.monotonic_ns()
            os.killpg(pid, signal.SIGSTOP)
            try:
                time.sleep(seconds)  # the fault itself: the node held this long
            finally:
                continued = time.monotonic_ns()
                os.killpg(pid, signal.SIGCONT)
            stop: dict[str, Any] = {"stopped_s": round((continued - stopped) * 1e-9, 3)}
            if name == DRIVER_NAME:
                zero = [
                    seen for _s, seen, u in list(probe.received[topics.VALVE_COMMAND])
                    if stopped < seen < continued and not any(u)
                ]  # fmt: skip
                stop["npi_commanded_0_v_after_s"] = round((zero[0] - stopped) * 1e-9, 3) if zero else None
            else:
                stop["time_to_valves_closed_s"] = round(g.valves_closed_after(stopped), 4)
            resumed = _applied_again(probe, continued)
            stop["commanding_again_after_continue_s"] = round((resumed[1] - continued) * 1e-9, 3)
            until = resumed[0] + round(1.5e9)
            probe.wait(lambda: probe.newest_stamp() > until, EVENT_S, "1.5 s after")  # noqa: B023
            stamps, f = probe.force(stopped_stamp)
            after = (stamps > resumed[0]) & (stamps <= resumed[0] + round(TRANSIENT_S * 1e9))
            stop["peak_force_n"] = round(float(f.max()), 1)
            stop["transient_after_resume_n"] = round(float(np.max(np.abs(f[after] - f_r))), 1)
            stop["hunting_band_before_n"] = round(band, 1)
            closed_in_time = (
                name == DRIVER_NAME or stop["time_to_valves_closed_s"] <= timeout + g.period + 0.025
            )
            stop["handled"] = bool(closed_in_time and stop["peak_force_n"] <= limit)
            stops[f"{seconds:g}_s"] = stop
    return {"stops": stops, "force_limit_n": limit, "handled": all(s["handled"] for s in stops.values())}


def _applied_again(probe: Probe, since_ns: int) -> tuple[int, int]:
    """Return (stamp, monotonic ns heard) of the first sample with a voltage applied after ``since_ns``.

    The first sample heard after monotonic ``since_ns`` with a voltage applied: the graph commanding again.
    """

    def first() -> tuple[int, int] | None:
        for stamp, seen, u in list(probe.received[topics.ACTUATOR_STATES]):
            if seen > since_ns and any(u):
                return stamp, seen
        return None

    probe.wait(lambda: first() is not None, EVENT_S, "voltages applied again")
    found = first()
    assert found is not None
    return found
