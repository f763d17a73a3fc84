"""``hydro tune``: a seeded search over a scheme's gains for the worst case over a stiffness range.

Search space: the gains of the scheme that carry ``tune`` bounds in ``modifiers.yaml`` (log or linear, each
with its reason). Not searched, on purpose: initial estimates and initial conditions (``x_e_hat_0``,
``k_e_hat_0``, ``g_0``) — they describe where the arm and plate are, not how the loop reacts, and tuning them
to the tuning cases would fit the start rather than the scheme — and the environment of
``known_environment`` (no gains: it is the plate).

Cases of one trial: stiffnesses ``--stiffness LO:HI[:N]`` (N log-spaced points, default 4: both ends and two
inside) × ``--start`` × ``--force``; the rest is the map's cell (:mod:`hydro.design.map`).

Objective (minimised), per case with f_r its set-point:

    J = w_t·t_s + w_o·100·overshoot/f_r + w_h·100·hunting/f_r          [s]

t_s the settling time into the hunting band (``settling_time_band_s`` of :mod:`hydro.design.verdict`), or,
not settled, the run's duration plus 100·|steady-state error|/f_r seconds (any settled case ranks better);
overshoot and hunting (half peak-to-peak over the final window, less the noise amplitude) in % of f_r.
Default weights w = (1 s/s, 0.1 s/%, 0.2 s/%): 10 % overshoot costs as much as 1 s of settling, ±5 % hunting
as 1 s. A trial's value is the worst J over its cases. Hard constraints, each case: no loss of contact after
first contact, no divergence, a start the plant accepts, and no force above ``--force-limit`` (default the
driver's safety stop, ``hydro.safety.SafetyConfig.force_limit`` = 2500 N: above it the graph latches a
stop) after f first reached f_r (a penetrated start begins above the set-point by the plate, not by the
controller). A trial that breaks any scores 1000 per broken case plus its worst J, above every feasible one.

Sampler: optuna TPE, seeded (``--seed``, default 0), trials one after another with the cases of a trial in
parallel; the thesis's gains are the first trial, so the result is never worse than them on the objective.
For direct adaptive the second trial is the law's integral corner (:func:`seed_trials`): 150 TPE trials from
the thesis's gains alone over its ten gains never came near it (measured), and it is the one point of that
space the physics names in advance.
Runs go through the batch engine's store, so the same command gives the same gains, and a second run of it
costs only the look-ups.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydro.design.batch import Row, run_batch
from hydro.design.map import MapSpec, cell_overrides, default_spec, parse_grid, parse_starts

DEFAULT_WEIGHTS = (1.0, 0.1, 0.2)
VIOLATION_COST = 1000.0
DEFAULT_POINTS = 4


@dataclass(frozen=True)
class Bound:
    name: str
    low: float
    high: float
    log: bool
    source: str


def bounds(modifier: str) -> list[Bound]:
    """The searched gains of ``modifier`` with their bounds from ``modifiers.yaml``."""
    from hydro.modifiers.registry import _defaults_file, default_parameters

    default_parameters(modifier)  # refuses an unknown name with the list
    out = []
    for name, entry in _defaults_file().get(modifier, {}).items():
        tune = entry.get("tune")
        if tune:
            low, high = (float(v) for v in tune["bounds"])
            out.append(Bound(name, low, high, tune["scale"] == "log", str(tune["source"])))
    if not out:
        raise ValueError(
            f"--modifier {modifier}: the scheme has no gains to tune (no tune bounds in modifiers.yaml)"
        )
    return out


def force_limit_default() -> float:
    from hydro.safety import SafetyConfig

    return float(SafetyConfig().force_limit)


@dataclass(frozen=True)
class TuneSpec:
    modifier: str
    stiffness: tuple[float, ...]
    starts: tuple[str, ...]
    force: tuple[float, ...]
    trials: int = 40
    seed: int = 0
    weights: tuple[float, float, float] = DEFAULT_WEIGHTS
    force_limit: float = field(default_factory=force_limit_default)
    duration: float = 20.0
    sets: Mapping[str, Any] = field(default_factory=dict)

    def map_spec(self, parameters: Mapping[str, Any]) -> MapSpec:
        return MapSpec(
            self.modifier,
            self.stiffness,
            self.force,
            self.starts,
            dict(parameters),
            dict(self.sets),
            duration=self.duration,
            thesis=False,
        )


def parse_stiffness_range(text: str) -> tuple[float, ...]:
    """``LO:HI`` (4 log points) or ``LO:HI:N`` or a list."""
    if text.count(":") == 1:
        text = f"{text}:{DEFAULT_POINTS}"
    return tuple(parse_grid(text, "stiffness", log=True))


def make_spec(
    modifier: str,
    stiffness: str,
    starts: str = "touching",
    force: str = "1000",
    trials: int = 40,
    seed: int = 0,
    weights: Sequence[float] = DEFAULT_WEIGHTS,
    force_limit: float | None = None,
    duration: float = 20.0,
    sets: Sequence[tuple[str, Any]] = (),
) -> TuneSpec:
    bounds(modifier)
    if trials < 1:
        raise ValueError(f"--trials must be >= 1, got {trials}")
    if len(weights) != 3 or not all(math.isfinite(w) and w >= 0 for w in weights):
        raise ValueError(f"--weights takes three numbers >= 0 (settling, overshoot, hunting), got {weights}")
    limit = force_limit_default() if force_limit is None else float(force_limit)
    if not (math.isfinite(limit) and limit > 0):
        raise ValueError(f"--force-limit must be > 0 N, got {force_limit}")
    map_spec = default_spec(modifier, starts=starts, sets=sets, duration=duration)  # validates sets/duration
    forces = tuple(parse_grid(force, "force", log=False))
    if max(forces) >= limit:
        raise ValueError(f"--force-limit ({limit:g} N) must be above every set-point (max {max(forces):g} N)")
    return TuneSpec(
        modifier,
        parse_stiffness_range(stiffness),
        tuple(parse_starts(starts)),
        forces,
        trials,
        seed,
        (float(weights[0]), float(weights[1]), float(weights[2])),
        limit,
        duration,
        dict(map_spec.sets),
    )


# ------------------------------------------------------------------------------------------ objective
def violations(row: Row, force_limit: float) -> list[str]:
    """The hard constraints a case breaks."""
    broken = []
    if row["verdict"] in ("lost contact", "diverged", "infeasible"):
        broken.append(row["verdict"])
    peak = row.get("peak_after_setpoint_n")
    if peak is not None and peak > force_limit:
        broken.append(f"force {peak:.0f} N above the {force_limit:.0f} N limit")
    return broken


def case_cost(row: Row, weights: Sequence[float], duration: float) -> float:
    """J of one case (see the module docstring) [s]."""
    m = row.get("metrics", {})
    if not m:
        return duration + 100.0
    f_r = float(row["f_r_n"])
    settling = row.get("settling_time_band_s")
    if settling is None:
        settling = duration + 100.0 * abs(float(m["steady_state_error_n"])) / f_r
    noise = float(row.get("sensor_noise_n") or 0.0)
    hunting = max(0.0, float(m["hunting_amplitude_n"]) - noise)
    overshoot = max(0.0, float(m.get("overshoot_n") or 0.0))
    w_t, w_o, w_h = weights
    return float(w_t * settling + w_o * 100.0 * overshoot / f_r + w_h * 100.0 * hunting / f_r)


def score(rows: Sequence[Row], spec: TuneSpec) -> tuple[float, list[str]]:
    """(trial value, broken constraints) of a trial's rows."""
    costs = [case_cost(r, spec.weights, spec.duration) for r in rows]
    broken: list[str] = []
    for row in rows:
        broken += [
            f"k_e = {row['k_e_n_per_m']:.0f}, {row['start']}, {row['f_r_n']:g} N: {v}"
            for v in violations(row, spec.force_limit)
        ]
    n_broken = sum(1 for r in rows if violations(r, spec.force_limit))
    return VIOLATION_COST * n_broken + max(costs), broken


