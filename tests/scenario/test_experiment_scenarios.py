"""The thesis's force-control experiments as scenario files, run in the core (thesis 5.3.3, 5.4.4, 5.5.3,
5.6.3, 5.6.4; ``scenarios/experiment_<scheme>_<10k|42k>.yaml``, their constants: docs/assumptions.md).

What each experiment shows, at the level the thesis states it:

- every one ("the end-effector was initially placed approximately 0.5 to 2 cm away", 5.3.3; the later
  sections apply "the same benchmark tests"): the tool starts that far above the plate, makes contact and
  regulates the 500 N — the mean force over the last 5 s within ``regulation_tolerance``;
- off-line identification (5.3.3): steps (i)–(ii) identify the plate (k̂_e within
  ``identification_tolerance``) and (5.7) then regulates with the estimates (Figs 5.6/5.8);
- direct adaptive (5.5.3): "the response for the high stiffness environment is faster and generally has a
  lower damping ratio than the case of the low stiffness environment", "the hunting effect is inevitable
  for high stiffness environments", "the experimental results were much slower" than the simulation's;
- integral (5.6.3): "works for regulating force in steady-state" — on a run of five time constants of
  (5.67) closed through the filter, τ = 1/(Γ·k_eq);
- rate-varying integral (5.6.4): "Both results show improvement over the previous controller" (the plain
  integral of 5.6.3 on the same plate).

Tolerances (from the positioner and the sensor, never from a run):

- **Regulation**: a static error of the NPI positioner of 0.05° at joint 2 (thesis 4.2.8: it regulates
  "to within two encoder resolutions (~0.05°)") moves the tool by δx = |∂x/∂θ2|·0.05° (1.09 mm at the
  experiments' pose, 1.25 m from the waist axis), and the plate turns that into k_e·δx: 10.9 N on
  10 000 N/m, 45.8 N on 42 000 N/m (the thesis's own 5.5.3 estimate of the hunting, ≈ 45 N on the soft
  plate from its 0.2° tracking error, is 4× this). Plus three standard deviations of the 5 s mean of the
  ±10 N uniform sensor noise (3.1), 0.35 N: 11.2 N and 46.2 N.
- **Identification**: each of the two 5 s force means of (5.18) off by up to k_eq·δx (the same static
  error seen through the target stiffness in series with the plate, (5.20)) plus the noise term; through
  (5.21) that is δk̂_e = K·f_r·2ε/(f_r − f_1)² with f_1 from (5.19): ≈ 9 % of 10 000 N/m at 500 N and
  ≈ 20 % of 42 000 N/m at the 600 N the thesis identified the stiff plate with.
- **Trend words** as docs/assumptions.md defines them: "faster" / "slower" is the time from the first
  contact until f first reaches 90 % of f_r (from contact, so that the two plates' start gaps do not
  count); "lower damping ratio" a larger overshoot; "hunting" the final window's half peak-to-peak
  (``hunting_amplitude_n``); "improvement" a smaller ∫|f_r − f| dt over the run.

A claim that does not hold on this plant is a strict expected failure with its measured reason.
Run time: ten 20–30 s scenarios, the direct scheme's simulation benchmark and two 124–200 s integral
runs, each simulated once per session: 5 s with numba's cache warm (2-core machine at load 11).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from hydro.base.paths import SCENARIOS
from hydro.impedance.force_axis import AXIS, SIGN
from hydro.loops.build import run_scenario
from hydro.modifiers.registry import MODIFIERS
from hydro.plant.kinematics import forward_kinematics, jacobian
from hydro.scenario.result import ScenarioResult
from hydro.scenario.spec import ModifierSpec, Scenario, load_scenario
from hydro.scenario.wiring import resolve

SCHEMES = (
    "offline_identification",
    "indirect_adaptive",
    "direct_adaptive",
    "integral",
    "rate_varying_integral",
)
PLATES = ("10k", "42k")
F_R = 500.0  # thesis 5.3.3: "apply a 500N force"
#: thesis 5.3.3: "initially placed approximately 0.5 to 2 cm away" (the value per plate: docs/assumptions.md)
START_GAP_RANGE = (0.005, 0.02)
REGULATION_DEG = 0.05  # thesis 4.2.8: the NPI regulates to within two encoder resolutions (~0.05°)
WINDOW_S = 5.0  # the mean force over the last 5 s (issue 15)
NOISE_SIGMAS = 3.0  # three standard deviations of a 5 s mean of the sensor noise
SETTLED_TIME_CONSTANTS = 5.0  # e^-5: 0.7 % of the integral's initial share of the error remains
COMMIT = "fffe3b8"  # the code and scenario files the strict expected failures were measured on


def scenario(scheme: str, plate: str) -> Scenario:
    return load_scenario(SCENARIOS / f"experiment_{scheme}_{plate}.yaml")


@functools.cache
def run(scheme: str, plate: str, duration: float | None = None) -> ScenarioResult:
    s = scenario(scheme, plate)
    return run_scenario(s if duration is None else s.with_(duration=duration))


def tool_lever(s: Scenario) -> float:
    """|∂x/∂θ2| at the start pose [m/rad]: how far a radian of joint 2 moves the tool along the force axis."""
    wiring = resolve(s)
    return abs(float(jacobian(np.array(wiring.start_joints), wiring.params.a2)[AXIS, 1]))


def noise_term(s: Scenario) -> float:
    """NOISE_SIGMAS standard deviations of the mean of WINDOW_S of uniform ±A sensor noise [N]."""
    samples = round(WINDOW_S / s.control_period)
    amplitude = float(s.plant.sensor_noise or 0.0)
    return NOISE_SIGMAS * amplitude / math.sqrt(3.0) / math.sqrt(samples)


def static_error(s: Scenario) -> float:
    """δx [m]: the positioner's static error of REGULATION_DEG at joint 2, at the tool."""
    return tool_lever(s) * math.radians(REGULATION_DEG)


