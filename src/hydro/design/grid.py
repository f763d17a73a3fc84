"""What a robustness map covers: its grid, its cells as cases, the thesis's tested points, and its result.

Each cell is the thesis benchmark (``scenarios/benchmark.yaml``: Unimate + NPI positioners + impedance filter
(2.4c/a) + the modifier, T = 2 ms, 20 s) with the plate stiffness, the 1000 N set-point and the start
replaced, and the scheme's parameters (defaults: the thesis's, ``modifiers.yaml``; ``--set``/
``--params-file`` override). Scheme rules, as in the ch. 5 study: ``known_environment`` is given the true
plate (it is the "known" case), ``offline_identification`` runs 30 s (two 10 s identification steps, then
10 s of regulation, Fig. 5.2).

Besides the grid, the thesis's own tested points of the scheme are run too and marked on the figures
(:data:`THESIS_POINTS`, with figure numbers): simulations at 1000 N on 7 000 / 70 000 / 140 000 N/m from
the three starts, experiments at 500 N on ≈ 10 000 / 42 000 N/m (run here touching, with ±10 N sensor
noise as in the study; the thesis started 0.5–2 cm away, 5.3.3), and plain PBIC's 150 N step on 7 200 N/m
(Fig. 4.54).

This module is the data of a map, below everything that runs, reports or draws one (:mod:`hydro.design.map`
runs it, :mod:`hydro.design.report` and :mod:`hydro.design.figures` read its :class:`MapResult`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from hydro.design import scenario_api
from hydro.design.batch import Case, load_base, make_case, with_overrides
from hydro.design.verdict import is_stable
from hydro.modifiers.registry import MODIFIERS

MODIFIER_NAMES: tuple[str, ...] = tuple(MODIFIERS)
#: Default grid: 12 stiffnesses log-spaced over 10³–10⁶ N/m (the issue), the thesis's three set-points
#: (150 N: Fig. 4.54; 500 N: the experiments; 1000 N: the ch. 5 simulations), the three starts of 5.3.2.
DEFAULT_STIFFNESS = "1e3:1e6:12"
DEFAULT_FORCE = "150,500,1000"
DEFAULT_STARTS = "touching,gap_7cm,penetrated_3cm"
DURATION_S = 20.0
#: Off-line identification: two 10 s identification steps (Fig. 5.2), then 10 s of regulation.
OFFLINE_DURATION_S = 30.0


@dataclass(frozen=True)
class ThesisPoint:
    """A point the thesis tested: stiffness, set-point, start, kind, its figure and the sensor noise."""

    k_e: float
    f_r: float
    start: str
    kind: str  #: "simulation" or "experiment"
    figure: str
    noise: float = 0.0


def _sim(figures: Mapping[tuple[float, str], str]) -> list[ThesisPoint]:
    return [ThesisPoint(k, 1000.0, start, "simulation", fig) for (k, start), fig in figures.items()]


def _exp(low: str, high: str) -> list[ThesisPoint]:
    return [
        ThesisPoint(10_000.0, 500.0, "touching", "experiment", low, 10.0),
        ThesisPoint(42_000.0, 500.0, "touching", "experiment", high, 10.0),
    ]


#: The thesis's tested points per scheme (khayyat-thesis ch. 4.3.2 and ch. 5; figure numbers).
THESIS_POINTS: dict[str, list[ThesisPoint]] = {
    "none": [
        ThesisPoint(7_200.0, 150.0, "touching", "simulation", "Fig. 4.54a"),
        ThesisPoint(7_200.0, 150.0, "touching", "experiment", "Fig. 4.54b", 10.0),
    ],
    "known_environment": [],
    "offline_identification": [
        ThesisPoint(70_000.0, 1000.0, "touching", "simulation", "Figs 5.2-5.4"),
        *_exp("Figs 5.5/5.6", "Figs 5.7/5.8"),
    ],
    "indirect_adaptive": [
        *_sim(
            {
                (70_000.0, "touching"): "Fig. 5.10",
                (7_000.0, "touching"): "Fig. 5.12",
                (140_000.0, "touching"): "Fig. 5.13",
                (70_000.0, "gap_7cm"): "Fig. 5.14",
                (70_000.0, "penetrated_3cm"): "Fig. 5.15",
            }
        ),
        *_exp("Fig. 5.26", "Fig. 5.27"),
    ],
    "direct_adaptive": [
        *_sim(
            {
                (70_000.0, "touching"): "Fig. 5.29",
                (7_000.0, "touching"): "Fig. 5.30",
                (140_000.0, "touching"): "Fig. 5.31",
                (70_000.0, "gap_7cm"): "Fig. 5.32",
                (70_000.0, "penetrated_3cm"): "Fig. 5.33",
            }
        ),
        *_exp("Fig. 5.56", "Fig. 5.57"),
    ],
    "integral": [
        *_sim(
            {
                (70_000.0, "touching"): "Fig. 5.59",
                (7_000.0, "touching"): "Fig. 5.60",
                (140_000.0, "touching"): "Fig. 5.61",
                (70_000.0, "gap_7cm"): "Fig. 5.62",
                (70_000.0, "penetrated_3cm"): "Fig. 5.63",
            }
        ),
        *_exp("Fig. 5.66", "Fig. 5.67"),
    ],
    "rate_varying_integral": [
        *_sim(
            {
                (70_000.0, "touching"): "Fig. 5.69",
                (70_000.0, "gap_7cm"): "Fig. 5.70",
                (70_000.0, "penetrated_3cm"): "Fig. 5.71",
            }
        ),
        *_exp("Fig. 5.73", "Fig. 5.74"),
    ],
}


# --------------------------------------------------------------------------------------------- parsing
def parse_grid(text: str, name: str, *, log: bool) -> list[float]:
    """``LO:HI:N`` (N points, log- or linearly spaced) or a comma list ``a,b,c`` → sorted values."""
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
            if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi and n >= 1):
                raise ValueError
            if n == 1:
                return [lo]
            spaced = np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
            return [float(v) for v in spaced]
        values = sorted(float(v) for v in text.split(","))
        if not values or not all(math.isfinite(v) and v > 0 for v in values):
            raise ValueError
        return values
    except ValueError:
        raise ValueError(
            f"--{name} takes LO:HI:N (0 < LO <= HI, N >= 1) or a list a,b,c of positive numbers, got {text!r}"
        ) from None


def parse_starts(text: str) -> list[str]:
    """Return the starts of a ``--start`` comma list; ValueError if empty or one is unknown."""
    starts = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in starts if s not in scenario_api.STARTS]
    if not starts or bad:
        raise ValueError(f"--start takes a comma list of {', '.join(scenario_api.STARTS)}, got {text!r}")
    return starts


def read_parameters(path: str | Path) -> dict[str, Any]:
    """Return the parameter block of a gains file or of a plain mapping.

    A gains file (``hydro tune`` output: a ROS 2 parameter file) or a plain mapping → the parameter block.
    """
    file = Path(path)
    try:
        raw = yaml.safe_load(file.read_text(encoding="utf-8"))
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"--params-file {str(file)!r}: cannot read it as YAML ({error})") from error
    if isinstance(raw, dict) and len(raw) == 1:
        (section,) = raw.values()
        if isinstance(section, dict) and set(section) == {"ros__parameters"}:
            raw = section["ros__parameters"]
    if not isinstance(raw, dict) or not all(isinstance(k, str) for k in raw):
        raise ValueError(f"--params-file {str(file)!r} must be a mapping of parameter names to values")
    return dict(raw)


# --------------------------------------------------------------------------------------------- cases
@dataclass(frozen=True)
class MapSpec:
    """What one map covers: scheme, parameters, grid, base scenario and its overrides."""

    modifier: str
    stiffness: tuple[float, ...]
    force: tuple[float, ...]
    starts: tuple[str, ...]
    parameters: Mapping[str, Any]
    sets: Mapping[str, Any]
    base: Path = scenario_api.BENCHMARK
    duration: float = DURATION_S
    thesis: bool = True

    def __post_init__(self) -> None:
        if self.modifier not in MODIFIERS:
            raise ValueError(f"--modifier must be one of {', '.join(MODIFIERS)}, got {self.modifier!r}")


def cell_overrides(
    spec: MapSpec, k_e: float, f_r: float, start: str, noise: float | None = None, x_e: float = 0.13
) -> dict[str, Any]:
    """The overrides of one cell (what the table shows)."""
    parameters = dict(spec.parameters)
    if spec.modifier == "known_environment":
        parameters = {"x_e": x_e, "k_e": k_e, **parameters}
    duration = OFFLINE_DURATION_S if spec.modifier == "offline_identification" else spec.duration
    overrides: dict[str, Any] = {
        "modifier": {"name": spec.modifier, "parameters": parameters},
        "plate.k_e": k_e,
        "task.force.value": f_r,
        "plant.start": start,
        "duration": duration,
    }
    if noise is not None:
        overrides["plant.sensor_noise"] = noise
    return overrides


def base_mapping(spec: MapSpec) -> dict[str, Any]:
    """The base scenario of ``spec`` with its ``--set`` overrides, as a mapping."""
    base = load_base(spec.base)
    return with_overrides(base, spec.sets)


def map_cases(spec: MapSpec) -> tuple[list[tuple[dict[str, Any], Case]], list[tuple[ThesisPoint, Case]]]:
    """(grid cells with their coordinates, thesis points) as cases."""
    base = base_mapping(spec)
    x_e = float(base.get("plate", {}).get("x_e", 0.13))
    grid = []
    for start in spec.starts:
        for f_r in spec.force:
            for k_e in spec.stiffness:
                cell = {"k_e": k_e, "f_r": f_r, "start": start}
                grid.append((cell, make_case(base, cell_overrides(spec, k_e, f_r, start, x_e=x_e))))
    thesis = []
    if spec.thesis:
        for point in THESIS_POINTS[spec.modifier]:
            if point.start in spec.starts:
                overrides = cell_overrides(spec, point.k_e, point.f_r, point.start, point.noise, x_e=x_e)
                thesis.append((point, make_case(base, overrides)))
    return grid, thesis


@dataclass
class MapResult:
    """A robustness map's outcome: its spec, every cell's row, the thesis's points and the wall time."""

    spec: MapSpec
    cells: list[dict[str, Any]]  #: k_e, f_r, start + the row
    thesis: list[dict[str, Any]]  #: the point + the row
    wall_s: float

    def cell(self, k_e: float, f_r: float, start: str) -> dict[str, Any]:
        """Return the cell at stiffness ``k_e``, set-point ``f_r`` and ``start``; KeyError if none."""
        for c in self.cells:
            if (c["k_e"], c["f_r"], c["start"]) == (k_e, f_r, start):
                return c
        raise KeyError((k_e, f_r, start))


