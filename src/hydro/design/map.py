"""``hydro map``: the robustness map of a force scheme over plate stiffness × set-point × start, run through
the batch engine and written out (map.json, map.csv, heat maps, report.md); ``--compare``: every scheme's
map and the "which scheme for which job" chart. What a map covers (grid, cells, the thesis's tested points)
is :mod:`hydro.design.grid`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from pathlib import Path

from hydro.design import report
from hydro.design.batch import run_batch, write_csv
from hydro.design.figures import compare_figure, map_figures
from hydro.design.grid import MapResult, MapSpec, map_cases, stable_intervals


def run_map(
    spec: MapSpec,
    out: Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    store: Path | None = None,
    progress: bool = True,
) -> MapResult:
    grid, thesis = map_cases(spec)
    start = time.perf_counter()
    rows = run_batch(
        [c for _, c in grid] + [c for _, c in thesis],
        store or out,
        workers=workers,
        scheduler=scheduler,
        progress=progress,
        description=f"map {spec.modifier}",
    )
    wall = time.perf_counter() - start
    cells = [{**cell, **row} for (cell, _), row in zip(grid, rows[: len(grid)], strict=True)]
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
        for (p, _), row in zip(thesis, rows[len(grid) :], strict=True)
    ]
    return MapResult(spec, cells, points, wall)


def write_map(result: MapResult, out: Path, figures: bool = True) -> dict[str, Path]:
    """map.json, map.csv, the heat maps and report.md in ``out``."""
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
    if figures:
        paths.update(map_figures(result, out / "figures"))
    paths["report"] = out / "report.md"
    paths["report"].write_text(report.map_report(result, paths), encoding="utf-8")
    return paths


def run_compare(
    specs: Sequence[MapSpec],
    out: Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    figures: bool = True,
    progress: bool = True,
) -> list[MapResult]:
    """Every scheme's map (each in ``out/<modifier>/``, one shared store in ``out``), and the chart."""
    results = []
    for spec in specs:
        result = run_map(
            spec, out / spec.modifier, workers=workers, scheduler=scheduler, store=out, progress=progress
        )
        write_map(result, out / spec.modifier, figures=figures)
        results.append(result)
    chart = None
    if figures:
        chart = compare_figure(results, out / "compare.png")
    (out / "report.md").write_text(report.compare_report(results, chart), encoding="utf-8")
    return results
