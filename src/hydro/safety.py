"""The driver's safety layer and what the controllers do while it holds the valves closed.

Driver side, :class:`Safety`: what reaches the valves, whatever the controllers ask. Every control period, in
priority order:

1. A latched stop closes the valves (0 V) until :meth:`Safety.reset`: the e-stop input, a silent e-stop
   heartbeat (heartbeat mode: the input must be heard every ``estop_heartbeat`` seconds), or the contact
   force above ``force_limit``.
2. No accepted command for ``watchdog_timeout`` seconds on the loop's clock (or none yet) closes the valves;
   the next accepted command reopens them.
3. Otherwise the last accepted command, saturated at ±``u_max``.

A realtime command is accepted only when it answers a sample the driver published at most
``command_max_age`` seconds ago (on the driver's clock, from that sample's publication) and not a sample it
has not published yet, nor one stamped before the newest command accepted (reordered); every other one is
refused and counted (:class:`CommandAges`). Commands come from one publisher at a time (:class:`Commander`:
the first whose command is applied holds the claim until it has been silent for ``watchdog_timeout`` or a
stop latches; any other's are refused and counted). The e-stop input is per source (each publisher's last
message: :class:`EStopSources`): the input is asserted while any source says true, a false from one never
clears another's true. A reset is refused while the cause of the stop is still there (a source asserting,
the heartbeat silent, the force above the limit), with the reason and the source.

Closed valves are the hydraulic arm's safe state: a closed-centre valve at 0 V holds the actuator
(thesis ch. 3.3).

Controller side, :class:`Freeze`: while a stop holds (:attr:`SafetyStatus.hold`), a controller block does
not step its state — integrators, references, adaptation and filter state stay at the values in force — and
answers every sample with its output in force; after the reset it steps on from that state, so the arm
resumes from where it stopped. :class:`HoldClock` does the same for a time-driven source (the task's
profiles stand still while the stop holds). The same blocks run in the nodes (hydro_sim driver, hydro_control
nodes) and in the in-process loop with scripted stops (:mod:`hydro.loops.stops`).

Limits (:data:`LIMITS`) are bounded at start and read-only while running; controller gains are bounded by
:func:`gain_bounds` and may be retuned at run time only within :data:`RETUNE_FACTOR` of their start value
(:func:`check_retune`).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Generic, TypeVar

import numpy as np
import yaml

#: The arm's parameter file, where the facts the limits are bounded by are written once with unit and
#: source. Read here as data: the plant package that loads (and validates) it is a layer above this one.
ARM_FILE = Path(__file__).with_name("plant") / "unimate.yaml"
_ARM = yaml.safe_load(ARM_FILE.read_text(encoding="utf-8"))


def _arm_fact(section: str, key: str) -> float:
    return float(_ARM[section][key]["value"])


#: The servo-valves' rated input [V]: the controllers' output saturates at ±u_max (``valve.u_max``, thesis
#: ch. 3.1: the control signals saturate at 3 V).
U_RATED_V = _arm_fact("valve", "u_max")
#: The force sensor's range [N] (``sensor.range``): a force limit above it could never trip.
SENSOR_RANGE_N = _arm_fact("sensor", "range")

#: Causes of a stop, in the order of the constants of hydro_msgs/msg/SafetyState (a test checks it).
CAUSES: tuple[str, ...] = ("", "estop", "estop_heartbeat", "force_limit", "watchdog", "no_command")
LATCHING: frozenset[str] = frozenset({"estop", "estop_heartbeat", "force_limit"})


@dataclass(frozen=True)
class Limit:
    """A safety limit: default, the range allowed at start, unit, and why."""

    name: str
    default: float
    low: float
    high: float
    unit: str
    why: str

    def check(self, value: float) -> float:
        value = float(value)
        if not (math.isfinite(value) and self.low <= value <= self.high):
            raise ValueError(
                f"{self.name} must be within [{self.low:g}, {self.high:g}] {self.unit}, got {value:g}"
            )
        return value


#: The driver's safety limits (read-only parameters of the same names).
LIMITS: dict[str, Limit] = {
    limit.name: limit
    for limit in (
        Limit(
            "u_max", U_RATED_V, 0.1, U_RATED_V, "V",
            f"valve voltage limit: commands are saturated here; at most the valves' rated {U_RATED_V:g} V "
            "(thesis ch. 3.1)",
        ),
        Limit(
            "watchdog_timeout", 0.05, 0.004, 0.2, "s",
            "wall time without an accepted valve command before the valves close. 50 ms: the graph's "
            "chain latency on this 2-core machine is p50 0.3-0.4 ms, p99 1.4-4.4 ms at T = 5 ms, so a "
            "healthy chain answers ten times faster; stalls of 10-45 ms were measured under CPU steal "
            "(docs/graph.md), which must not close the valves. At most 0.2 s: at the extension's saturated "
            "0.1 m/s an unchecked arm travels 20 mm in 0.2 s (1400 N into the 70 kN/m plate)",
        ),
        Limit(
            "force_limit", 2500.0, 1.0, SENSOR_RANGE_N, "N",
            f"contact force that latches a stop; at most the force sensor's {SENSOR_RANGE_N:g} N range "
            "(unimate.yaml): a "
            "limit the sensor cannot read never trips. 2500 N: the thesis's runs reach ~2100 N "
            "(3 cm into 70 kN/m)",
        ),
        Limit(
            "command_max_age", 0.02, 0.001, 1.0, "s",
            "realtime: a valve command answering a sample published longer ago than this (on the driver's "
            "clock), or a sample not yet published, is refused and counted. 20 ms: 5-15x the chain's p99 "
            "latency; a command that old was computed from a state the arm has left (2 mm at 0.1 m/s)",
        ),
        Limit(
            "estop_heartbeat", 0.0, 0.0, 10.0, "s",
            "heartbeat mode (0 = off): the e-stop input must be heard at least this often (true or false, "
            "e.g. a physical button node every 50 ms); a silent one latches a stop",
        ),
    )
}  # fmt: skip


@dataclass(frozen=True)
class SafetyConfig:
    u_max: float = LIMITS["u_max"].default  # V
    watchdog_timeout: float = LIMITS["watchdog_timeout"].default  # s on the loop's clock
    force_limit: float = LIMITS["force_limit"].default  # N
    command_max_age: float = LIMITS["command_max_age"].default  # s
    estop_heartbeat: float = LIMITS["estop_heartbeat"].default  # s, 0 = off

    def __post_init__(self) -> None:
        for name, limit in LIMITS.items():
            limit.check(getattr(self, name))

    def with_period(self, period: float) -> SafetyConfig:
        """The config checked against the control period ``period`` [s]: the watchdog must allow more than
        two periods between commands (else a healthy chain would trip it every period)."""
        if not self.watchdog_timeout > 2.0 * period:
            raise ValueError(
                f"watchdog_timeout must exceed two control periods ({2.0 * period:g} s), "
                f"got {self.watchdog_timeout:g}"
            )
        if not self.command_max_age >= period:
            raise ValueError(
                f"command_max_age must be at least one control period ({period:g} s), "
                f"got {self.command_max_age:g}"
            )
        return self


@dataclass(frozen=True)
class SafetyStatus:
    """What the driver tells the graph about its safety layer (hydro_msgs/msg/SafetyState)."""

    valves_closed: bool = True  #: the driver applies 0 V on every valve
    hold: bool = False  #: a stop holds: the controllers freeze (:class:`Freeze`)
    cause: str = "no_command"  #: one of :data:`CAUSES` ("" = running)
    reason: str = "no valve command yet"
    latched: bool = False  #: cleared only by a reset
    estop_asserted: bool = False  #: the e-stop input is asserted now
    stops: int = 0  #: stops so far (each latched stop or watchdog trip after commands flowed)


@dataclass
class SafetyState:
    latched: str = ""  #: cause of a latched stop ("" = none)
    reason: str = ""  #: its reason, for people
    last_command: np.ndarray = field(default_factory=lambda: np.zeros(3))
    last_command_time: float = -math.inf
    commanded: bool = False  #: a command was accepted since the start
    watchdog_tripped: bool = True  #: no command yet
    watchdog_trips: int = 0  #: trips after commands had flowed
    last_trip_after: float = math.nan  #: the last trip: time since the last accepted command [s]
    saturated: np.ndarray = field(default_factory=lambda: np.zeros(3, dtype=bool))
    estop_asserted: bool = False  #: a source of the e-stop input asserts it (its last message said true)
    estop_heard: float = -math.inf  #: when the e-stop input was last heard [s, the loop's clock]
    estop_true_heard: float = -math.inf  #: when it last said true
    estops: int = 0  #: e-stop messages that said true
    stops: int = 0
    force: float = 0.0  #: the last measured contact force [N]


class Safety:
    """Decides the applied valve voltages from the last accepted command, the clock and the measured force.

    ``now`` is the loop's clock in seconds: the driver's monotonic wall clock in a node, the simulated time
    in the in-process loop.
    """

    def __init__(self, config: SafetyConfig, now: float = 0.0) -> None:
        self.config = config
        self.state = SafetyState()
        self._started = now
        #: who commands: one publisher at a time, its claim lapsing after ``watchdog_timeout`` of silence
        self.commander = Commander(config.watchdog_timeout)
        #: the e-stop input's sources, each publisher's last message
        self.estop_sources = EStopSources(config.estop_heartbeat)
        if config.estop_heartbeat > 0.0:
            self._latch("estop_heartbeat", "no e-stop heartbeat heard yet")

    # -- inputs ----------------------------------------------------------------------------------------
    def command(self, u: np.ndarray, now: float, fresh: bool = True) -> None:
        """An accepted valve command (validated finite and 3-long by the caller) arrived at ``now``.

        ``fresh`` false: it answers no newer sample than the last accepted one (a controller repeating its
        last stamp, as the NPI does with 0 V while its inputs are stale). It is applied, but does not feed
        the watchdog: a chain that stopped answering new samples cannot keep the valves open — nor, with
        its 0 V, make the safety state flicker between hold and running every watchdog period."""
        self.state.last_command = np.asarray(u, dtype=float).copy()
        if fresh:
            self.state.last_command_time = now
        self.state.commanded = True

    def estop_input(self, asserted: bool, now: float, source: bytes = b"", name: str = "") -> None:
        """A message on the e-stop input from publisher ``source`` (its GID; ``name``: its node, when the
        graph knows it): ``True`` latches a stop; any message is that source's heartbeat. A ``False``
        releases only its own source's ``True``: the input stays asserted while any source asserts."""
        s = self.state
        s.estop_heard = now
        self.estop_sources.heard(source, bool(asserted), now, name)
        s.estop_asserted = self.estop_sources.asserted
        if asserted:
            s.estop_true_heard = now
            s.estops += 1
            by = f" ({self.estop_sources.label(source)})" if source else ""
            self._latch("estop", f"e-stop input{by}")

    def estop_sources_present(self, present: Collection[bytes], now: float) -> None:
        """The e-stop publishers the graph has now (GIDs): a source gone from it is forgotten — its stop
        stays latched until a reset, which it no longer blocks (no remaining source may assert)."""
        self.estop_sources.present(present, now)
        self.state.estop_asserted = self.estop_sources.asserted

    def estop(self, reason: str = "e-stop input") -> None:
        """Latch an e-stop (e.g. from a program); cleared by :meth:`reset`."""
        self._latch("estop", reason)

    def _latch(self, cause: str, reason: str) -> None:
        self.commander.release()  # a stop ends the claim: after the reset, the first to command holds it
        if not self.state.latched:
            self.state.latched, self.state.reason = cause, reason
            self.state.stops += 1

    def reset_refusal(self, now: float) -> str:
        """Why a reset is refused now ("" if it would be accepted)."""
        s, c = self.state, self.config
        asserting = self.estop_sources.asserting()
        if asserting:
            return (
                f"the e-stop input is still asserted by {', '.join(asserting)} (its last message: true): "
                "release it first"
            )
        if c.estop_heartbeat > 0.0:
            if now - s.estop_heard > c.estop_heartbeat:
                return (
                    f"the e-stop heartbeat is silent (none for {_ms(now - s.estop_heard)}, "
                    f"expected every {c.estop_heartbeat * 1e3:g} ms)"
                )
            silent = self.estop_sources.silent(now)
            if silent:
                return f"the e-stop heartbeat of {', '.join(silent)} is silent"
            recent = self.estop_sources.recently_true(now)
            if recent:
                return (
                    f"the e-stop input said true within the last heartbeat period ({', '.join(recent)}): "
                    "release it first"
                )
        if s.force > c.force_limit:
            return f"contact force {s.force:.0f} N is still above the limit {c.force_limit:.0f} N"
        return ""

    def reset(self, now: float) -> tuple[bool, str]:
        """Clear a latched stop unless its cause is still there: (cleared, message)."""
        refusal = self.reset_refusal(now)
        if refusal:
            return False, f"refused: {refusal}"
        cause, reason = self.state.latched, self.state.reason
        self.state.latched = self.state.reason = ""
        return True, (f"cleared: {reason}" if cause else "nothing was latched")

    # -- every period ----------------------------------------------------------------------------------
    def applied(self, now: float, force: float) -> np.ndarray:
        """Valve voltages to apply over the period starting at ``now``, given the measured contact
        ``force`` [N]."""
        s, c = self.state, self.config
        s.force = float(force)
        if force > c.force_limit:
            self._latch("force_limit", f"contact force {force:.0f} N above the limit {c.force_limit:.0f} N")
        if c.estop_heartbeat > 0.0 and now - s.estop_heard > c.estop_heartbeat and s.estop_heard > -math.inf:
            self._latch(
                "estop_heartbeat",
                f"e-stop heartbeat lost (none for {_ms(now - s.estop_heard)}, "
                f"expected every {c.estop_heartbeat * 1e3:g} ms)",
            )
        silent = self.estop_sources.silent(now) if c.estop_heartbeat > 0.0 else []
        if silent:
            self._latch(
                "estop_heartbeat",
                f"e-stop heartbeat of {', '.join(silent)} lost "
                f"(expected every {c.estop_heartbeat * 1e3:g} ms)",
            )
        tripped = now - s.last_command_time > c.watchdog_timeout
        if tripped and not s.watchdog_tripped and s.commanded:
            s.watchdog_trips += 1
            s.last_trip_after = now - s.last_command_time
            if not s.latched:
                s.stops += 1
        s.watchdog_tripped = tripped
        if s.latched or s.watchdog_tripped:
            s.saturated = np.zeros(3, dtype=bool)
            return np.zeros(3)
        s.saturated = np.abs(s.last_command) > c.u_max
        result: np.ndarray = np.clip(s.last_command, -c.u_max, c.u_max)
        return result

    def status(self) -> SafetyStatus:
        """The safety state after the last :meth:`applied` (and any input since)."""
        s, c = self.state, self.config
        if s.latched:
            cause, reason = s.latched, s.reason
        elif s.watchdog_tripped:
            if s.commanded:
                cause = "watchdog"
                reason = f"no fresh valve command for {c.watchdog_timeout * 1e3:g} ms: valves closed"
            else:
                cause, reason = "no_command", "no valve command yet"
        else:
            cause, reason = "", "running"
        return SafetyStatus(
            valves_closed=bool(s.latched) or s.watchdog_tripped,
            hold=bool(s.latched) or cause == "watchdog",
            cause=cause,
            reason=reason,
            latched=bool(s.latched),
            estop_asserted=s.estop_asserted,
            stops=s.stops,
        )


