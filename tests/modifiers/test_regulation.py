"""Every modifier regulates f_r = 1000 N with a perfect positioner on the thesis's three springs (ch. 5)."""

from __future__ import annotations

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.impedance import ImpedanceFilter, regulation_form, study_target
from hydro.loops.ideal import IdealLoopTrace, simulate_perfect_positioner
from hydro.modifiers import Modifier, make_modifier

T = CONTROL_PERIOD
X_E = 0.13
F_R = 1000.0
STIFFNESSES = (7_000.0, 70_000.0, 140_000.0)
STARTS = {"touching": X_E, "gap_7cm": X_E - 0.07, "penetrated_3cm": X_E + 0.03}
TOLERANCE = 0.02 * F_R  # issue 5 target: steady-state error below 2 % of f_r
SECONDS = {"offline_identification": 30.0}  # 20 s of identification first (thesis 10 s per step)
ADAPTIVE = ("indirect_adaptive", "direct_adaptive", "integral", "rate_varying_integral")


def run(
    name: str, k_e: float, x_0: float, seconds: float, overrides: dict[str, object] | None = None
) -> tuple[IdealLoopTrace, Modifier]:
    target = study_target("force_regulation", regulation_form(name))
    modifier = make_modifier(name, overrides, target_stiffness=float(target.K[2]))
    trace = simulate_perfect_positioner(
        ImpedanceFilter(target, T), modifier, np.full(round(seconds / T), F_R), x_0=x_0, x_e=X_E, k_e=k_e
    )
    return trace, modifier


def steady_state_error(force: np.ndarray) -> float:
    """|mean force over the last second − f_r|."""
    return abs(float(np.mean(force[-round(1.0 / T) :])) - F_R)


@pytest.mark.parametrize("k_e", STIFFNESSES)
@pytest.mark.parametrize("name", ["known_environment", "offline_identification", *ADAPTIVE])
def test_touching_start_regulates_within_two_percent(name: str, k_e: float) -> None:
    overrides = {"k_e": k_e} if name == "known_environment" else None
    trace, _ = run(name, k_e, X_E, SECONDS.get(name, 20.0), overrides)
    assert steady_state_error(trace.f) < TOLERANCE


#: (modifier, k_e, start) that does not regulate with a perfect positioner, with the measured reason
DIVERGES: dict[tuple[str, float, str], str] = {
    # direct adaptive from 7 cm on 140 000 N/m diverged while (5.61) ran on e = f_r before contact; read
    # as adapting in contact only it regulates (issue 26, docs/assumptions.md)
}


def _start_cases() -> list[object]:
    cases = []
    for name in ADAPTIVE:
        for k_e in STIFFNESSES:
            for start in ("gap_7cm", "penetrated_3cm"):
                reason = DIVERGES.get((name, k_e, start))
                marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
                cases.append(pytest.param(name, k_e, start, id=f"{name}-{k_e}-{start}", marks=marks))
    return cases


@pytest.mark.parametrize(("name", "k_e", "start"), _start_cases())
def test_adaptive_schemes_regulate_from_any_start(name: str, k_e: float, start: str) -> None:
    trace, _ = run(name, k_e, STARTS[start], 20.0)
    assert steady_state_error(trace.f) < TOLERANCE


def test_plain_pbic_leaves_the_equation_4_15_error() -> None:
    """The contrast: without a modifier the force settles at k_e/(K + k_e)·f_r on the benchmark."""
    trace, _ = run("none", 70_000.0, X_E, 20.0)
    assert steady_state_error(trace.f) == pytest.approx(F_R * 10_000.0 / 80_000.0, rel=1e-6)


def test_offline_identification_on_the_benchmark_meets_the_issue_targets() -> None:
    """x̂_e within 1 mm, k̂_e within 3 % (issue 5), identified from the perfect-positioner loop."""
    _, modifier = run("offline_identification", 70_000.0, X_E, 21.0)
    estimates = modifier.estimates()
    assert abs(estimates["x_e_hat"] - X_E) < 1e-3
    assert abs(estimates["k_e_hat"] - 70_000.0) / 70_000.0 < 0.03


def test_indirect_adaptive_regulates_without_finding_the_environment() -> None:
    """Thesis 5.4.3: the force is right, the estimates are not (no persistent excitation, 5.38)."""
    trace, modifier = run("indirect_adaptive", 70_000.0, X_E, 20.0)
    estimates = modifier.estimates()
    assert steady_state_error(trace.f) < TOLERANCE
    assert abs(estimates["k_e_hat"] - 70_000.0) > 0.3 * 70_000.0
    # What is identified is the combination (5.23) needs: x̂_e + f_r/k̂_e equals the reference that works.
    assert estimates["x_e_hat"] + F_R / estimates["k_e_hat"] == pytest.approx(trace.x_r[-1])


@pytest.mark.parametrize(
    "name", ["none", "indirect_adaptive", "direct_adaptive", "integral", "rate_varying_integral"]
)
def test_swapping_modifiers_in_contact_does_not_jump_the_reference(name: str) -> None:
    """Bumpless swap: take over from the integral scheme mid-transient, passing the reference in force.

    The first reference may differ from the one in force by less than the 0.105 mm encoder resolution
    of the extension joint (docs/conventions.md), a step the positioner cannot see; the rate-varying
    integral's own per-period integration at the thesis's Γ = 7e-4 is larger than that, so for it the
    bound is Γ·|e|·T.
    """
    trace, _ = run("integral", 70_000.0, X_E, 0.1)
    x, xdot, f, x_r = trace.x[-1], trace.xdot[-1], trace.f[-1], trace.x_r[-1]
    assert 50.0 < f < 950.0  # genuinely in contact and mid-transient
    successor = make_modifier(name, target_stiffness=10_000.0)
    successor.reset(x, xdot, f, F_R, x_r=x_r)
    first, _ = successor.step(F_R, f, x, xdot)
    allowed = 0.105e-3
    if name == "rate_varying_integral":
        allowed = max(allowed, 7e-4 * abs(F_R - f) * T)
    assert abs(first - x_r) <= allowed
