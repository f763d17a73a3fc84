"""The ch. 4 study: every position-control law on every benchmark input of joint 2, on the simulated plant.

:func:`run_study` runs the grid and returns ``{law: {input: metrics}}``; :func:`write_study` also writes
``metrics.json``, ``report.md``, the time series (``runs/<law>__<input>.npz``) and the figures
(:mod:`hydro.studies.position_figures`). Joints 1 and 3 hold their start positions under the NPI law
while joint 2 runs the law under test, as the thesis tested the up/down link alone.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hydro.base.clock import CONTROL_PERIOD
from hydro.control.controller import JointControllers
from hydro.control.gains import LAWS, Gains, load_gains
from hydro.control.setpoints import INPUTS, Benchmark, benchmark, shortened
from hydro.loops.position import run_position_loop
from hydro.loops.runner import PlantLike, RunResult, Trajectory
from hydro.plant.params import load_params
from hydro.plant.unimate import Plant
from hydro.studies import claims as thesis_claims
from hydro.studies import position_figures as fig
from hydro.studies.position_metrics import METRICS, SETTLING_BAND_DEG, all_metrics, control_jumps_per_s
from hydro.studies.position_report import report_markdown

JOINT = 1  #: joint 2 (shoulder, up/down link) — index in q
#: a law "hunts" when its hunting amplitude (half the peak-to-peak of the encoder reading, a multiple of
#: half a count) is more than one joint-2 encoder count (0.028°, thesis ch. 3), i.e. ≥ 1.5 counts. Not
#: ``> 0.028``: the count is 4.886922e-4 rad = 0.0280000005°, so a ±1-count flicker would pass that by
#: round-off (claims_ch4.yaml reads "more than one count" as > 0.0281 too)
HUNTS_ABOVE_DEG = 0.0281
#: one joint-2 encoder count [°] (4.886922e-4 rad, thesis ch. 3): the smallest improvement one can see
ENCODER_COUNT_DEG = 0.028
Metrics = dict[str, float | None]


@dataclass(frozen=True)
class PlantSetup:
    """How the study builds a plant: a fresh reset plant per run, encoder resolutions, start posture."""

    make: Callable[[], PlantLike]  #: returns a plant reset at ``q0``
    q0: np.ndarray  #: start joint vector (rad, rad, m)
    resolution: np.ndarray  #: encoder resolution per joint
    joint_gains: tuple[
        Gains, Gains, Gains
    ]  #: gains of the holding law of joints 1 and 3 (joint 2: the study's)


def default_plant_setup(seed: int = 0, params_path: str | Path | None = None) -> PlantSetup:
    """Return the study's plant setup: the simulated Unimate at the study's start posture.

    The simulated Unimate of ``hydro.plant`` (packaged parameters unless ``params_path``), at the start
    posture of the study.
    """
    params = load_params(params_path)
    q0 = start_posture()
    resolution = np.asarray(params.encoder_resolution, dtype=np.float64)

    def make() -> PlantLike:
        plant = Plant(params, seed=seed)
        plant.reset(q0)
        made: PlantLike = plant
        return made

    sim = load_gains("simulation")
    return PlantSetup(make, q0, resolution, (load_gains("waist"), sim, load_gains("extension")))


def start_posture() -> np.ndarray:
    """Start joint vector of the study (rad, rad, m): waist 0, shoulder 0 (horizontal), extension 1.3 m.

    The thesis does not give it; d3 = 1.3 m is the extension of its force tests (0.2° ≈ 4.5 mm at the tool).
    """
    return np.array([0.0, 0.0, 1.3])


def run_one(
    setup: PlantSetup, law: str, bench: Benchmark, gains: Gains, dt: float = CONTROL_PERIOD
) -> RunResult:
    """One closed-loop run: joint 2 under ``law`` following ``bench``, the others held by the NPI law."""
    plant = setup.make()
    laws = ["npi", law, "npi"]
    joint_gains = list(setup.joint_gains)
    joint_gains[JOINT] = gains
    controllers = JointControllers(laws, dt, joint_gains, resolution=setup.resolution)
    source = Trajectory.hold_except(setup.q0, JOINT, bench.q_d, bench.qd_d, bench.qdd_d)
    return run_position_loop(plant, controllers, source, dt)


def p_loop_oscillation_deg(setup: PlantSetup, k_p: float, dt: float = CONTROL_PERIOD) -> float:
    """Return joint 2's peak-to-peak error under P control with ``k_p`` on a ramp [deg].

    Peak-to-peak error (true angle, deg) of joint 2 under P control with ``k_p`` on a 2 °/s ramp, over
    1.5–3 s: a few encoder counts when the loop is stable, a limit cycle's amplitude when it is not.

    The thesis requires the loop with its k_p = 950 V/rad to be stable and well damped (docs/assumptions.md).
    """
    n = round(3.0 / dt)
    t = np.arange(n) * dt
    rate = math.radians(2.0)
    ramp = np.where(t > 0.5, rate * (t - 0.5), 0.0)
    source = Trajectory.hold_except(setup.q0, JOINT, ramp, np.where(t > 0.5, rate, 0.0), np.zeros(n))
    gains = list(setup.joint_gains)
    gains[JOINT] = load_gains("simulation").with_(k_p=k_p)
    controllers = JointControllers(["npi", "p", "npi"], dt, gains, resolution=setup.resolution)
    result = run_position_loop(setup.make(), controllers, source, dt)
    late = t >= 1.5
    return math.degrees(float(np.ptp(result.q_d[late, JOINT] - result.q_true[late, JOINT])))


def joint_metrics(result: RunResult, bench: Benchmark) -> Metrics:
    """The metrics of joint 2 in ``result`` (response = encoder reading, relative to the start angle).

    Times are the benchmark's exact k·T (the set-point was sampled on them), not the plant's summed clock.
    """
    q0 = result.q_d[0, JOINT] - bench.q_d[0]
    values = all_metrics(bench.t, result.q_d[:, JOINT] - q0, result.q[:, JOINT] - q0, bench)
    values["control_jumps_per_s"] = control_jumps_per_s(bench.t, result.u[:, JOINT], bench)
    return values


def run_study(
    setup: PlantSetup,
    laws: Sequence[str] = LAWS,
    inputs: Sequence[str] = INPUTS,
    gains: Gains | None = None,
    dt: float = CONTROL_PERIOD,
    until: float | None = None,
    progress: Callable[[int, int, str, str, float], None] | None = None,
    keep: Callable[[str, str, RunResult, Benchmark], None] | None = None,
) -> dict[str, dict[str, Metrics]]:
    """Metrics of every (law, input); ``until`` (s) shortens every input (for tests)."""
    gains = gains or load_gains("simulation")
    benches = {name: benchmark(name, dt) for name in inputs}
    if until is not None:
        benches = {name: shortened(b, until) for name, b in benches.items()}
    results: dict[str, dict[str, Metrics]] = {}
    total = len(laws) * len(inputs)
    done = 0
    for law in laws:
        results[law] = {}
        for name, bench in benches.items():
            started = time.perf_counter()
            result = run_one(setup, law, bench, gains, dt)
            results[law][name] = joint_metrics(result, bench)
            done += 1
            if keep is not None:
                keep(law, name, result, bench)
            if progress is not None:
                progress(done, total, law, name, time.perf_counter() - started)
    return results


# --- the qualitative ranking of ch. 4.2 ---------------------------------------------------------------


@dataclass(frozen=True)
class Claim:
    """One statement of the thesis's ranking, checked on the metrics."""

    text: str
    holds: bool
    evidence: str


