"""``hydro tune``: the objective and its hard constraints, a seeded search that repeats itself, and a gains
file that is both a scenario's ``modifier.parameters`` and the modifier node's ``--params-file`` (read back
over ROS 2 from a real node process)."""

from __future__ import annotations

import os
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest

from hydro.design import batch, objective, scenario_api, tune
from hydro.design.grid import read_parameters


def _row(verdict: str = "regulated", **changes: Any) -> dict[str, Any]:
    row: dict[str, Any] = {
        "verdict": verdict,
        "k_e_n_per_m": 70000.0,
        "start": "gap_7cm",
        "f_r_n": 1000.0,
        "sensor_noise_n": 0.0,
        "settling_time_band_s": 3.0,
        "peak_after_setpoint_n": 1050.0,
        "metrics": {"steady_state_error_n": 1.0, "overshoot_n": 50.0, "hunting_amplitude_n": 20.0},
    }
    row.update(changes)
    return row


def test_the_objective_is_the_worst_weighted_case_and_constraints_dominate() -> None:
    spec = objective.make_spec("integral", "7000:140000", force_limit=2500.0)
    ratio = 20.0 ** (1.0 / 3.0)  # 4 log-spaced points over 7 000-140 000 N/m
    assert spec.stiffness == pytest.approx((7000.0, 7000.0 * ratio, 7000.0 * ratio**2, 140000.0), rel=1e-9)
    # J = 1·3 s + 0.1·5 % + 0.2·2 % = 3.9 s
    assert objective.case_cost(_row(), spec.weights, spec.duration) == pytest.approx(3.9)
    unsettled = _row(
        settling_time_band_s=None,
        metrics={"steady_state_error_n": 100.0, "overshoot_n": 0.0, "hunting_amplitude_n": 0.0},
    )
    assert objective.case_cost(unsettled, spec.weights, spec.duration) == pytest.approx(20.0 + 10.0)
    value, broken = objective.score([_row(), unsettled], spec)
    assert value == pytest.approx(30.0) and broken == []
    for bad, reason in (
        (_row("lost contact"), "lost contact"),
        (_row("diverged"), "diverged"),
        (_row(peak_after_setpoint_n=2600.0), "above the 2500 N limit"),
    ):
        value, broken = objective.score([_row(), bad], spec)
        assert value == pytest.approx(objective.VIOLATION_COST + 3.9) and reason in broken[0]


def test_bounds_come_from_modifiers_yaml_with_their_reasons() -> None:
    names = [b.name for b in objective.bounds("direct_adaptive")]
    assert "g_0" not in names and "beta_2" in names and len(names) == 10  # initial position: not a gain
    for modifier in ("indirect_adaptive", "direct_adaptive", "integral", "rate_varying_integral"):
        gains = objective.thesis_gains(modifier)
        for b in objective.bounds(modifier):
            assert b.low <= gains[b.name] <= b.high and b.source.startswith(("thesis", "assumed"))
    with pytest.raises(ValueError, match="no gains to tune"):
        objective.bounds("known_environment")


@pytest.fixture(scope="module")
def tuned(tmp_path_factory: pytest.TempPathFactory) -> tuple[objective.TuneResult, Path]:
    spec = objective.make_spec("integral", "7000:140000:2", starts="touching", trials=4, duration=2.0)
    folder = tmp_path_factory.mktemp("tune")
    result = tune.tune(spec, folder / "a", workers=2, progress=False)
    paths = tune.save(result, folder / "gains.yaml", folder / "a", "hydro tune (test)")
    return result, paths["gains"]


def test_the_same_command_gives_the_same_gains(
    tuned: tuple[objective.TuneResult, Path], tmp_path: Path
) -> None:
    first, _ = tuned
    assert first.trials[0].parameters == objective.thesis_gains("integral")  # the thesis's gains go first
    again = tune.tune(first.spec, tmp_path, workers=1, progress=False)  # a fresh store, another pool size
    assert [t.parameters for t in again.trials] == [t.parameters for t in first.trials]
    assert [t.value for t in again.trials] == [t.value for t in first.trials]
    assert again.best == first.best
    assert first.best_trial.value <= first.trials[0].value