def evaluate(
    spec: TuneSpec, parameters: Mapping[str, Any], store: Path, workers: int, scheduler: str | None = None
) -> list[Row]:
    from hydro.design.map import map_cases

    grid, _ = map_cases(spec.map_spec(parameters))
    return run_batch([c for _, c in grid], store, workers=workers, scheduler=scheduler, progress=False)


# ------------------------------------------------------------------------------------------------ search
@dataclass
class Trial:
    number: int
    parameters: dict[str, float]
    value: float
    broken: list[str]
    worst: str


@dataclass
class TuneResult:
    spec: TuneSpec
    thesis: dict[str, float]
    best: dict[str, float]
    trials: list[Trial]
    thesis_rows: list[Row]
    best_rows: list[Row]
    wall_s: float
    check_thesis: list[Row] = field(default_factory=list)
    check_tuned: list[Row] = field(default_factory=list)

    @property
    def best_trial(self) -> Trial:
        return min(self.trials, key=lambda t: (t.value, t.number))


def seed_trials(modifier: str) -> list[tuple[str, dict[str, float]]]:
    """Trials enqueued after the thesis's gains, with the reason for each.

    Direct adaptive (5.61) contains the integral law (5.67): with the k_p and k_v adaptation off
    (k_p(0) = β1 = β2 = 0, k_v(0) = λ1 = λ2 = 0, ω_v = 0, α2 = 0) it is x_r = g(0) + α1·ω_p·∫e dt, the
    integral law with Γ = α1·ω_p. The seed is that corner inside the search bounds (each of those gains at
    its lower bound) with α1·ω_p = the thesis's integral gain Γ = 7e-5 (5.6.2, α1 kept at the thesis's 2);
    the search then explores from a scheme known to regulate as the integral law does.
    """
    if modifier != "direct_adaptive":
        return []
    from hydro.modifiers.registry import default_parameters

    space = {b.name: b for b in bounds(modifier)}
    seed = {name: b.low for name, b in space.items()}
    alpha_1 = float(default_parameters(modifier)["alpha_1"])
    seed["alpha_1"] = alpha_1
    seed["omega_p"] = float(default_parameters("integral")["gamma"]) / alpha_1
    return [
        (
            "integral corner of (5.61): k_p, k_v adaptation at their lower bounds, alpha_1 omega_p = the "
            "integral law's Gamma",
            seed,
        )
    ]