def _ms(seconds: float) -> str:
    return "ever" if math.isinf(seconds) else f"{seconds * 1e3:.0f} ms"


class CommandAges:
    """Which realtime commands a driver accepts: those answering a sample it published at most
    ``max_age`` seconds ago on its clock, never one stamped ahead of its newest sample, nor one stamped
    before the newest command already accepted (a command overtaken on the way: the newer one holds the
    newer state of the arm; applying the older after it would step the valves back in time).

    The driver reports each sample it publishes (:meth:`published`) and each command it applies
    (:meth:`accepted`); :meth:`check` classifies a command by its stamp. Samples are kept for ``max_age``
    plus a margin, so the memory is bounded. A command stamped as the newest accepted one (a controller
    repeating its last sample, as the NPI does with 0 V while an input is stale) is accepted, not fresh.
    """

    def __init__(self, max_age: float, period: float) -> None:
        self.max_age = float(max_age)
        self._samples: deque[tuple[int, float]] = deque(maxlen=max(16, int(2 * max_age / period) + 16))
        self.refused_old = 0
        self.refused_future = 0
        self.refused_reordered = 0  #: stamped before the newest command accepted
        self.newest_refused_ns = 0  #: stamp of the last refused command [ns]
        self.newest_accepted_ns: int | None = None  #: stamp of the newest command accepted [ns]

    def published(self, t_ns: int, now: float) -> None:
        self._samples.append((int(t_ns), float(now)))

    def accepted(self, t_ns: int) -> bool:
        """A command stamped ``t_ns`` was applied; True when it answers a newer sample than any before
        (only such a one feeds the watchdog: :meth:`Safety.command`)."""
        newest = self.newest_accepted_ns
        if newest is not None and t_ns <= newest:
            return False
        self.newest_accepted_ns = int(t_ns)
        return True

    def check(self, t_ns: int, now: float) -> str:
        """'' if a command stamped ``t_ns`` arriving at ``now`` is accepted, else why not (and counted)."""
        if not self._samples:
            return self._refuse("future", t_ns, "no sample published yet")
        newest_ns, _ = self._samples[-1]
        if t_ns > newest_ns:
            return self._refuse(
                "future", t_ns, f"stamped {(t_ns - newest_ns) * 1e-9:.3f} s ahead of the newest sample"
            )
        newest_accepted = self.newest_accepted_ns
        if newest_accepted is not None and t_ns < newest_accepted:
            return self._refuse(
                "reordered", t_ns,
                f"stamped {(newest_accepted - t_ns) * 1e-9:.3f} s before the newest command accepted",
            )  # fmt: skip
        published = None
        for stamp, when in reversed(self._samples):  # the newest sample at or before the stamp
            if stamp <= t_ns:
                published = when
                break
        if published is None:
            oldest_ns = self._samples[0][0]
            return self._refuse(
                "old", t_ns, f"stamped {(oldest_ns - t_ns) * 1e-9:.3f} s before the samples kept"
            )
        age = now - published
        if age > self.max_age:
            return self._refuse("old", t_ns, f"answers a sample published {age * 1e3:.1f} ms ago")
        return ""

    def _refuse(self, kind: str, t_ns: int, why: str) -> str:
        if kind == "old":
            self.refused_old += 1
        elif kind == "reordered":
            self.refused_reordered += 1
        else:
            self.refused_future += 1
        self.newest_refused_ns = int(t_ns)
        return f"{why} (limit {self.max_age * 1e3:g} ms)" if kind == "old" else why


