"""Each law of thesis ch. 4.2 against hand-computed control periods."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.control import laws
from hydro.control.controller import JointControllers
from hydro.control.gains import GAIN_NAMES, LAWS, gains_vector, law_id, load_gains

DT = CONTROL_PERIOD
DEG = math.pi / 180.0
G = load_gains("simulation")
GV = gains_vector(G)


def step(
    law: str, state: np.ndarray, e: float, qd: float = 0.0, qd_d: float = 0.0, qdd_d: float = 0.0
) -> float:
    return float(laws.law_step(law_id(law), GV, state, e, qd, qd_d, qdd_d, DT))


def fresh() -> np.ndarray:
    return np.zeros(laws.N_LAW_STATE)


def test_kernel_gain_indices_follow_gain_names() -> None:
    for index, name in enumerate(GAIN_NAMES):
        assert getattr(laws, f"G_{name.upper()}") == index
    assert len(GAIN_NAMES) == laws.N_GAINS
    for index, name in enumerate(LAWS):
        assert getattr(laws, f"LAW_{name.upper()}") == index


def test_p_output_is_kp_times_error_and_saturates_at_3_volts() -> None:
    e = 0.5e-3  # rad: inside the linear range (k_p e = 0.475 V)
    assert step("p", fresh(), e) == pytest.approx(G.k_p * e)
    assert step("p", fresh(), 0.1) == 3.0
    assert step("p", fresh(), -0.1) == -3.0


def test_pi_integrates_the_error_with_its_own_gain() -> None:
    s, e = fresh(), 1e-4
    for n in range(1, 6):
        u = step("pi", s, e)
        assert u == pytest.approx(G.k_p * e + G.k_i_pi * n * e * DT)


def test_pi_winds_up_under_saturation_but_antiwindup_holds_the_output_at_the_limit() -> None:
    e = math.radians(5.0)
    pi, aw = fresh(), fresh()
    for _ in range(500):  # 1 s saturated
        assert step("pi", pi, e) == 3.0
        assert step("pi_antiwindup", aw, e) == 3.0
        assert aw[laws.S_V] == pytest.approx(3.0)  # the unsaturated output is held exactly at the limit
    assert G.k_i_pi * pi[laws.S_INTEGRAL] == pytest.approx(G.k_i_pi * e * 1.0, rel=1e-9)  # wound up: 524 V
    assert aw[laws.S_INTEGRAL] == pytest.approx(3.0 - G.k_p * e)
    # a small error of the other sign: the anti-wind-up output leaves the limit at once, PI stays saturated
    assert step("pi", pi, -1e-4) == 3.0
    assert step("pi_antiwindup", aw, -1e-4) < 0.0


def test_rate_factor_is_one_at_rest_and_falls_continuously_to_zero() -> None:
    alpha = G.alpha_morse
    assert laws.rate_factor(alpha, 0.0) == 1.0
    v = np.linspace(0.0, 100.0 * math.sqrt(alpha), 20001)
    f = np.array([laws.rate_factor(alpha, x) for x in v])
    assert np.all(np.diff(f) < 0.0)
    # continuous: the steepest slope of α/(α+v²) is 3√3/(8√α); adjacent samples differ by no more than that
    assert (
        np.max(np.abs(np.diff(f))) <= 3.0 * math.sqrt(3.0) / (8.0 * math.sqrt(alpha)) * (v[1] - v[0]) * 1.0001
    )
    assert f[-1] < 1e-3
    assert laws.rate_factor(alpha, -0.3) == laws.rate_factor(alpha, 0.3)


def test_morse_multiplies_the_whole_integral_by_the_factor_of_the_joint_velocity() -> None:
    s, e, qd = fresh(), 2e-4, 0.2 * DEG
    s[laws.S_INTEGRAL] = 1e-5
    u = step("rate_varying", s, e, qd=qd, qd_d=5.0)
    f = G.alpha_morse / (G.alpha_morse + qd**2)
    assert s[laws.S_INTEGRAL] == pytest.approx((1e-5 + e * DT) * f)
    assert u == pytest.approx(G.k_p * e + G.k_i * (1e-5 + e * DT) * f)


def test_modified_law_uses_the_velocity_error_so_tracking_keeps_the_integral() -> None:
    s = fresh()
    s[laws.S_INTEGRAL] = 1e-5
    step("modified_rate_varying", s, 0.0, qd=10 * DEG, qd_d=10 * DEG)  # on the trajectory: ė = 0
    assert s[laws.S_INTEGRAL] == 1e-5
    step("rate_varying", s, 0.0, qd=10 * DEG, qd_d=10 * DEG)  # Morse resets at speed
    assert s[laws.S_INTEGRAL] < 1e-8


def test_alpha_is_tied_to_the_setpoint_velocity() -> None:
    at_rest = laws.alpha_of_setpoint_velocity(G.alpha_max, G.gamma, G.theta_dot_max, 0.0)
    at_max = laws.alpha_of_setpoint_velocity(G.alpha_max, G.gamma, G.theta_dot_max, -G.theta_dot_max)
    assert at_rest == pytest.approx(G.gamma * G.alpha_max)
    assert at_max == pytest.approx(G.alpha_max * (G.gamma + 1.0))


def test_stiction_estimate_is_the_velocity_error_when_stuck_and_zero_at_rest_or_on_track() -> None:
    qd_d = 1.0 * DEG
    assert laws.stiction_velocity_error(qd_d, 0.0, G.beta) == pytest.approx(qd_d)
    assert laws.stiction_velocity_error(qd_d, qd_d, G.beta) == 0.0
    assert laws.stiction_velocity_error(0.0, 0.0, G.beta) == 0.0
    assert laws.stiction_velocity_error(0.0, qd_d, G.beta) == 0.0
    half = laws.stiction_velocity_error(qd_d, 0.5 * qd_d, G.beta)
    assert half == pytest.approx((0.5 * qd_d) / (1.0 + G.beta * 0.25))


def test_augmentation_fires_exactly_once_per_detection() -> None:
    s = fresh()
    e = 1e-4  # rad: k_p e = 0.095 V, far below U_upper
    qd_d = 1.0 * DEG  # set-point moving, joint stuck: ė_stiction = 1 °/s > ė_min
    u = step("npi", s, e, qd=0.0, qd_d=qd_d)
    assert u == pytest.approx(G.u_upper)
    assert s[laws.S_INTEGRAL] == pytest.approx((G.u_upper - G.k_p * e) / G.k_i)
    # still stuck: the integral continues from the augmented level, no second augmentation
    integral = s[laws.S_INTEGRAL]
    f = G.alpha_max * (G.gamma + qd_d / G.theta_dot_max)
    f = f / (f + qd_d**2)
    u = step("npi", s, e, qd=0.0, qd_d=qd_d)
    assert s[laws.S_N_FIRED] == 1.0
    assert u == pytest.approx(G.k_p * e + G.k_i * (integral + e * DT) * f)
    for _ in range(100):
        step("npi", s, e, qd=0.0, qd_d=qd_d)
    assert s[laws.S_N_FIRED] == 1.0
    # the joint moves (detection ends), then sticks again: a new detection, one more augmentation
    s[laws.S_INTEGRAL] = 0.0
    step("npi", s, e, qd=qd_d, qd_d=qd_d)
    assert s[laws.S_DETECTION] == 0.0
    assert step("npi", s, e, qd=0.0, qd_d=qd_d) == pytest.approx(G.u_upper)
    assert s[laws.S_N_FIRED] == 2.0
    # downward: to −U_lower
    s = fresh()
    assert step("npi", s, -e, qd=0.0, qd_d=-qd_d) == pytest.approx(-G.u_lower)


def test_augmentation_does_not_fire_below_the_threshold_or_against_the_output_sign() -> None:
    s = fresh()
    step("npi", s, 1e-4, qd=0.0, qd_d=0.5 * G.e_dot_min)
    assert s[laws.S_N_FIRED] == 0.0
    s = fresh()
    step("npi", s, -1e-4, qd=0.0, qd_d=1.0 * DEG)  # u < 0 while the set-point moves up
    assert s[laws.S_N_FIRED] == 0.0


def test_braking_acceleration_only_when_the_setpoint_slows_down() -> None:
    assert laws.braking_acceleration(1.0, -2.0) == -2.0
    assert laws.braking_acceleration(-1.0, 2.0) == 2.0
    assert laws.braking_acceleration(1.0, 2.0) == 0.0
    assert laws.braking_acceleration(0.0, 2.0) == 0.0
    qd_d, qdd_d = 5 * DEG, -30 * DEG  # on track (ė = 0, so f = 1 and no detection)
    braking, accelerating = fresh(), fresh()
    step("npi", braking, 0.0, qd=qd_d, qd_d=qd_d, qdd_d=qdd_d)
    step("npi", accelerating, 0.0, qd=qd_d, qd_d=qd_d, qdd_d=-qdd_d)
    assert braking[laws.S_INTEGRAL] == pytest.approx(G.k_a * qdd_d * DT)
    assert accelerating[laws.S_INTEGRAL] == 0.0


def test_conventional_deadband_augmentation_has_an_off_position() -> None:
    inside = 0.5 * G.u_min / G.k_p  # |u| < U_min
    outside = 2.0 * G.u_min / G.k_p
    s = fresh()
    assert step("deadband_comp", s, outside) == pytest.approx(G.k_p * outside + G.k_i * outside * DT + G.u_0)
    assert step("deadband_comp", fresh(), inside) == pytest.approx(G.k_p * inside + G.k_i * inside * DT)
    assert step("deadband_comp", fresh(), -outside) < -G.u_0


def test_hysteresis_augmentation_switches_only_when_the_sign_has_definitely_changed() -> None:
    inside = 0.5 * G.u_min / G.k_p
    outside = 2.0 * G.u_min / G.k_p
    s = fresh()
    assert step("deadband_hysteresis", s, inside) < G.u_min  # off until the first switch
    step("deadband_hysteresis", s, outside)
    assert s[laws.S_AUGMENT] == G.u_0
    s[laws.S_INTEGRAL] = 0.0
    step("deadband_hysteresis", s, -inside)  # slightly negative: keeps +U_0
    assert s[laws.S_AUGMENT] == G.u_0
    s[laws.S_INTEGRAL] = 0.0
    step("deadband_hysteresis", s, -outside)
    assert s[laws.S_AUGMENT] == -G.u_0


@pytest.mark.parametrize("law", LAWS)
def test_every_law_saturates_at_3_volts(law: str) -> None:
    s = fresh()
    for _ in range(50):
        assert abs(step(law, s, 0.3, qd=0.0, qd_d=1.0)) <= 3.0


@pytest.mark.parametrize(
    ("change", "message"),
    [({"k_p": -950.0}, "k_p must be > 0"), ({"k_i": -1.0}, "k_i must be >= 0"),
     ({"alpha": 0.0}, "alpha must be > 0"), ({"alpha_max": -1.0}, "alpha_max must be > 0"),
     ({"u_upper": 4.0}, "u_upper must be <= u_sat")],
)  # fmt: skip
def test_bad_gains_are_refused_with_the_reason(change: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        G.with_(**change)


def test_unknown_law_is_refused_with_the_known_names() -> None:
    with pytest.raises(ValueError, match="law must be one of p, pi"):
        JointControllers("pid", DT)


def test_gains_are_loaded_in_si() -> None:
    assert G.alpha_max == pytest.approx(15000.0 * DEG**2)
    assert G.theta_dot_max == pytest.approx(14.0 * DEG)
    assert G.k_a == pytest.approx(150e-6)
    assert G.e_dot_min == pytest.approx(0.15 * DEG)
    experiment = load_gains("experiment")
    assert (experiment.k_p, experiment.u_upper) == (1200.0, 1.1)
    with pytest.raises(ValueError, match="gain_set must be one of"):
        load_gains("lab")


def test_modified_law_with_alpha_of_the_setpoint_velocity_hand_computed() -> None:
    s, e, qd, qd_d = fresh(), 3e-4, 1.0 * DEG, 4.0 * DEG
    s[laws.S_INTEGRAL] = 2e-5
    u = step("modified_rate_varying_alpha", s, e, qd=qd, qd_d=qd_d)
    alpha = G.alpha_max * (G.gamma + qd_d / G.theta_dot_max)
    integral = (2e-5 + e * DT) * alpha / (alpha + (qd_d - qd) ** 2)
    assert s[laws.S_INTEGRAL] == pytest.approx(integral, rel=1e-12)
    assert u == pytest.approx(G.k_p * e + G.k_i * integral, rel=1e-12)
