"""The commands print what they promise: ``hydro run --core --json`` and ``hydro identify --json``."""

from __future__ import annotations

import json

import pytest

from hydro.base.paths import SCENARIOS
from hydro.cli import main


def test_run_core_json_prints_the_metrics_and_the_simulated_duration(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["run", str(SCENARIOS / "regulation_step_preamplified.yaml"), "--core", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["duration_s"] == 8.0
    for key in ("steady_state_error_n", "overshoot_n", "peak_force_n", "settling_time_s",
                "hunting_amplitude_n", "time_to_contact_s", "xe_hat_m", "ke_hat_n_per_m"):  # fmt: skip
        assert key in printed


def test_identify_json_reports_the_benchmark_estimates_within_the_issue_targets(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["identify", "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert set(printed) >= {
        "f2_n",
        "f1_plus_f2_n",
        "xe_hat_m",
        "ke_hat_n_per_m",
        "xe_true_m",
        "ke_true_n_per_m",
    }
    assert abs(printed["xe_hat_m"] - printed["xe_true_m"]) < 1e-3
    assert abs(printed["ke_hat_n_per_m"] / printed["ke_true_n_per_m"] - 1.0) < 0.03
