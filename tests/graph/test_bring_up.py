"""Bring-up for any driver, without processes: ``hydro graph params`` files and lines, the external graph's
nodes, namespaces, the watch's report, and ``hydro run`` refusing graph options with ``--core``."""

from __future__ import annotations

import math
import shlex
from pathlib import Path

import pytest
import yaml

from hydro import topics
from hydro.base.clock import CONTROL_PERIOD, StampClock
from hydro.cli import main
from hydro.graph.external import DriverWait, check_namespace, read_report
from hydro.graph.params import bring_up_nodes, write_params

ROOT = Path(__file__).resolve().parents[2]
BENCHMARK = ROOT / "scenarios" / "benchmark.yaml"


def test_external_graph_has_no_driver_and_nothing_of_the_simulators_start() -> None:
    nodes = {n.name: n for n in bring_up_nodes(BENCHMARK)}
    assert sorted(nodes) == [
        "impedance_filter", "indirect_adaptive", "npi_controller", "recorder", "robot_state", "task",
    ]  # fmt: skip
    task = nodes["task"].parameters
    assert all(math.isnan(v) for v in task["position.origin"])  # the arm's first sample, not the sim's start
    assert task["time_base"] == nodes["npi_controller"].parameters["time_base"] == "first_sample"
    expect = nodes["recorder"].parameters["expect"]
    assert f"{topics.JOINT_STATES}=sensor_msgs/msg/JointState" in expect
    assert nodes["recorder"].parameters["nice_middleware"] is False
    # the simulator's start, from which the scenario's positions move to the arm's first sample
    assert task["frame_origin"] == pytest.approx([1.25, 0.0, -0.13])
    assert nodes["indirect_adaptive"].parameters["frame_origin"] == pytest.approx(0.13)


def test_params_files_apply_under_any_namespace_and_the_lines_start_the_same_nodes(tmp_path: Path) -> None:
    nodes = bring_up_nodes(BENCHMARK, namespace="arm1", encoder_resolution=[5e-4, 5e-4, 1e-4])
    lines = write_params(nodes, tmp_path)
    for node, line in zip(nodes, lines, strict=True):
        data = yaml.safe_load(line.params_file.read_text())
        assert list(data) == ["/**"]  # any name, any namespace
        assert data["/**"]["ros__parameters"] == yaml.safe_load(yaml.safe_dump(dict(node.parameters)))
        argv = shlex.split(line.ros2_run)
        assert argv[:4] == ["ros2", "run", node.package, node.executable]
        assert argv[4:6] == ["--ros-args", "-r"] and "__ns:=/arm1" in argv
        assert argv[argv.index("--params-file") + 1] == str(line.params_file)
        # the line from install/ takes the same arguments as `ros2 run`
        assert shlex.split(line.install)[1:] == argv[4:]
        assert shlex.split(line.install)[0].endswith(f"{node.package}/lib/{node.package}/{node.executable}")
    npi = yaml.safe_load((tmp_path / "npi_controller.yaml").read_text())["/**"]["ros__parameters"]
    assert npi["encoder_resolution"] == [5e-4, 5e-4, 1e-4]


def test_a_lockstep_graph_in_a_namespace_has_its_own_clock() -> None:
    for node in bring_up_nodes(BENCHMARK, mode="lockstep", driver="sim", namespace="arm2"):
        assert node.namespace == "/arm2"
        assert dict(node.remaps)[topics.CLOCK] == "/arm2/clock"


@pytest.mark.parametrize("bad", ["1arm", "arm-1", "a//b", "a b"])
def test_a_bad_namespace_is_refused_naming_the_rule(bad: str) -> None:
    with pytest.raises(ValueError, match="--namespace must be ROS name tokens"):
        check_namespace(bad)


def test_the_watch_report_and_the_runners_lines(tmp_path: Path) -> None:
    report = tmp_path / "driver.json"
    said: list[str] = []
    wait = DriverWait(report, "/joint_states", 5.0, said.append)
    assert wait.poll().state == "starting" and said == ["starting the controllers (0 s)"]
    report.write_text('{"state": "waiting"}')
    wait.poll()
    assert said[-1] == "waiting for a driver on /joint_states (up to 5 s): start it now"
    report.write_text(
        '{"state": "running", "first_stamp_ns": 7, "first_position": [0, 1, 2], "driver": ["/d"]}'
    )
    assert wait.poll().first_stamp_ns == 7 and said[-1].startswith(
        "driver found (/d): first joints [0, 1, 2]"
    )
    report.write_text('{"state": "timeout", "error": "no driver within 5 s: nothing heard on joint_states"}')
    with pytest.raises(TimeoutError, match="no driver within 5 s"):
        wait.poll()
    assert read_report(tmp_path / "none.json").state == "starting"


def test_first_sample_time_counts_from_the_first_stamp_and_grid_is_k_t() -> None:
    grid = StampClock(CONTROL_PERIOD)
    assert grid.index(4_000_000) == 2 and grid.time(4_000_000) == 0.004 and grid.stamp(3) == 6_000_000
    own = StampClock(0.005, "first_sample")
    t0 = 1_797_588_881_585_099_601  # ROS time, not on any grid
    assert own.index(t0) == 0 and own.time(t0) == 0.0
    assert own.index(t0 + 5_100_000) == 1 and own.time(t0 + 5_100_000) == pytest.approx(0.0051, abs=1e-12)
    with pytest.raises(ValueError, match="time_base must be one of"):
        StampClock(CONTROL_PERIOD, "wall")


@pytest.mark.parametrize("option", [["--bag", "x"], ["--mode", "realtime"], ["--driver", "external"],
                                    ["--namespace", "a"], ["--compose"]])  # fmt: skip
def test_graph_options_with_core_are_refused_in_one_line(
    option: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["run", str(BENCHMARK), "--core", *option]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("hydro: error: --") and "not for --core" in err and len(err.splitlines()) == 1
