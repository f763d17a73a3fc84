"""``hydro study impedance``: the ch. 4.3 tests of position-based impedance control on the real loop.

Cases, each a scenario file under ``scenarios/`` (or a stated variant of one):

- ``free_space_step`` (4.3.1, Fig. 4.52): apparent overshoot and damped period of the tool against the
  target's (M = 125 kg, ζ = 0.3, K = 500 N/m); target: within 10 %;
- ``regulation_step`` / ``regulation_step_preamplified`` (Fig. 4.54): steady force against (4.15),
  k_e/(K + k_e)·f_ref;
- ``tracking_sine`` / ``tracking_sine_plain`` (Fig. 4.55; the second without pre-amplification): gain and
  phase of f/f_r at 0.1 Hz against (4.14) with the perfect-positioner assumption;
- ``interrupted_circle`` (4.3.3, Fig. 4.56): peak force, tracking error off the plate.
"""

from __future__ import annotations

import cmath
import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from hydro.base.paths import SCENARIOS
from hydro.impedance.filter import ImpedanceFilter
from hydro.impedance.target import TargetImpedance
from hydro.impedance.targets import study_target
from hydro.scenario.result import ScenarioResult
from hydro.scenario.spec import ModifierSpec, Scenario, load_scenario
from hydro.studies import claims as thesis_claims
from hydro.studies.cases import Case, Metrics, fmt, load_result, run_cases
from hydro.studies.figures import free_space_figure, run_figure

TOLERANCE = 0.10  #: issue 5: apparent overshoot and period within 10 % of the target's


def second_order_step(zeta: float, omega_n: float) -> tuple[float, float]:
    """(fractional overshoot, damped period [s]) of an under-damped second-order step response."""
    root = math.sqrt(1.0 - zeta * zeta)
    return math.exp(-zeta * math.pi / root), 2.0 * math.pi / (omega_n * root)


def step_shape(t: np.ndarray, y: np.ndarray, final: float, start: float) -> tuple[float, float | None]:
    """(fractional overshoot, period) of a decaying under-damped step response y(t) after ``start``.

    The period is twice the time from the first peak (the global maximum) to the first trough (the
    minimum after it). Extremes rather than crossings of the final value, because the real arm carries
    a fast ripple (≈ 1 mm at the joint-3 hydraulic mode while moving) that crosses the final value many
    times near each crossing, while it moves a peak's time by a few ms only.
    """
    after = t >= start
    times, values = t[after], y[after]
    peak = int(np.argmax(values))
    overshoot = float(values[peak]) / final - 1.0
    if peak >= values.size - 2:
        return overshoot, None
    trough = peak + int(np.argmin(values[peak:]))
    if trough >= values.size - 1:
        return overshoot, None
    return overshoot, float(2.0 * (times[trough] - times[peak]))


def target_response(result: ScenarioResult, zeta: float | None = None) -> np.ndarray:
    """Return the free-space target impedance's own response to the run's force set-point.

    The response with a perfect positioner, f = 0: the displacement along the force axis from rest, one
    value per sample (x − x0, m).
    """
    target = study_target("free_space")
    if zeta is not None:
        target = TargetImpedance.from_zeta(target.form, target.M, zeta, target.K)
    impedance_filter = ImpedanceFilter(target, float(result.t[1] - result.t[0]))
    impedance_filter.reset(np.zeros(3))
    out = np.zeros(result.t.size)
    x_r = np.zeros(3)
    for k in range(result.t.size - 1):
        x_d, _, _ = impedance_filter.step(x_r, np.array([0.0, 0.0, float(result.f_ref[k])]))
        out[k + 1] = x_d[2]
    return out


