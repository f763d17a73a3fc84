"""What arrives, checked: arrays of the right size and finite, warnings throttled per cause."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Iterable

import numpy as np
from rclpy.node import Node

WARN_THROTTLE_S = 2.0


_LAST_WARNED: dict[tuple[int, str], float] = {}


def warn_throttled(
    node: Node, key: str, message: str | Callable[[], str], period: float = WARN_THROTTLE_S
) -> None:
    """Log a warning at most once per ``period`` [s] for each (node, ``key``).

    rclpy's own ``throttle_duration_sec`` inspects the caller's stack frame on every call (≈ 0.6 ms here,
    measured: a filter clamping every sample spent 690 µs a period in it), far too slow for a per-sample path;
    this costs a dict lookup. ``message`` may be a callable, built only when the warning is logged.
    """
    now = time.monotonic()
    slot = (id(node), key)
    if now - _LAST_WARNED.get(slot, -math.inf) >= period:
        _LAST_WARNED[slot] = now
        node.get_logger().warning(message() if callable(message) else message)


def checked_array(
    node: Node, values: Iterable[float], size: int, what: str, *, topic: str
) -> np.ndarray | None:
    """``values`` as a float64 array if it has ``size`` finite entries, else None and a throttled warning."""
    array = np.asarray(list(values), dtype=float)
    if array.shape != (size,):
        warn_throttled(
            node, f"dropped {topic}", f"dropped {topic}: {what} has {array.size} entries, expected {size}"
        )
        return None
    if not np.all(np.isfinite(array)):
        warn_throttled(node, f"dropped {topic}", f"dropped {topic}: {what} is not finite ({array.tolist()})")
        return None
    return array
