"""``hydro map``: grids, the thesis's tested points, map.json / map.csv / heat-map PNGs / report.md, the
comparison chart, and one-line refusals of bad arguments."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from hydro.cli import main
from hydro.design import grid
from hydro.design import map as robustness
from hydro.design.batch import without_timing
from hydro.design.phases import Phases

PNG = b"\x89PNG\r\n\x1a\n"


def test_grids_parse_as_the_issue_writes_them() -> None:
    k = grid.parse_grid(grid.DEFAULT_STIFFNESS, "stiffness", log=True)
    assert len(k) == 12 and k[0] == pytest.approx(1e3) and k[-1] == pytest.approx(1e6)
    assert k[1] / k[0] == pytest.approx(k[-1] / k[-2])  # log-spaced
    assert grid.parse_grid("100:1000:3", "force", log=False) == [100.0, 550.0, 1000.0]
    assert grid.parse_grid(grid.DEFAULT_FORCE, "force", log=False) == [150.0, 500.0, 1000.0]
    for bad in ("1e3:1e6", "0:10:3", "1e6:1e3:4", "a,b", "5:6:0"):
        with pytest.raises(ValueError, match="--stiffness takes LO:HI:N"):
            grid.parse_grid(bad, "stiffness", log=True)
    with pytest.raises(ValueError, match="--start takes a comma list"):
        grid.parse_starts("touching,floating")


def test_the_thesis_points_are_the_thesis_s_stiffnesses_and_set_points() -> None:
    tested = {7_000.0, 7_200.0, 10_000.0, 42_000.0, 70_000.0, 140_000.0}
    for modifier, points in grid.THESIS_POINTS.items():
        assert modifier in grid.MODIFIER_NAMES
        for p in points:
            assert p.k_e in tested and p.f_r in (150.0, 500.0, 1000.0) and p.figure.startswith("Fig")
            assert (p.kind == "experiment") == (p.noise > 0)


@pytest.fixture(scope="module")
def small_map(tmp_path_factory: pytest.TempPathFactory) -> tuple[grid.MapResult, dict[str, Path]]:
    out = tmp_path_factory.mktemp("map")
    spec = grid.default_spec(
        "integral", stiffness="7e3:1.4e5:2", force="1000", starts="touching,gap_7cm", duration=3.0
    )
    result = robustness.run_map(spec, out, workers=2, progress=False)
    return result, robustness.write_map(result, out)


def test_a_map_writes_its_table_figures_and_report(
    small_map: tuple[grid.MapResult, dict[str, Path]],
) -> None:
    result, paths = small_map
    assert len(result.cells) == 4  # 2 stiffnesses x 1 set-point x 2 starts
    # the thesis's integral-scheme points from those starts: Figs 5.59-5.62 and the experiments 5.66/5.67
    assert sorted(p["figure"] for p in result.thesis) == [
        "Fig. 5.59",
        "Fig. 5.60",
        "Fig. 5.61",
        "Fig. 5.62",
        "Fig. 5.66",
        "Fig. 5.67",
    ]
    document = json.loads(paths["json"].read_text())
    assert document["grid"]["stiffness_n_per_m"] == pytest.approx([7000.0, 140000.0])
    assert len(document["cells"]) == 4 and set(document["stable_region"]) == {"touching", "gap_7cm"}
    with paths["csv"].open() as stream:
        rows = list(csv.DictReader(stream))
    assert len(rows) == 4 + 6 and {"verdict", "steady_state_error_n", "hunting_band_n"} <= set(rows[0])
    for name in ("verdict", "steady_state_error", "overshoot", "settling_time", "hunting"):
        data = paths[name].read_bytes()
        assert data.startswith(PNG) and len(data) > 10_000, name
    report = paths["report"].read_text()
    assert "## Stable region" in report and "Fig. 5.62" in report and "| hunting |" in report


def test_the_store_makes_a_second_map_free(
    small_map: tuple[grid.MapResult, dict[str, Path]], tmp_path: Path
) -> None:
    result, paths = small_map
    store = paths["json"].parent / "results.jsonl"
    stored = store.read_bytes()
    phases = Phases()
    again = robustness.run_map(result.spec, paths["json"].parent, workers=2, progress=False, phases=phases)
    assert [c["key"] for c in again.cells] == [c["key"] for c in result.cells]
    assert store.read_bytes() == stored  # nothing ran: only the store was read
    assert [p.name for p in phases.phases][-1].startswith("runs: 0 cases run")


def test_compare_draws_every_given_scheme(tmp_path: Path) -> None:
    specs = [
        grid.default_spec(m, stiffness="70000:70000:1", force="1000", starts="touching", duration=2.0)
        for m in ("integral", "direct_adaptive")
    ]
    results = robustness.run_compare(specs, tmp_path, workers=2, progress=False)
    assert (tmp_path / "compare.png").read_bytes().startswith(PNG)
    report = (tmp_path / "report.md").read_text()
    assert "| integral | thesis |" in report and "| direct_adaptive | thesis |" in report
    assert (tmp_path / "integral" / "map.json").is_file() and len(results) == 2
    assert "## Timing" in report and "| figures (11 PNGs) |" in report
    # every scheme's cases ran as one batch: each map holds the rows a map of its own computes
    for result in results:
        alone = robustness.run_map(result.spec, tmp_path / "alone", workers=1, progress=False)
        assert without_timing(alone.cells) == without_timing(result.cells)
        assert without_timing(alone.thesis) == without_timing(result.thesis)


def test_bad_arguments_are_one_line_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    cases = [
        (
            ["map", "--modifier", "integral", "--stiffness", "1:x", "--out", str(tmp_path)],
            "--stiffness takes",
        ),
        (["map", "--out", str(tmp_path)], "--modifier NAME is required"),
        (["map", "--modifier", "bogus", "--out", str(tmp_path)], "--modifier must be one of"),
        (["map", "--modifier", "integral", "--set", "plate.k_e", "--out", str(tmp_path)], "KEY=VALUE"),
        (
            ["map", "--modifier", "integral", "--set", "modifier.name=none", "--out", str(tmp_path)],
            "--modifier",
        ),
        (
            [
                "map",
                "--modifier",
                "integral",
                "--params-file",
                str(tmp_path / "none.yaml"),
                "--out",
                str(tmp_path),
            ],
            "cannot read",
        ),
        (
            ["tune", "--modifier", "none", "--stiffness", "7000:140000", "--out", str(tmp_path / "g.yaml")],
            "no gains to tune",
        ),
        (
            [
                "tune",
                "--modifier",
                "integral",
                "--stiffness",
                "7000:140000",
                "--force-limit",
                "900",
                "--out",
                str(tmp_path / "g.yaml"),
            ],
            "must be above every set-point",
        ),
    ]
    for argv, message in cases:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip()
        assert err.startswith("hydro: error: ") and message in err and "\n" not in err, (argv, err)


def test_hydro_map_from_the_command_line_prints_the_stable_region(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [
        "map",
        "--modifier",
        "integral",
        "--stiffness",
        "70000:70000:1",
        "--force",
        "1000",
        "--start",
        "touching",
        "--duration",
        "2",
        "--set",
        "plant.sensor_noise=0",
        "--out",
        str(tmp_path),
        "--workers",
        "1",
        "--no-figures",
        "--no-progress",
    ]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "touching" in out and "regulated on" in out and (tmp_path / "map.json").is_file()
    document = json.loads((tmp_path / "map.json").read_text())
    assert document["sets"] == {"plant.sensor_noise": 0}
