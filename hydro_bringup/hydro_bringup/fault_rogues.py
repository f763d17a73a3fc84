"""The intruder cases of ``hydro bench faults`` (:mod:`hydro_bringup.fault_bench` lists them).

Other participants on the graph's DDS domain, played by nodes of the bench's probe with publishers of their
own (their own GIDs), on one regulating realtime graph — a second commander, reordered commands, a second node
clearing the operator's e-stop, a second set-point source (docs/security.md).

What protects against each is the driver's (``hydro.safety.valves.Commander``, ``CommandAges``,
``EStopSources``) or the controllers' (``hydro_bringup.inputs.Pin``); what each case counts is the
driver's ``…: commands`` and ``…: e-stop`` statuses and the samples the probe heard: the voltages the
driver applied (``actuator_states``) and the force.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from hydro_msgs.msg import CartesianReference, ValveCommand
from std_msgs.msg import Bool

from hydro import topics
from hydro.safety.limits import LIMITS
from hydro_bringup.fault_cases import FaultGraph, _f_r, _reset_until, _safety, _safety_stamp
from hydro_bringup.fault_probe import EVENT_S, Probe, qos

#: The intruders' cases, in the order they run on one graph (the set-point last: it may latch a stop).
ROGUE_CASES = ("rogue_commander", "reordered_commands", "rogue_estop_clear", "rogue_setpoint")
ROGUE_S = 2.0  #: how long a rogue publishes [s]
#: What the rogue commander adds to the NPI's newest command: issue 23's +1.5 V on joint 2 took the force
#: from 1006 N to 2213 N in 1 s when it was applied.
ROGUE_VOLTS = (0.0, 1.5, 0.0)
ROGUE_RATE_HZ = 400.0  #: the rogue commander's rate (the issue's: ~400 Hz, twice the chain's at 5 ms)
OLDER_VOLTS = (0.0, -0.3, 0.0)  #: what a reordered (older) command asks, never to be applied
SETPOINT_FACTOR = 2.0  #: the rogue set-point against the task's (the issue's 2 x f_r: 2579 N)
#: How long the rogue set-point is sent at most [s]: the force follows a set-point through the target
#: impedance, slowly — 2 s of it moved the benchmark's force by 48 N only (1047.6 N peak)
SETPOINT_S = 8.0
FOREIGN = "hydro_sim: commands"
ESTOP = "hydro_sim: e-stop"


def _count(probe: Probe, key: str, status: str = FOREIGN) -> int:
    return int(probe.driver_values(status).get(key, "0"))


def _stamp(msg: Any, t_ns: int) -> None:
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(max(0, int(t_ns)), 1_000_000_000)


def _applied_since(probe: Probe, since_ns: int) -> list[tuple[int, tuple[float, ...]]]:
    """(stamp, applied voltages) of the actuator states heard since monotonic ``since_ns``."""
    return [(s, tuple(u)) for s, seen, u in list(probe.received[topics.ACTUATOR_STATES]) if seen >= since_ns]


def _max_error(probe: Probe, from_stamp: int, f_r: float, to_stamp: int | None = None) -> tuple[float, float]:
    """(peak force, max |f − f_r|) of the samples stamped after ``from_stamp`` (up to ``to_stamp``)."""
    stamps, f = probe.force(from_stamp)
    if to_stamp is not None:
        f = f[stamps <= to_stamp]
    if not f.size:
        return math.nan, math.nan
    return float(f.max()), float(np.max(np.abs(f - f_r)))


def _guarded(case: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    """One case whose failure to happen (a timeout) is its result, so the cases after it still run."""
    try:
        return case()
    except (TimeoutError, RuntimeError, ValueError) as exc:
        return {"handled": False, "error": str(exc)}


def rogue_cases(
    scenario: Path, folder: Path, only: tuple[str, ...] = ROGUE_CASES, hold: Callable[[], None] | None = None
) -> dict[str, dict[str, Any]]:
    """The cases of :data:`ROGUE_CASES` in ``only``, on one regulating graph, in that order.

    ``hold``: called with the graph regulating, before the cases (tests use it to check the graph).
    """
    f_r = _f_r(scenario)
    out: dict[str, dict[str, Any]] = {}
    with FaultGraph(scenario, folder, "rogues") as g:
        g.regulating()
        if hold is not None:
            hold()
        cases: dict[str, Callable[[], dict[str, Any]]] = {
            "rogue_commander": lambda: rogue_commander(g, f_r),
            "reordered_commands": lambda: reordered_commands(g, f_r),
            "rogue_estop_clear": lambda: rogue_estop_clear(g),
            "rogue_setpoint": lambda: rogue_setpoint(g, f_r),
        }
        for name in ROGUE_CASES:
            if name in only:
                steady = g._probe().newest_stamp() + round(2.0 * 1e9)
                g.regulating(max(steady * 1e-9, 0.0))  # 2 s more of regulation before each case
                out[name] = _guarded(cases[name])
    return out


def rogue_commander(g: FaultGraph, f_r: float) -> dict[str, Any]:
    """Run the ``rogue_commander`` case: a second ``valve_command`` publisher.

    Correctly stamped (the newest sample), the NPI's newest command + :data:`ROGUE_VOLTS`, at
    :data:`ROGUE_RATE_HZ` for :data:`ROGUE_S`: every one refused and counted (``refused_foreign``), none
    applied, the force undisturbed.
    """
    probe = g._probe()
    u_max = LIMITS["u_max"].default
    band = g.band(4.0, f_r)
    rogue = probe.other_node("rogue_commander")
    try:
        publisher = rogue.create_publisher(ValveCommand, topics.VALVE_COMMAND, qos(depth=1000))
        probe.wait(lambda: publisher.get_subscription_count() >= 1, EVENT_S, "the driver matching the rogue")
        before = _count(probe, "refused_foreign")
        start_stamp, start = probe.newest_stamp(), time.monotonic_ns()
        sent: set[tuple[float, ...]] = set()
        count = 0
        end = time.monotonic() + ROGUE_S
        while time.monotonic() < end:
            commands = probe.received[topics.VALVE_COMMAND]
            if commands:
                u = np.clip(np.asarray(commands[-1][2]) + ROGUE_VOLTS, -u_max, u_max)
                msg = ValveCommand(name=list(topics.JOINT_NAMES), voltage=u.tolist())
                _stamp(msg, probe.newest_stamp())
                publisher.publish(msg)
                sent.add(tuple(float(v) for v in u))
                count += 1
            time.sleep(1.0 / ROGUE_RATE_HZ)
        stop_stamp = probe.newest_stamp()
        refused_by = time.monotonic() + EVENT_S
        while _count(probe, "refused_foreign") - before < count and time.monotonic() < refused_by:
            time.sleep(0.05)  # the driver reports its count about 10 times a second
        refused = _count(probe, "refused_foreign") - before
        values = probe.driver_values(FOREIGN)
        probe.wait(lambda: probe.newest_stamp() > stop_stamp + round(1e9), EVENT_S, "1 s after the rogue")
    finally:
        probe.drop_node(rogue)
    applied = _applied_since(probe, start)
    foreign_applied = sum(1 for _s, u in applied if u in sent)
    peak, error = _max_error(probe, start_stamp, f_r, stop_stamp + round(1e9))
    return {
        "rogue": f"a second node publishing the NPI's newest command + {list(ROGUE_VOLTS)} V, stamped "
        f"with the newest sample, at ~{ROGUE_RATE_HZ:g} Hz for {ROGUE_S:g} s",
        "sent": count,
        "refused_foreign": refused,
        "applied_foreign_samples": foreign_applied,
        "samples_heard": len(applied),
        "commander": values.get("commander", ""),
        "foreign_publishers": values.get("foreign_publishers", ""),
        "peak_force_n": round(peak, 1),
        "max_force_error_n": round(error, 1),
        "hunting_band_before_n": round(band, 1),
        "handled": bool(count > 0 and foreign_applied == 0 and refused >= count),
    }


def reordered_commands(g: FaultGraph, f_r: float) -> dict[str, Any]:
    """Run the ``reordered_commands`` case: a commander whose commands arrive out of order.

    With the NPI stopped (SIGSTOP), a tool of the probe takes the claim once the NPI has been silent for
    the watchdog time, then sends for every sample the answer to it (0 V) and after it one to the sample
    before (:data:`OLDER_VOLTS`): every older one refused and counted (``refused_reordered``;
    ``refused_old`` when its pair came later than ``command_max_age``), none applied. Then the tool goes
    silent, the NPI is continued and takes the claim back.
    """
    probe = g._probe()
    npi = g.graph.processes["npi_controller"].pid
    tool = probe.other_node("reordering_commander")
    closed = (0.0, 0.0, 0.0)
    try:
        publisher = tool.create_publisher(ValveCommand, topics.VALVE_COMMAND, qos(depth=1000))
        probe.wait(lambda: publisher.get_subscription_count() >= 1, EVENT_S, "the driver matching the tool")

        def command(u: tuple[float, ...], t_ns: int) -> None:
            msg = ValveCommand(name=list(topics.JOINT_NAMES), voltage=list(u))
            _stamp(msg, t_ns)
            publisher.publish(msg)

        os.killpg(npi, signal.SIGSTOP)
        stopped = time.monotonic_ns()
        try:
            g.valves_closed_after(stopped)

            def claimed() -> bool:
                command(closed, probe.newest_stamp())
                time.sleep(0.005)
                return tool.get_name() in probe.driver_values(FOREIGN).get("commander", "")

            probe.wait(claimed, EVENT_S, "the tool holding the claim")
            before = _count(probe, "refused_reordered")
            old_before = _count(probe, "refused_old")
            start = time.monotonic_ns()
            older = 0
            end = time.monotonic() + ROGUE_S
            while time.monotonic() < end:
                stamps = [s for s, _seen, _u in list(probe.received[topics.WRENCH])[-2:]]
                if len(stamps) == 2 and stamps[1] > stamps[0]:
                    command(closed, stamps[1])
                    command(OLDER_VOLTS, stamps[0])
                    older += 1
                time.sleep(g.period)
            refused_by = time.monotonic() + EVENT_S

            def refusals() -> tuple[int, int]:
                return _count(probe, "refused_reordered") - before, _count(probe, "refused_old") - old_before

            while sum(refusals()) < older and time.monotonic() < refused_by:
                time.sleep(0.05)
            refused, refused_old = refusals()
            applied = _applied_since(probe, start)
        finally:
            continued = time.monotonic_ns()
            os.killpg(npi, signal.SIGCONT)
        resumed_s = _resumed(g, continued)
        with contextlib.suppress(TimeoutError):  # the driver's status says so within its next reports
            probe.wait(
                lambda: "npi_controller" in probe.driver_values(FOREIGN).get("commander", ""),
                EVENT_S, "the NPI holding the claim again",
            )  # fmt: skip
        commander = probe.driver_values(FOREIGN).get("commander", "")
    finally:
        probe.drop_node(tool)
    applied_older = sum(1 for _s, u in applied if u == OLDER_VOLTS)
    return {
        "sent_older": older,
        "refused_reordered": refused,
        # a pair the tool sent late (a loaded machine): its newer command already older than
        # command_max_age, refused as old, and the older one then too
        "refused_old": refused_old,
        "applied_older_samples": applied_older,
        "samples_heard": len(applied),
        "npi_commanding_again_after_s": round(resumed_s, 3),
        "commander_after": commander,
        "handled": bool(older > 0 and applied_older == 0 and refused > 0 and refused + refused_old >= older),
    }


def _resumed(g: FaultGraph, since_ns: int) -> float:
    """Seconds from monotonic ``since_ns`` to the first sample heard after it with a voltage applied."""
    probe = g._probe()

    def applying() -> bool:
        return any(any(u) for _s, u in _applied_since(probe, since_ns))

    probe.wait(applying, EVENT_S, "voltages applied again")
    heard = list(probe.received[topics.ACTUATOR_STATES])
    first = next(seen for _s, seen, u in heard if seen >= since_ns and any(u))
    return (first - since_ns) * 1e-9


def rogue_estop_clear(g: FaultGraph) -> dict[str, Any]:
    """Run the ``rogue_estop_clear`` case: a second node clearing the operator's e-stop.

    The operator's button (the probe) asserts the e-stop; a second node publishes ``false`` and asks for
    ``estop_reset`` while it is pressed: the reset refused naming the button, the valves closed in every
    sample meanwhile. Then the button releases and its reset is accepted (the graph regulates on).
    """
    probe = g._probe()
    button = probe.publisher(Bool, topics.ESTOP, qos(depth=10))
    rogue = probe.other_node("rogue_estop")
    try:
        other = rogue.create_publisher(Bool, topics.ESTOP, qos(depth=10))
        probe.wait(lambda: other.get_subscription_count() >= 1, EVENT_S, "the driver matching the rogue")
        pressed = time.monotonic_ns()
        button.publish(Bool(data=True))
        closed_s = g.valves_closed_after(pressed, "estop")
        probe.wait(lambda: _safety(probe, "latched"), EVENT_S, "the stop latched on safety_state")
        start = time.monotonic_ns()
        for _ in range(10):
            other.publish(Bool(data=False))
            time.sleep(0.02)
        # estop_reset carries no caller (docs/security.md): the probe's call is anyone's
        accepted, reason = probe.reset()
        after_reset = time.monotonic_ns()
        probe.wait(
            lambda: sum(1 for _ in _applied_since(probe, after_reset)) >= round(1.0 / g.period),
            EVENT_S, "1 s of samples after the rogue's reset",
        )  # fmt: skip
        applied = _applied_since(probe, start)
        open_samples = sum(1 for _s, u in applied if any(u))
        still = _safety(probe, "estop_asserted") and _safety(probe, "latched")
        asserting = probe.driver_values(ESTOP).get("asserting", "")
        button.publish(Bool(data=False))
        probe.wait(lambda: not _safety(probe, "estop_asserted"), EVENT_S, "the button's release")
        released, message = _reset_until(probe, True)
        probe.wait(lambda: not _safety(probe, "hold"), EVENT_S, "the hold released")
        reset_stamp = _safety_stamp(probe)
        g.regulating((reset_stamp + round(2e9)) * 1e-9)
    finally:
        probe.drop_node(rogue)
        with probe.lock:
            probe.node.destroy_publisher(button)
    return {
        "time_to_valves_closed_s": round(closed_s, 4),
        "reset_by_the_rogue": {"accepted": accepted, "reason": reason},
        "asserting_sources": asserting,
        "samples_with_valves_open_while_pressed": open_samples,
        "samples_heard_while_pressed": len(applied),
        "stop_held_after_the_rogue": still,
        "reset_after_the_button_released": {"accepted": released, "reason": message},
        "handled": bool(
            not accepted and open_samples == 0 and len(applied) > 0 and still and released
            and probe.node.get_name() in reason
        ),
    }  # fmt: skip


PINNED_KEY = "refused_foreign_task_reference"  #: the modifier's count of refused set-points


def rogue_setpoint(g: FaultGraph, f_r: float) -> dict[str, Any]:
    """Run the ``rogue_setpoint`` case: a second ``task_reference`` publisher.

    The task's newest reference with the force :data:`SETPOINT_FACTOR` x, stamped as the task's (the sample
    the chain computes next) and the one after, for :data:`SETPOINT_S` or until a stop latches. What the
    chain does with it: the peak force, whether the force limit latched a stop, and the refusals the
    modifier's pinned task_reference counted (``hydro_bringup.inputs.Pin``).
    """
    probe = g._probe()
    band = g.band(4.0, f_r)
    limit = LIMITS["force_limit"].default
    rogue = probe.other_node("rogue_setpoint")
    try:
        publisher = rogue.create_publisher(CartesianReference, topics.TASK_REFERENCE, qos(depth=1000))
        probe.wait(lambda: publisher.get_subscription_count() >= 1, EVENT_S, "a reader of the rogue")
        before = {n: v for n, v in probe.statuses_with(PINNED_KEY).items() if n != FOREIGN}
        start_stamp = probe.newest_stamp()
        stops = int(probe.latest(topics.SAFETY_STATE).stops)
        sent = 0
        period_ns = round(g.period * 1e9)
        end = time.monotonic() + SETPOINT_S
        while time.monotonic() < end and not _safety(probe, "latched"):
            references = probe.received[topics.TASK_REFERENCE]
            if references:
                stamp, _seen, values = references[-1]
                for t_ns in (stamp, stamp + period_ns):
                    msg = CartesianReference()
                    _stamp(msg, t_ns)
                    for field, i in (("position", 0), ("velocity", 3), ("acceleration", 6), ("force", 9)):
                        vector = getattr(msg, field)
                        scale = SETPOINT_FACTOR if field == "force" else 1.0
                        vector.x, vector.y, vector.z = (scale * v for v in values[i : i + 3])
                    publisher.publish(msg)
                    sent += 1
            time.sleep(g.period / 2.0)
        stop_stamp = probe.newest_stamp()
        probe.wait(lambda: probe.newest_stamp() > stop_stamp + round(1e9), EVENT_S, "1 s after the rogue")
        after = {n: v for n, v in probe.statuses_with(PINNED_KEY).items() if n != FOREIGN}
    finally:
        probe.drop_node(rogue)
    peak, error = _max_error(probe, start_stamp, f_r, stop_stamp + round(1e9))
    state = probe.latest(topics.SAFETY_STATE)
    latched = bool(state.latched and int(state.stops) > stops)
    refused = {
        name: int(values.get(PINNED_KEY, "0")) - int(before.get(name, {}).get(PINNED_KEY, "0"))
        for name, values in after.items()
    }
    return {
        "rogue": f"a second task_reference publisher at {SETPOINT_FACTOR:g} x the task's force, stamped as "
        f"the task's next reference, for up to {SETPOINT_S:g} s",
        "sent": sent,
        "set_point_n": f_r,
        "peak_force_n": round(peak, 1),
        "max_force_error_n": round(error, 1),
        "hunting_band_before_n": round(band, 1),
        "force_limit_n": limit,
        "stop_latched": latched,
        "stop_reason": state.reason if latched else "",
        "refused_foreign_by_status": refused,
        # not obeyed: the force stays within twice the band it hunted in before (its bursts come and go)
        "handled": bool(sent > 0 and not latched and error <= 2.0 * band and sum(refused.values()) > 0),
    }
