"""``hydro run --graph`` in lockstep computes what ``--core`` computes, and does it the same way twice."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from hydro.bag import bag_custom_data, raw_stamp_ns, read_bag
from hydro.base.timing import read_step_times, step_timing
from hydro.bench.graph import driver_timing
from hydro.graph.run import result_from_bag, run_graph
from hydro.loops.build import run_scenario
from hydro.scenario.spec import load_scenario

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
#: topics not sent once per sample (left out of the comparison: _data)
NOT_PER_SAMPLE = ("/rosout", "/diagnostics", "/safety_state", "/tf", "/contact_force", "/robot_description")
PERIODS = 200  # 0.4 s: contact, the estimator moving, the positioner breaking away


def _short_benchmark(tmp_path: Path) -> Path:
    data = yaml.safe_load((ROOT / "scenarios" / "benchmark.yaml").read_text())
    data["duration"] = PERIODS * data["control_period"]
    path = tmp_path / "benchmark_short.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def _data(bag: Path, last_ns: int) -> dict[str, list[bytes]]:
    """Per topic, the first message of each stamp up to ``last_ns`` (the last sample the chain completed),
    in stamp order: what each node computed for each sample.

    Left out, being wall-clock dependent by design: what the graph did with the driver's final sample and
    the task's reference sent ahead for it (the graph is stopped when the driver reports the end, so how far
    each node got is a race); receive times; how often the driver re-sent a waiting
    sample (identical bytes); the NPI's safe 0 V re-statements of its last answered stamp while an input is
    stale (start-up, a waiting lockstep driver ignores them); diagnostics, the driver's safety state (sent
    on change, not per sample), logs, and the viewer's topics (robot_state: tf and the force arrow at 50/s by
    stamp from a best-effort reader, the URDF once).
    """
    first: dict[str, dict[int, bytes]] = {}
    for m in read_bag(bag):
        if m.topic in NOT_PER_SAMPLE:
            continue
        stamp = raw_stamp_ns(m.raw)  # every chain message starts with a header (and /clock with a time)
        if stamp <= last_ns:
            first.setdefault(m.topic, {}).setdefault(stamp, m.raw)
    return {topic: [by_stamp[s] for s in sorted(by_stamp)] for topic, by_stamp in first.items()}


def test_lockstep_graph_equals_the_in_process_run_and_repeats_bit_for_bit(tmp_path: Path) -> None:
    path = _short_benchmark(tmp_path)
    scenario = load_scenario(path)
    steps_csv = tmp_path / "steps.csv"
    first = run_graph(
        path, "lockstep", bag=tmp_path / "first", log_dir=tmp_path / "logs1", step_times=steps_csv
    )
    second = run_graph(path, "lockstep", bag=tmp_path / "second", log_dir=tmp_path / "logs2")
    core = run_scenario(scenario)
    graph = result_from_bag(first.bag, scenario)

    assert len(graph.t) == len(core.t) == PERIODS
    # issue target: the same force trace within 1e-6 N (the chain computes the same floats)
    assert np.max(np.abs(graph.f - core.f)) <= 1e-6
    assert np.array_equal(graph.u, core.u)
    assert graph.metrics() == core.metrics()
    last_ns = round((PERIODS - 1) * scenario.control_period * 1e9)
    data = _data(first.bag, last_ns)
    assert {k: len(v) for k, v in data.items() if len(v) != PERIODS} == {}  # every topic, every sample
    assert first.missing == {} and second.missing == {}  # and the runner's own check agrees
    assert data == _data(second.bag, last_ns)

    # the driver timed its own stepping, samples 1 … PERIODS (sample 0 waits for the graph to start): a
    # span inside the run's wall time, so at least as fast as the run from launch
    timing = driver_timing(first.bag)
    assert timing["timed_periods"] == PERIODS - 1
    assert timing["steady_real_time_factor"] >= first.real_time_factor
    quantiles = list(timing["wall_per_period_ms"].values())
    assert quantiles == sorted(quantiles) and quantiles[0] > 0.0
    # … and wrote the times it took them from: every sample once, in order, on a clock that only advances
    steps, wall_ns = read_step_times(steps_csv)
    assert steps == list(range(1, PERIODS + 1)) and bool(np.all(np.diff(wall_ns) > 0))
    assert step_timing(steps, wall_ns, scenario.control_period) == timing

    custom = bag_custom_data(first.bag)
    assert yaml.safe_load(custom["scenario"]) == yaml.safe_load(path.read_text())
    assert custom["mode"] == "lockstep" and custom["git_commit"]
    frames = _frames(first.bag)
    assert {t: f for t, f in frames.items() if not f <= FRAMES.get(t, frozenset())} == {}, frames
    assert {"/joint_states", "/valve_command", "/position_reference", "/tf"} <= set(frames)


#: The frame every stamped message of the graph names (REP-105; hydro.plant.frames): the wrench its sensor's,
#: the rest base_link (joint-space messages as ros2_control's joint_state_broadcaster names them); the tf
#: transforms their parents. Diagnostics arrays name none (diagnostic_updater's convention).
FRAMES = {
    **dict.fromkeys(
        ("/joint_states", "/actuator_states", "/valve_command", "/joint_setpoint", "/safety_state",
         "/task_reference", "/position_reference", "/controller_diagnostics", "/environment_estimate"),
        frozenset({"base_link"}),
    ),
    "/force_torque_sensor_broadcaster/wrench": frozenset({"force_sensor"}),
    "/contact_force": frozenset({"force_sensor"}),
    "/tf": frozenset({"base_link", "waist_link", "shoulder_link", "boom_link", "tool0"}),
    "/diagnostics": frozenset({""}),
}  # fmt: skip


def _frames(bag: Path) -> dict[str, set[str]]:
    """The frame ids each topic's stamped messages name (a tf message: its transforms' parents)."""
    from hydro.bag import read_bag_decoded

    seen: dict[str, set[str]] = {}
    for topic, _t, msg in read_bag_decoded(bag):
        if hasattr(msg, "transforms"):
            seen.setdefault(topic, set()).update(t.header.frame_id for t in msg.transforms)
        elif hasattr(msg, "header"):
            seen.setdefault(topic, set()).add(msg.header.frame_id)
    return seen


def test_plate_events_reach_the_graph_at_the_sample_the_in_process_run_applies_them(tmp_path: Path) -> None:
    data = yaml.safe_load((ROOT / "scenarios" / "benchmark.yaml").read_text())
    data["duration"] = 100 * data["control_period"]
    # at 0.1 s the plate stiffens to 140 000 N/m and moves 2 mm (t between two samples: the next one applies)
    data["events"] = [{"t": 0.1001, "k_e": 140_000.0, "x_e": data["plate"]["x_e"] + 0.002}]
    path = tmp_path / "events.yaml"
    path.write_text(yaml.safe_dump(data))
    scenario = load_scenario(path)
    run = run_graph(path, "lockstep", bag=tmp_path / "bag", log_dir=tmp_path / "logs")
    graph, core = result_from_bag(run.bag, scenario), run_scenario(scenario)
    without = run_scenario(load_scenario(_without_events(data, tmp_path)))

    assert np.max(np.abs(graph.f - core.f)) <= 1e-6 and np.array_equal(graph.u, core.u)
    assert graph.metrics() == core.metrics()
    changed = np.flatnonzero(core.f != without.f)
    assert changed.size and core.t[changed[0]] > 0.1  # the event is felt, and not before its time
    assert "plate event at t = 0.1020 s" in (run.log_dir / "hydro_sim.log").read_text()


def _without_events(data: dict, tmp_path: Path) -> Path:  # type: ignore[type-arg]
    path = tmp_path / "no_events.yaml"
    path.write_text(yaml.safe_dump({k: v for k, v in data.items() if k != "events"}))
    return path


@pytest.mark.parametrize(
    ("text", "reason"),
    [
        ("{", "not JSON"),
        ('{"t": 1}', "JSON list"),
        ('[{"t": 1}]', "at least one of"),
        ('[{"t": 1, "k": 5}]', "at least one of"),
        ('[{"t": -1, "k_e": 5}]', "t >= 0"),
        ('[{"t": 1, "k_e": -5}]', "k_e and c_e must be >= 0"),
        ('[{"t": 1, "x_e": NaN}]', "finite"),
    ],
)
def test_bad_plate_events_are_refused_with_the_reason(text: str, reason: str) -> None:
    from hydro_sim.driver import _plate_events

    with pytest.raises(ValueError, match=reason):
        _plate_events(text)
    assert _plate_events('[{"t": 2, "k_e": 1}, {"t": 1, "x_e": 0.1}]') == [
        (1.0, {"x_e": 0.1}),
        (2.0, {"k_e": 1.0}),
    ]
