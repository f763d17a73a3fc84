"""The scenario file format: the shipped files load, bad input is refused naming the key and the rule."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from hydro.base.clock import CONTROL_PERIOD, sample_time
from hydro.base.paths import SCENARIOS
from hydro.impedance.force_axis import AXIS, SIGN
from hydro.plant.kinematics import forward_kinematics
from hydro.plant.params import load_params
from hydro.scenario.profiles import (
    ForceProfile,
    PositionProfile,
    force_series,
    force_setpoint,
    position_reference,
    position_series,
)
from hydro.scenario.spec import load_scenario, scenario_from_mapping
from hydro.scenario.wiring import start_joints


def _benchmark() -> dict:
    with (SCENARIOS / "benchmark.yaml").open(encoding="utf-8") as stream:
        loaded: dict = yaml.safe_load(stream)
    return loaded


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_scenario_loads(path: Path) -> None:
    scenario = load_scenario(path)
    assert scenario.name == path.stem
    assert scenario.n_steps * scenario.control_period == pytest.approx(scenario.duration)


def test_benchmark_is_the_thesis_benchmark() -> None:
    s = load_scenario(SCENARIOS / "benchmark.yaml")
    assert (s.plate.x_e, s.plate.k_e, s.plant.start, s.modifier.name) == (
        0.13,
        70_000.0,
        "touching",
        "indirect_adaptive",
    )
    assert s.task.force == ForceProfile("constant", 1000.0)
    assert s.target_impedance().form == "c"


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (("plate", "k_e"), -5.0, "plate.k_e must be >= 0"),
        (("duration",), 0.0, "duration must be > 0"),
        (("duration",), 1.0005, "duration must be a whole number"),
        (("control_period",), "fast", "control_period must be a number"),
        (("plant", "start"), "hovering", "plant.start must be one of"),
        (("plant", "start"), {"gap": -0.01}, "plant.start.gap must be in [0, 1] m"),
        (("plant", "start"), {"gap": 2.0}, "plant.start.gap must be in [0, 1] m"),
        (("plant", "start"), {"gap": "1cm"}, "plant.start.gap must be a number"),
        (("plant", "start"), {"gap": 0.01, "q": [0, 0, 1]}, "exactly one of q, xyz, gap"),
        (("plant", "sensor_noise"), -1.0, "plant.sensor_noise must be >= 0"),
        (("controller", "law"), "pid", "controller.law must be one of"),
        (("controller", "gains"), "lab", "controller.gains must be one of"),
        (("controller", "overrides"), {"k_q": 1.0}, "controller.overrides.k_q is not a known key"),
        (("controller", "overrides"), {"k_p": -1.0}, "k_p must be > 0"),
        (("impedance", "form"), "d", "impedance.form must be one of"),
        (("impedance", "target"), "nothing", "impedance.target must be one of"),
        (("impedance", "zeta"), -0.1, "zeta must be > 0"),
        (("modifier", "name"), "magic", "modifier.name must be one of"),
        (("modifier", "parameters"), {"gamma_1": -2.0}, "gamma_1 must be > 0"),
        (("modifier", "parameters"), {"k_e_bounds": [2e5, 1e3]}, "inverted bounds"),
        (("modifier", "parameters"), {"gamma_9": 1.0}, "unknown parameters"),
        (("task", "force", "profile"), "ramp", "task.force.profile must be one of"),
        (("task", "force", "value"), float("nan"), "task.force.value must be finite"),
        (("task", "position", "profile"), "square", "task.position.profile must be one of"),
        (("events",), [{"t": 1.0}], "events[0] needs t and at least one of"),
        (("events",), [{"t": 99.0, "k_e": 1.0}], "events[0].t must be <= duration"),
        (("colour",), "blue", "colour is not a known key"),
    ],
)
def test_loader_refuses_bad_values_naming_the_key(path: tuple[str, ...], value: object, message: str) -> None:
    raw = _benchmark()
    node = raw
    for key in path[:-1]:
        node = node.setdefault(key, {})
    node[path[-1]] = value
    with pytest.raises(ValueError, match=message.replace("[", r"\[").replace(".", r"\.")):
        scenario_from_mapping(raw)


def test_a_gap_start_puts_the_tool_that_far_above_the_plate() -> None:
    raw = _benchmark()
    raw["plant"] = {"start": {"gap": 0.015}}
    scenario = scenario_from_mapping(raw)
    assert (scenario.plant.start, scenario.plant.start_gap) == ("gap", 0.015)
    a2 = load_params(None).a2
    x = SIGN * forward_kinematics(np.array(start_joints(scenario, a2)), a2)[AXIS]
    assert scenario.plate.x_e - x == pytest.approx(0.015, abs=1e-12)


def test_loader_requires_name_and_duration() -> None:
    raw = _benchmark()
    del raw["duration"]
    with pytest.raises(ValueError, match="duration is required"):
        scenario_from_mapping(raw)
    raw = _benchmark()
    raw["name"] = ""
    with pytest.raises(ValueError, match="name must be a non-empty string"):
        scenario_from_mapping(raw)


def test_force_profiles_follow_their_definitions() -> None:
    step = ForceProfile("step", value=10.0, amplitude=150.0, start_time=0.5)
    assert (force_setpoint(0.498, step), force_setpoint(0.5, step)) == (10.0, 160.0)
    sine = ForceProfile("sine", value=150.0, amplitude=100.0, frequency=0.1, start_time=2.0)
    assert force_setpoint(1.0, sine) == 150.0
    assert force_setpoint(4.5, sine) == 150.0 + 100.0 * math.sin(2.0 * math.pi * 0.1 * 2.5)


def test_circle_starts_at_its_phase_and_returns_after_one_period() -> None:
    circle = PositionProfile("circle", center=(1.25, 0.0, -0.13), radius=0.05, period=10.0,
                             phase=0.5 * math.pi, start_time=1.0)  # fmt: skip
    start = position_reference(0.0, circle, (0.0, 0.0, 0.0))
    assert start == pytest.approx((1.25, 0.0, -0.08), abs=1e-15)
    assert position_reference(11.0, circle, (0.0, 0.0, 0.0)) == pytest.approx(start, abs=1e-12)
    bottom = position_reference(6.0, circle, (0.0, 0.0, 0.0))
    assert bottom == pytest.approx((1.25, 0.0, -0.18), abs=1e-12)


@pytest.mark.parametrize(
    "force",
    [
        ForceProfile("constant", value=1000.0),
        ForceProfile("step", value=10.0, amplitude=150.0, start_time=0.5),
        ForceProfile("sine", value=150.0, amplitude=100.0, frequency=0.1, start_time=2.0),
    ],
)
@pytest.mark.parametrize(
    "position",
    [
        PositionProfile("hold"),
        PositionProfile("fixed", xyz=(1.2, 0.1, -0.13)),
        PositionProfile("circle", center=(1.25, 0.0, -0.13), radius=0.05, period=10.0, start_time=1.0),
    ],
)
def test_the_series_of_a_run_are_the_set_points_of_each_sample_bit_for_bit(
    force: ForceProfile, position: PositionProfile
) -> None:
    n, period, origin = 1500, CONTROL_PERIOD, (1.1, 0.05, -0.12)
    times = [sample_time(k, period) for k in range(n)]
    forces = force_series(force, n, period)
    assert forces.dtype == np.float64 and forces.tolist() == [force_setpoint(t, force) for t in times]
    rows = position_series(position, origin, n, period)
    assert rows.shape == (n, 3) and rows.flags.c_contiguous
    assert rows.tolist() == [list(position_reference(t, position, origin)) for t in times]


def test_a_fixed_point_or_a_circle_moves_with_the_arm_and_a_hold_has_nothing_to_move() -> None:
    from hydro.scenario.profiles import PositionProfile, relocated_profile

    circle = PositionProfile(kind="circle", center=(1.25, 0.0, -0.13), radius=0.05)
    moved = relocated_profile(circle, (-0.04, 0.0, 0.087))
    assert moved.center == pytest.approx((1.21, 0.0, -0.043)) and moved.radius == circle.radius
    fixed = relocated_profile(PositionProfile(kind="fixed", xyz=(1.0, 0.0, 0.0)), (0.5, 0.0, 0.0))
    assert fixed.xyz == pytest.approx((1.5, 0.0, 0.0))
    assert relocated_profile(PositionProfile(), (0.1, 0.2, 0.3)) == PositionProfile()
    with pytest.raises(ValueError, match="three finite"):
        relocated_profile(circle, (0.0, float("nan"), 0.0))