def test_gains_yaml_is_a_scenario_parameter_block(tuned: tuple[objective.TuneResult, Path]) -> None:
    result, gains = tuned
    parameters = read_parameters(gains)
    assert parameters == result.best  # exact floats through YAML
    base = batch.load_base(scenario_api.BENCHMARK)
    base["modifier"] = {"name": "integral", "parameters": parameters}
    base["duration"] = 0.5
    scenario = scenario_api.scenario_from_mapping(base)
    assert dict(scenario.modifier.parameters) == result.best
    assert scenario_api.run_scenario(scenario).t.size == 250
    # as a scenario file: the block pasted under modifier.parameters
    text = gains.read_text()
    block = text.split("ros__parameters:\n", 1)[1]
    scenario_file = gains.with_name("tuned.yaml")
    scenario_file.write_text(
        f"name: tuned\nduration: 0.5\nmodifier:\n  name: integral\n  parameters:\n{block}", encoding="utf-8"
    )
    assert dict(scenario_api.load_scenario(scenario_file).modifier.parameters) == result.best


def test_the_modifier_node_takes_gains_yaml_as_its_params_file(
    tuned: tuple[objective.TuneResult, Path], tmp_path: Path, stop_process: Any
) -> None:
    rclpy = pytest.importorskip("rclpy")
    from rcl_interfaces.srv import GetParameters
    from rclpy.executors import SingleThreadedExecutor

    from hydro.graph.processes import dds_environment, executable_path

    result, gains = tuned
    name = f"tuned_modifier_{os.getpid()}"
    argv = [
        str(executable_path("hydro_control", "modifier")),
        "--ros-args",
        "-r",
        f"__node:={name}",
        "-p",
        "modifier:=integral",
        "--params-file",
        str(gains),
    ]
    log = (tmp_path / "modifier.log").open("wb")
    proc = subprocess.Popen(
        argv, stdout=log, stderr=subprocess.STDOUT, env=dds_environment(os.environ), start_new_session=True
    )
    context = rclpy.Context()
    rclpy.init(context=context)  # the caller's ROS_DOMAIN_ID
    try:
        node = rclpy.create_node(f"gains_reader_{os.getpid()}", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        client = node.create_client(GetParameters, f"/{name}/get_parameters")
        assert client.wait_for_service(timeout_sec=120.0), (tmp_path / "modifier.log").read_text()
        request = GetParameters.Request(names=["modifier", *result.best])
        values = None
        deadline = time.monotonic() + 120.0
        while (
            values is None and time.monotonic() < deadline
        ):  # a response can be lost before matching: ask again
            future = client.call_async(request)
            executor.spin_until_future_complete(future, timeout_sec=5.0)
            if future.done():
                values = future.result().values
            else:
                client.remove_pending_request(future)
        assert values is not None, "the node did not answer get_parameters"
        assert values[0].string_value == "integral"
        assert {n: v.double_value for n, v in zip(result.best, values[1:], strict=True)} == result.best
        assert proc.poll() is None  # it runs with those gains
        executor.shutdown()
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
        stop_process(proc)
        log.close()


def test_direct_adaptive_is_also_seeded_with_its_integral_corner() -> None:
    ((_, seed),) = objective.seed_trials("direct_adaptive")
    space = {b.name: b for b in objective.bounds("direct_adaptive")}
    assert set(seed) == set(space)
    for name, value in seed.items():
        assert space[name].low <= value <= space[name].high, name
    # (5.61) with the k_p / k_v adaptation off is the integral law with Γ = α1·ω_p: the thesis's 7e-5 m/(N s)
    assert seed["alpha_1"] * seed["omega_p"] == pytest.approx(7e-5)
    assert seed["k_p_0"] == 0.0 and seed["beta_2"] == space["beta_2"].low
    assert objective.seed_trials("integral") == []