def regulation_tolerance(s: Scenario) -> float:
    """k_e·δx plus the noise term [N] (module docstring)."""
    return s.plate.k_e * static_error(s) + noise_term(s)


def target_stiffness(s: Scenario) -> float:
    return float(s.target_impedance().K[AXIS])


def series_stiffness(s: Scenario) -> float:
    """k_eq = K·k_e/(K + k_e) (5.17/5.20): the target stiffness in series with the plate [N/m]."""
    k, k_e = target_stiffness(s), s.plate.k_e
    return k * k_e / (k + k_e)


def identification_tolerance(s: Scenario, f_id: float) -> float:
    """δk̂_e [N/m] of (5.21) when each force mean of (5.18) is off by ε = k_eq·δx + noise (module doc)."""
    k = target_stiffness(s)
    epsilon = series_stiffness(s) * static_error(s) + noise_term(s)
    f_1 = s.plate.k_e / (k + s.plate.k_e) * f_id  # (5.19)
    return k * f_id * 2.0 * epsilon / (f_id - f_1) ** 2


def last_mean(result: ScenarioResult) -> float:
    window = result.t >= result.t[-1] - WINDOW_S
    return float(np.mean(result.f[window]))


def rise_from_contact(result: ScenarioResult) -> float:
    """Time from the first contact until f first reaches 90 % of f_r [s]; inf if never."""
    contact = result.metrics()["time_to_contact_s"]
    reached = np.nonzero(result.f >= 0.9 * float(result.f_r[-1]))[0]
    if contact is None or reached.size == 0:
        return math.inf
    return float(result.t[reached[0]]) - contact


def integrated_error(result: ScenarioResult, period: float) -> float:
    """∫|f_r − f| dt over the run [N s]."""
    return float(np.sum(np.abs(result.f_r - result.f)) * period)


def xfail(reason: str) -> pytest.MarkDecorator:
    return pytest.mark.xfail(strict=True, reason=f"measured at {COMMIT}: {reason}")


CASES = [(scheme, plate) for scheme in SCHEMES for plate in PLATES]
IDS = [f"{scheme}_{plate}" for scheme, plate in CASES]

#: The experiments whose 500 N is not regulated within the run on this plant, with the measured reason.
NOT_REGULATED: dict[tuple[str, str], str] = {
    ("direct_adaptive", "10k"): (
        "mean over the last 5 s 487.0 N, 13.0 N short against the 11.2 N tolerance: still rising when the"
        " 20 s run ends (90 % of f_r 6.2 s after contact; in a 200 s run the 5 s mean enters the "
        "tolerance at 20.9 s and stays). The thesis calls its experiment 'much slower' than the "
        "simulation (5.5.3): here slower than the run. Again at f56cc14, the law adapting in contact only "
        "(issue 26): 484.1 N, contact at 1.44 s, 90 % of f_r 7.3 s after it; in a 200 s run the 5 s mean "
        "is within the tolerance from 22.5 s on (500.0 N at the end)"
    ),
    ("integral", "10k"): (
        "mean over the last 5 s 274.7 N: (5.67) closed through the filter's static compliance is a first-"
        "order loop of tau = 1/(Gamma k_eq) = 1/(5e-6 * 5000) = 40 s, the 20 s run half of it; the 5 s "
        "mean is within the 11.2 N tolerance from 138 s on, 497.8 N after 5 tau = 200 s "
        "(test_integral_regulates_in_the_steady_state)"
    ),
    ("integral", "42k"): (
        "mean over the last 5 s 435.5 N, 64.5 N short against the 46.2 N tolerance: tau = 1/(Gamma k_eq) "
        "= 24.8 s (k_eq = 8077 N/m); within the tolerance from 28.7 s on, 498.1 N after 5 tau = 124 s"
    ),
}


def test_every_scheme_has_both_experiments() -> None:
    files = sorted(p.stem for p in SCENARIOS.glob("experiment_*.yaml"))
    assert files == sorted(f"experiment_{scheme}_{plate}" for scheme, plate in CASES)
    assert set(SCHEMES) == set(MODIFIERS) - {"none", "known_environment"}  # every ch. 5 scheme