def _get(m: dict[str, dict[str, Metrics]], law: str, name: str, metric: str) -> float:
    value = m.get(law, {}).get(name, {}).get(metric)
    return math.inf if value is None else float(value)


def ranking_claims(m: dict[str, dict[str, Metrics]], sine_rms_deg: dict[str, float]) -> list[Claim]:
    """The ch. 4 ranking (issue 4) as checks; ``sine_rms_deg``: RMS of each sine set-point in its window."""
    claims: list[Claim] = []

    def add(text: str, holds: bool, evidence: str) -> None:
        claims.append(Claim(text, bool(holds), evidence))

    if {"p", "npi"} <= m.keys():
        p_ramp, npi_ramp = (_get(m, law, "large_step_ramp", "rms_tracking_error_deg") for law in ("p", "npi"))
        add(
            "P lags the ramp (RMS ramp error well above the NPI's)",
            p_ramp > 2.0 * npi_ramp,
            f"RMS ramp error P {p_ramp:.3f}°, NPI {npi_ramp:.3f}°",
        )
        if "small_sine" in sine_rms_deg:
            p_sine = _get(m, "p", "small_sine", "rms_tracking_error_deg")
            ref = sine_rms_deg["small_sine"]
            add(
                "P fails the small sine (RMS error ≥ half the set-point's RMS)",
                p_sine >= 0.5 * ref,
                f"RMS error {p_sine:.3f}° vs set-point RMS {ref:.3f}°",
            )
    if {"pi", "pi_antiwindup"} <= m.keys():
        pi_os, aw_os = (_get(m, law, "large_step_ramp", "overshoot_deg") for law in ("pi", "pi_antiwindup"))
        add("PI overshoots the large step (wind-up; > 0.2°)", pi_os > 0.2, f"PI overshoot {pi_os:.3f}°")
        add(
            "anti-wind-up removes that overshoot (< half of PI's)",
            aw_os < 0.5 * pi_os,
            f"overshoot PI {pi_os:.3f}°, anti-wind-up {aw_os:.3f}°",
        )
    if {"p", "rate_varying"} <= m.keys():
        for name in ("large_step_ramp", "small_step_ramp"):
            rv_ss, p_ss = (_get(m, law, name, "steady_state_error_deg") for law in ("rate_varying", "p"))
            # "works well for regulating" against P, which "performed poorly ... in regulating" (4.2.2):
            # within the NPI's 0.05° and better than P by at least one encoder count, a visible improvement
            add(
                f"Morse's rate-varying integral regulates well ({name}: steady-state error ≤ 0.05°, one "
                "encoder count below P's)",
                rv_ss <= SETTLING_BAND_DEG and rv_ss <= p_ss - ENCODER_COUNT_DEG,
                f"steady-state error rate-varying {rv_ss:.3f}°, P {p_ss:.3f}°"
                + (" (not a count better than P here)" if rv_ss > p_ss - ENCODER_COUNT_DEG else ""),
            )
            rv_tr, p_tr = (_get(m, law, name, "rms_tracking_error_deg") for law in ("rate_varying", "p"))
            add(
                f"… but tracks the ramp no better than P ({name}: RMS error ≥ 0.8 × P's)",
                rv_tr >= 0.8 * p_tr,
                f"RMS ramp error rate-varying {rv_tr:.3f}°, P {p_tr:.3f}°",
            )
    if {"rate_varying", "modified_rate_varying"} <= m.keys():
        for name in ("large_step_ramp", "small_step_ramp"):
            mod, rv = (
                _get(m, law, name, "rms_tracking_error_deg")
                for law in ("modified_rate_varying", "rate_varying")
            )
            add(
                f"the modified law tracks the ramp ({name}: RMS error < half of Morse's)",
                mod < 0.5 * rv,
                f"RMS ramp error modified {mod:.3f}°, Morse {rv:.3f}°",
            )
    if {"modified_rate_varying", "modified_rate_varying_alpha"} <= m.keys():
        fixed_os = _get(m, "modified_rate_varying", "large_step_ramp", "overshoot_deg")
        add(
            "the modified law (4.8, fixed α) steps with almost no overshoot (Figs 4.22–4.23; < 0.2°)",
            fixed_os < 0.2,
            f"overshoot modified {fixed_os:.3f}°",
        )
        # on the small step: the large step's overshoot (above) dies out slowly and would count as hunting
        hunt = {
            law: _get(m, law, "small_step_ramp", "hunting_amplitude_deg")
            for law in ("modified_rate_varying", "modified_rate_varying_alpha")
        }
        add(
            "α tied to the set-point velocity (4.9) reduces the fixed-α law's steady-state hunting "
            "(Figs 4.22–4.27; small step: the fixed-α law hunts, half peak-to-peak > one count, α(θ̇_d) less)",
            hunt["modified_rate_varying"] > HUNTS_ABOVE_DEG
            and hunt["modified_rate_varying_alpha"] < hunt["modified_rate_varying"],
            f"hunting amplitude fixed α {hunt['modified_rate_varying']:.3f}°, "
            f"α(θ̇_d) {hunt['modified_rate_varying_alpha']:.3f}°",
        )
    if {"npi", "deadband_comp", "deadband_hysteresis"} <= m.keys():
        jumps = {law: _get(m, law, "small_sine", "control_jumps_per_s") for law in ("deadband_comp", "npi")}
        add(
            "conventional deadband compensation switches bang-bang on the small sine (≥ 2× NPI jumps)",
            jumps["deadband_comp"] >= 2.0 * jumps["npi"],
            f"jumps of u > 1 V per second: deadband_comp {jumps['deadband_comp']:.1f}, "
            f"NPI {jumps['npi']:.1f}",
        )
    if "npi" in m and "small_sine" in sine_rms_deg:
        rms = {law: _get(m, law, "small_sine", "rms_tracking_error_deg") for law in m}
        best = min(rms, key=lambda law: rms[law])
        add(
            "NPI follows the small sine best (lowest RMS error)",
            best == "npi",
            "RMS error: "
            + ", ".join(f"{law} {value:.3f}°" for law, value in sorted(rms.items(), key=lambda x: x[1])),
        )
    return claims


