"""``hydro study position`` and ``hydro bench closed-loop`` end to end (tiny runs)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hydro.cli import main
from hydro.studies.position_metrics import METRICS


def test_study_writes_metrics_report_and_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "study"
    args = [
        "study",
        "position",
        "--out",
        str(out),
        "--laws",
        "p",
        "npi",
        "--inputs",
        "small_sine",
        "--until",
        "1.5",  # the small sine's first tracking window (1.25 s on) is what the metrics need
    ]
    assert main(args) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == {"p", "npi"}
    assert set(METRICS) <= set(metrics["npi"]["small_sine"])
    report = (out / "report.md").read_text()
    for name in METRICS:
        assert f"``{name}``" in report
    assert (out / "npi__small_sine.png").stat().st_size > 0
    assert (out / "summary.png").stat().st_size > 0
    assert (out / "runs" / "p__small_sine.npz").exists()
    assert "2/2 npi × small_sine" in capsys.readouterr().err  # the progress display


def test_unknown_law_is_refused_before_running(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["study", "position", "--out", str(tmp_path), "--laws", "pid"]) == 2
    assert "law must be one of" in capsys.readouterr().err


def test_bench_prints_the_real_time_factor(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["bench", "closed-loop", "--json", "--runs", "1", "--duration", "0.2"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["joints"] == 3
    assert result["real_time_factor"] > 0.0