def gid_hex(gid: bytes) -> str:
    """A publisher's GID as people read it (hex, as ``ros2 topic info -v`` prints it)."""
    return gid.hex(".") if gid else "unknown publisher"


class Commander:
    """One commander at a time on ``valve_command``: the first publisher whose command is applied holds the
    claim until it has been silent for ``silence_s`` (the driver's ``watchdog_timeout``, on its monotonic
    clock in both modes) or a stop latches (:meth:`release`); commands from any other publisher meanwhile
    are refused and counted. A publisher is its GID (16 bytes, the middleware's writer identity).

    Why: every other participant of the DDS domain can publish on ``valve_command`` (a second graph started
    by mistake, a teleop or test node left running). A rogue node at ~400 Hz had its commands applied in
    92-98 % of the samples and took the force from 1006 N to 2213 N in 1 s. The claim's silence is the
    watchdog's: a commander that has said nothing for that long has stopped commanding (its valves are
    closed by then in realtime), and a restarted controller takes over without a reset.
    """

    def __init__(self, silence_s: float, topic: str = "valve_command") -> None:
        self.silence_s = float(silence_s)
        self.topic = topic  #: what is claimed (a controller pins its upstream input the same way)
        self.claim: bytes | None = None  #: the GID holding the claim (None: nobody)
        self.claim_name = ""  #: its node's name, when the graph knew it
        self.heard_at = -math.inf  #: when the claimant was last heard [s]
        self.claims = 0  #: claims taken so far
        self.refused_foreign = 0  #: commands refused: another publisher held the claim
        self.foreign: dict[bytes, int] = {}  #: refused commands per foreign GID
        self.foreign_names: dict[bytes, str] = {}  #: their node names, when known
        self.last_refused_at = -math.inf  #: when a foreign command was last refused [s]

    def holds(self, now: float) -> bool:
        """A claim is held at ``now`` (its holder heard within ``silence_s``)."""
        return self.claim is not None and now - self.heard_at <= self.silence_s

    def check(self, gid: bytes, now: float, name: str = "") -> str:
        """'' if a command from ``gid`` (node ``name`` if known) may be applied at ``now``, else why not
        (and counted). A command from the claimant keeps its claim alive, applied or not."""
        if gid == self.claim:
            self.heard_at = now
            return ""
        if not self.holds(now):
            return ""
        self.refused_foreign += 1
        self.foreign[gid] = self.foreign.get(gid, 0) + 1
        if name:
            self.foreign_names[gid] = name
        self.last_refused_at = now
        return f"from {self._label(gid)}: {self.claim_label()} holds the claim on {self.topic}"

    def take(self, gid: bytes, now: float, name: str = "") -> str:
        """'' and the claim held or taken by ``gid`` if its message may be used at ``now``, else why not
        (counted): :meth:`check` then :meth:`applied`, for an input used as soon as it is accepted."""
        why = self.check(gid, now, name)
        if not why:
            self.applied(gid, now, name)
        return why

    def applied(self, gid: bytes, now: float, name: str = "") -> None:
        """A command from ``gid`` was applied at ``now``: it holds the claim (taking it if free)."""
        if gid != self.claim:
            self.claim, self.claim_name, self.claims = gid, name, self.claims + 1
        elif name:
            self.claim_name = name
        self.heard_at = now

    def release(self) -> None:
        """A stop latched: the claim ends (after the reset, the first publisher to command takes it)."""
        self.claim, self.claim_name = None, ""

    def claim_label(self) -> str:
        return "nobody" if self.claim is None else self._label(self.claim, self.claim_name)

    def _label(self, gid: bytes, name: str = "") -> str:
        name = name or self.foreign_names.get(gid, "")
        return f"{name} ({gid_hex(gid)})" if name else gid_hex(gid)

    def foreign_labels(self) -> list[str]:
        """Each foreign publisher refused so far, with its count: 'node (gid): n'."""
        return [f"{self._label(g)}: {n}" for g, n in sorted(self.foreign.items(), key=lambda i: -i[1])]


