"""``hydro map``: the robustness map of a force scheme over plate stiffness × set-point × start.

The map is run through the batch engine and written out (map.json, map.csv, heat maps, report.md);
``--compare``: every scheme's map and the "which scheme for which job" chart. What a map covers (grid,
cells, the thesis's tested points) is :mod:`hydro.design.grid`.

Where the time goes (each report's "Timing" table, :mod:`hydro.design.phases`): the cases of every map
asked for at once are run as one batch, so the workers are never idle between two maps, and the figures
(five per map, ~0.6 s of CPU each) are drawn by the same worker processes, side by side, not one after
another in this process while the workers wait.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hydro.design import report
from hydro.design.batch import TIMING, Row, in_pool, pending, prepare, run_batch, write_csv
from hydro.design.figures import compare_figure, map_figure_jobs
from hydro.design.grid import MapResult, MapSpec, map_cases, stable_intervals
from hydro.design.phases import Phases, timed_call


def run_maps(
    specs: Sequence[MapSpec],
    store: Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    progress: bool = True,
    phases: Phases | None = None,
) -> list[MapResult]:
    """The maps of ``specs``, their cases run as one batch (results store in ``store``)."""
    phases = phases or Phases()
    with phases("cases: build, validate, key"):
        built = [map_cases(spec) for spec in specs]
        cases = [case for grid, thesis in built for _, case in (*grid, *thesis)]
        todo = pending(cases, store)
    if scheduler is None and todo:
        with phases("worker start: kernels loaded (or compiled) once, then forked"):
            prepare([case.mapping for case in todo], workers)
    ran: list[Row] = []
    name = specs[0].modifier if len(specs) == 1 else f"{len(specs)} maps"
    with phases(f"runs ({len(cases)} cases)") as phase:
        rows = run_batch(
            cases,
            store,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
            description=f"map {name}",
            on_row=ran.append,
        )
        phase.worker_cpu_s = sum(float(row[TIMING]["cpu_s"]) for row in ran)
        distinct = len({case.key for case in cases})
        phase.name = (
            f"runs: {len(ran)} cases run ({len(cases)} asked for, {distinct} distinct, "
            f"{distinct - len(todo)} already in the store)"
        )
    results = []
    for spec, (grid, thesis) in zip(specs, built, strict=True):
        mine, rows = rows[: len(grid) + len(thesis)], rows[len(grid) + len(thesis) :]
        cells = [{**cell, **row} for (cell, _), row in zip(grid, mine[: len(grid)], strict=True)]
        points = [
            {
                "k_e": p.k_e,
                "f_r": p.f_r,
                "start": p.start,
                "kind": p.kind,
                "figure": p.figure,
                "sensor_noise_n": p.noise,
                **row,
            }
            for (p, _), row in zip(thesis, mine[len(grid) :], strict=True)
        ]
        results.append(MapResult(spec, cells, points, phase.wall_s))
    return results


def run_map(
    spec: MapSpec,
    out: Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    store: Path | None = None,
    progress: bool = True,
    phases: Phases | None = None,
) -> MapResult:
    """Return the map of ``spec``, its cases run as one batch (results store in ``store``, else ``out``)."""
    (result,) = run_maps(
        [spec], store or out, workers=workers, scheduler=scheduler, progress=progress, phases=phases
    )
    return result


def write_tables(result: MapResult, out: Path) -> dict[str, Path]:
    """map.json and map.csv in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    spec = result.spec
    document = {
        "modifier": spec.modifier,
        "parameters": dict(spec.parameters),
        "sets": dict(spec.sets),
        "base": str(spec.base),
        "grid": {
            "stiffness_n_per_m": list(spec.stiffness),
            "force_n": list(spec.force),
            "start": list(spec.starts),
        },
        "cells": result.cells,
        "thesis_points": result.thesis,
        "stable_region": {
            start: {f"{f_r:g}": stable_intervals(result, f_r, start) for f_r in spec.force}
            for start in spec.starts
        },
        "wall_s": result.wall_s,
    }
    paths = {"json": out / "map.json"}
    paths["json"].write_text(json.dumps(document, indent=1) + "\n", encoding="utf-8")
    paths["csv"] = write_csv(result.cells + result.thesis, out / "map.csv")
    return paths


def draw(jobs: dict[Any, tuple[Any, tuple[Any, ...]]], workers: int, phases: Phases) -> dict[Any, Path]:
    """Every figure job (key → (figure function, arguments)), spread over the workers."""
    with phases(f"figures ({len(jobs)} PNGs)") as phase:
        drawn = in_pool(timed_call, list(jobs.values()), workers)
        phase.worker_cpu_s = sum(cpu for _, cpu in drawn) if workers > 1 and len(jobs) > 1 else 0.0
    return {key: path for key, (path, _) in zip(jobs, drawn, strict=True)}


def write_map(
    result: MapResult,
    out: Path,
    figures: bool = True,
    *,
    workers: int = 2,
    phases: Phases | None = None,
) -> dict[str, Path]:
    """map.json, map.csv, the heat maps and report.md in ``out``."""
    phases = phases or Phases()
    with phases("tables: map.json, map.csv"):
        paths = write_tables(result, out)
    if figures:
        paths.update(draw(map_figure_jobs(result, out / "figures"), workers, phases))
    paths["report"] = out / "report.md"
    with phases("report.md"):
        text = report.map_report(result, paths)
    paths["report"].write_text(text + report.timing_section(phases), encoding="utf-8")
    return paths


def run_compare(
    specs: Sequence[MapSpec],
    out: Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    figures: bool = True,
    progress: bool = True,
    phases: Phases | None = None,
) -> list[MapResult]:
    """Every scheme's map (each in ``out/<modifier>/``, one shared store in ``out``), and the chart."""
    phases = phases or Phases()
    results = run_maps(specs, out, workers=workers, scheduler=scheduler, progress=progress, phases=phases)
    paths: dict[str, dict[str, Path]] = {}
    with phases(f"tables: {len(results)} × map.json, map.csv"):
        for result in results:
            paths[result.spec.modifier] = write_tables(result, out / result.spec.modifier)
    chart = None
    if figures:
        jobs: dict[Any, tuple[Any, tuple[Any, ...]]] = {
            (result.spec.modifier, name): job
            for result in results
            for name, job in map_figure_jobs(result, out / result.spec.modifier / "figures").items()
        }
        jobs["compare"] = (compare_figure, (results, out / "compare.png"))
        drawn = draw(jobs, workers, phases)
        chart = drawn.pop("compare")
        for (modifier, name), path in drawn.items():
            paths[modifier][name] = path
    with phases(f"reports: {len(results) + 1} × report.md"):
        texts = {}
        for result in results:
            folder = out / result.spec.modifier
            paths[result.spec.modifier]["report"] = folder / "report.md"
            texts[folder / "report.md"] = report.map_report(result, paths[result.spec.modifier])
        texts[out / "report.md"] = report.compare_report(results, chart)
        for path, text in texts.items():
            path.write_text(text, encoding="utf-8")
    (out / "report.md").write_text(texts[out / "report.md"] + report.timing_section(phases), encoding="utf-8")
    return results