# --- the runs some ch. 4 claims need beyond the grid ---------------------------------------------------

#: Fig. 4.35: the law in use before the stiction compensation of 4.2.6 (the modified law with α(θ̇_d))
BREAKAWAY_LAW = "modified_rate_varying_alpha"
#: the arm has broken free once the true angle moved this far [deg] (far below a count, far above round-off)
BREAKAWAY_DEG = 1e-3


def cosine_bench(dt: float = CONTROL_PERIOD, duration: float = 2.0) -> Benchmark:
    """Fig. 4.35's input: θ_d(t) = 0.1 − 0.1·cos t (degrees), from rest."""
    t = np.arange(round(duration / dt) + 1) * dt
    amplitude = math.radians(0.1)
    return Benchmark(
        name="cosine_0_1_deg",
        t=t,
        q_d=amplitude * (1.0 - np.cos(t)),
        qd_d=amplitude * np.sin(t),
        qdd_d=amplitude * np.cos(t),
        tracking=((0.0, duration),),
        regulation=(),
    )


def breakaway_time_s(setup: PlantSetup, dt: float = CONTROL_PERIOD) -> float | None:
    """Return when the arm first moves following Fig. 4.35's cosine [s].

    When the arm first moves (true angle > :data:`BREAKAWAY_DEG` from its start) following Fig. 4.35's
    θ_d = 0.1 − 0.1 cos t under :data:`BREAKAWAY_LAW` (None: not within the 2 s).
    """
    bench = cosine_bench(dt)
    result = run_one(setup, BREAKAWAY_LAW, bench, load_gains("simulation"), dt)
    moved = np.abs(np.degrees(result.q_true[:, JOINT] - result.q_true[0, JOINT])) > BREAKAWAY_DEG
    return float(bench.t[np.argmax(moved)]) if moved.any() else None


