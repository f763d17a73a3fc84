"""One sample per stamp (docs/graph.md): the rule every chain node fires on (``stamp_sync.StampSync``).

Pure protocol logic: these tests need no ROS (no rclpy, no built workspace: without ``install/`` sourced the
module comes from its source folder, which alone would be taken for a namespace package).
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

_SPEC = importlib.util.find_spec("hydro_bringup")
if _SPEC is None or _SPEC.origin is None:
    sys.path.append(str(Path(__file__).resolve().parents[2] / "hydro_bringup"))

from hydro_bringup.stamp_sync import StampSync  # noqa: E402


class Recorder:
    def __init__(self) -> None:
        self.sent: list[Any] = []

    def publish(self, message: Any) -> None:
        self.sent.append(message)


def _sync(outputs: Recorder, steps: list[int]) -> Any:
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
    answers: list[Any] = [None, [(Recorder(), "x")]]
    sync = StampSync(("a",), lambda t, v: answers.pop(0))
    sync.offer("a", 3, 0)
    assert sync.done_ns == -1
    sync.offer("a", 3, 0)
    assert sync.done_ns == 3 and sync.computed == 1


def test_a_declined_stamp_keeps_its_inputs_so_a_partial_re_send_asks_again() -> None:
    """A listening modifier declines sample t_k; the task's reference for t_k came once (sent ahead), the
    driver then re-sends only its own sample: the stamp must complete again with the held reference."""
    out = Recorder()
    answers: list[Any] = [None, [(out, "x")]]
    sync = StampSync(("task", "joints"), lambda t, v: answers.pop(0))
    sync.offer("task", 3, "r3")
    sync.offer("joints", 3, "j3")
    assert sync.done_ns == -1 and out.sent == []
    sync.offer("joints", 3, "j3 re-sent")
    assert sync.done_ns == 3 and out.sent == ["x"]


def test_a_resend_hook_replaces_the_cached_outputs_on_a_repeated_sample() -> None:
    out = Recorder()
    sync = StampSync(
        ("a",), lambda t, v: [(out, f"ahead {t + 1}")], lambda t: [(out, f"{t}"), (out, f"{t + 1}")]
    )
    sync.offer("a", 3, 0)
    sync.offer("a", 3, 0)
    assert out.sent == ["ahead 4", "3", "4"] and sync.computed == 1 and sync.republished == 1


def test_a_deferred_message_is_built_after_the_ones_before_it_went_out_and_cached_as_built() -> None:
    out = Recorder()
    sync = StampSync(("a",), lambda t, v: [(out, "command"), (out, lambda: f"diagnostics after {out.sent}")])
    sync.offer("a", 1, 0)
    sync.offer("a", 1, 0)  # re-sent: the cached, already built message again
    built = "diagnostics after ['command']"
    assert out.sent == ["command", built, "command", built]


def test_the_stamp_rule_imports_no_rclpy() -> None:
    """``hydro_bringup.stamp_sync`` runs where ROS is not installed: importing it imports no rclpy."""
    code = "import sys, hydro_bringup.stamp_sync; sys.exit('rclpy' in sys.modules)"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}  # where this process found it
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr or "importing hydro_bringup.stamp_sync imported rclpy"