@dataclass
class EStopSource:
    asserted: bool = False  #: its last message said true
    heard: float = -math.inf  #: when it was last heard [s]
    true_heard: float = -math.inf  #: when it last said true [s]
    name: str = ""  #: its node's name, when the graph knew it


class EStopSources:
    """The e-stop input per publisher (GID): asserted while the latest message of *any* source says true; a
    false from one source never clears another's true. In heartbeat mode (``heartbeat`` > 0) every source
    heard must go on being heard that often. A source that leaves the graph (:meth:`present`) is
    forgotten: the stop it latched stays latched, but it no longer blocks the reset.

    Why: with the input "the last message from anyone", a second node's ``false`` and ``estop_reset``
    cleared the operator's e-stop while the button was still pressed (valves open in 402 of 466 samples).
    """

    def __init__(self, heartbeat: float = 0.0) -> None:
        self.heartbeat = float(heartbeat)
        self.sources: dict[bytes, EStopSource] = {}
        self.forgotten_asserting = 0  #: sources that left the graph while asserting

    def heard(self, gid: bytes, asserted: bool, now: float, name: str = "") -> None:
        source = self.sources.setdefault(gid, EStopSource())
        source.asserted, source.heard = bool(asserted), now
        if asserted:
            source.true_heard = now
        if name:
            source.name = name

    def present(self, gids: Collection[bytes], now: float) -> None:
        """The publishers the graph has now: the others are forgotten. A source heard within the last
        second is kept even if the graph does not list it yet (discovery may lag its first message)."""
        for gid in [g for g in self.sources if g not in gids and now - self.sources[g].heard > 1.0]:
            if self.sources[gid].asserted:
                self.forgotten_asserting += 1
            del self.sources[gid]

    def names(self, names: Mapping[bytes, str]) -> None:
        """Node names the graph knows for sources' GIDs."""
        for gid, name in names.items():
            if gid in self.sources and name:
                self.sources[gid].name = name

    @property
    def asserted(self) -> bool:
        return any(s.asserted for s in self.sources.values())

    def label(self, gid: bytes) -> str:
        source = self.sources.get(gid)
        name = source.name if source is not None else ""
        return f"{name} ({gid_hex(gid)})" if name else gid_hex(gid)

    def asserting(self) -> list[str]:
        """The sources asserting now, as people read them."""
        return [self.label(g) for g, s in self.sources.items() if s.asserted]

    def silent(self, now: float) -> list[str]:
        """Heartbeat mode: the sources not heard within the heartbeat period."""
        if self.heartbeat <= 0.0:
            return []
        return [self.label(g) for g, s in self.sources.items() if now - s.heard > self.heartbeat]

    def recently_true(self, now: float) -> list[str]:
        """Heartbeat mode: the sources that said true within the last heartbeat period."""
        if self.heartbeat <= 0.0:
            return []
        return [self.label(g) for g, s in self.sources.items() if now - s.true_heard <= self.heartbeat]


