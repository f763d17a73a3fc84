"""A scenario that cannot be loaded is refused with one line naming the file and the problem — no
traceback, exit status 2 — by every command that loads one; runs too long to hold are refused before
any set-point is built (docs/assumptions.md: limits of a run)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from hydro.base.clock import CONTROL_PERIOD
from hydro.base.paths import SCENARIOS
from hydro.cli import main
from hydro.scenario.spec import MAX_SAMPLES, load_scenario, scenario_from_mapping


def _benchmark() -> dict:  # type: ignore[type-arg]
    loaded: dict = yaml.safe_load((SCENARIOS / "benchmark.yaml").read_text(encoding="utf-8"))  # type: ignore[type-arg]
    return loaded


def _bad_files(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    """Each kind of unloadable file → (its path, what the one line must say)."""
    malformed = tmp_path / "malformed.yaml"
    malformed.write_text("name: benchmark\nduration: [20.0\nplate: {k_e: 1}\n", encoding="utf-8")
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"name: \xff\xfe\x00")
    folder = tmp_path / "folder.yaml"
    folder.mkdir()
    return {
        "missing": (tmp_path / "missing.yaml", "no such scenario file"),
        "directory": (folder, "is a directory"),
        "malformed": (malformed, "not valid YAML"),
        "not text": (binary, "not a text (UTF-8) file"),
    }


@pytest.mark.parametrize("kind", ["missing", "directory", "malformed", "not text"])
def test_an_unloadable_file_is_one_line_naming_the_file(tmp_path: Path, kind: str) -> None:
    path, problem = _bad_files(tmp_path)[kind]
    with pytest.raises(ValueError) as error:
        load_scenario(path)
    text = str(error.value)
    assert text.startswith(f"{path}: ") and problem in text and "\n" not in text


def test_malformed_yaml_says_where(tmp_path: Path) -> None:
    path, _ = _bad_files(tmp_path)["malformed"]
    with pytest.raises(ValueError, match=r"line 3, column 6"):
        load_scenario(path)


@pytest.mark.parametrize(
    "command",
    [
        ["run", "{path}", "--core"],
        ["run", "{path}", "--graph"],
        ["identify", "--scenario", "{path}"],
        ["bench", "force", "--scenario", "{path}", "--runs", "1"],
        ["bench", "graph", "--scenario", "{path}"],
    ],
    ids=lambda c: " ".join(c[:2]),
)
@pytest.mark.parametrize("kind", ["missing", "directory", "malformed", "not text"])
def test_every_command_that_loads_a_scenario_prints_one_line_and_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: list[str], kind: str
) -> None:
    path, problem = _bad_files(tmp_path)[kind]
    assert main([str(path) if part == "{path}" else part for part in command]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and "Traceback" not in captured.err
    assert captured.err.startswith(f"hydro: error: {path}: ") and problem in captured.err


def test_a_bad_value_names_the_file_and_the_key(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    raw = _benchmark()
    raw["plate"]["k_e"] = -5.0
    path = tmp_path / "negative.yaml"
    path.write_text(yaml.safe_dump(raw), encoding="utf-8")
    assert main(["run", str(path), "--core"]) == 2
    assert capsys.readouterr().err == f"hydro: error: {path}: plate.k_e must be >= 0, got -5.0\n"


@pytest.mark.parametrize("duration", [1e12, 1e9, (MAX_SAMPLES + 1) * CONTROL_PERIOD])
def test_a_run_longer_than_the_limit_is_refused_before_anything_is_built(duration: float) -> None:
    raw = _benchmark()
    raw["duration"] = duration
    with pytest.raises(ValueError, match=rf"duration must be > 0 and at most {MAX_SAMPLES} control periods"):
        scenario_from_mapping(raw)
    with pytest.raises(ValueError, match="at most"):
        load_scenario(SCENARIOS / "benchmark.yaml").with_(duration=duration)


def test_the_longest_run_allowed_is_accepted() -> None:
    raw = _benchmark()
    raw["duration"] = MAX_SAMPLES * CONTROL_PERIOD
    assert scenario_from_mapping(raw).n_steps == MAX_SAMPLES


def test_exponent_numbers_are_numbers_so_1e12_meets_the_limit_not_a_type_error(tmp_path: Path) -> None:
    text = (SCENARIOS / "benchmark.yaml").read_text(encoding="utf-8")
    path = tmp_path / "long.yaml"
    path.write_text(text.replace("duration: 20.0", "duration: 1e12"), encoding="utf-8")
    with pytest.raises(ValueError, match="duration must be > 0 and at most"):
        load_scenario(path)
    path.write_text(text.replace("k_e: 70000.0", "k_e: 7e4"), encoding="utf-8")
    assert load_scenario(path).plate.k_e == 70_000.0


@pytest.mark.parametrize("period", [1e-9, 0.5])
def test_control_periods_outside_the_range_are_refused(period: float) -> None:
    raw = _benchmark()
    raw["control_period"] = period
    raw["duration"] = 1.0
    with pytest.raises(ValueError, match=r"control_period must be in \[0.0001, 0.1\] s"):
        scenario_from_mapping(raw)


def test_a_period_that_is_not_a_whole_number_of_plant_steps_is_refused_when_wired() -> None:
    from hydro.scenario.wiring import resolve

    raw = _benchmark()
    raw["control_period"] = 0.0003  # 1.5 integrator steps of 0.2 ms
    raw["duration"] = 0.3
    with pytest.raises(
        ValueError, match="control_period must be a positive whole number of integrator steps"
    ):
        resolve(scenario_from_mapping(raw))


def test_a_run_that_ends_before_its_scheme_regulates_is_wired_with_a_warning() -> None:
    """20 s of the off-line identification (two 10 s steps) regulates nothing: said when it is wired; a
    run long enough, or a scheme that regulates from the first tick, is wired silently."""
    import warnings

    from hydro.scenario.wiring import ShortRunWarning, resolve

    raw = _benchmark()
    raw["modifier"] = {"name": "offline_identification", "parameters": {"phase_duration": 10.0}}
    raw["duration"] = 20.0
    with pytest.warns(ShortRunWarning, match="ends at 20 s, before offline_identification regulates"):
        resolve(scenario_from_mapping(raw))
    raw["duration"] = 20.5
    with warnings.catch_warnings():
        warnings.simplefilter("error", ShortRunWarning)
        resolve(scenario_from_mapping(raw))
        resolve(load_scenario(SCENARIOS / "benchmark.yaml"))


@pytest.mark.parametrize(
    "command",
    [
        ["bench", "force", "--runs", "0"],
        ["bench", "force", "--runs", "1000"],
        ["bench", "force", "--duration", "1e9"],
        ["bench", "force", "--duration", "-1"],
        ["bench", "impedance", "--seconds", "1e12"],
        ["bench", "impedance", "--repeat", "0"],
        ["bench", "closed-loop", "--duration", "1e12"],
        ["bench", "closed-loop", "--runs", "1000"],
        ["bench", "graph", "--runs", "1000"],
        ["bench", "graph", "--lockstep-seconds", "1e12"],
    ],
    ids=" ".join,
)
def test_benchmark_grids_are_bounded(command: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(command) == 2
    err = capsys.readouterr().err
    assert err.startswith("hydro: error: --") and err.count("\n") == 1


@pytest.mark.parametrize("study", ["impedance", "force"])
def test_a_study_whose_scenario_files_are_missing_says_which_one(
    study: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    import importlib

    module = importlib.import_module(f"hydro.studies.{study}")
    monkeypatch.setattr(module, "SCENARIOS", tmp_path / "nowhere")
    assert main(["study", study, "--out", str(tmp_path / "out"), "--quick", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"hydro: error: {tmp_path / 'nowhere'}/") and "no such scenario file" in err
    assert err.count("\n") == 1


def test_a_missing_plant_parameter_file_is_one_line_too(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    missing = tmp_path / "plant.yaml"
    assert main(["study", "position", "--out", str(tmp_path), "--params", str(missing)]) == 2
    assert capsys.readouterr().err == f"hydro: error: {missing}: no such plant parameter file\n"
