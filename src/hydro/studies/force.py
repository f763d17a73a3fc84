"""``hydro study force``: the ch. 5 force-regulation study on the real closed loop.

Cases (each a variant of ``scenarios/benchmark.yaml``: plant + NPI + impedance filter + modifier):

- the grid: every modifier × k_e ∈ {7 000, 70 000, 140 000} N/m × start ∈ {touching, gap_7cm,
  penetrated_3cm}, f_r = 1000 N, the thesis's simulation gains (docs/assumptions.md);
- experiment-like: every modifier at 500 N on 10 000 / 42 000 N/m, touching, ±10 N sensor noise
  (positioner: the simulation gains as everywhere, so that only plate, set-point and noise change; the
  sweep ``positioner_gains_10k_noise`` compares the experiment gain set);
- the thesis's cases (``cases:`` of ``claims_ch5.yaml``, keyed ``("thesis", name)``): every run a ch. 5
  figure shows, Figs 5.2–5.72 with the gain-sensitivity sweeps among them (indirect adaptive: initial
  estimates, γ1, γ2; direct adaptive: each gain ×/÷; integral gain), measured against the chapter's claims.

``known_environment`` is given the true plate (it is the "known" case); the thesis's location values are
mirrored here (x positive into the plate, docs/conventions.md), so "10 cm away" is x_e − 0.10.

Outputs: ``metrics.json`` keyed ``{modifier: {stiffness: {start: metrics}}}`` (grid and experiment-like
runs; every entry carries ``f_r_n`` and ``sensor_noise_n``), ``sweeps.json`` keyed
``{sweep: {value: metrics}}`` (the thesis's cases under ``thesis``), ``claims.json`` (every ch. 5 claim,
measured), ``report.md`` (with the claims table), ``figures/`` (``fig_5_NN.png`` per thesis figure) and
``runs/`` (npz time series).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from hydro.base.paths import SCENARIOS
from hydro.modifiers.registry import MODIFIERS
from hydro.plant.params import load_params
from hydro.scenario.spec import ModifierSpec, Scenario, load_scenario
from hydro.studies import claims as thesis_claims
from hydro.studies.cases import Case, Key, Metrics, fmt, load_result, nest, run_cases
from hydro.studies.figures import overlay_figure, thesis_figure

MODIFIER_NAMES: tuple[str, ...] = tuple(MODIFIERS)  #: every modifier, in the registry's (thesis's) order
STIFFNESSES: tuple[float, ...] = (7_000.0, 70_000.0, 140_000.0)
START_NAMES: tuple[str, ...] = ("touching", "gap_7cm", "penetrated_3cm")
EXPERIMENT_STIFFNESSES: tuple[float, ...] = (10_000.0, 42_000.0)
#: Steady-state error limit of the issue-5 target: 2 % of f_r.
TARGET_FRACTION = 0.02

#: Sweeps: name → (modifier, [(label, parameter overrides)]); a label is a plain file-name word (it names the
#: case's files: hydro.studies.cases.case_name).
_BENCHMARK_PLATE = load_params(None)  # the thesis's benchmark plate: unimate.yaml's plate section
X_E, K_E = _BENCHMARK_PLATE.x_e, _BENCHMARK_PLATE.k_e
#: The gain-sensitivity variants of the thesis's figures are the cases of ``claims_ch5.yaml`` (one figure
#: each, ``figures/fig_5_NN.png``); this sweep compares the positioner's two gain sets (no thesis figure).
SWEEPS: dict[str, tuple[str, list[tuple[str, dict[str, Any]]]]] = {
    "positioner_gains_10k_noise": ("indirect_adaptive", [
        ("simulation_gains", {}),  # 500 N on 10 000 N/m, ±10 N sensor noise, touching
        ("experiment_gains", {}),
    ]),
}  # fmt: skip


GRID_COLUMNS: tuple[str, ...] = (
    "steady_state_error_n",
    "overshoot_n",
    "peak_force_n",
    "settling_time_s",
    "hunting_amplitude_n",
    "time_to_contact_s",
    "xe_hat_m",
    "ke_hat_n_per_m",
)


def stiffness_key(k_e: float) -> str:
    """Return plate stiffness ``k_e`` [N/m] as a case-key part: whole N/m."""
    return f"{k_e:.0f}"


def variant(
    base: Scenario,
    modifier: str,
    k_e: float,
    start: str,
    *,
    f_r: float = 1000.0,
    parameters: dict[str, Any] | None = None,
    quick: bool = False,
    noise: float = 0.0,
    gains: str = "simulation",
) -> Scenario:
    """The benchmark with another modifier, plate stiffness, start, set-point, noise and gain set."""
    params = dict(parameters or {})
    duration = 20.0
    if modifier == "known_environment":
        params = {"x_e": base.plate.x_e, "k_e": k_e, **params}
    if modifier == "offline_identification":
        duration = 30.0  # two 10 s identification steps (Fig. 5.2), then 10 s of regulation
        if quick:
            params = {"phase_duration": 3.0, "average_window": 2.0, **params}
    if quick:
        duration = 9.0 if modifier == "offline_identification" else 8.0
    return dataclasses.replace(
        base,
        name=f"{modifier}_{stiffness_key(k_e)}_{start}",
        duration=duration,
        plant=dataclasses.replace(base.plant, start=start, sensor_noise=noise),
        plate=dataclasses.replace(base.plate, k_e=k_e),
        controller=dataclasses.replace(base.controller, gains=gains),
        modifier=ModifierSpec(modifier, params),
        task=dataclasses.replace(base.task, force=dataclasses.replace(base.task.force, value=f_r)),
    ).with_()


def thesis_scenario(base: Scenario, spec: dict[str, Any], quick: bool = False) -> Scenario:
    """A case of ``claims_ch5.yaml`` (modifier, k_e, start, f_r, parameters, form) as a benchmark variant."""
    scenario = variant(
        base,
        str(spec["modifier"]),
        float(spec.get("k_e", K_E)),
        str(spec.get("start", "touching")),
        f_r=float(spec.get("f_r", 1000.0)),
        parameters=dict(spec.get("parameters", {})),
        quick=quick,
    )
    if "form" in spec:
        impedance = dataclasses.replace(scenario.impedance, form=str(spec["form"]))
        scenario = dataclasses.replace(scenario, impedance=impedance).with_()
    return scenario


def thesis_cases(names: list[str] | None = None, quick: bool = False) -> list[Case]:
    """The cases the ch. 5 claims are measured on (all, or those named), keyed ``("thesis", name)``."""
    base = load_scenario(SCENARIOS / "benchmark.yaml")
    specs = thesis_claims.case_specs("5")
    chosen = list(specs) if names is None else names
    return [
        Case(("thesis", name), thesis_scenario(base, specs[name], quick), name, figure="none")
        for name in chosen
    ]


def measure_thesis_cases(
    out: Path, workers: int = 2, names: list[str] | None = None, flat: dict[Key, Metrics] | None = None
) -> thesis_claims.Measurements:
    """Run the thesis cases (unless ``flat`` holds their metrics already) and read back their runs."""
    cases = thesis_cases(names)
    if flat is None:
        flat = run_cases(cases, out, workers=workers, figures=False)
    measured = thesis_claims.Measurements()
    for case in cases:
        result = load_result(out, case.key)
        if result is None:
            measured.add_error(case.key[1], str(flat.get(case.key, {}).get("error", "no run")))
        else:
            measured.add(case.key[1], result)
    return measured


def thesis_figures(out: Path, measured: thesis_claims.Measurements, thesis_axes: bool = False) -> list[Path]:
    """One figure per thesis figure of ch. 5 (``figures:`` of ``claims_ch5.yaml``), fig_5_NN.png."""
    written = []
    for number, names in thesis_claims.figure_cases("5").items():
        runs = [(name, measured.results[name]) for name in names if name in measured.results]
        if runs and runs[0][0] == names[0]:
            path = out / "figures" / f"fig_{number.replace('.', '_')}.png"
            title = f"thesis Fig. {number}: {names[0]}" + (
                f" (dashed: {', '.join(names[1:])})" if names[1:] else ""
            )
            written.append(thesis_figure(runs, title, path, thesis_axes))
    return written


def study_cases(quick: bool = False) -> tuple[list[Case], list[Case]]:
    """(grid and experiment-like cases, sweep cases)."""
    base = load_scenario(SCENARIOS / "benchmark.yaml")
    starts = ("touching",) if quick else START_NAMES
    grid = []
    for modifier in MODIFIER_NAMES:
        for k_e in STIFFNESSES:
            for start in starts:
                key = (modifier, stiffness_key(k_e), start)
                title = f"{modifier}, k_e = {k_e:.0f} N/m, {start}, f_r = 1000 N"
                grid.append(Case(key, variant(base, modifier, k_e, start, quick=quick), title))
        for k_e in EXPERIMENT_STIFFNESSES if not quick else EXPERIMENT_STIFFNESSES[:1]:
            key = (modifier, stiffness_key(k_e), "touching")
            title = f"{modifier}, k_e = {k_e:.0f} N/m, touching, 500 N, ±10 N noise"
            scenario = variant(base, modifier, k_e, "touching", f_r=500.0, quick=quick, noise=10.0)
            grid.append(Case(key, scenario, title))
    sweeps = []
    for sweep, (modifier, values) in SWEEPS.items():
        chosen = values if not quick else values[:2]
        for label, overrides in chosen:
            if sweep == "positioner_gains_10k_noise":
                gains = label.split("_")[0]
                scenario = variant(base, modifier, 10_000.0, "touching", f_r=500.0, noise=10.0, gains=gains,
                                   quick=quick)  # fmt: skip
            else:
                scenario = variant(base, modifier, K_E, "touching", parameters=overrides, quick=quick)
            sweeps.append(Case((sweep, label), scenario, f"{modifier}: {label}", figure="none"))
    return grid, sweeps


def run_force_study(
    out: Path, quick: bool = False, workers: int = 2, figures: bool = True, thesis_axes: bool = False
) -> dict[str, Any]:
    """Run the ch. 5 study into ``out`` (metrics, sweeps, claims, report, figures); return grid metrics."""
    grid, sweeps = study_cases(quick)
    thesis = thesis_cases(quick=quick)
    out.mkdir(parents=True, exist_ok=True)
    flat = run_cases(grid + sweeps + thesis, out, workers=workers, figures=figures)
    grid_metrics = nest({c.key: flat[c.key] for c in grid})
    sweep_metrics = nest({c.key: flat[c.key] for c in sweeps + thesis})
    measured = measure_thesis_cases(out, flat=flat)
    verdicts = thesis_claims.judge(thesis_claims.load_claims("5", "force"), measured)
    thesis_claims.write_claims_json(verdicts, out / "claims.json")
    (out / "metrics.json").write_text(json.dumps(grid_metrics, indent=2, sort_keys=False) + "\n")
    (out / "sweeps.json").write_text(json.dumps(sweep_metrics, indent=2, sort_keys=False) + "\n")
    if figures:
        for sweep, (modifier, _) in SWEEPS.items():
            runs = []
            for case in sweeps:
                if case.key[0] == sweep:
                    result = load_result(out, case.key)
                    if result is not None:
                        runs.append((case.key[1], result))
            if runs:
                path = out / "figures" / f"sweep__{sweep}.png"
                overlay_figure(runs, f"{sweep} ({modifier}, touching)", path, float(runs[0][1].f_r[-1]))
        thesis_figures(out, measured, thesis_axes)
    text = report(grid, sweeps + thesis, flat, quick)
    text += "\n" + "\n".join(thesis_claims.claims_section(verdicts, "Thesis claims of chapter 5"))
    (out / "report.md").write_text(text)
    return grid_metrics


def passes(metrics: Metrics) -> bool:
    """The issue-5 target: |steady-state error| (mean over the final window) < 2 % of f_r."""
    if "error" in metrics:
        return False
    return abs(float(metrics["steady_state_error_n"])) < TARGET_FRACTION * float(metrics["f_r_n"])


def steady(metrics: Metrics) -> bool:
    """No limit cycle beyond the band: hunting amplitude less the sensor-noise amplitude < 2 % of f_r."""
    if "error" in metrics:
        return False
    hunting = float(metrics["hunting_amplitude_n"]) - float(metrics["sensor_noise_n"])
    return hunting < TARGET_FRACTION * float(metrics["f_r_n"])


#: One joint-2 encoder count (0.028°) at the tool, d ≈ 1.29 m from the shoulder [m].
COUNT_AT_TOOL = 0.63e-3


def diagnosis(key: Key, metrics: Metrics) -> str:
    """Plain statement of why a case misses a target, from its measured metrics."""
    modifier, stiffness, start = key
    k_e = float(stiffness)
    if "error" in metrics:
        reason = f"cannot start: {metrics['error']}"
        if start == "penetrated_3cm":
            reason += (f" (3 cm into {k_e:.0f} N/m is {0.03 * k_e:.0f} N; the shoulder actuator cannot "
                       "hold that at rest with the supply pressure)")  # fmt: skip
        return reason
    f_r = float(metrics["f_r_n"])
    error = float(metrics["steady_state_error_n"])
    reasons = []
    if modifier == "none":
        reasons.append("plain PBIC has the (4.15) steady-state error K/(K + k_e)·f_r by design")
        if start == "gap_7cm":
            reasons.append("x_r is held 7 cm above the plate, so it never touches")
    if metrics.get("time_to_contact_s") is None:
        reasons.append("never touched the plate")
    if modifier == "offline_identification" and metrics.get("ke_hat_n_per_m") is None:
        reasons.append("identification failed: the probe x̂_ei = start + 2 cm does not reach the plate "
                       "from 7 cm away (the procedure assumes x̂_ei inside the environment)")  # fmt: skip
    hunting = float(metrics["hunting_amplitude_n"])
    if not steady(metrics):
        count = COUNT_AT_TOOL * k_e
        if hunting > 0.5 * f_r:
            reasons.append(f"the tool bounces on the plate (±{hunting:.0f} N, peaks of "
                           f"{float(metrics['peak_force_n']):.0f} N)")  # fmt: skip
            if modifier == "direct_adaptive":
                reasons.append(
                    "on the plate the e³ term k_p·e = β2·ω_p·e³ throws x_r back after each impact "
                    "(e = −1000 N moves it 0.5 m), so the loop limit-cycles between free flight and "
                    "impacts (docs/assumptions.md, \"Direct adaptive (5.61)\")"
                )
        elif count >= hunting / 3.0:
            reasons.append(
                f"limit cycle ±{hunting:.0f} N: one joint-2 encoder count (0.028° ≈ 0.63 mm at the tool) "
                f"is {count:.0f} N on this plate (thesis: hunting on stiff environments)"
            )
        else:
            reasons.append(
                f"oscillation ±{hunting:.0f} N, much larger than one encoder count ({count:.0f} N)"
            )
    missed = abs(error) >= TARGET_FRACTION * f_r
    slow = metrics.get("settling_time_s") is None and (steady(metrics) or missed)
    if slow and modifier in ("integral", "rate_varying_integral"):
        reasons.append("slow integral response: not settled within the run")
    if modifier == "rate_varying_integral" and missed:
        reasons.append(
            "Γ = 7e-4 is 10 × the plain integral's gain and the rate factor α/(α + ẋ²) barely "
            "slows it on the plate, so the law rings (Fig. 5.64's very oscillatory response); "
            "the thesis shows this law on the benchmark only"
        )
    if not reasons:
        reasons.append(f"mean force {metrics['final_force_n']:.1f} N, error {error:+.1f} N")
    return "; ".join(reasons)


def benchmark_estimates(flat: dict[Key, Metrics]) -> list[str]:
    """The benchmark's final estimates against the thesis's (its location coordinate points up)."""
    m = flat.get(("indirect_adaptive", "70000", "touching"), {})
    if "error" in m or m.get("xe_hat_m") is None:
        return []
    mirrored = 2.0 * X_E - float(m["xe_hat_m"])
    return [
        f"Benchmark (indirect adaptive, 70 000 N/m, touching): x̂_e = {m['xe_hat_m']:.4f} m, i.e. "
        f"{mirrored:.4f} m in the thesis's upward coordinate (thesis: 0.1446 m); k̂_e = "
        f"{m['ke_hat_n_per_m']:.0f} N/m (thesis: 34 956 N/m); "
        f"mean force error {m['steady_state_error_n']:+.2f} N."
    ]


def report(grid: list[Case], sweeps: list[Case], flat: dict[Key, Metrics], quick: bool) -> str:
    """Return the force study's report.md text, before its claims section."""
    lines = [
        "# Force-regulation study (thesis ch. 5) on the simulated Unimate",
        "",
        "Closed loop: plant (`hydro.plant`) + NPI joint positioners + impedance filter "
        "(4.1) + force-reference "
        "modifier, T = 2 ms. Command: `hydro study force --out DIR" + (" --quick`" if quick else "`") + ".",
        "Target impedance (2.4c) (a for direct adaptive/integral, b for none): M = 500 kg, K = 10 kN/m, "
        "C = 12 649 N s/m (ζ = 1 on K + 70 kN/m, eq. 5.15); modifier gains: the thesis's.",
        "",
        "## Metric definitions",
        "",
        "- `steady_state_error_n`: f_r − mean f over the last 10 % of the run (≥ 0.5 s); "
        "target |·| < 2 % f_r.",
        "- `overshoot_n`: largest excursion of f past f_r after first crossing it (from above for the "
        "penetrated start).",
        "- `peak_force_n`: max f. `settling_time_s`: from t = 0 until f stays within ±2 "
        "% of f_r (— = never).",
        "- `hunting_amplitude_n`: half peak-to-peak of f over the final window (limit "
        "cycle; includes noise).",
        "- `time_to_contact_s`: first f > 1 N (+ noise amplitude). `xe_hat_m`, "
        "`ke_hat_n_per_m`: final estimates.",
        "",
        "## Results (f_r = 1000 N; 10 000 / 42 000 N/m rows: 500 N, ±10 N noise)",
        "",
        "| modifier | k_e (N/m) | start | e_ss (N) | overshoot (N) | peak (N) | t_s (s) | hunting (N) | "
        "contact (s) | x̂_e (m) | k̂_e (N/m) | e_ss < 2 % | hunting < 2 % |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    failing = []
    for case in grid:
        m = flat[case.key]
        if "error" in m:
            lines.append(f"| {' | '.join(case.key)} | cannot start | | | | | | | | no | no |")
        else:
            cells = [m[k] for k in GRID_COLUMNS]
            row = " | ".join(fmt(v) for v in cells)
            lines.append(f"| {' | '.join(case.key)} | {row} | {fmt(passes(m))} | {fmt(steady(m))} |")
        if not (passes(m) and steady(m)):
            failing.append((case.key, m))
    lines += ["", "## Cases that miss the 2 % targets (mean error or hunting), and why (as measured)", ""]
    for key, m in failing:
        lines.append(f"- **{' / '.join(key)}**: {diagnosis(key, m)}.")
    if not failing:
        lines.append("None.")
    lines += [
        "",
        "Estimates: the indirect adaptive scheme regulates the force but its estimates (x̂_e, k̂_e) end away "
        "from the truth — expected (thesis 5.4.3): with a constant set-point the "
        "regressor is not persistently "
        "exciting, so only the combination k̂_e·(x − x̂_e) = f is identified, not each parameter.",
        "",
        *benchmark_estimates(flat),
        "",
        "## Gain-sensitivity sweeps (70 000 N/m, touching, 1000 N unless the case says otherwise; "
        "`sweeps.json`, `figures/sweep__*.png`)",
        "",
        "| sweep | case | e_ss (N) | overshoot (N) | peak (N) | t_s (s) | hunting (N) | "
        "x̂_e (m) | k̂_e (N/m) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for case in sweeps:
        m = flat[case.key]
        if "error" in m:
            lines.append(f"| {case.key[0]} | {case.key[1]} | {m['error']} | | | | | | |")
            continue
        cells = [m[k] for k in GRID_COLUMNS if k != "time_to_contact_s"]
        lines.append(f"| {case.key[0]} | {case.key[1]} | {' | '.join(fmt(v) for v in cells)} |")
    lines += ["", "Figures: `figures/<modifier>__<k_e>__<start>.png` (force & set-point, position, control "
              "voltage, estimates), `figures/sweep__<sweep>.png`.", ""]  # fmt: skip
    return "\n".join(lines)