T = TypeVar("T")


#: Samples after the stamp of a state that reports the valves closed without a hold (no valve command
#: applied yet: ``no_command``) from which a controller block holds too (:meth:`Freeze.holds_at`). In
#: realtime the driver's clock runs whether or not the joint controllers command: a filter or modifier that
#: steps meanwhile integrates against an arm that does not move (measured: an NPI controller that started
#: 30 s after the impedance filter found its set-point 10 cm into the plate, and its first commands pushed
#: 2513 N, past the 2500 N force limit, in 0.15 s). In lockstep no sample after t_0 exists before the first
#: command is applied, so the margin only has to cover a state message that arrives after the next sample
#: (the task computes one sample ahead: its reference for t_2 at t_1): 2 samples. Every sample of margin
#: is one a realtime block may step before the arm moves: with 5, a graph at T = 5 ms that started all at
#: once stepped its modifier 3 samples ahead of the arm (0.2 mm on the benchmark), and its first
#: contact peaked 1156-1296 N against the in-process start's 1042 N.
CLOSED_HOLD_AFTER_SAMPLES = 2

#: Steps a block keeps for undoing while it has heard no safety state (:class:`Freeze`): the earliest
#: ones, which are the ones an undo goes back to; later ones are not kept, so a node whose driver never
#: publishes ``safety_state`` holds a bounded copy of its state, not one per sample. Measured need: a
#: late NPI stepped 9 samples before it heard the state (assumed: 1000, 100x that, 5 s at T = 5 ms).
UNHEARD_KEPT = 1000

#: What a block in a node takes as in force before it hears the driver's first safety state (or its
#: restarted driver's): no command applied yet, from the first sample it answers. A driver has applied no
#: command of a graph that has not commanded it, so this is what its state will say; a block that stepped
#: on instead integrated against an arm that could not move (a restarted driver's state heard 36 samples
#: after its first sample under load: the filter and modifier stepped on, and the first applied command
#: pushed 2192 N against a fresh start's 1042 N). Fail closed: a driver that never says its valves apply
#: commands leaves every block held where it started.
ASSUMED_UNPOWERED = SafetyStatus(reason="no safety_state heard yet: taken as no valve command applied")


