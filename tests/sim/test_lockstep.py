"""The driver's side of lockstep (``hydro_sim.lockstep``) and its bench records (``hydro_sim.bench_records``).

Pure protocol logic: these tests need no ROS (no rclpy, no built workspace: without ``install/`` sourced the
module comes from its source folder, which alone would be taken for a namespace package).
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

_SPEC = importlib.util.find_spec("hydro_sim")
if _SPEC is None or _SPEC.origin is None:
    sys.path.append(str(Path(__file__).resolve().parents[2] / "hydro_sim"))

from hydro_sim.bench_records import BenchRecords  # noqa: E402
from hydro_sim.lockstep import AHEAD, ANSWER, DUPLICATE, Lockstep, acknowledgements_due  # noqa: E402

from hydro.base.clock import CONTROL_PERIOD, sample_stamp_ns  # noqa: E402
from hydro.base.stalls import read_chain_times  # noqa: E402

T = CONTROL_PERIOD


def test_only_the_command_stamped_with_the_waiting_sample_answers_it() -> None:
    lockstep, waiting = Lockstep(0.0), sample_stamp_ns(5, T)
    u = np.array([0.1, 0.2, 0.3])
    assert lockstep.take() is None  # nothing has answered yet
    assert lockstep.answer(sample_stamp_ns(4, T), waiting, u) == DUPLICATE  # an answer to a re-send
    assert lockstep.answer(sample_stamp_ns(6, T), waiting, u) == AHEAD  # a sample not published yet
    assert lockstep.take() is None
    assert lockstep.answer(waiting, waiting, u) == ANSWER
    assert lockstep.take() is u
    assert lockstep.take() is None  # taken once: the plant advances once per sample


def test_the_waiting_sample_is_resent_every_resend_period() -> None:
    lockstep = Lockstep(0.0)
    assert not lockstep.resend_due(1.24, 1.0, 0.25)
    assert lockstep.resend_due(1.25, 1.0, 0.25)


def test_a_wait_longer_than_the_stall_timeout_is_one_stall_until_the_plant_advances() -> None:
    lockstep = Lockstep(10.0)
    assert not lockstep.stall_begins(15.0, 5.0) and not lockstep.stalled  # 5 s: not longer
    assert lockstep.stall_begins(15.01, 5.0) and lockstep.stalled
    assert not lockstep.stall_begins(20.0, 5.0) and lockstep.stalled  # reported once
    lockstep.advanced(20.0)
    assert not lockstep.stalled
    assert not lockstep.stall_begins(24.0, 5.0)  # the next sample waits from the advance
    assert lockstep.stall_begins(25.5, 5.0)


def test_the_driver_waits_for_acknowledgements_every_window_samples() -> None:
    assert [k for k in range(1, 7) if acknowledgements_due(k, 2)] == [2, 4, 6]
    assert not any(acknowledgements_due(k, 0) for k in range(1, 7))  # 0: never


def test_the_chain_times_keep_each_samples_first_publication_and_first_answer(tmp_path: Path) -> None:
    path, warnings = tmp_path / "chain.csv", []
    records = BenchRecords(T, 3, "", str(path), warnings.append)
    for k in range(4):
        records.sent(k)
        records.sent(k)  # a re-send: the first time counts
        if k != 2:
            records.answered(k)
    records.answered(9)  # beyond the run: not recorded
    records.write_chain_times(3)
    records.write_chain_times(3)  # once
    k, published, answered = read_chain_times(path)
    assert k.tolist() == [0, 1, 2, 3] and warnings == []
    assert answered[2] == -1 and (answered[[0, 1, 3]] >= published[[0, 1, 3]]).all()


def test_the_step_timing_needs_three_samples_and_a_file_not_written_is_a_warning(tmp_path: Path) -> None:
    warnings: list[str] = []
    records = BenchRecords(T, -1, str(tmp_path / "missing" / "steps.csv"), "", warnings.append)
    records.stepped(1)
    assert records.timing() == {}
    for k in (2, 3, 4):
        records.stepped(k)
    timing = records.complete(4)
    assert timing and records.timing_values
    assert len(warnings) == 1 and "step_times_file" in warnings[0]


def test_the_driver_modules_import_no_rclpy() -> None:
    """``hydro_sim.lockstep`` and ``hydro_sim.bench_records`` run where ROS is not installed."""
    code = "import sys, hydro_sim.lockstep, hydro_sim.bench_records; sys.exit('rclpy' in sys.modules)"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}  # where this process found them
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr or "importing the driver's protocol modules imported rclpy"