def free_space_analysis(result: ScenarioResult, zeta: float | None = None) -> Metrics:
    """Return the apparent impedance against the target's (ζ of ``free_space``, or ``zeta``).

    Overshoot and period for an under-damped target, and for every ζ the RMS difference of the tool's
    displacement from the target's own response, as a fraction of the final displacement.
    """
    target = study_target("free_space")
    m, k = float(target.M[2]), float(target.K[2])
    zeta = float(target.zeta[2]) if zeta is None else zeta
    step = float(result.f_r[-1] - result.f_r[0])
    start = float(result.settle_from)
    final = step / k
    response = target_response(result, zeta)
    after = result.t >= start
    rms = float(np.sqrt(np.mean(((result.x - result.x[0]) - response)[after] ** 2))) / abs(final)
    if zeta >= 1.0:
        return {
            "target_zeta": zeta,
            "response_rms_error": rms,
            "response_within_10_percent": rms <= TOLERANCE,
            "final_displacement_m": float(np.mean((result.x - result.x[0])[result.t >= result.t[-1] - 1.0])),
            "target_displacement_m": final,
        }
    os_target, period_target = second_order_step(zeta, math.sqrt(k / m))
    step = float(result.f_r[-1] - result.f_r[0])
    start = float(result.settle_from)
    final = step / k
    os_tool, period_tool = step_shape(result.t, result.x - result.x[0], final, start)
    os_filter, period_filter = step_shape(result.t, result.x_d - result.x_d[0], final, start)
    os_error = abs(os_tool - os_target) / os_target
    period_error = None if period_tool is None else abs(period_tool - period_target) / period_target
    return {
        "target_overshoot": os_target,
        "target_period_s": period_target,
        "apparent_overshoot": os_tool,
        "apparent_period_s": period_tool,
        "filter_overshoot": os_filter,
        "filter_period_s": period_filter,
        "overshoot_error": os_error,
        "period_error": period_error,
        "within_10_percent": bool(
            os_error <= TOLERANCE and period_error is not None and period_error <= TOLERANCE
        ),
        "final_displacement_m": float(np.mean((result.x - result.x[0])[result.t >= result.t[-1] - 1.0])),
        "target_displacement_m": final,
        "target_zeta": zeta,
        "response_rms_error": rms,
        "response_within_10_percent": rms <= TOLERANCE,
    }


def free_space_analysis_zeta_1(result: ScenarioResult) -> Metrics:
    """Return :func:`free_space_analysis` against a critically damped target (ζ = 1)."""
    return free_space_analysis(result, 1.0)


def free_space_analysis_zeta_2(result: ScenarioResult) -> Metrics:
    """Return :func:`free_space_analysis` against an over-damped target (ζ = 2)."""
    return free_space_analysis(result, 2.0)


def _filter_gain(result: ScenarioResult) -> float:
    return float(result.f_ref[-1] / result.f_r[-1]) if result.f_r[-1] != 0 else 1.0


def regulation_analysis(result: ScenarioResult) -> Metrics:
    """Return a regulation step's final force against the prediction of (4.15), and the pre-amplification."""
    k = float(study_target("force_tracking").K[2])
    predicted = result.k_e / (k + result.k_e) * float(result.f_ref[-1])
    final = float(np.mean(result.f[result.t >= result.t[-1] - 1.0]))
    return {
        "predicted_force_4_15_n": predicted,
        "final_force_1s_n": final,
        "pre_amplification": _filter_gain(result),
        "error_vs_4_15": (final - predicted) / predicted,
    }


def tracking_analysis(result: ScenarioResult) -> Metrics:
    """Least-squares sine fit of f and f_r over the last two periods; (4.14) with m_e = c_e = 0."""
    target = study_target("force_tracking")
    m, c, k = float(target.M[2]), float(target.C[2]), float(target.K[2])
    frequency = 0.1
    window = result.t >= result.t[-1] - 2.0 / frequency
    t = result.t[window]
    basis = np.column_stack([np.sin(2 * np.pi * frequency * t), np.cos(2 * np.pi * frequency * t),
                             np.ones_like(t)])  # fmt: skip
    (a_f, b_f, mean_f), *_ = np.linalg.lstsq(basis, result.f[window], rcond=None)
    (a_r, b_r, mean_r), *_ = np.linalg.lstsq(basis, result.f_r[window], rcond=None)
    ratio = complex(a_f, b_f) / complex(a_r, b_r)
    s = 2j * math.pi * frequency
    predicted = _filter_gain(result) * result.k_e / (m * s * s + c * s + k + result.k_e)
    return {
        "amplitude_ratio": abs(ratio),
        "phase_deg": math.degrees(cmath.phase(ratio)),
        "predicted_amplitude_ratio_4_14": abs(predicted),
        "predicted_phase_deg_4_14": math.degrees(cmath.phase(predicted)),
        "gain_error_vs_4_14": (abs(ratio) - abs(predicted)) / abs(predicted),
        "mean_force_n": float(mean_f),
        "mean_set_point_n": float(mean_r),
    }


def circle_analysis(result: ScenarioResult) -> Metrics:
    """Return the interrupted circle's peak force, penetration, deviation in free space and contact share."""
    free = result.f <= 0.0
    deviation = np.linalg.norm(result.p - result.reference, axis=1)
    started = result.t >= 1.0
    return {
        "peak_force_n": float(np.max(result.f)),
        "max_penetration_mm": float(1e3 * max(0.0, float(np.max(result.x - result.x_e)))),
        "max_deviation_free_mm": float(1e3 * np.max(deviation[free & started])) if np.any(free & started)
        else None,
        "rms_deviation_free_mm": float(1e3 * np.sqrt(np.mean(deviation[free & started] ** 2)))
        if np.any(free & started) else None,
        "contact_fraction": float(np.mean(~free[started])),
    }  # fmt: skip