class Freeze(Generic[T]):
    """A controller block's side of a stop: its step runs while no stop holds; while one holds it answers
    with the output in force and its state stays untouched (integrators, references, adaptation, filter
    state), so after the reset it steps on from where the stop found it.

    ``status`` is the driver's latest :class:`SafetyStatus` (in a node: as heard on ``safety_state``).
    A block that has no output yet (started during a stop) steps once to have one. A state stamped t_k (the
    newest sample the driver had published when it changed) is in force from sample t_k+1 on; a block that
    answers sample t_k or an older one after hearing it (a realtime node behind the driver) answers it under
    the state before (:meth:`in_force`), so every block holds and resumes from the same sample whenever
    it hears of it — the lockstep chain, which computes t_k before the driver can change state, the same.

    Given the control period (``period_ns``) and the state's stamp (:meth:`update`), a block also holds
    while the driver reports its valves closed without a hold — no command applied yet — for samples more
    than :data:`CLOSED_HOLD_AFTER_SAMPLES` periods after that stamp (:meth:`holds_at`): the arm is not
    moving, so nothing may integrate towards it. The state that says its valves apply commands ends the
    hold. The joint controllers, whose commands open the valves, answer such samples with a trial step
    from their state in force (:meth:`held_unpowered`; the NPI node): the arm's measured joints against
    the held set-point, the integrators untouched however long it lasts, so the first command the driver
    applies is the in-process run's first and the blocks step on together from the sample after the state
    that says so. (Until this was measured, they answered 0 V: the 0 V opened the valves, the filter and
    the modifier stepped on while the NPI's first real command came one to three samples later, and a
    late NPI at T = 5 ms peaked 1195-1424 N against the in-process start's 1042 N.) A driver that never
    says its valves apply commands leaves the set-point where it is held, and the joint controllers'
    trial steps hold the arm there. Without ``period_ns`` (the in-process loops, which have no unpowered
    samples) only a hold holds.

    A block that has heard no state yet (a node can hear the driver's samples before its transient-local
    state) takes :data:`ASSUMED_UNPOWERED` as in force, stamped at the first sample it answers: it steps
    the margin's samples and then holds unpowered until it hears the driver's state. Given ``keep`` (the
    NPI's integrators), the steps it took so are undone if the first state heard says no command was applied.
    """

    def __init__(
        self,
        period_ns: int | None = None,
        keep: tuple[Callable[[], Any], Callable[[Any], None]] | None = None,
    ) -> None:
        self.status: SafetyStatus | None = None
        self.output: T | None = None
        self.held = 0  #: samples answered from the hold
        self.holds = 0  #: hold episodes seen
        self.stamp_ns: int | None = None  #: stamp of the state in force
        self.period_ns = period_ns  #: the control period [ns] (None: only a hold holds)
        #: the state before the newest and its stamp: in force up to the newest's stamp
        self._before: tuple[SafetyStatus | None, int | None] = (None, None)
        #: (copy of the block's state, restore it): steps taken before any state was heard are undone if
        #: the first state heard says nothing was applied meanwhile (:meth:`update`)
        self._keep = keep
        #: (sample, state before its step, output) of the first :data:`UNHEARD_KEPT` steps taken so
        self._unheard: list[tuple[int, Any, T | None]] = []
        self._steps_unheard = 0  #: steps taken before any state was heard (kept or not)
        self.undone = 0  #: steps undone so far
        #: the first sample answered before any state was heard: :data:`ASSUMED_UNPOWERED` is stamped there
        self._assumed_ns: int | None = None

    def restart(self) -> None:
        """A new start (a restarted driver: ``hydro_bringup.restart``): no state heard, no output in force,
        nothing to undo — as constructed; the counts (``held``, ``holds``, ``undone``) go on."""
        self.status, self.output, self.stamp_ns = None, None, None
        self._before = (None, None)
        self._unheard, self._steps_unheard = [], 0
        self._assumed_ns = None

    @property
    def holding(self) -> bool:
        """The newest state holds (a stop)."""
        return self.status is not None and self.status.hold

    @property
    def unpowered(self) -> bool:
        """The newest state: the driver applies 0 V without a hold, no valve command applied yet."""
        return self.status is not None and self.status.valves_closed and not self.status.hold

    def in_force(self, t_ns: int | None) -> tuple[SafetyStatus | None, int | None]:
        """(state, its stamp) in force at sample ``t_ns``: the newest from the sample after its stamp on,
        the one before it up to that stamp; before any is heard, :data:`ASSUMED_UNPOWERED` (given
        ``period_ns``) stamped at the first sample answered."""
        if self.status is None:
            if self.period_ns is None or self._assumed_ns is None:
                return None, None
            return ASSUMED_UNPOWERED, self._assumed_ns
        before = self._before
        if t_ns is not None and self.stamp_ns is not None and t_ns <= self.stamp_ns and before[0] is not None:
            return before
        return self.status, self.stamp_ns

    def _answering(self, t_ns: int | None) -> None:
        """Sample ``t_ns`` is being answered: the first before any state is heard stamps the assumption."""
        if self.status is None and self._assumed_ns is None and t_ns is not None:
            self._assumed_ns = t_ns

    def holds_at(self, t_ns: int | None) -> bool:
        """Whether the block holds at sample ``t_ns``: a hold, or (given ``period_ns``) unpowered valves
        for more than :data:`CLOSED_HOLD_AFTER_SAMPLES` periods after the state's stamp."""
        self._answering(t_ns)
        return self._holds(*self.in_force(t_ns), t_ns)

    def _holds(self, status: SafetyStatus | None, stamp: int | None, t_ns: int | None) -> bool:
        if status is None:
            return False
        if status.hold:
            return True
        return (
            status.valves_closed
            and self.period_ns is not None
            and t_ns is not None
            and stamp is not None
            and t_ns - stamp > CLOSED_HOLD_AFTER_SAMPLES * self.period_ns
        )

    def held_unpowered(self, t_ns: int | None) -> bool:
        """Whether sample ``t_ns`` is held for unpowered valves (not for a stop): the joint controllers
        answer it with a trial step from their state in force."""
        self._answering(t_ns)
        status, stamp = self.in_force(t_ns)
        return status is not None and not status.hold and self._holds(status, stamp, t_ns)

    def report(self, t_ns: int | None) -> tuple[bool, str]:
        """(holding, what to say) at sample ``t_ns`` — a node's ``diagnostics`` line for its hold."""
        status, stamp = self.in_force(t_ns)
        holds = self._holds(status, stamp, t_ns)
        if status is None or (self.status is None and not holds):
            return False, "no safety_state heard yet: stepping"
        if self.status is None:
            return True, (
                "no safety_state heard yet: held unpowered as if no command were applied (the joint "
                "controllers answer with trial steps) until the driver's state is heard"
            )
        if status.hold:
            return True, f"holding at the values in force: {status.reason}"
        if holds:
            return True, (
                "held unpowered: the driver's safety_state says its valves are closed and no command "
                f"applied yet ({status.reason}); holding at the values in force (the joint controllers "
                "answer with trial steps from theirs) until it says they apply commands"
            )
        valves = "closed" if status.valves_closed else "open"
        return False, f"stepping (valves {valves}, {self.holds} holds so far)"

    def update(self, status: SafetyStatus, stamp_ns: int | None = None) -> bool:
        """A new safety state (stamped ``stamp_ns``: the newest sample the driver had published when it
        changed); True when it starts or ends a hold."""
        was, first = self.holding, self.status is None
        self._before = (self.status, self.stamp_ns)
        self.status, self.stamp_ns = status, stamp_ns
        if self.holding and not was:
            self.holds += 1
        if first:
            self._undo_unheard()
        return self.holding != was

    def _undo_unheard(self) -> None:
        """The first state heard says no command was applied yet: the steps this block took before it, for
        samples it now holds (:meth:`holds_at`), integrated against an arm that could not move — undone
        (its state and output as before the first of them). A node that starts while the driver's clock
        runs can hear samples before the driver's transient-local state: under load a late NPI stepped 9
        samples so and its first applied command pushed 1294 N against the in-process start's 1042 N."""
        unheard, self._unheard = self._unheard, []
        steps, self._steps_unheard = self._steps_unheard, 0
        if self._keep is None or not self.unpowered:
            return
        for n, (t_ns, kept, output) in enumerate(unheard):
            if self.holds_at(t_ns):
                self._keep[1](kept)
                self.output = output
                self.undone += steps - n
                return

    def __call__(self, step: Callable[[], T], t_ns: int | None = None) -> T:
        self._answering(t_ns)
        if self.output is not None and self.holds_at(t_ns):
            self.held += 1
            return self.output
        keep, unheard = self._keep, self._unheard
        if keep is not None and self.status is None and t_ns is not None:
            self._steps_unheard += 1
            if len(unheard) < UNHEARD_KEPT:  # the first ones: the earliest step undone is the one wanted
                unheard.append((t_ns, keep[0](), self.output))
        self.output = step()
        return self.output


