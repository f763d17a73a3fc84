"""The lockstep protocol on the driver's side (docs/graph.md), as pure protocol logic: no rclpy here.

The driver publishes sample t_k (and ``/clock`` = t_k), then advances one period only when the
``valve_command`` stamped t_k has arrived. Until it does, sample t_k is re-sent every ``resend_period``
wall seconds (a late-joining node still gets it), and a wait longer than ``stall_timeout`` is a stall,
reported once per wait. Every :data:`ACK_WINDOW` samples the driver waits for every reliable reader's
acknowledgements (:func:`acknowledgements_due`). The rclpy side (timers, publishers, the safety layer the
command goes through, the plant it advances) is :mod:`hydro_sim.driver`.
"""

from __future__ import annotations

from typing import Any

#: Lockstep: samples between two waits for every reader's acknowledgements (driver parameter ``ack_window``).
#: A fifth of the writers' history (hydro_bringup.qos.CHAIN_DEPTH = 10 000): a reader can never fall more
#: than ~2 000 samples behind, while a wait costs at most a heartbeat period (0.1 s, hydro's Fast DDS profile)
#: per 2 000 samples (4 s simulated).
ACK_WINDOW = 2000

#: What a ``valve_command`` is to the sample waiting (:meth:`Lockstep.answer`).
ANSWER = "answer"  #: stamped t_k: it advances the plant at the next poll
AHEAD = "ahead"  #: stamped after t_k, a sample not published yet: refused and counted by the driver
DUPLICATE = "duplicate"  #: stamped before t_k: a duplicate answer to a re-sent sample, ignored


class Lockstep:
    """The waiting sample's side of lockstep.

    The command that answers it, when to re-send it, when the wait is a stall. Times are the driver's
    monotonic wall clock [s].
    """

    def __init__(self, now: float) -> None:
        self.pending: Any = None  #: the command answering the waiting sample (None: none yet)
        self.waiting_since = now  #: when the driver started waiting for it
        self.stalled = False  #: the wait is a stall (reported)

    def answer(self, t_ns: int, waiting_ns: int, command: Any) -> str:
        """Classify a ``valve_command`` stamped ``t_ns`` while sample ``waiting_ns`` waits.

        Returns :data:`ANSWER` (the command kept as :attr:`pending`), :data:`AHEAD` or :data:`DUPLICATE`.
        """
        if t_ns == waiting_ns:
            self.pending = command
            return ANSWER
        return AHEAD if t_ns > waiting_ns else DUPLICATE

    def take(self) -> Any:
        """The command that answers the waiting sample, once (None: none has arrived)."""
        command, self.pending = self.pending, None
        return command

    def advanced(self, now: float) -> None:
        """The plant advanced at ``now``: the next sample waits from here, not stalled."""
        self.waiting_since = now
        self.stalled = False

    def resend_due(self, now: float, sent: float, resend_period: float) -> bool:
        """Whether the waiting sample, last sent at ``sent``, is re-sent at ``now``."""
        return now - sent >= resend_period

    def stall_begins(self, now: float, stall_timeout: float) -> bool:
        """Whether the wait becomes a stall at ``now`` (once per wait: :attr:`stalled` from then on)."""
        if self.stalled or not now - self.waiting_since > stall_timeout:
            return False
        self.stalled = True
        return True


def acknowledgements_due(step: int, window: int) -> bool:
    """Return whether the driver waits for the reliable readers' acknowledgements before sample ``step``.

    The driver waits for every reliable reader's acknowledgements before the sample goes out every
    ``window`` samples (0: never).
    """
    return window > 0 and step % window == 0