def study_cases(quick: bool = False) -> list[Case]:
    """Return the ch. 4.3 cases (``quick``: shortened runs)."""
    def load(name: str) -> Scenario:
        scenario = load_scenario(SCENARIOS / f"{name}.yaml")
        if quick:
            scenario = scenario.with_(duration=min(scenario.duration, 8.0 if "circle" not in name else 12.0))
        return scenario

    def damped(zeta: float) -> Scenario:
        scenario = load("free_space_step")
        impedance = dataclasses.replace(scenario.impedance, zeta=zeta)
        return dataclasses.replace(
            scenario, name=f"free_space_step_zeta_{zeta:g}", impedance=impedance
        ).with_()

    plain_sine = load("tracking_sine")
    plain_sine = dataclasses.replace(plain_sine, name="tracking_sine_plain",
                                     modifier=ModifierSpec("none", {})).with_()  # fmt: skip
    return [
        Case(("free_space_step",), load("free_space_step"), "free-space force step (Fig. 4.52)",
             analysis=free_space_analysis, figure="none"),
        Case(("free_space_step_zeta_1",), damped(1.0), "free-space step, critically damped target (4.3.1)",
             analysis=free_space_analysis_zeta_1, figure="none"),
        Case(("free_space_step_zeta_2",), damped(2.0), "free-space step, over-damped target (4.3.1)",
             analysis=free_space_analysis_zeta_2, figure="none"),
        Case(("regulation_step",), load("regulation_step"), "150 N step, no pre-amplification (Fig. 4.54)",
             analysis=regulation_analysis),
        Case(("regulation_step_preamplified",), load("regulation_step_preamplified"),
             "150 N step, pre-amplified (Fig. 4.54)", analysis=regulation_analysis),
        Case(("tracking_sine",), load("tracking_sine"), "0.1 Hz sine, pre-amplified (Fig. 4.55)",
             analysis=tracking_analysis),
        Case(("tracking_sine_plain",), plain_sine, "0.1 Hz sine, no pre-amplification (Fig. 4.55)",
             analysis=tracking_analysis),
        Case(("interrupted_circle",), load("interrupted_circle"), "interrupted circle (Fig. 4.56)",
             figure="circle", analysis=circle_analysis),
    ]  # fmt: skip


def run_impedance_study(
    out: Path, quick: bool = False, workers: int = 2, figures: bool = True
) -> dict[str, Any]:
    """Run the ch. 4.3 study into ``out`` (metrics, claims, report, figures); return the metrics by case."""
    cases = study_cases(quick)
    out.mkdir(parents=True, exist_ok=True)
    flat = run_cases(cases, out, workers=workers, figures=figures)
    metrics = {case.key[0]: flat[case.key] for case in cases}
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    if figures:
        for case in cases:
            if case.key[0].startswith("free_space_step") and "error" not in flat[case.key]:
                run = load_result(out, case.key)
                if run is not None:
                    zeta = float(flat[case.key]["target_zeta"])
                    free_space_figure(run, target_response(run, zeta), f"{case.title}, ζ = {zeta:g}",
                                      out / "figures" / f"{case.key[0]}.png")  # fmt: skip
        result = load_result(out, ("interrupted_circle",))
        if result is not None:
            run_figure(result, "interrupted circle: force axis (Fig. 4.56)",
                       out / "figures" / "interrupted_circle__force_axis.png")  # fmt: skip
    verdicts = thesis_claims.judge(thesis_claims.load_claims("4", "impedance"), claim_measurements(metrics))
    thesis_claims.write_claims_json(verdicts, out / "claims.json")
    text = (
        report(metrics, quick)
        + "\n"
        + "\n".join(thesis_claims.claims_section(verdicts, "Thesis claims of chapter 4.3"))
    )
    (out / "report.md").write_text(text)
    return metrics


def claim_measurements(metrics: dict[str, Metrics]) -> thesis_claims.Measurements:
    """The study's metrics by case name, as ``claims_ch4.yaml``'s impedance claims read them."""
    measured = thesis_claims.Measurements()
    measured.metrics.update(metrics)
    return measured