@pytest.mark.parametrize(("scheme", "plate"), CASES, ids=IDS)
def test_the_scenario_is_the_thesis_experiment(scheme: str, plate: str) -> None:
    s = scenario(scheme, plate)
    assert s.modifier.name == scheme
    assert s.task.force.kind == "constant" and s.task.force.value == F_R
    assert s.plate.k_e == {"10k": 10_000.0, "42k": 42_000.0}[plate]
    assert s.plant.sensor_noise == 10.0  # thesis 3.1
    assert s.controller.gains == "experiment"  # thesis 4.2.8
    assert s.plant.start == "gap" and s.plant.start_gap is not None
    assert START_GAP_RANGE[0] <= s.plant.start_gap <= START_GAP_RANGE[1]
    assert s.description.endswith(")") and "thesis 5." in s.description and "Fig" in s.description


@pytest.mark.parametrize(("scheme", "plate"), CASES, ids=IDS)
def test_starts_off_the_plate_and_makes_contact(scheme: str, plate: str) -> None:
    s = scenario(scheme, plate)
    wiring = resolve(s)
    x_0 = SIGN * float(forward_kinematics(np.array(wiring.start_joints), wiring.params.a2)[AXIS])
    assert s.plate.x_e - x_0 == pytest.approx(s.plant.start_gap, abs=1e-12)
    result = run(scheme, plate)
    assert result.x[0] == pytest.approx(x_0, abs=1e-9)
    contact = result.metrics()["time_to_contact_s"]
    assert contact is not None and contact > 0.0


@pytest.mark.parametrize(
    ("scheme", "plate"),
    [pytest.param(*case, id=i, marks=[xfail(NOT_REGULATED[case])] if case in NOT_REGULATED else [])
     for case, i in zip(CASES, IDS, strict=True)],
)  # fmt: skip
def test_regulates_500_n_over_the_last_5_s(scheme: str, plate: str) -> None:
    s = scenario(scheme, plate)
    mean = last_mean(run(scheme, plate))
    assert abs(mean - F_R) <= regulation_tolerance(s), f"mean {mean:.1f} N"


@pytest.mark.parametrize("plate", PLATES)
def test_offline_identification_identifies_the_plate(plate: str) -> None:
    s = scenario("offline_identification", plate)
    result = run("offline_identification", plate)
    k_e_hat, x_e_hat = float(result.k_e_hat[-1]), float(result.x_e_hat[-1])
    assert math.isfinite(k_e_hat) and math.isfinite(x_e_hat)  # identified (not held on the probe)
    f_id = s.modifier_parameters()["identification_force"]  # type: ignore[index]
    assert isinstance(f_id, float)
    assert abs(k_e_hat - s.plate.k_e) <= identification_tolerance(s, f_id)


def test_direct_adaptive_is_faster_on_the_stiff_plate() -> None:
    assert rise_from_contact(run("direct_adaptive", "42k")) < rise_from_contact(run("direct_adaptive", "10k"))


def test_direct_adaptive_has_a_lower_damping_ratio_on_the_stiff_plate() -> None:
    soft, stiff = run("direct_adaptive", "10k").metrics(), run("direct_adaptive", "42k").metrics()
    assert stiff["overshoot_n"] is not None and soft["overshoot_n"] is not None
    assert stiff["overshoot_n"] > soft["overshoot_n"]


def test_direct_adaptive_hunts_more_on_the_stiff_plate() -> None:
    soft, stiff = run("direct_adaptive", "10k").metrics(), run("direct_adaptive", "42k").metrics()
    assert stiff["hunting_amplitude_n"] is not None and soft["hunting_amplitude_n"] is not None
    assert stiff["hunting_amplitude_n"] > soft["hunting_amplitude_n"]


@functools.cache
def direct_adaptive_simulation() -> ScenarioResult:
    """5.5.2's simulation: the benchmark (1000 N on 70 000 N/m, touching) with the simulation gains."""
    benchmark = load_scenario(SCENARIOS / "benchmark.yaml")
    return run_scenario(benchmark.with_(modifier=ModifierSpec("direct_adaptive", {})))


@pytest.mark.parametrize("plate", PLATES)
def test_direct_adaptive_experiment_is_slower_than_the_simulation(plate: str) -> None:
    assert rise_from_contact(run("direct_adaptive", plate)) > rise_from_contact(direct_adaptive_simulation())


@pytest.mark.parametrize("plate", PLATES)
def test_integral_regulates_in_the_steady_state(plate: str) -> None:
    s = scenario("integral", plate)
    gamma = s.modifier_parameters()["gamma"]  # type: ignore[index]
    assert isinstance(gamma, float)
    tau = 1.0 / (gamma * series_stiffness(s))
    result = run("integral", plate, float(math.ceil(SETTLED_TIME_CONSTANTS * tau)))
    mean = last_mean(result)
    assert abs(mean - F_R) <= regulation_tolerance(s), f"mean {mean:.1f} N after {result.t[-1]:.0f} s"


@pytest.mark.parametrize("plate", PLATES)
def test_rate_varying_integral_improves_on_the_integral(plate: str) -> None:
    period = scenario("integral", plate).control_period
    assert integrated_error(run("rate_varying_integral", plate), period) < integrated_error(
        run("integral", plate), period
    )
