"""One sample per stamp (docs/graph.md): the rule every chain node fires on, as pure protocol logic.

No rclpy here: a publisher is anything with ``publish(message)``, a header anything with ``stamp.sec``,
``stamp.nanosec`` and ``frame_id``; the rclpy side (subscriptions feeding a :class:`StampSync`, watching
its inputs go stale) is in :mod:`hydro_bringup.inputs`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any


def stamp_ns(header: Any) -> int:
    """Return a message header's stamp in nanoseconds."""
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def set_stamp(header: Any, t_ns: int, frame_id: str = "") -> None:
    """Set a message header's stamp to ``t_ns`` nanoseconds and its frame id to ``frame_id``."""
    header.stamp.sec, header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    header.frame_id = frame_id


#: What a node publishes for one sample: (publisher, message) pairs, in publication order. A message may be
#: a callable returning it: it is built only after the pairs before it went out (the chain output first,
#: diagnostics built while the next node already works).
Outputs = Sequence[tuple[Any, Any]]


class StampSync:
    """One sample per control period (docs/graph.md): fire ``compute`` once per stamp when every input has it.

    :meth:`offer` keeps the last :attr:`HISTORY` stamps per input. When a message completes a stamp t_k
    (every input holds it), ``compute(t_k, values)`` runs (values by input name), its outputs are published
    and cached, and every stamp up to t_k is dropped: samples older than the last computed one are
    discarded. A complete set of inputs again at the stamp already computed (the lockstep driver's
    re-send) re-publishes the cached outputs instead (or ``resend(t_k)``), so state steps exactly once per
    stamp. ``compute`` may return None to publish nothing (and leave the stamp open: a re-send of it asks
    again).

    In lockstep only one stamp is ever in flight, so this is docs/graph.md's "latest message per input" rule;
    the short history matters in realtime, where a downstream input (a reference) arrives a chain latency
    after the driver's newer samples: holding only the latest joint state there would never match it.
    """

    HISTORY = 64  #: stamps kept per input (0.13 s at T = 2 ms)

    def __init__(
        self,
        inputs: Sequence[str],
        compute: Callable[[int, dict[str, Any]], Outputs | None],
        resend: Callable[[int], Outputs] | None = None,
    ) -> None:
        self.inputs = tuple(inputs)
        self._compute = compute
        self._resend = resend  #: what to re-publish for a stamp already computed (default: its outputs)
        self._held: dict[str, dict[int, Any]] = {name: {} for name in self.inputs}
        self.newest: dict[str, int] = {}  #: newest stamp seen per input [ns]
        self.fresh_wall: dict[str, float] = {}  #: monotonic time the newest stamp arrived, per input
        self.done_ns = -1  #: stamp of the last computed sample [ns]
        self.cached: Outputs = ()
        #: what feeds each input, by name (the rclpy side puts its subscriptions here; unused in this module)
        self.sources: dict[str, Any] = {}
        #: the pin of each input held to one publisher (``hydro_bringup.inputs.Pin``; unused in this module)
        self.pins: dict[str, Any] = {}
        self.computed = 0  #: number of samples computed
        self.republished = 0  #: number of cached re-publications

    def offer(self, name: str, t_ns: int, value: Any) -> None:
        """Hold input ``name``'s ``value`` at ``t_ns``; compute (or re-publish) once every input has it."""
        if t_ns > self.newest.get(name, -1):
            self.newest[name] = t_ns
            self.fresh_wall[name] = time.monotonic()
        if t_ns < self.done_ns or name not in self._held:
            return
        held = self._held[name]
        held[t_ns] = value
        if len(held) > self.HISTORY:
            del held[min(held)]
        if not all(t_ns in self._held[n] for n in self.inputs):
            return
        values = {n: self._held[n][t_ns] for n in self.inputs}
        if t_ns == self.done_ns:
            self._drop_through(t_ns)
            self.republished += 1
            publish(self.cached if self._resend is None else self._resend(t_ns))
            return
        outputs = self._compute(t_ns, values)
        if outputs is None:
            return  # the inputs stay held: the next offer of this stamp (a re-send) asks again
        self._drop_through(t_ns)
        self.done_ns = t_ns
        self.computed += 1
        self.cached = publish(outputs)

    def retire(self, name: str) -> None:
        """Stop waiting for input ``name`` (a node that needed it only to start); later offers are ignored."""
        self.inputs = tuple(n for n in self.inputs if n != name)
        self._held.pop(name, None)
        self.newest.pop(name, None)
        self.fresh_wall.pop(name, None)

    def restart(self, inputs: Sequence[str] | None = None) -> None:
        """Start again as constructed, for a restarted driver (:mod:`hydro_bringup.restart`).

        Nothing held, nothing computed, as constructed — waiting for ``inputs`` (default: the current ones;
        a retired input back).
        """
        self.inputs = tuple(self.inputs if inputs is None else inputs)
        self._held = {name: {} for name in self.inputs}
        self.newest, self.fresh_wall = {}, {}
        self.done_ns, self.cached = -1, ()

    def _drop_through(self, t_ns: int) -> None:
        for n in self.inputs:
            held = self._held[n]
            for stamp in [s for s in held if s <= t_ns]:
                del held[stamp]


def publish(outputs: Outputs) -> Outputs:
    """Publish in order (building deferred messages on the way); the outputs as published."""
    published = []
    for publisher, message in outputs:
        if callable(message):
            message = message()
        publisher.publish(message)
        published.append((publisher, message))
    return published
