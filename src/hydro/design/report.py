"""report.md of a map, of the comparison of every scheme, and of a tuning run."""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hydro.design.grid import MapResult, stable_intervals
from hydro.design.objective import TuneResult, bounds, case_cost, score, seed_trials
from hydro.design.phases import Phases
from hydro.design.scenario_api import SCENARIOS
from hydro.design.verdict import VERDICTS
from hydro.modifiers.registry import parameter_entries

RULES: tuple[tuple[str, str], ...] = (
    ("infeasible", "the plant refuses the start (e.g. the shoulder cannot hold 3 cm into a stiff plate)"),
    ("diverged", "a signal non-finite, or the reference ends > 1 m from the tool (beyond the arm's stroke)"),
    (
        "lost contact",
        "after first contact (f > 1 N + 5a, a = noise amplitude), f ≤ 1 N + a at any later "
        "sample (the tool left the plate)",
    ),
    (
        "saturated",
        "> 50 % of the final window: a joint set-point clamped at a joint limit, or a valve at "
        "±3 V; or the force sensor at its range",
    ),
    ("no contact", "never touched the plate"),
    (
        "hunting",
        "hunting amplitude (half peak-to-peak over the final window, less noise) > max(2 % f_r, "
        "k_e·δ), δ = one joint-2 encoder count at the tool (0.028° × ≈ 1.29 m ≈ 0.63 mm)",
    ),
    ("offset", "steady and in contact, but the mean force over the final window misses f_r by > 2 %"),
    ("regulated", "in contact after first contact, mean force within 2 % of f_r, hunting within the band"),
)
VERDICT_RULES = "\n".join(
    [
        "Verdicts (first that applies; `src/hydro/design/verdict.py` gives the reasons):",
        "",
        "| verdict | rule |",
        "|---|---|",
        *(f"| {name} | {rule} |" for name, rule in RULES),
        "",
        "The stable region is the set of regulated cells.",
        "",
    ]
)


def fmt(value: Any, digits: int = 3) -> str:
    """Return ``value`` for a table: a float to ``digits`` significant digits, None as "—"."""
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def k_text(k_e: float) -> str:
    """Return a stiffness [N/m] as a whole number with spaces between thousands."""
    return f"{k_e:,.0f}".replace(",", " ")


def intervals_text(intervals: Sequence[tuple[float, float]]) -> str:
    """Return stiffness intervals as "lo–hi" ranges (one value when lo = hi), "none" when there are none."""
    if not intervals:
        return "none"
    return ", ".join(k_text(a) if a == b else f"{k_text(a)}–{k_text(b)}" for a, b in intervals)


def _relative(path: Path, folder: Path) -> str:
    return os.path.relpath(path, folder)


def base_text(path: Path) -> str:
    """A scenario path as the repository names it (``scenarios/…``) when it is one of its files."""
    try:
        return str(path.resolve().relative_to(SCENARIOS.parent))
    except ValueError:
        return str(path)


def parameters_text(parameters: Mapping[str, Any]) -> str:
    """Return the gains of a map as the report names them (none given: the thesis's defaults)."""
    if not parameters:
        return "the thesis's (defaults of `src/hydro/modifiers/modifiers.yaml`)"
    return ", ".join(f"{k} = {fmt(v, 4)}" for k, v in parameters.items()) + " (others: the defaults)"


def stable_region_lines(result: MapResult) -> list[str]:
    """Return the report's stable region: regulated cells, and a table of intervals per start × set-point."""
    spec = result.spec
    regulated = sum(1 for c in result.cells if c["verdict"] == "regulated")
    lines = [
        f"Regulated in {regulated} of {len(result.cells)} cells. Stiffness intervals (N/m) on the grid "
        "where the scheme regulates:",
        "",
        "| start | " + " | ".join(f"{f:g} N" for f in spec.force) + " |",
        "|---|" + "---|" * len(spec.force),
    ]
    for start in spec.starts:
        cells = [intervals_text(stable_intervals(result, f, start)) for f in spec.force]
        lines.append(f"| {start} | " + " | ".join(cells) + " |")
    return lines