def stable_intervals(result: MapResult, f_r: float, start: str) -> list[tuple[float, float]]:
    """Runs of consecutive grid stiffnesses whose verdict is regulated, as (lowest, highest) k_e."""
    intervals: list[tuple[float, float]] = []
    current: list[float] = []
    for k_e in result.spec.stiffness:
        if is_stable(result.cell(k_e, f_r, start)["verdict"]):
            current.append(k_e)
        elif current:
            intervals.append((current[0], current[-1]))
            current = []
    if current:
        intervals.append((current[0], current[-1]))
    return intervals


def default_spec(
    modifier: str,
    stiffness: str = DEFAULT_STIFFNESS,
    force: str = DEFAULT_FORCE,
    starts: str = DEFAULT_STARTS,
    parameters: Mapping[str, Any] | None = None,
    sets: Sequence[tuple[str, Any]] = (),
    base: Path | None = None,
    duration: float = DURATION_S,
) -> MapSpec:
    """A :class:`MapSpec` from command-line style arguments."""
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"--duration must be > 0 s, got {duration}")
    set_map = dict(sets)
    params = dict(parameters or {})
    for key in [k for k in set_map if k.startswith("modifier.parameters.")]:
        params[key.removeprefix("modifier.parameters.")] = set_map.pop(key)
    if any(k == "modifier" or k.startswith("modifier.") for k in set_map):
        raise ValueError(
            "--set: choose the scheme with --modifier and its gains with --set modifier.parameters.NAME=VALUE"
        )
    return MapSpec(
        modifier=modifier,
        stiffness=tuple(parse_grid(stiffness, "stiffness", log=True)),
        force=tuple(parse_grid(force, "force", log=False)),
        starts=tuple(parse_starts(starts)),
        parameters=params,
        sets=set_map,
        base=base or scenario_api.BENCHMARK,
        duration=duration,
    )