def extra_claim_metrics(
    setup: PlantSetup, benches: dict[str, Benchmark], dt: float = CONTROL_PERIOD
) -> dict[str, dict[str, Metrics]]:
    """Return what the ch. 4 claims read beyond the study's grid.

    The NPI without its braking term (k_a = 0, the law of Figs 4.37–4.40) on the sines, and the
    breakaway time of Fig. 4.35 — what the ch. 4 claims read beyond the study's grid.
    """
    no_k_a = load_gains("simulation").with_(k_a=0.0)
    extra: dict[str, dict[str, Metrics]] = {"npi_without_k_a": {}}
    for name, bench in benches.items():
        if name.endswith("sine"):
            extra["npi_without_k_a"][name] = joint_metrics(run_one(setup, "npi", bench, no_k_a, dt), bench)
    extra["fig_4_35"] = {"cosine": {"breakaway_s": breakaway_time_s(setup, dt)}}
    return extra


def claim_measurements(
    metrics: dict[str, dict[str, Metrics]], claims: Sequence[Claim]
) -> thesis_claims.Measurements:
    """Return the position study's metrics and ranking checks as what ``claims_ch4.yaml`` reads.

    Case ``"<law>:<input>"``, and ``"ranking"`` (claim text → holds, evidence).
    """
    measured = thesis_claims.Measurements()
    for law, by_input in metrics.items():
        for name, values in by_input.items():
            measured.metrics[f"{law}:{name}"] = values
    measured.ranking = {c.text: (c.holds, c.evidence) for c in claims}
    return measured


