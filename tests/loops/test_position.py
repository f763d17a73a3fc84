"""The fused position loop is the runner, bit for bit, only faster."""

from __future__ import annotations

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.control.controller import JointControllers
from hydro.control.setpoints import benchmark, shortened
from hydro.loops.position import fusable, run_position_loop
from hydro.loops.runner import RunResult, Trajectory, run
from hydro.studies.position import JOINT, PlantSetup, default_plant_setup

DT = CONTROL_PERIOD
FIELDS = ("t", "q_d", "qd_d", "q", "q_true", "qd_est", "u", "integral", "n_fired")


@pytest.fixture(scope="module")
def setup() -> PlantSetup:
    return default_plant_setup()


def both(setup: PlantSetup, law: str, name: str, until: float) -> tuple[RunResult, RunResult]:
    bench = shortened(benchmark(name, DT), until)
    source = Trajectory.hold_except(setup.q0, JOINT, bench.q_d, bench.qd_d, bench.qdd_d)

    def controllers() -> JointControllers:
        return JointControllers(["npi", law, "npi"], DT, list(setup.joint_gains), resolution=setup.resolution)

    plant = setup.make()
    assert fusable(plant)
    return run(setup.make(), controllers(), source, len(source), DT), run_position_loop(
        plant, controllers(), source, DT
    )


@pytest.mark.parametrize(
    ("law", "name", "until"),
    [("npi", "small_sine", 2.0), ("deadband_hysteresis", "small_sine", 2.0), ("pi", "large_step_ramp", 8.5)],
)
def test_fused_loop_equals_the_runner(setup: PlantSetup, law: str, name: str, until: float) -> None:
    runner, fused = both(setup, law, name, until)
    assert np.ptp(runner.q_true[:, JOINT]) > 0.0  # the joint moved: the comparison is not of two rests
    for field in FIELDS:
        np.testing.assert_array_equal(getattr(fused, field), getattr(runner, field), err_msg=field)


def test_a_plant_with_sensor_noise_runs_through_the_runner() -> None:
    from hydro.plant import Plant, load_params

    noisy = Plant(load_params().replace(sensor_noise=5.0), seed=1)
    assert not fusable(noisy)