class HoldClock:
    """The sample index of a time-driven source (the task's profiles): it stands still while a stop holds
    and runs on from there after it, so a trajectory resumes where it stopped instead of jumping to where
    the clock has gone meanwhile. Without stops, the index is the sample's own.

    Samples come in increasing order; a sample asked for again (a lockstep re-send) gets the index it got.
    """

    RECENT = 16  #: samples whose index is remembered for repeats

    def __init__(self) -> None:
        self.offset = 0  #: samples held so far
        self._last: int | None = None
        self._recent: dict[int, int] = {}

    def index(self, k: int, holding: bool) -> int:
        """The source's index for sample ``k``."""
        if k in self._recent:
            return self._recent[k]
        last = self._last
        if last is not None and k > last and holding:
            self.offset += k - last
        if last is None or k > last:
            self._last = k
        index = k - self.offset
        self._recent[k] = index
        if len(self._recent) > self.RECENT:
            del self._recent[min(self._recent)]
        return index


#: A running controller's gain may be retuned within this factor of the value it started with (either
#: way); a gain that started at 0 (a term switched off) stays 0. Larger changes need a restart, which
#: applies the start-up bounds (:func:`gain_bounds`): nobody on the domain can loosen a controller to an
#: absurd value at run time (k_p = 1e12 was accepted).
RETUNE_FACTOR = 4.0


def check_retune(name: str, start: float, value: float, factor: float = RETUNE_FACTOR) -> None:
    """ValueError unless ``value`` is within ``factor`` of ``start`` (both ways; 0 stays 0)."""
    start, value = float(start), float(value)
    if value == start:
        return
    if start == 0.0:
        raise ValueError(f"{name} started at 0 (switched off) and stays 0 while running, got {value:g}")
    low, high = sorted((start / factor, start * factor))
    if not (math.isfinite(value) and low <= value <= high):
        raise ValueError(
            f"{name} may be retuned at run time within {factor:g}x of its start value {start:g}: "
            f"[{low:g}, {high:g}], got {value:g} (restart the node for more)"
        )


