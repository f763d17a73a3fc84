"""The force study's thesis figures and the run figure are real PNGs drawn from real runs."""

from __future__ import annotations

from pathlib import Path

import pytest

from hydro.loops.build import run_scenario
from hydro.scenario.result import ScenarioResult
from hydro.studies import claims as thesis
from hydro.studies.figures import run_figure, thesis_figure
from hydro.studies.force import thesis_cases

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def runs() -> dict[str, ScenarioResult]:
    return {case.key[1]: run_scenario(case.scenario.with_(duration=1.0))
            for case in thesis_cases(["indirect", "known_a"])}  # fmt: skip


@pytest.mark.parametrize("thesis_axes", [False, True])
def test_a_thesis_figure_with_estimates_and_a_comparison_run(
    runs: dict[str, ScenarioResult], tmp_path: Path, thesis_axes: bool
) -> None:
    path = thesis_figure([("indirect", runs["indirect"]), ("known_a", runs["known_a"])], "Fig. 5.10",
                         tmp_path / "fig_5_10.png", thesis_axes)  # fmt: skip
    assert path.read_bytes()[:8] == PNG


def test_the_run_figure_is_a_png(runs: dict[str, ScenarioResult], tmp_path: Path) -> None:
    assert run_figure(runs["indirect"], "indirect", tmp_path / "run.png").read_bytes()[:8] == PNG


def test_every_thesis_figure_of_chapter_5_draws_its_own_case_first() -> None:
    specs = thesis.case_specs("5")
    for number, names in thesis.figure_cases("5").items():
        assert names and names[0] in specs, number
