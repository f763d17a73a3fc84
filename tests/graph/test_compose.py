"""A scenario maps onto the graph's node processes with the parameters the in-process runner uses."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from hydro.graph.compose import graph_for
from hydro.scenario.spec import load_scenario

ROOT = Path(__file__).resolve().parents[2]


def test_benchmark_runs_the_indirect_adaptive_estimator_node_between_task_and_filter() -> None:
    nodes = graph_for(load_scenario(ROOT / "scenarios" / "benchmark.yaml"))
    assert [(n.package, n.executable) for n in nodes] == [
        ("hydro_sim", "driver"),
        ("hydro_control", "task"),
        ("hydro_estimation", "indirect_adaptive"),
        ("hydro_control", "impedance_filter"),
        ("hydro_control", "npi_controller"),
    ]
    by_name = {n.name: n for n in nodes}
    assert by_name["indirect_adaptive"].parameters["k_e_hat_0"] == 35_000.0
    assert by_name["hydro_sim"].parameters["mode"] == "lockstep"
    task = by_name["task"].parameters
    assert task["force.value"] == 1000.0 and all(math.isfinite(v) for v in task["position.origin"])
    assert all(not n.remaps for n in nodes)


def test_controller_gains_of_the_scenario_reach_every_joint() -> None:
    nodes = graph_for(load_scenario(ROOT / "scenarios" / "benchmark.yaml"))
    npi = next(n for n in nodes if n.executable == "npi_controller").parameters
    assert npi["joint_2.k_p"] == 950.0 and npi["joint_3.k_p"] == 2000.0  # simulation set, extension set
    assert npi["laws"] == ["npi", "npi", "npi"]


def test_plain_pbic_on_a_moving_reference_has_no_modifier_and_the_filter_reads_the_task() -> None:
    nodes = graph_for(load_scenario(ROOT / "scenarios" / "interrupted_circle.yaml"), "realtime")
    assert "modifier" not in {n.executable for n in nodes}
    impedance = next(n for n in nodes if n.executable == "impedance_filter")
    assert impedance.remaps == {"position_reference": "task_reference"}
    assert impedance.parameters["M"] == [50.0, 50.0, 50.0]  # the interrupted_circle target (thesis 4.3.3)


def test_unknown_clock_mode_is_refused() -> None:
    with pytest.raises(ValueError, match="mode must be one of"):
        graph_for(load_scenario(ROOT / "scenarios" / "benchmark.yaml"), "fast")


def test_the_driver_waits_until_every_published_topic_has_the_readers_the_graph_keeps() -> None:
    from hydro.graph.compose import start_gate

    nodes = graph_for(load_scenario(ROOT / "scenarios" / "benchmark.yaml"))
    assert dict(entry.rsplit("=", 1) for entry in start_gate(nodes, "lockstep")) == {
        "/clock": "1",  # the recorder only
        "actuator_states": "1",
        "controller_diagnostics": "1",
        "environment_estimate": "1",
        "force_torque_sensor_broadcaster/wrench": "3",  # modifier, filter, recorder
        # not the readers a node drops after its first sample (the filter's joint states, the modifier's
        # ear for the reference in force): a restarted driver would wait for them for ever
        "joint_states": "4",  # task, modifier, NPI, recorder
        "position_reference": "2",  # filter, recorder
        "task_reference": "2",
        "joint_setpoint": "2",
        "valve_command": "2",  # driver, recorder
        "safety_state": "9",  # two per controller (task, modifier, filter, NPI), recorder
    }
    assert not any(e.startswith("/clock") for e in start_gate(nodes, "realtime"))


def test_the_gate_follows_a_remap() -> None:
    from hydro.graph.compose import start_gate

    nodes = graph_for(load_scenario(ROOT / "scenarios" / "interrupted_circle.yaml"))
    gate = dict(entry.rsplit("=", 1) for entry in start_gate(nodes, "lockstep", recorder=False))
    assert gate["task_reference"] == "1" and "position_reference" not in gate  # the filter reads the task


def test_the_critical_path_runs_at_realtime_priority_and_the_task_does_not() -> None:
    scenario = load_scenario(ROOT / "scenarios" / "benchmark.yaml")
    priority = {n.executable: n.parameters.get("realtime_priority", 0) for n in graph_for(scenario)}
    assert priority == {
        "driver": 20, "task": 0, "indirect_adaptive": 20, "impedance_filter": 20, "npi_controller": 20,
    }  # fmt: skip
    # realtime: the task runs below the chain, above every normal process (a starved task stalls the chain)
    realtime = {
        n.executable: n.parameters.get("realtime_priority", 0) for n in graph_for(scenario, "realtime")
    }
    assert realtime["task"] == 10 and realtime["npi_controller"] == 20
    off = {n.parameters.get("realtime_priority", 0) for n in graph_for(scenario, "lockstep", 0)}
    assert off == {0}
    with pytest.raises(ValueError, match="realtime_priority must be"):
        graph_for(scenario, "lockstep", 100)


def test_no_process_off_the_chain_has_a_middleware_thread_at_or_above_the_chain() -> None:
    """Issue 23: every recorder's middleware at the chain's + 5 starved the chain (477 watchdog trips in
    10 min, ``recorder/dds.ev.0`` holding the CPU). Off the chain — recorder, task, the external driver's
    watch — the middleware runs above every normal thread and below the chain; the chain's own above it."""
    from hydro.graph.compose import REALTIME_PRIORITY
    from hydro.graph.run import external_graph_nodes, graph_nodes

    chain = {"driver", "indirect_adaptive", "impedance_filter", "npi_controller"}
    benchmark = ROOT / "scenarios" / "benchmark.yaml"
    for mode in ("lockstep", "realtime"):
        recorder, nodes = graph_nodes(benchmark, mode, Path("bag"))
        ext_recorder, ext_nodes = external_graph_nodes(
            benchmark, mode, Path("bag"), None, None, 60.0, Path("report.json")
        )
        for node in [recorder, *nodes, ext_recorder, *ext_nodes]:
            middleware = int(node.parameters.get("middleware_priority", 0))
            own = int(node.parameters.get("realtime_priority", 0))
            if node.executable in chain:
                assert middleware == REALTIME_PRIORITY + 5, (mode, node.name)
            else:
                assert own < middleware < REALTIME_PRIORITY, (mode, node.name, own, middleware)
        recorder, nodes = graph_nodes(benchmark, mode, Path("bag"), realtime_priority=0)
        assert {int(n.parameters.get("middleware_priority", 0)) for n in [recorder, *nodes]} == {0}