def gain_bounds(resolution: float, period: float, u_max: float = U_RATED_V) -> dict[str, tuple[float, float]]:
    """Physical upper bounds of a joint's position-control gains (``hydro.control.gains.Gains`` names).

    - k_p ≤ u_max / one encoder count: above it a single count of error saturates the valve, the loop is
      bang-bang (joint 2: 3 V / 0.028° = 6139 V/rad; the thesis runs 950-1200);
    - k_i, k_i_pi ≤ u_max / (one count · one period): above it one count of error held for one period swings
      the integral term over the valve's whole range (joint 2 at 2 ms: 3.1e6; the thesis runs 38 000);
    - voltages ≤ u_max.

    :func:`gain_rule` says each rule in words.
    """
    count = float(resolution)
    return {
        "k_p": (0.0, u_max / count),
        "k_i": (0.0, u_max / (count * period)),
        "k_i_pi": (0.0, u_max / (count * period)),
        **{name: (0.0, u_max) for name in ("u_lower", "u_upper", "u_min", "u_0", "u_sat")},
    }


def gain_rule(name: str, u_max: float = U_RATED_V) -> str:
    """The physical rule behind :func:`gain_bounds`' bound of gain ``name``, in words."""
    per_period = f"one encoder count of error over one control period may move the output at most {u_max:g} V"
    rules = {"k_p": f"one encoder count of error may ask for at most {u_max:g} V", "k_i": per_period,
             "k_i_pi": per_period}  # fmt: skip
    return rules.get(name, f"at most the valves' rated {u_max:g} V")


#: The boom's extension stroke [m] (joint_3 ``q_max`` − ``q_min`` of unimate.yaml): the farthest a
#: reference can sensibly move along the force axis.
_BOOM = _ARM["joints"]["joint_3"]
EXTENSION_STROKE_M = float(_BOOM["q_max"]["value"]) - float(_BOOM["q_min"]["value"])
#: An encoder's resolution [rad or m]: at least 1e-9 — finer than any encoder (a 32-bit count per
#: revolution is 1.5e-9 rad; a 1 nm linear scale) and the gain bounds divide by it (1e-300 accepted a
#: k_p of 3e300 V/rad) — and at most 1e-2: one count of 0.57° or 1 cm cannot resolve the thesis's 0.05°
#: steady-state target (the Unimate's are 4.9e-4 rad and 1.05e-4 m).
ENCODER_RESOLUTION_RANGE = (1e-9, 1e-2)


def check_force_setpoint(key: str, peak: float) -> None:
    """ValueError unless the largest force set-point ``peak`` [N] is within the force sensor's range."""
    if not (math.isfinite(peak) and abs(peak) <= SENSOR_RANGE_N):
        raise ValueError(
            f"{key} must be within ±{SENSOR_RANGE_N:g} N, the force sensor's range (unimate.yaml "
            f"sensor.range: a force the sensor cannot read cannot be regulated), got {peak:g}"
        )


def check_reference_rate_gain(key: str, gamma: float, period: float) -> None:
    """ValueError unless Γ [m/(N·s)] moves the reference, in one control period ``period`` of a force
    error as large as the sensor's range, by at most the boom's extension stroke."""
    high = EXTENSION_STROKE_M / (SENSOR_RANGE_N * period)
    if not (math.isfinite(gamma) and gamma <= high):
        raise ValueError(
            f"{key} must be <= {high:.3g} m/(N s) (one control period of a {SENSOR_RANGE_N:g} N force error "
            f"may move the reference at most the boom's {EXTENSION_STROKE_M:g} m stroke), got {gamma:g}"
        )


def check_adaptation_rate(key: str, rate: float, period: float, unit: str, lever: str = "") -> None:
    """ValueError unless an estimator's gain ``rate`` [1/s, at a unit lever] makes one Euler step per
    control period of at most 2: beyond it the discrete update (5.35) diverges whatever the error."""
    high = 2.0 / period
    if not (math.isfinite(rate) and rate <= high):
        raise ValueError(
            f"{key} must be <= {high:g} {unit} (rate × control period <= 2{lever}: beyond it the Euler step "
            f"of the estimate's update overshoots and diverges), got {rate:g}"
        )


def check_encoder_resolution(key: str, values: Any) -> np.ndarray:
    """The 3 encoder resolutions [rad, rad, m] within :data:`ENCODER_RESOLUTION_RANGE` (ValueError)."""
    low, high = ENCODER_RESOLUTION_RANGE
    res = np.asarray(values, dtype=np.float64)
    if res.shape != (3,) or not np.all((res >= low) & (res <= high)):
        raise ValueError(
            f"{key} must be 3 values in [{low:g}, {high:g}] rad or m (finer than any encoder is a unit "
            f"mistake, and the gain bounds divide by it; coarser cannot resolve the thesis's 0.05°), "
            f"got {res.tolist()}"
        )
    return res


def config_from(values: dict[str, float]) -> SafetyConfig:
    """A :class:`SafetyConfig` from parameter ``values`` named as :data:`LIMITS` (others ignored)."""
    return replace(SafetyConfig(), **{k: float(values[k]) for k in LIMITS if k in values})


class NewestStates:
    """The safety states one node hears through more than one reader (a driver's ``safety_state`` read
    transient-local and volatile: hydro_bringup.any_driver): each state once, and never one stamped before
    the newest already taken — the second reader's copy of an old state would otherwise undo a newer one
    (a hold heard again after its release)."""

    def __init__(self) -> None:
        self.stamp_ns = -1  #: stamp of the newest state taken [ns]
        self._at_stamp: set[SafetyStatus] = set()

    def fresh(self, stamp_ns: int, status: SafetyStatus) -> bool:
        """True when ``status`` stamped ``stamp_ns`` is to be applied (newest so far, not yet heard)."""
        if stamp_ns < self.stamp_ns:
            return False
        if stamp_ns > self.stamp_ns:
            self.stamp_ns, self._at_stamp = stamp_ns, set()
        if status in self._at_stamp:
            return False
        self._at_stamp.add(status)
        return True
