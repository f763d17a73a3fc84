"""Is this a new start? A controller's view of its driver restarting (docs/graph.md, "Driver restart").

Pure protocol logic, no rclpy (the rclpy side is :class:`hydro_bringup.inputs.Restarts`). A driver that
restarts is taken as a new start: the node re-initialises its block exactly as at its first sample. What
counts as a restart (:class:`DriverEpoch`):

- **stamps that go back**: a sample on one of the driver's own inputs (``joint_states``, the wrench) stamped
  more than :data:`BACK_PERIODS` periods before the newest that same input has had. One input has one
  writer and a reliable reader delivers its samples in order, so the same driver never does this: a
  lockstep re-send is the same stamp again, and a realtime node behind the driver holds older stamps of
  *other* inputs (an upstream reference, StampSync's history), never an older one on the same input.
  A restarted hydro_sim counts from t_0 = 0 again;
- **a safety_state with no command applied after the graph ran**: a state newer than every one heard
  (:class:`hydro.safety.hold.NewestStates`) that says the valves are closed because no command was applied yet
  (cause ``no_command``, which a driver reports only before its first command) after one that said they
  apply commands — a driver on its own clock (ROS time) restarted: its stamps go on, its state starts over.

A restarted driver's first ``safety_state`` usually arrives before its first sample (hydro_sim publishes
it before its start gate opens) and, stamped 0, is older than the last state heard: it is refused then,
kept, and taken as the new driver's state when its first sample shows the restart (:meth:`DriverEpoch.
sample`). After a restart of the first kind, a message of the driver before (stamped near where it stopped)
that arrives late is dropped (:data:`OLD`).

The rclpy of this ROS 2 Jazzy build gives no publisher GID, and its EventsExecutor (which every node spins)
fails a callback that asks for the message info, so a new writer is recognised by what it sends.
"""

from __future__ import annotations

from typing import Any

from hydro.safety.hold import NewestStates

#: A sample of a driver input more than this many control periods before the newest of that input is a new
#: driver's (a clock stepped back by a few milliseconds is not).
BACK_PERIODS = 10
#: States refused as older than the newest heard, kept for a restart that their driver's first sample shows.
REFUSED_KEPT = 8

#: What :meth:`DriverEpoch.sample` says of a sample.
SAME = "same"  #: the running driver's: use it
RESTART = "restart"  #: a new driver's first: re-initialise as at the first sample, then use it
OLD = "old"  #: the driver before a restart, arriving late: drop it


class DriverEpoch:
    """One node's view of which driver it runs with; ``period_ns``: the control period [ns]."""

    def __init__(self, period_ns: int) -> None:
        self.back_ns = BACK_PERIODS * int(period_ns)
        self.newest: dict[str, int] = {}  #: newest stamp per driver input, this driver [ns]
        self.states = NewestStates()  #: the safety states taken from this driver
        self.applied = False  #: a state of this driver said its valves apply commands
        self.restarts = 0  #: restarts seen
        self.reason = ""  #: why the last restart was taken as one
        #: stamp of the newest sample of the driver before a restart whose stamps went back (None: none)
        self.boundary_ns: int | None = None
        self._refused: list[tuple[int, Any]] = []

    def _old(self, name: str | None, t_ns: int) -> bool:
        """Return whether a message stamped ``t_ns`` is the driver's from before the restart.

        A message of the driver before the restart: stamped where that one stopped (within
        :data:`BACK_PERIODS` of its newest sample), a jump ahead of this driver's newest. The new driver's
        own stamps pass there in order (never dropped); a gap of its own into that window loses at most
        the samples in it.
        """
        boundary = self.boundary_ns
        if boundary is None or not boundary - self.back_ns <= t_ns <= boundary + self.back_ns:
            return False
        newest = max(self.newest.values(), default=-1) if name is None else self.newest.get(name, -1)
        return t_ns > newest + self.back_ns

    def sample(self, name: str, t_ns: int) -> tuple[str, list[tuple[int, Any]]]:
        """Classify a sample stamped ``t_ns`` on driver input ``name``.

        Returns (:data:`SAME`, :data:`RESTART` or :data:`OLD`, the safety states (stamp, status) to apply
        after the restart, in order).
        """
        if self._old(name, t_ns):
            return OLD, []
        newest = self.newest.get(name)
        if newest is None or t_ns >= newest - self.back_ns:
            if newest is None or t_ns > newest:
                self.newest[name] = t_ns
            return SAME, []
        before = max(self.newest.values())
        refused = [(s, status) for s, status in self._refused if s <= t_ns]
        self._new_driver(
            f"{name} stamped {t_ns / 1e9:.3f} s after {newest / 1e9:.3f} s: the stamps went back", before
        )
        self.newest[name] = t_ns
        states = [(s, status) for s, status in refused if self.states.fresh(s, status)]
        self.applied = any(not status.valves_closed for _, status in states)
        return RESTART, states

    def state(self, t_ns: int, status: Any) -> tuple[bool, list[tuple[int, Any]]]:
        """Take a safety state (a :class:`hydro.safety.valves.SafetyStatus`) stamped ``t_ns``.

        Returns (a restart, the states to apply — this one, or none: a copy, an older one, one of the
        driver before).
        """
        if self._old(None, t_ns):
            return False, []
        if not self.states.fresh(t_ns, status):
            if t_ns < self.states.stamp_ns:  # perhaps a restarted driver's first: kept for its first sample
                self._refused = [*self._refused, (t_ns, status)][-REFUSED_KEPT:]
            return False, []
        restart = self.applied and status.valves_closed and status.cause == "no_command"
        if restart:
            self._new_driver(
                f"safety_state stamped {t_ns / 1e9:.3f} s says no command was applied yet ({status.reason}) "
                "after commands were applied",
                None,
            )
            self.states.fresh(t_ns, status)
        if not status.valves_closed:
            self.applied = True
        return restart, [(t_ns, status)]

    def _new_driver(self, reason: str, boundary_ns: int | None) -> None:
        self.newest, self.states, self.applied, self._refused = {}, NewestStates(), False, []
        self.boundary_ns, self.reason = boundary_ns, reason
        self.restarts += 1