def map_report(result: MapResult, paths: Mapping[str, Path]) -> str:
    """Return the report.md of one robustness map (``paths``: its files, the report's among them)."""
    spec = result.spec
    folder = paths["report"].parent
    counts = Counter(c["verdict"] for c in result.cells)
    lines = [
        f"# Robustness map: `{spec.modifier}`",
        "",
        f"Each cell: `{base_text(spec.base)}` (plant + NPI + "
        f"impedance filter + modifier, in process) with the plate stiffness, the set-point and the start "
        f"replaced; {spec.duration:g} s simulated (off-line identification 30 s). Gains: "
        f"{parameters_text(spec.parameters)}."
        + (
            f" Scenario overrides: {', '.join(f'{k} = {v}' for k, v in spec.sets.items())}."
            if spec.sets
            else ""
        ),
        "",
        f"Grid: {len(spec.stiffness)} stiffnesses "
        f"{k_text(spec.stiffness[0])}–{k_text(spec.stiffness[-1])} N/m "
        f"(log) × set-points {', '.join(f'{f:g}' for f in spec.force)} N × starts {', '.join(spec.starts)}: "
        f"{len(result.cells)} cells, plus {len(result.thesis)} thesis points; "
        f"wall time of the batch of runs it was part of {result.wall_s:.0f} s "
        "(cases already in the store are not rerun; `--compare` runs every scheme's cases as one batch).",
        "",
        "## Stable region",
        "",
        *stable_region_lines(result),
        "",
        "Verdict counts: " + ", ".join(f"{v} {counts[v]}" for v in VERDICTS if counts[v]) + ".",
        "",
    ]
    if result.thesis:
        lines += [
            "## The thesis's tested points",
            "",
            "| thesis | kind | k_e (N/m) | f_r (N) | start | verdict | steady-state error (N) | "
            "overshoot (N) | hunting (N) | why |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for p in result.thesis:
            m = p.get("metrics", {})
            lines.append(
                f"| {p['figure']} | {p['kind']} | {k_text(p['k_e'])} | {p['f_r']:g} | {p['start']} | "
                f"{p['verdict']} | {fmt(m.get('steady_state_error_n'))} | {fmt(m.get('overshoot_n'))} | "
                f"{fmt(m.get('hunting_amplitude_n'))} | {p['reason']} |"
            )
        lines += [
            "",
            "Experiments are run touching with ±10 N sensor noise (the thesis started 0.5–2 cm away, "
            "5.3.3; its sensor noise is the study's assumption).",
            "",
        ]
    figures = [(name, path) for name, path in paths.items() if path.suffix == ".png"]
    if figures:
        lines += ["## Figures", ""]
        lines += [f"- {name}: `{_relative(path, folder)}`" for name, path in figures]
        lines.append("")
    lines += [
        VERDICT_RULES,
        "Files: `map.json` (grid, every cell's row, thesis points, stable region), `map.csv` "
        "(one row per case).",
        "",
    ]
    return "\n".join(lines)


def compare_report(results: Sequence[MapResult], chart: Path | None) -> str:
    """Return the report.md of ``--compare``: every scheme's regulated intervals per start and set-point."""
    first = results[0].spec
    lines = [
        "# Which scheme for which job",
        "",
        f"Every scheme's map over {len(first.stiffness)} stiffnesses "
        f"{k_text(first.stiffness[0])}–{k_text(first.stiffness[-1])} N/m × set-points "
        f"{', '.join(f'{f:g}' for f in first.force)} N × starts {', '.join(first.starts)}; "
        "each scheme's own map and report in `<scheme>/`.",
        "",
    ]
    if chart is not None:
        lines += [f"![stable regions]({chart.name})", ""]
    lines += ["Regulated stiffness intervals (N/m) per start and set-point:", ""]
    for start in first.starts:
        lines += [
            f"### {start}",
            "",
            "| scheme | gains | " + " | ".join(f"{f:g} N" for f in first.force) + " | regulated cells |",
            "|---|---|" + "---|" * len(first.force) + "---|",
        ]
        for result in results:
            cells = [intervals_text(stable_intervals(result, f, start)) for f in first.force]
            count = sum(1 for c in result.cells if c["start"] == start and c["verdict"] == "regulated")
            total = sum(1 for c in result.cells if c["start"] == start)
            gains = "thesis" if not result.spec.parameters else "given"
            lines.append(
                f"| {result.spec.modifier} | {gains} | " + " | ".join(cells) + f" | {count}/{total} |"
            )
        lines.append("")
    lines += [
        f"Wall time of the runs (every scheme's cases in one batch): {max(r.wall_s for r in results):.0f} s.",
        "",
        VERDICT_RULES,
    ]
    return "\n".join(lines)


def timing_section(phases: Phases) -> str:
    """The "Timing" section of a report: wall and CPU time of each phase of the command so far."""
    return "\n".join(["", "## Timing", "", *phases.lines(), ""])


def tune_report(
    result: TuneResult, maps: Sequence[MapResult], paths: Mapping[str, Path], command: str
) -> str:
    """report.md of ``hydro tune``: tuned against thesis gains at the tuning cases and on the whole map."""
    spec = result.spec
    folder = paths["report"].parent
    best = result.best_trial
    thesis_value, thesis_broken = score(result.thesis_rows, spec)
    lines = [
        f"# Tuning `{spec.modifier}`",
        "",
        f"Command: `{command}` ({len(result.trials)} trials, seed {spec.seed}, {result.wall_s:.0f} s wall).",
        "",
        f"Tuning cases: k_e = {', '.join(k_text(k) for k in spec.stiffness)} N/m × start "
        f"{', '.join(spec.starts)} × f_r = {', '.join(f'{f:g}' for f in spec.force)} N, {spec.duration:g} s "
        "each (the map's cell: `scenarios/benchmark.yaml` with plate, set-point and start replaced).",
        "",
        "Objective (minimised, worst case over the tuning cases): "
        "J = w_t·t_s + w_o·overshoot% + w_h·hunting% "
        f"with w = {', '.join(f'{w:g}' for w in spec.weights)} (s/s, s/% of f_r, s/% of f_r); t_s = settling "
        "time into ±max(2 % f_r, one encoder count at the tool), not settled = duration + 100·|error|/f_r. "
        f"Hard constraints: no loss of contact after first contact, no divergence, no force above "
        f"{spec.force_limit:.0f} N after f first reached f_r; each broken case adds {1000:g}.",
        "",
        "| gain | unit | thesis | tuned | search bounds | bounds' reason |",
        "|---|---|---|---|---|---|",
    ]
    entries = parameter_entries(spec.modifier)
    for b in bounds(spec.modifier):
        scale = "log" if b.log else "linear"
        lines.append(
            f"| {b.name} | {entries[b.name]['unit']} | {fmt(result.thesis[b.name], 4)} | "
            f"{fmt(result.best[b.name], 4)} | [{fmt(b.low, 3)}, {fmt(b.high, 3)}] {scale} | {b.source} |"
        )
    for i, (why, _) in enumerate(seed_trials(spec.modifier), 1):
        lines += [
            "",
            f"Trial 0 is the thesis's gains; trial {i} is seeded: {why} (`seed_trials` in "
            "`src/hydro/design/objective.py` gives the reason).",
        ]
    lines += [
        "",
        f"Objective: tuned **{best.value:.3f}** (trial {best.number}), thesis gains **{thesis_value:.3f}**"
        + (f" — the thesis gains break: {'; '.join(thesis_broken)}" if thesis_broken else "")
        + ".",
        "",
        "| case | thesis: verdict | J | tuned: verdict | J | tuned: error (N) | overshoot (N) | "
        "hunting (N) | settling (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for t, r in zip(result.thesis_rows, result.best_rows, strict=True):
        m = r.get("metrics", {})
        lines.append(
            f"| {k_text(r['k_e_n_per_m'])} N/m, {r['start']}, {r['f_r_n']:g} N | {t['verdict']} | "
            f"{case_cost(t, spec.weights, spec.duration):.2f} | {r['verdict']} | "
            f"{case_cost(r, spec.weights, spec.duration):.2f} | {fmt(m.get('steady_state_error_n'))} | "
            f"{fmt(m.get('overshoot_n'))} | {fmt(m.get('hunting_amplitude_n'))} | "
            f"{fmt(r.get('settling_time_band_s'))} |"
        )
    lines.append("")
    if result.check_tuned:
        lines += [
            "Check after the search, on the range's ends and the thesis's simulation stiffnesses inside it:",
            "",
            "| case | thesis gains | tuned gains |",
            "|---|---|---|",
        ]
        for t, r in zip(result.check_thesis, result.check_tuned, strict=True):
            lines.append(
                f"| {k_text(r['k_e_n_per_m'])} N/m, {r['start']}, {r['f_r_n']:g} N | "
                f"{t['verdict']}: {t['reason']} | {r['verdict']}: {r['reason']} |"
            )
        lines.append("")
    if "traces" in paths:
        lines += [f"![force traces]({_relative(paths['traces'], folder)})", ""]
    if maps:
        lines += ["## Thesis against tuned gains on the whole map", ""]
        if "compare" in paths:
            lines += [f"![stable regions]({_relative(paths['compare'], folder)})", ""]
        for label, m in zip(("thesis gains", "tuned gains"), maps, strict=False):
            lines += [f"### {label}", "", *stable_region_lines(m), ""]
            lines.append(
                f"Maps: `{_relative(paths[label], folder)}/` (verdict figure "
                f"`{_relative(paths[label] / 'figures' / 'verdict.png', folder)}`)."
            )
            lines.append("")
    lines += [
        "Files: `gains.yaml` (a ROS 2 parameter file; the mapping under `ros__parameters` is a scenario's "
        "`modifier.parameters`), `trials.csv` (every trial), `tune.json` (summary).",
        "",
        VERDICT_RULES,
    ]
    return "\n".join(lines)
