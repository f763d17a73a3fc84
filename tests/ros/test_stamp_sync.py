"""One sample per stamp (GRAPH.md): the rule every chain node fires on (``plumbing.StampSync``)."""

from __future__ import annotations

from typing import Any

import pytest

pytestmark = pytest.mark.ros


class Recorder:
    def __init__(self) -> None:
        self.sent: list[Any] = []

    def publish(self, message: Any) -> None:
        self.sent.append(message)


def _sync(outputs: Recorder, steps: list[int]) -> Any:
    from hydro_bringup.plumbing import StampSync

    def compute(t_ns: int, values: dict[str, Any]) -> Any:
        steps.append(t_ns)
        return [(outputs, (t_ns, values["a"], values["b"]))]

    return StampSync(("a", "b"), compute)


def test_fires_once_when_every_input_holds_the_same_stamp() -> None:
    out, steps = Recorder(), []
    sync = _sync(out, steps)
    sync.offer("a", 1, "a1")
    assert steps == []
    sync.offer("b", 1, "b1")
    assert steps == [1] and out.sent == [(1, "a1", "b1")]


def test_samples_older_than_the_last_computed_one_are_discarded() -> None:
    out, steps = Recorder(), []
    sync = _sync(out, steps)
    sync.offer("a", 5, "a5")
    sync.offer("a", 6, "a6")
    sync.offer("b", 6, "b6")
    assert steps == [6] and out.sent == [(6, "a6", "b6")]
    sync.offer("b", 5, "late")  # completes 5, but 6 is already computed
    sync.offer("a", 5, "late")
    assert steps == [6]


def test_a_lagging_input_still_meets_the_sample_it_belongs_to() -> None:
    """Realtime: the driver's samples run ahead of a reference that comes a chain latency later."""
    out, steps = Recorder(), []
    sync = _sync(out, steps)
    for k in range(1, 6):
        sync.offer("a", k, f"a{k}")  # the joint states, arriving first
    sync.offer("b", 2, "b2")  # the reference for sample 2
    assert steps == [2] and out.sent == [(2, "a2", "b2")]
    sync.offer("b", 4, "b4")
    assert steps == [2, 4]


def test_a_repeated_sample_republishes_the_cached_output_without_stepping() -> None:
    out, steps = Recorder(), []
    sync = _sync(out, steps)
    sync.offer("a", 2, "a2")
    sync.offer("b", 2, "b2")
    sync.offer("b", 2, "b2 again")
    assert out.sent == [(2, "a2", "b2")]  # half a set: nothing yet
    sync.offer("a", 2, "a2 again")
    assert steps == [2] and out.sent == [(2, "a2", "b2")] * 2 and sync.republished == 1


def test_a_compute_that_declines_leaves_the_stamp_open() -> None:
    from hydro_bringup.plumbing import StampSync

    answers: list[Any] = [None, [(Recorder(), "x")]]
    sync = StampSync(("a",), lambda t, v: answers.pop(0))
    sync.offer("a", 3, 0)
    assert sync.done_ns == -1
    sync.offer("a", 3, 0)
    assert sync.done_ns == 3 and sync.computed == 1
