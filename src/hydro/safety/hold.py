"""The controllers' hold: what a controller block does while the driver's safety layer holds the valves.

While a stop holds (:attr:`hydro.safety.valves.SafetyStatus.hold`), a controller block does not step its
state — integrators, references, adaptation and filter state stay at the values in force — and answers
every sample with its output in force; after the reset it steps on from that state, so the arm resumes
from where it stopped (:class:`Freeze`). :class:`HoldClock` does the same for a time-driven source (the
task's profiles stand still while the stop holds); :class:`NewestStates` takes each safety state a node
hears once, newest first. The same blocks run in the nodes (hydro_sim driver, hydro_control nodes) and in
the in-process loop with scripted stops (:mod:`hydro.loops.stops`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Generic, TypeVar

from hydro.safety.valves import SafetyStatus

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
    """A controller block's side of a stop.

    Its step runs while no stop holds; while one holds it answers with the output in force and its state
    stays untouched (integrators, references, adaptation, filter state), so after the reset it steps on
    from where the stop found it.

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
        """Start anew, as constructed, for a restarted driver (``hydro_bringup.restart``).

        A new start: no state heard, no output in force, nothing to undo — as constructed; the counts
        (``held``, ``holds``, ``undone``) go on.
        """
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
        """Return (state, its stamp) in force at sample ``t_ns``.

        The newest is in force from the sample after its stamp on, the one before it up to that stamp;
        before any is heard, :data:`ASSUMED_UNPOWERED` (given ``period_ns``) stamped at the first sample
        answered.
        """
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
        """Return whether the block holds at sample ``t_ns``.

        It holds for a hold, or (given ``period_ns``) for unpowered valves for more than
        :data:`CLOSED_HOLD_AFTER_SAMPLES` periods after the state's stamp.
        """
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
        """Return whether sample ``t_ns`` is held for unpowered valves (not for a stop).

        The joint controllers answer such a sample with a trial step from their state in force.
        """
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
        """Take a new safety state; return True when it starts or ends a hold.

        The state is stamped ``stamp_ns``: the newest sample the driver had published when it changed.
        """
        was, first = self.holding, self.status is None
        self._before = (self.status, self.stamp_ns)
        self.status, self.stamp_ns = status, stamp_ns
        if self.holding and not was:
            self.holds += 1
        if first:
            self._undo_unheard()
        return self.holding != was

    def _undo_unheard(self) -> None:
        """Undo the steps taken before the first state heard, when it says no command was applied yet.

        The first state heard says no command was applied yet: the steps this block took before it, for
        samples it now holds (:meth:`holds_at`), integrated against an arm that could not move — undone
        (its state and output as before the first of them). A node that starts while the driver's clock
        runs can hear samples before the driver's transient-local state: under load a late NPI stepped 9
        samples so and its first applied command pushed 1294 N against the in-process start's 1042 N.
        """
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
        """Answer sample ``t_ns``: the output in force while it holds (once it has one), else ``step()``."""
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
    """The sample index of a time-driven source (the task's profiles).

    It stands still while a stop holds and runs on from there after it, so a trajectory resumes where it
    stopped instead of jumping to where the clock has gone meanwhile. Without stops, the index is the
    sample's own.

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


class NewestStates:
    """The safety states one node hears through more than one reader.

    A driver's ``safety_state`` is read transient-local and volatile (hydro_bringup.any_driver): each
    state is taken once, and never one stamped before the newest already taken — the second reader's copy
    of an old state would otherwise undo a newer one (a hold heard again after its release).
    """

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