def thesis_gains(modifier: str) -> dict[str, float]:
    from hydro.modifiers.registry import default_parameters

    defaults = default_parameters(modifier)
    return {b.name: float(defaults[b.name]) for b in bounds(modifier)}


def tune(
    spec: TuneSpec, store: Path, *, workers: int = 2, scheduler: str | None = None, progress: bool = True
) -> TuneResult:
    import optuna
    from tqdm import tqdm  # type: ignore[import-untyped]

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    space = bounds(spec.modifier)
    sampler = optuna.samplers.TPESampler(
        seed=spec.seed,
        n_startup_trials=min(10, max(1, spec.trials // 4)),
        multivariate=True,
    )
    study = optuna.create_study(direction="minimize", sampler=sampler)
    thesis = thesis_gains(spec.modifier)
    study.enqueue_trial(thesis)
    for _, seed in seed_trials(spec.modifier):
        study.enqueue_trial(seed)
    trials: list[Trial] = []
    start = time.perf_counter()
    bar = tqdm(total=spec.trials, desc=f"tune {spec.modifier}", unit="trial", disable=not progress)
    for number in range(spec.trials):
        trial = study.ask()
        parameters = {b.name: float(trial.suggest_float(b.name, b.low, b.high, log=b.log)) for b in space}
        rows = evaluate(spec, parameters, store, workers, scheduler)
        value, broken = score(rows, spec)
        study.tell(trial, value)
        worst = max(rows, key=lambda r: case_cost(r, spec.weights, spec.duration))
        trials.append(
            Trial(
                number,
                parameters,
                value,
                broken,
                f"k_e = {worst['k_e_n_per_m']:.0f}, {worst['start']}, {worst['f_r_n']:g} N",
            )
        )
        bar.update(1)
        bar.set_postfix(best=f"{min(t.value for t in trials):.2f}")
    bar.close()
    best = min(trials, key=lambda t: (t.value, t.number)).parameters
    thesis_rows = evaluate(spec, thesis, store, workers, scheduler)
    best_rows = evaluate(spec, best, store, workers, scheduler)
    check = dataclasses.replace(spec, stiffness=check_stiffness(spec.stiffness))
    check_thesis = evaluate(check, thesis, store, workers, scheduler)
    check_tuned = evaluate(check, best, store, workers, scheduler)
    wall = time.perf_counter() - start
    return TuneResult(spec, thesis, best, trials, thesis_rows, best_rows, wall, check_thesis, check_tuned)


#: The thesis's simulation stiffnesses (ch. 5: Figs 5.10-5.13, 5.29-5.31, 5.59-5.61) [N/m].
THESIS_STIFFNESSES = (7_000.0, 70_000.0, 140_000.0)


def check_stiffness(stiffness: Sequence[float]) -> tuple[float, ...]:
    """Where tuned and thesis gains are checked after the search: the range's ends and the thesis's
    simulation stiffnesses inside it (the issue's acceptance: 7 000, 70 000 and 140 000 N/m)."""
    lo, hi = min(stiffness), max(stiffness)
    return tuple(sorted({lo, hi, *(k for k in THESIS_STIFFNESSES if lo <= k <= hi)}))


# ------------------------------------------------------------------------------------------------ output
def gains_document(result: TuneResult, command: str) -> str:
    """gains.yaml: a ROS 2 parameter file whose ``ros__parameters`` block is a scenario's
    ``modifier.parameters``."""
    import yaml

    spec = result.spec
    best = result.best_trial
    thesis_value, _ = score(result.thesis_rows, spec)
    header = [
        f"# Gains of {spec.modifier} from `{command}`",
        f"# Worst-case objective over k_e = {', '.join(f'{k:.0f}' for k in spec.stiffness)} N/m, start "
        f"{', '.join(spec.starts)}, f_r = {', '.join(f'{f:g}' for f in spec.force)} N:",
        f"#   tuned {best.value:.3f} (trial {best.number} of {len(result.trials)}, seed {spec.seed}); "
        f"thesis gains {thesis_value:.3f}"
        + (" (breaks a hard constraint)" if thesis_value >= VIOLATION_COST else ""),
        "# Units: those of src/hydro/modifiers/modifiers.yaml (SI). Use it as",
        "#  - a scenario's modifier.parameters: the mapping under ros__parameters (hydro map",
        "#    --params-file reads this file as it is);",
        f"#  - the modifier node's parameter file: modifier --ros-args -p modifier:={spec.modifier} "
        "--params-file gains.yaml",
    ]
    body = yaml.safe_dump(
        {"/**": {"ros__parameters": {k: float(v) for k, v in result.best.items()}}}, sort_keys=False
    )
    return "\n".join(header) + "\n" + body


def write_trials(result: TuneResult, path: Path) -> Path:
    import csv

    names = [b.name for b in bounds(result.spec.modifier)]
    with path.open("w", newline="", encoding="utf-8") as stream:
        writer = csv.writer(stream)
        writer.writerow(["trial", "value", *names, "worst_case", "broken"])
        for t in result.trials:
            writer.writerow(
                [
                    t.number,
                    repr(t.value),
                    *(repr(t.parameters[n]) for n in names),
                    t.worst,
                    "; ".join(t.broken),
                ]
            )
    return path


def _pairs(thesis: Sequence[Row], tuned: Sequence[Row]) -> list[dict[str, Any]]:
    """Case by case: the verdicts of thesis and tuned gains."""
    return [
        {
            "k_e": r["k_e_n_per_m"],
            "start": r["start"],
            "f_r": r["f_r_n"],
            "thesis": {"verdict": t["verdict"], "reason": t["reason"]},
            "tuned": {"verdict": r["verdict"], "reason": r["reason"]},
        }
        for t, r in zip(thesis, tuned, strict=True)
    ]


def summary(result: TuneResult) -> dict[str, Any]:
    spec = result.spec
    thesis_value, thesis_broken = score(result.thesis_rows, spec)
    best = result.best_trial
    return {
        "modifier": spec.modifier,
        "stiffness_n_per_m": list(spec.stiffness),
        "starts": list(spec.starts),
        "force_n": list(spec.force),
        "trials": len(result.trials),
        "seed": spec.seed,
        "weights": list(spec.weights),
        "force_limit_n": spec.force_limit,
        "tuned": {"parameters": result.best, "value": best.value, "broken": best.broken},
        "thesis": {"parameters": result.thesis, "value": thesis_value, "broken": thesis_broken},
        "wall_s": result.wall_s,
        "check": _pairs(result.check_thesis, result.check_tuned),
        "cases": _pairs(result.thesis_rows, result.best_rows),
    }


def save(result: TuneResult, out: Path, report_dir: Path, command: str) -> dict[str, Path]:
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(gains_document(result, command), encoding="utf-8")
    report_dir.mkdir(parents=True, exist_ok=True)
    paths = {"gains": out, "trials": write_trials(result, report_dir / "trials.csv")}
    paths["summary"] = report_dir / "tune.json"
    paths["summary"].write_text(json.dumps(summary(result), indent=1) + "\n", encoding="utf-8")
    return paths


def traces(result: TuneResult) -> list[tuple[str, list[tuple[str, Any]]]]:
    """The tuning cases re-run with thesis and tuned gains, for the force-trace figure."""
    from hydro.design import _scenario as api
    from hydro.design.batch import make_case
    from hydro.design.map import _base_mapping

    spec = result.spec
    base = _base_mapping(spec.map_spec({}))
    out = []
    for start in spec.starts:
        for f_r in spec.force:
            for k_e in check_stiffness(spec.stiffness):
                runs = []
                for label, gains in (("thesis gains", result.thesis), ("tuned gains", result.best)):
                    case = make_case(base, cell_overrides(spec.map_spec(gains), k_e, f_r, start))
                    try:
                        runs.append((label, api.run_scenario(api.scenario_from_mapping(case.mapping))))
                    except ValueError:
                        continue
                if runs:
                    out.append((f"k_e = {k_e:.0f} N/m, {start}, {f_r:g} N", runs))
    return out