def test_the_gate_counts_safety_readers_only_of_the_nodes_that_hold_on_the_state() -> None:
    """Two safety_state readers per controller (task, modifier, filter, NPI) and the recorder's: the
    viewer's robot_state reads none, and a gate counting it waited for ever (no regulation in 180 s)."""
    from hydro.graph.run import graph_nodes

    for mode in ("lockstep", "realtime"):
        _recorder, nodes = graph_nodes(ROOT / "scenarios" / "benchmark.yaml", mode, Path("bag"))
        assert "robot_state" in {n.executable for n in nodes}
        driver = next(n for n in nodes if n.executable == "driver")
        gate = dict(entry.rsplit("=", 1) for entry in driver.parameters["start_gate"])
        assert gate["safety_state"] == "9", (mode, gate)


def test_only_the_realtime_controller_closes_the_valves_with_0_v_while_an_input_is_stale() -> None:
    """A lockstep driver never advances without the answer; a 0 V stamped with a sample whose answer it
    missed would be taken for it (hydro_control.npi_controller.NpiController._hold_safe)."""
    scenario = load_scenario(ROOT / "scenarios" / "benchmark.yaml")
    for mode, hold in (("lockstep", False), ("realtime", True)):
        (npi,) = [n for n in graph_for(scenario, mode) if n.executable == "npi_controller"]
        assert npi.parameters["stale_hold"] is hold, mode
