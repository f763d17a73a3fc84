"""The commands print what they promise: ``hydro run --core --json`` and ``hydro identify --json``."""

from __future__ import annotations

import json
from pathlib import Path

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


def test_identify_with_a_scenario_uses_its_own_probe(capsys: pytest.CaptureFixture[str]) -> None:
    """``hydro identify --scenario``: the scenario's probe (5 cm past a start 2 cm above the soft plate,
    500 N), not the benchmark's 2 cm; the estimates are the scenario's own run's."""
    path = SCENARIOS / "experiment_offline_identification_10k.yaml"
    assert main(["identify", "--json", "--scenario", str(path)]) == 0
    printed = json.loads(capsys.readouterr().out)
    start = printed["xe_true_m"] - 0.02
    assert printed["x_ei_m"] == pytest.approx(start + 0.05, abs=1e-3)  # the start sits within a count
    assert abs(printed["ke_hat_n_per_m"] / printed["ke_true_n_per_m"] - 1.0) < 0.03


def test_period_runs_the_scenario_at_another_control_period_or_refuses_in_one_line(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """``hydro run … --period 0.005``: the metrics of the scenario at 5 ms; a period the scenario rules
    refuse is one line naming it."""
    import json

    from hydro.base.paths import SCENARIOS
    from hydro.cli import main
    from hydro.loops.build import run_scenario
    from hydro.scenario.spec import load_scenario

    path = SCENARIOS / "benchmark.yaml"
    assert main(["run", str(path), "--core", "--period", "0.005", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    expected = run_scenario(load_scenario(path).with_(control_period=0.005)).metrics()
    assert {k: got[k] for k in expected} == pytest.approx(dict(expected), nan_ok=True)
    for bad, says in (("0", "positive number"), ("1e-5", "control_period must be in")):
        assert main(["run", str(path), "--core", "--period", bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and says in err[0] and "Traceback" not in err[0], err


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["run", "{b}", "--core", "--out", "/proc/hydro-none/x.npz"], "/proc/hydro-none"),
        (["run", "{b}", "--core", "--plots", "/proc/hydro-none"], "/proc/hydro-none"),
        (["study", "position", "--out", "{tmp}", "--until", "-1", "--no-figures"], "--until"),
        (["run", "{b}", "--graph", "--driver", "external", "--driver-timeout", "nan"], "--driver-timeout"),
        (["graph", "params", "{b}", "--out", "{tmp}", "--encoder-resolution", "-1", "0", "nan"],
         "--encoder-resolution"),
    ],
)  # fmt: skip
def test_a_bad_path_or_option_is_one_line_naming_it(
    argv: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hydro.base.paths import SCENARIOS
    from hydro.cli import main

    args = [a.format(b=SCENARIOS / "benchmark.yaml", tmp=tmp_path) for a in argv]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("hydro: error:") and says in err[0], err
