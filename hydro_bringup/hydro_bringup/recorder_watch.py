"""Say on ``diagnostics`` when the graph's recorder is gone.

A recording that stops while the arm runs is a fault an operator must see (a SIGKILLed recorder says
nothing itself).

:class:`RecorderWatch` attaches to a node that already publishes diagnostics (the driver: it runs for the
whole session and knows the graph). Every :data:`CHECK_PERIOD_S` it looks for a node named
:data:`RECORDER_NODE` in the ROS graph. Until one has been seen it says nothing (a graph may run without
recording); from then on it publishes a status ``<node>: recorder``: OK while the recorder is there, ERROR
once it has left the graph (repeated every second; OK again when a recorder is back). A process that dies
leaves the graph when the middleware stops hearing it: 2 s after its last announcement with hydro's Fast DDS
profile (``hydro_bringup/config/fastdds.xml``), so the report comes ~2–3 s after the kill. A recorder stopped
on purpose leaves the graph too: the graph runner stops it after the driver, so a clean stop is not reported.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node

from hydro_bringup.diagnostics import ERROR, OK, diagnostic, diagnostic_array

#: Node name of the recorder (hydro_bringup's ``recorder``, as the graph runner names it).
RECORDER_NODE = "recorder"
#: How often the graph is looked at [s] (a graph query costs tens of µs).
CHECK_PERIOD_S = 0.5
#: While the recorder is missing the ERROR is repeated this often [s].
REPEAT_S = 1.0


class RecorderWatch:
    """Reports the presence of the recorder on ``publisher``.

    ``publisher`` is a ``DiagnosticArray`` publisher of ``node``; ``stamp()`` gives the header stamp [ns]
    of each report (the node's sample time).
    """

    def __init__(
        self,
        node: Node,
        publisher: Any,
        stamp: Callable[[], int],
        recorder: str = RECORDER_NODE,
        period: float = CHECK_PERIOD_S,
        hardware_id: str = "",
    ) -> None:
        self._node, self._publisher, self._stamp, self._recorder = node, publisher, stamp, recorder
        self.hardware_id = hardware_id  #: the reporting driver's hardware, on every status
        self.name = f"{node.get_name()}: recorder"
        self.seen = False  #: a recorder was in the graph at some point
        self.present = False
        self._left_at: float | None = None
        self._reported = -float("inf")
        node.create_timer(period, self.check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def check(self) -> None:
        """Look for the recorder in the graph; log and report when it leaves or comes back."""
        present = any(name == self._recorder for name, _ns in self._node.get_node_names_and_namespaces())
        now = time.monotonic()
        changed = present != self.present
        if changed and not present and self.seen:
            self._left_at = now
            self._node.get_logger().error(
                f"the recorder ({self._recorder}) left the graph: recording stopped"
            )
        if changed and present and self.seen:
            self._node.get_logger().info(f"a recorder ({self._recorder}) is back in the graph")
        self.present = present
        self.seen = self.seen or present
        if not self.seen:
            return
        if changed or (not present and now - self._reported >= REPEAT_S):
            self._reported = now
            status = self.status(now)
            status.hardware_id = self.hardware_id
            self._publisher.publish(diagnostic_array([status], self._stamp()))

    def status(self, now: float | None = None) -> Any:
        """Return the ``<node>: recorder`` status: OK while the recorder is there, else ERROR."""
        if self.present:
            return diagnostic(self.name, OK, "recording", {"recorder": self._recorder})
        gone = (time.monotonic() if now is None else now) - (self._left_at or 0.0)
        return diagnostic(
            self.name,
            ERROR,
            f"the recorder left the graph {gone:.1f} s ago: nothing is recorded; a killed recorder's bag "
            "needs `hydro bag repair BAG`",
            {"recorder": self._recorder, "gone_s": f"{gone:.1f}"},
        )
