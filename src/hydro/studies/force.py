"""``hydro study force``: the ch. 5 force-regulation study on the real closed loop.

Cases (each a variant of ``scenarios/benchmark.yaml``: plant + NPI + impedance filter + modifier):

- the grid: every modifier × k_e ∈ {7 000, 70 000, 140 000} N/m × start ∈ {touching, gap_7cm,
  penetrated_3cm}, f_r = 1000 N, the thesis's simulation gains (docs/assumptions.md);
- experiment-like: every modifier at 500 N on 10 000 / 42 000 N/m, touching, ±10 N sensor noise
  (positioner: the simulation gains as everywhere, so that only plate, set-point and noise change; the
  sweep ``positioner_gains_10k_noise`` compares the experiment gain set);
- the gain-sensitivity sweeps on the benchmark (70 000 N/m, touching): Figs 5.16–5.25 (indirect adaptive:
  initial estimates, γ1, γ2), 5.34–5.55 (direct adaptive: each gain ×/÷), 5.64–5.65 (integral gain).

``known_environment`` is given the true plate (it is the "known" case); the thesis's location values are
mirrored here (x positive into the plate, docs/conventions.md), so "10 cm away" is x_e − 0.10.

Outputs: ``metrics.json`` keyed ``{modifier: {stiffness: {start: metrics}}}`` (grid and experiment-like
runs; every entry carries ``f_r_n`` and ``sensor_noise_n``), ``sweeps.json`` keyed
``{sweep: {value: metrics}}``, ``report.md``, ``figures/`` and ``runs/`` (npz time series).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from hydro.modifiers.registry import MODIFIERS
from hydro.plant.params import load_params
from hydro.scenario.spec import ModifierSpec, Scenario, load_scenario
from hydro.studies.cases import SCENARIOS, Case, Key, Metrics, fmt, load_result, nest, run_cases
from hydro.studies.figures import overlay_figure

MODIFIER_NAMES: tuple[str, ...] = tuple(MODIFIERS)  #: every modifier, in the registry's (thesis's) order
STIFFNESSES: tuple[float, ...] = (7_000.0, 70_000.0, 140_000.0)
START_NAMES: tuple[str, ...] = ("touching", "gap_7cm", "penetrated_3cm")
EXPERIMENT_STIFFNESSES: tuple[float, ...] = (10_000.0, 42_000.0)
#: Steady-state error limit of the issue-5 target: 2 % of f_r.
TARGET_FRACTION = 0.02

#: Sweeps on the benchmark: name → (modifier, [(label, parameter overrides)]). Thesis figure numbers in the
#: labels; location values mirrored (x into the plate).
_BENCHMARK_PLATE = load_params(None)  # the thesis's benchmark plate: unimate.yaml's plate section
X_E, K_E = _BENCHMARK_PLATE.x_e, _BENCHMARK_PLATE.k_e
SWEEPS: dict[str, tuple[str, list[tuple[str, dict[str, Any]]]]] = {
    "indirect_initial_estimates": ("indirect_adaptive", [
        ("nominal", {}),
        ("k_e_hat_0 = 10 k_e (Fig 5.16)", {"k_e_hat_0": 10 * K_E}),
        ("k_e_hat_0 = 0.1 k_e (Fig 5.17)", {"k_e_hat_0": 0.1 * K_E}),
        ("x_e_hat_0 = x_e - 0.1 m, above (Fig 5.18)", {"x_e_hat_0": X_E - 0.10}),
        ("x_e_hat_0 = x_e + 0.1 m, beyond (Fig 5.19)", {"x_e_hat_0": X_E + 0.10}),
    ]),
    "indirect_gamma_1": ("indirect_adaptive", [
        ("gamma_1 = 2", {}),
        ("gamma_1 = 2 x 0.01 (Fig 5.20)", {"gamma_1": 0.02}),
        ("gamma_1 = 2 x 100 (Fig 5.21)", {"gamma_1": 200.0}),
    ]),
    "indirect_gamma_2": ("indirect_adaptive", [
        ("gamma_2 = 1", {}),
        ("gamma_2 = 0 (Fig 5.22)", {"gamma_2": 0.0}),
        ("gamma_2 = 0.025 (Fig 5.23)", {"gamma_2": 0.025}),
        ("gamma_2 = 40 (Fig 5.24)", {"gamma_2": 40.0}),
        ("gamma_2 = 100 (Fig 5.25)", {"gamma_2": 100.0}),
    ]),
    "direct_gains": ("direct_adaptive", [
        ("nominal", {}),
        ("omega_p x 1.2 (Fig 5.34)", {"omega_p": 1.2 * 5e-5}),
        ("omega_p x 0.8 (Fig 5.35)", {"omega_p": 0.8 * 5e-5}),
        ("omega_v x 10 (Fig 5.36)", {"omega_v": 10 * 1e-7}),
        ("omega_v x 0.1 (Fig 5.37)", {"omega_v": 0.1 * 1e-7}),
        ("g(0) 7 cm above (Fig 5.38)", {"g_0": -0.07}),
        ("g(0) 7 cm into (Fig 5.39)", {"g_0": 0.07}),
        ("k_p(0) = 0.002 (Fig 5.40)", {"k_p_0": 0.002}),
        ("k_p(0) = 0.004 (Fig 5.41)", {"k_p_0": 0.004}),
        ("k_v(0) x 1.2 (Fig 5.42)", {"k_v_0": 1.2 * 5.5e-5}),
        ("k_v(0) x 0.8 (Fig 5.43)", {"k_v_0": 0.8 * 5.5e-5}),
        ("alpha_1 x 10 (Fig 5.44)", {"alpha_1": 20.0}),
        ("alpha_1 x 0.1 (Fig 5.45)", {"alpha_1": 0.2}),
        ("alpha_2 x 1000 (Fig 5.46)", {"alpha_2": 1.0}),
        ("alpha_2 x 10000 (Fig 5.47)", {"alpha_2": 10.0}),
        ("beta_1 x 10 (Fig 5.48)", {"beta_1": 1e-4}),
        ("beta_1 x 0.1 (Fig 5.49)", {"beta_1": 1e-6}),
        ("beta_2 x 5 (Fig 5.50)", {"beta_2": 5e-5}),
        ("beta_2 / 5 (Fig 5.51)", {"beta_2": 2e-6}),
        ("lambda_1 x 10 (Fig 5.52)", {"lambda_1": 2e-5}),
        ("lambda_1 x 0.1 (Fig 5.53)", {"lambda_1": 2e-7}),
        ("lambda_2 x 10 (Fig 5.54)", {"lambda_2": 1.2e-7}),
        ("lambda_2 x 0.1 (Fig 5.55)", {"lambda_2": 1.2e-9}),
    ]),
    "positioner_gains_10k_noise": ("indirect_adaptive", [
        ("simulation gains, 500 N, 10 000 N/m, ±10 N", {}),
        ("experiment gains, 500 N, 10 000 N/m, ±10 N", {}),
    ]),
    "integral_gain": ("integral", [
        ("Gamma = 7e-5", {}),
        ("Gamma x 10 (Fig 5.64)", {"gamma": 7e-4}),
        ("Gamma x 0.1 (Fig 5.65)", {"gamma": 7e-6}),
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
                gains = label.split()[0]
                scenario = variant(base, modifier, 10_000.0, "touching", f_r=500.0, noise=10.0, gains=gains,
                                   quick=quick)  # fmt: skip
            else:
                scenario = variant(base, modifier, K_E, "touching", parameters=overrides, quick=quick)
            sweeps.append(Case((sweep, label), scenario, f"{modifier}: {label}", figure="none"))
    return grid, sweeps


def run_force_study(out: Path, quick: bool = False, workers: int = 2, figures: bool = True) -> dict[str, Any]:
    grid, sweeps = study_cases(quick)
    out.mkdir(parents=True, exist_ok=True)
    flat = run_cases(grid + sweeps, out, workers=workers, figures=figures)
    grid_metrics = nest({c.key: flat[c.key] for c in grid})
    sweep_metrics = nest({c.key: flat[c.key] for c in sweeps})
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
    (out / "report.md").write_text(report(grid, sweeps, flat, quick))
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
                    "with e = f_r − f = 1000 N before contact, k_p = β2·q·e alone is 5e-4 m/N, so "
                    "x_r = g + k_p·e leaps ≈ 0.5 m past the tool and keeps growing; the arm meets "
                    "the plate at its saturated speed (≈ 0.3 m/s) and the loop limit-cycles between "
                    "free flight and impacts (the thesis, Fig. 5.32, reports a stable contact)"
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
            "(5.70) multiplies the whole accumulated correction by α/(α + ẋ²) every tick "
            "(T = 2 ms), so while the tool moves the correction leaks at ≈ ẋ²/(α·T) per second "
            "and x_r stalls before the force reaches the set-point (with the true velocity "
            "instead of the encoder-derived one the 7 000 N/m touching case still misses by "
            "164 N, measured); the thesis shows this law on the benchmark only"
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
