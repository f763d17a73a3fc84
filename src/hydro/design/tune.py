"""``hydro tune``: a seeded search over a scheme's gains for the worst case over a stiffness range.

Also what it writes (gains.yaml, trials.csv, tune.json). Search space, objective and hard constraints are
:mod:`hydro.design.objective`.

Sampler: optuna TPE, seeded (``--seed``, default 0), trials one after another with the cases of a trial in
parallel; the thesis's gains are the first trial, so the result is never worse than them on the objective.
For direct adaptive the second trial is the law's integral corner
(:func:`~hydro.design.objective.seed_trials`): 150 TPE trials from the thesis's gains alone over its ten
gains never came near it (measured), and it is the one point of that space the physics names in advance.
Runs go through the batch engine's store, so the same command gives the same gains, and a second run of it
costs only the look-ups.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import optuna
import yaml
from tqdm import tqdm  # type: ignore[import-untyped]

from hydro.design import scenario_api
from hydro.design.batch import Row, make_case, run_batch
from hydro.design.grid import base_mapping, cell_overrides, map_cases
from hydro.design.objective import (
    VIOLATION_COST,
    Trial,
    TuneResult,
    TuneSpec,
    bounds,
    case_cost,
    check_stiffness,
    score,
    seed_trials,
    thesis_gains,
)


def evaluate(
    spec: TuneSpec, parameters: Mapping[str, Any], store: Path, workers: int, scheduler: str | None = None
) -> list[Row]:
    """Return the rows of the tuning cases run with gains ``parameters`` (through the store in ``store``)."""
    grid, _ = map_cases(spec.map_spec(parameters))
    return run_batch([c for _, c in grid], store, workers=workers, scheduler=scheduler, progress=False)


def tune(
    spec: TuneSpec, store: Path, *, workers: int = 2, scheduler: str | None = None, progress: bool = True
) -> TuneResult:
    """Run the seeded search of ``spec`` (thesis gains first), then check thesis and best gains."""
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


# ------------------------------------------------------------------------------------------------ output
def gains_document(result: TuneResult, command: str) -> str:
    """Return gains.yaml: a ROS 2 parameter file whose ``ros__parameters`` block is the tuned gains.

    That block is a scenario's ``modifier.parameters``.
    """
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
    """Write trials.csv (one row per trial: value, gains, worst case, broken constraints); return its path."""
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
    """Return tune.json's contents: the search, tuned and thesis gains with their scores, the cases."""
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
    """Write the gains to ``out``, trials.csv and tune.json to ``report_dir``; return their paths."""
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(gains_document(result, command), encoding="utf-8")
    report_dir.mkdir(parents=True, exist_ok=True)
    paths = {"gains": out, "trials": write_trials(result, report_dir / "trials.csv")}
    paths["summary"] = report_dir / "tune.json"
    paths["summary"].write_text(json.dumps(summary(result), indent=1) + "\n", encoding="utf-8")
    return paths


def traces(result: TuneResult) -> list[tuple[str, list[tuple[str, Any]]]]:
    """The tuning cases re-run with thesis and tuned gains, for the force-trace figure."""
    spec = result.spec
    base = base_mapping(spec.map_spec({}))
    out = []
    for start in spec.starts:
        for f_r in spec.force:
            for k_e in check_stiffness(spec.stiffness):
                runs = []
                for label, gains in (("thesis gains", result.thesis), ("tuned gains", result.best)):
                    case = make_case(base, cell_overrides(spec.map_spec(gains), k_e, f_r, start))
                    try:
                        scenario = scenario_api.scenario_from_mapping(case.mapping)
                        runs.append((label, scenario_api.run_scenario(scenario)))
                    except ValueError:
                        continue
                if runs:
                    out.append((f"k_e = {k_e:.0f} N/m, {start}, {f_r:g} N", runs))
    return out