def report(metrics: dict[str, Metrics], quick: bool) -> str:
    """Return the impedance study's report.md text, before its claims section."""
    fs = metrics["free_space_step"]
    lines = [
        "# Impedance-control tests (thesis ch. 4.3) on the simulated Unimate",
        "",
        "Closed loop: plant + NPI joint positioners + impedance filter (4.1), T = 2 ms. Command: "
        f"`hydro study impedance --out DIR{' --quick' if quick else ''}`.",
        "",
        "## Free-space force step (4.3.1, Fig. 4.52; M = 125 kg, ζ = 0.3, K = 500 N/m, 20 N step)",
        "",
        "Apparent overshoot: max(x − x0)/(Δf_r/K) − 1; apparent period: twice the time from the first peak "
        "to the first trough. Target: both within 10 % of the target impedance's.",
        "",
        "| | target | tool (apparent) | filter output x_d | error | within 10 % |",
        "|---|---|---|---|---|---|",
    ]
    if "error" in fs:
        lines.append(f"| run failed: {fs['error']} | | | | | |")
    else:
        lines.append(
            f"| overshoot | {fmt(fs['target_overshoot'])} | {fmt(fs['apparent_overshoot'])} | "
            f"{fmt(fs['filter_overshoot'])} | {fmt(fs['overshoot_error'])} | "
            f"{fmt(fs['within_10_percent'])} |"
        )
        lines.append(
            f"| period (s) | {fmt(fs['target_period_s'])} | {fmt(fs['apparent_period_s'])} | "
            f"{fmt(fs['filter_period_s'])} | {fmt(fs['period_error'])} | |"
        )
    lines += ["", "## Force regulation, 150 N step on 7 200 N/m "
              "(Fig. 4.54; M = 500 kg, ζ = 1.2, K = 50 kN/m)", "",
              "| case | pre-amplification | predicted (4.15) (N) | measured (N) | relative "
              "error | overshoot (N) | "
              "settling (s) |", "|---|---|---|---|---|---|---|"]  # fmt: skip
    for name in ("regulation_step", "regulation_step_preamplified"):
        m = metrics[name]
        if "error" in m:
            lines.append(f"| {name} | run failed: {m['error']} | | | | | |")
            continue
        lines.append(f"| {name} | {fmt(m['pre_amplification'])} | {fmt(m['predicted_force_4_15_n'])} | "
                     f"{fmt(m['final_force_1s_n'])} | {fmt(m['error_vs_4_15'])} | {fmt(m['overshoot_n'])} | "
                     f"{fmt(m['settling_time_s'])} |")  # fmt: skip
    lines += ["", "## Force tracking, 150 ± 100 N at 0.1 Hz on 7 200 N/m (Fig. 4.55)", "",
              "Gain and phase of f/f_r from a sine fit over the last two periods, against "
              "(4.14) with a perfect "
              "positioner.", "",
              "| case | gain | predicted gain | phase (deg) | predicted phase (deg) | RMS error (N) |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    for name in ("tracking_sine", "tracking_sine_plain"):
        m = metrics[name]
        if "error" in m:
            lines.append(f"| {name} | run failed: {m['error']} | | | | |")
            continue
        lines.append(f"| {name} | {fmt(m['amplitude_ratio'])} | {fmt(m['predicted_amplitude_ratio_4_14'])} | "
                     f"{fmt(m['phase_deg'])} | {fmt(m['predicted_phase_deg_4_14'])} | "
                     f"{fmt(m.get('tracking_rms_error_n'))} |")  # fmt: skip
    c = metrics["interrupted_circle"]
    lines += ["", "## Interrupted circle (4.3.3, Fig. 4.56; M = 50 kg, ζ = 1, K = 1000 N/m, f_r = 0)", "",
              "Radius 5 cm, 10 s per revolution (assumed; the thesis gives neither), "
              "plate at the centre height.", ""]  # fmt: skip
    if "error" in c:
        lines.append(f"run failed: {c['error']}")
    else:
        lines += [
            f"- peak contact force: {fmt(c['peak_force_n'])} N (K·k_e/(K + k_e)·r = "
            f"{1000 * 7200 / 8200 * 0.05:.1f} N for a perfect positioner at the bottom of the circle);",
            f"- max penetration {fmt(c['max_penetration_mm'])} mm; "
            f"in contact {fmt(100 * c['contact_fraction'])} % of the time after the start;",
            f"- deviation from the circle off the plate: max {fmt(c['max_deviation_free_mm'])} mm, "
            f"RMS {fmt(c['rms_deviation_free_mm'])} mm.",
        ]
    lines += ["", "Figures: `figures/<case>.png` (force & set-point, position, control voltage; "
              "the circle in "
              "the XZ plane).", ""]  # fmt: skip
    return "\n".join(lines)