def setpoint_rms_deg(bench: Benchmark) -> float:
    """RMS of the set-point over its tracking windows (what a response stuck at rest would score)."""
    mask = np.zeros(bench.t.shape, dtype=bool)
    for a, b in bench.tracking:
        mask |= (bench.t >= a) & (bench.t < b)
    return math.degrees(float(np.sqrt(np.mean(bench.q_d[mask] ** 2)))) if mask.any() else math.nan


def to_json(metrics: dict[str, dict[str, Metrics]]) -> str:
    """``metrics.json`` text: ``{law: {input: {metric: value or null}}}``."""
    clean = {
        law: {
            name: {k: (None if v is None or not math.isfinite(v) else v) for k, v in row.items()}
            for name, row in by.items()
        }
        for law, by in metrics.items()
    }
    return json.dumps(clean, indent=2) + "\n"


def write_study(
    out: Path,
    setup: PlantSetup | None = None,
    laws: Sequence[str] = LAWS,
    inputs: Sequence[str] = INPUTS,
    until: float | None = None,
    figures: bool = True,
    progress: Callable[[int, int, str, str, float], None] | None = None,
    gains: Gains | None = None,
    extra_report: str = "",
) -> dict[str, Any]:
    """Run the study and write ``metrics.json``, ``report.md``, ``runs/*.npz`` and the PNGs into ``out``."""
    setup = setup or default_plant_setup()
    out.mkdir(parents=True, exist_ok=True)
    (out / "runs").mkdir(exist_ok=True)
    benches: dict[str, Benchmark] = {}

    def keep(law: str, name: str, result: RunResult, bench: Benchmark) -> None:
        benches[name] = bench
        result.save_npz(out / "runs" / f"{law}__{name}.npz")
        if figures:
            fig.run_figure(result, bench, law, name, JOINT, out / f"{law}__{name}.png")

    started = time.perf_counter()
    metrics = run_study(setup, laws, inputs, gains=gains, until=until, progress=progress, keep=keep)
    elapsed = time.perf_counter() - started
    (out / "metrics.json").write_text(to_json(metrics), encoding="utf-8")
    sine_rms = {name: setpoint_rms_deg(b) for name, b in benches.items() if name.endswith("sine")}
    claims = ranking_claims(metrics, sine_rms)
    metrics_for_claims = {**metrics, **extra_claim_metrics(setup, benches)} if "npi" in laws else metrics
    verdicts = thesis_claims.judge(
        thesis_claims.load_claims("4", "position"), claim_measurements(metrics_for_claims, claims)
    )
    thesis_claims.write_claims_json(verdicts, out / "claims.json")
    if figures:
        fig.summary_figure(metrics, out / "summary.png")
    simulated = sum(b.duration for b in benches.values()) * len(laws)
    k_p = (gains or load_gains("simulation")).k_p
    probe = {value: p_loop_oscillation_deg(setup, value) for value in (k_p, 0.6 * k_p)}
    plant_check = (
        "## Plant check: the proportional loop\n\n"
        "Peak-to-peak error of joint 2 under P control on a 2 °/s ramp (true angle, 1.5–3 s); a stable loop "
        "shows one or two encoder counts (0.028° each), a limit cycle much more. The thesis's "
        "k_p = 950 V/rad must give a stable, well-damped loop (docs/assumptions.md).\n\n"
        + "\n".join(f"- k_p = {value:.0f} V/rad: {p2p:.3f}° peak-to-peak" for value, p2p in probe.items())
    )
    extra = "\n\n".join(part for part in (plant_check, extra_report) if part)
    text = report_markdown(metrics, claims, benches, simulated, elapsed, extra)
    text += "\n" + "\n".join(thesis_claims.claims_section(verdicts, "Thesis claims of chapter 4.2"))
    (out / "report.md").write_text(text, encoding="utf-8")
    return {"metrics": metrics, "claims": claims, "elapsed_s": elapsed, "simulated_s": simulated,
            "verdicts": verdicts}  # fmt: skip


__all__ = ["METRICS", "PlantSetup", "default_plant_setup", "run_one", "run_study", "write_study"]
