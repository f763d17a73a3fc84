"""The driver's valve safety: what reaches the valves, whatever the controllers ask.

Every control period, in priority order (:class:`Safety`):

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

The limits are :data:`hydro.safety.limits.LIMITS`; what the controllers do while a stop holds is
:mod:`hydro.safety.hold`.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Collection, Mapping
from dataclasses import dataclass, field

import numpy as np

from hydro.safety.limits import SafetyConfig

#: Causes of a stop, in the order of the constants of hydro_msgs/msg/SafetyState (a test checks it).
CAUSES: tuple[str, ...] = ("", "estop", "estop_heartbeat", "force_limit", "watchdog", "no_command")
LATCHING: frozenset[str] = frozenset({"estop", "estop_heartbeat", "force_limit"})


@dataclass(frozen=True)
class SafetyStatus:
    """What the driver tells the graph about its safety layer (hydro_msgs/msg/SafetyState)."""

    valves_closed: bool = True  #: the driver applies 0 V on every valve
    hold: bool = False  #: a stop holds: the controllers freeze (:class:`hydro.safety.hold.Freeze`)
    cause: str = "no_command"  #: one of :data:`CAUSES` ("" = running)
    reason: str = "no valve command yet"
    latched: bool = False  #: cleared only by a reset
    estop_asserted: bool = False  #: the e-stop input is asserted now
    stops: int = 0  #: stops so far (each latched stop or watchdog trip after commands flowed)


@dataclass
class SafetyState:
    """The safety layer's mutable state: latched stop, last command, watchdog, e-stop input, force."""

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
        its 0 V, make the safety state flicker between hold and running every watchdog period.
        """
        self.state.last_command = np.asarray(u, dtype=float).copy()
        if fresh:
            self.state.last_command_time = now
        self.state.commanded = True

    def estop_input(self, asserted: bool, now: float, source: bytes = b"", name: str = "") -> None:
        """Take a message on the e-stop input from publisher ``source``.

        ``source`` is its GID; ``name``: its node, when the graph knows it. ``True`` latches a stop; any
        message is that source's heartbeat. A ``False`` releases only its own source's ``True``: the input
        stays asserted while any source asserts.
        """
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
        """Take the e-stop publishers the graph has now (GIDs).

        A source gone from it is forgotten — its stop stays latched until a reset, which it no longer
        blocks (no remaining source may assert).
        """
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
        """Return the valve voltages to apply over the period starting at ``now``.

        They follow from the measured contact ``force`` [N] too, which can latch a stop.
        """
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
    """Which realtime commands a driver accepts, by their stamps.

    It accepts those answering a sample it published at most ``max_age`` seconds ago on its clock, never
    one stamped ahead of its newest sample, nor one stamped before the newest command already accepted (a
    command overtaken on the way: the newer one holds the newer state of the arm; applying the older after
    it would step the valves back in time).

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
        """Note that the sample stamped ``t_ns`` was published at ``now``."""
        self._samples.append((int(t_ns), float(now)))

    def accepted(self, t_ns: int) -> bool:
        """Note that a command stamped ``t_ns`` was applied; return True when it answers a newer sample.

        True when it answers a newer sample than any before (only such a one feeds the watchdog:
        :meth:`Safety.command`).
        """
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
    """One commander at a time on ``valve_command``.

    The first publisher whose command is applied holds the claim until it has been silent for
    ``silence_s`` (the driver's ``watchdog_timeout``, on its monotonic clock in both modes) or a stop
    latches (:meth:`release`); commands from any other publisher meanwhile are refused and counted. A
    publisher is its GID (16 bytes, the middleware's writer identity).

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
        """Return '' if a command from ``gid`` may be applied at ``now``, else why not (and counted).

        ``name`` is the node of ``gid`` if known. A command from the claimant keeps its claim alive, applied
        or not.
        """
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
        """Return '' and hold or take the claim for ``gid`` if its message may be used at ``now``.

        Else why not (counted): :meth:`check` then :meth:`applied`, for an input used as soon as it is
        accepted.
        """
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
        """Return the claimant as people read it ('node (gid)' or its GID), or 'nobody'."""
        return "nobody" if self.claim is None else self._label(self.claim, self.claim_name)

    def _label(self, gid: bytes, name: str = "") -> str:
        name = name or self.foreign_names.get(gid, "")
        return f"{name} ({gid_hex(gid)})" if name else gid_hex(gid)

    def foreign_labels(self) -> list[str]:
        """Each foreign publisher refused so far, with its count: 'node (gid): n'."""
        return [f"{self._label(g)}: {n}" for g, n in sorted(self.foreign.items(), key=lambda i: -i[1])]


@dataclass
class EStopSource:
    """One publisher's e-stop input: its last message and when it was heard."""

    asserted: bool = False  #: its last message said true
    heard: float = -math.inf  #: when it was last heard [s]
    true_heard: float = -math.inf  #: when it last said true [s]
    name: str = ""  #: its node's name, when the graph knew it


class EStopSources:
    """The e-stop input per publisher (GID).

    It is asserted while the latest message of *any* source says true; a false from one source never
    clears another's true. In heartbeat mode (``heartbeat`` > 0) every source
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
        """Record a message from ``gid`` at ``now`` saying ``asserted`` (``name``: its node, if known)."""
        source = self.sources.setdefault(gid, EStopSource())
        source.asserted, source.heard = bool(asserted), now
        if asserted:
            source.true_heard = now
        if name:
            source.name = name

    def present(self, gids: Collection[bytes], now: float) -> None:
        """Take the publishers the graph has now: the others are forgotten.

        A source heard within the last second is kept even if the graph does not list it yet (discovery
        may lag its first message).
        """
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
        """Whether any source's last message said true."""
        return any(s.asserted for s in self.sources.values())

    def label(self, gid: bytes) -> str:
        """Return source ``gid`` as people read it: 'node (gid)', or the GID alone."""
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
