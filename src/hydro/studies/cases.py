"""Running a set of scenario cases for a study: worker processes, time series, figures, a progress line.

A :class:`Case` is one scenario under a key path (``("integral", "70000", "touching")``); :func:`run_cases`
runs them on ``workers`` processes (the machine has 2 cores), writes ``runs/<key>.npz`` and
``figures/<key>.png`` under the output directory and returns ``{key: metrics}``. A case whose scenario
cannot start (e.g. the plant cannot hold the initial contact force) gets ``{"error": reason}``: it is
reported, never dropped.
"""

from __future__ import annotations

import multiprocessing
import re
import sys
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from tqdm import tqdm  # type: ignore[import-untyped]

from hydro.loops.build import run_scenario
from hydro.scenario.result import ScenarioResult
from hydro.scenario.spec import Scenario
from hydro.studies import figures as fig

Metrics = dict[str, Any]
Key = tuple[str, ...]


@dataclass(frozen=True)
class Case:
    """A study case: its key, scenario, title, figure kind and extra analysis."""

    key: Key
    scenario: Scenario
    title: str
    figure: str = "run"  #: "run" (stacked panels), "circle" (XZ path), "none"
    analysis: Callable[[ScenarioResult], Metrics] | None = None  #: extra metrics (module-level function)


#: what a part of a case key may hold: it names the case's files (runs/<name>.npz, figures/<name>.png)
SAFE_NAME = re.compile(r"[\w.+=-]+")


def case_name(key: Key) -> str:
    """Return the file name of a case: its key's parts joined by ``__``.

    Each part is a plain file-name word: no '/', no spaces, so that a label never becomes a folder.
    """
    for part in key:
        if not SAFE_NAME.fullmatch(part):
            raise ValueError(f"case key part {part!r} must be letters, digits, '_', '.', '+', '=' or '-'")
    return "__".join(key)


def _run_case(job: tuple[Case, Path, bool]) -> tuple[Key, Metrics, float]:
    case, out, figures = job
    start = time.perf_counter()
    try:
        result = run_scenario(case.scenario)
    except ValueError as error:
        return case.key, {"error": str(error)}, time.perf_counter() - start
    metrics: Metrics = dict(result.metrics())
    if case.analysis is not None:
        metrics.update(case.analysis(result))
    metrics["f_r_n"] = float(result.f_r[-1])
    metrics["sensor_noise_n"] = result.sensor_noise
    result.save_npz(out / "runs" / f"{case_name(case.key)}.npz")
    if figures and case.figure != "none":
        path = out / "figures" / f"{case_name(case.key)}.png"
        if case.figure == "circle":
            fig.circle_figure(result, case.title, path)
        else:
            fig.run_figure(result, case.title, path)
    return case.key, metrics, time.perf_counter() - start


#: A study's progress bar (tqdm, as the design tools'): done/total, the case that ended last, its time.
BAR_FORMAT = "[{bar:24}] {n_fmt}/{total_fmt} {desc} [{elapsed}]"


def progress_bar(total: int, unit: str, enabled: bool = True) -> tqdm:
    """A study's progress bar on stderr: :meth:`advance` it with what ended (:data:`BAR_FORMAT`)."""
    return tqdm(total=total, unit=unit, bar_format=BAR_FORMAT, disable=not enabled, file=sys.stderr)


def advance(bar: tqdm, label: str, seconds: float) -> None:
    """One more done: ``label`` ended after ``seconds``."""
    bar.set_description_str(f"{label[:60]} ({seconds:.1f} s)", refresh=False)
    bar.update(1)


def run_cases(
    cases: Iterable[Case], out: Path, workers: int = 2, figures: bool = True, progress: bool = True
) -> dict[Key, Metrics]:
    """Run every case (``workers`` processes; 1 = in this process) → ``{key: metrics}`` in case order."""
    jobs = [(case, out, figures) for case in cases]
    results: dict[Key, Metrics] = {}
    with progress_bar(len(jobs), "case", progress) as bar:
        if workers <= 1:
            outcomes: Iterable[tuple[Key, Metrics, float]] = map(_run_case, jobs)
            for key, metrics, seconds in outcomes:
                results[key] = metrics
                advance(bar, " × ".join(key), seconds)
        else:
            with multiprocessing.get_context("fork").Pool(workers) as pool:
                for key, metrics, seconds in pool.imap_unordered(_run_case, jobs):
                    results[key] = metrics
                    advance(bar, " × ".join(key), seconds)
    return {job[0].key: results[job[0].key] for job in jobs}


def nest(flat: Mapping[Key, Metrics]) -> dict[str, Any]:
    """``{("a", "b", "c"): m}`` → ``{"a": {"b": {"c": m}}}``."""
    tree: dict[str, Any] = {}
    for key, metrics in flat.items():
        node = tree
        for part in key[:-1]:
            node = node.setdefault(part, {})
        node[key[-1]] = metrics
    return tree


def load_result(out: Path, key: Key) -> ScenarioResult | None:
    """Return the saved run of case ``key`` in ``out``, or None if there is none."""
    path = out / "runs" / f"{case_name(key)}.npz"
    return ScenarioResult.load_npz(path) if path.is_file() else None


def fmt(value: Any, digits: int = 4) -> str:
    """A metric for a markdown table: 4 significant digits, '—' for None/missing."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)
