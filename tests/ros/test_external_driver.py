"""``hydro run … --graph --driver external --mode realtime`` on a driver that is not ours.

The driver is tests/ros/reference_driver.py, written from docs/driver.md's topic-contract table alone (typed
messages, ROS default QoS on every topic, its own ROS-time stamps, wall-clock timer and crude plant). The
controllers must regulate the benchmark's force on it, and the bag must hold every topic and the driver's
samples. Everything is waited for as an event, with generous deadlines (conftest.DEADLINE_S).
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import DEADLINE_S, python_script, stop

from hydro import topics
from hydro.bag import raw_stamp_ns, read_bag, read_bag_decoded
from hydro.graph.run import result_from_bag
from hydro.scenario.spec import load_scenario

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
#: The benchmark at T = 5 ms (realtime on two shared cores: docs/graph.md), 20 s as in the thesis.
PERIOD_S = 0.005
#: The issue's criterion: the mean force over the last 5 s within 3 % of the set-point.
LAST_S, FORCE_TOLERANCE = 5.0, 0.03
#: Share of the driver's samples (over the run) the bag must hold.
SAMPLES_KEPT = 0.99
#: The peak force an arm starting elsewhere may reach [N]: a quarter of the 1000 N set-point over it (1038 N
#: measured); a start whose plate estimate lies inside the plate goes to the force limit (4002 N mean here
#: with the relocation off, 2565 N in issue 24).
PEAK_BOUND_N = 1250.0
#: The reference driver as the conformance tests start it (a loaded machine answers late: the command age at
#: its maximum; the force-limit check pushes 1.25 x 800 N, the benchmark's 1000 N).
REFERENCE = (
    f"{sys.executable} {ROOT / 'tests/ros/reference_driver.py'} --ros-args -p command_max_age:=1.0 "
    "-p force_limit:=800.0"
)


def _scenario(tmp_path: Path, name: str = "benchmark") -> Path:
    data = yaml.safe_load((ROOT / "scenarios" / "benchmark.yaml").read_text())
    data["control_period"] = PERIOD_S
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


class Lines:
    """A process's stderr lines, read by a thread (the pipe never fills); wait for one as an event."""

    def __init__(self, proc: subprocess.Popen[str]) -> None:
        self.lines: list[str] = []
        self._event = threading.Condition()
        assert proc.stderr is not None
        self._thread = threading.Thread(target=self._read, args=(proc.stderr,), daemon=True)
        self._thread.start()

    def _read(self, stream: object) -> None:
        for line in stream:  # type: ignore[attr-defined]
            with self._event:
                self.lines.append(line)
                self._event.notify_all()

    def read_all(self, timeout: float) -> list[str]:
        """Every line, once the process has closed its stderr (the reader thread ends at EOF)."""
        self._thread.join(timeout)
        with self._event:
            return list(self.lines)

    def wait_for(self, text: str, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        with self._event:
            while not any(text in line for line in self.lines):
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._event.wait(left)
            return True


def hydro_run(*args: str | Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, "-m", "hydro.cli", "run", *map(str, args)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip


def start_reference_driver(stamps: Path, *params: str, namespace: str = "") -> subprocess.Popen[bytes]:
    """The reference driver (``name:=value`` parameters), in ``namespace``; its stamps go to ``stamps``."""
    argv = [*python_script("reference_driver.py"), "--ros-args"]
    if namespace:
        argv += ["-r", f"__ns:={namespace}"]
    for p in (f"stamps_file:={stamps}", f"control_period:={PERIOD_S}", *params):
        argv += ["-p", p]
    return subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)


def run_on_reference_driver(
    tmp_path: Path,
    scenario: Path,
    bag: Path,
    namespace: str = "",
    plate: tuple[float, float] | None = None,
    start: list[float] | None = None,
    driver_params: tuple[str, ...] = (),
    run_args: tuple[str, ...] = (),
) -> tuple[dict[str, object], list[int]]:
    """``hydro run --driver external --mode realtime`` with the reference driver (its ``plate`` location and
    stiffness, its ``start`` joints) started once the graph waits for it; the run's JSON and the stamps the
    driver published."""
    extra = ["--namespace", namespace] if namespace else []
    run = hydro_run(scenario, "--graph", "--driver", "external", "--mode", "realtime", "--bag", bag, "--json",
                    *extra, *run_args)  # fmt: skip
    lines = Lines(run)
    stamps = tmp_path / f"stamps-{bag.name}.txt"
    driver = None
    try:
        assert lines.wait_for("waiting for a driver", DEADLINE_S), "".join(lines.lines)
        params = [] if plate is None else [f"plate_location:={plate[0]}", f"plate_stiffness:={plate[1]}"]
        if start is not None:
            params.append(f"initial_position:=[{', '.join(repr(float(v)) for v in start)}]")
        params += driver_params
        driver = start_reference_driver(stamps, *params, namespace=namespace)
        # stderr is the Lines thread's alone (communicate() would read it too, and take lines from it);
        # the JSON on stdout is small enough for the pipe until the process ends
        run.wait(timeout=DEADLINE_S + 60.0)
        assert run.stdout is not None
        out = run.stdout.read()
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
        if driver is not None:
            stop(driver)
    report = json.loads(out)
    said = lines.read_all(DEADLINE_S)  # the process has ended: its last lines may still be in the pipe
    report["stderr_lines"] = said  # what the runner said while the run went
    # the exit status is the verdict's: 0 for a run that passed every rule, 1 with the reasons on stderr
    verdict = str(report["verdict"])
    assert run.returncode == (0 if verdict == "ok" else 1), (run.returncode, verdict, said[-30:])
    return report, [int(s) for s in stamps.read_text().split()]


def check_run(report: dict[str, object], published: list[int], scenario: Path, namespace: str = "") -> float:
    """The issue's criteria on one run; the mean force over the last 5 s."""
    bag = Path(str(report["bag"]))
    first = int(str(report["first_stamp_ns"]))
    sc = load_scenario(scenario)
    result = result_from_bag(bag, sc, namespace, first)
    last = result.t >= result.t[-1] - LAST_S
    mean = float(np.mean(result.f[last]))
    # no stop latched. A trip or a driver below its rate is the verdict's to report (exit 1, checked in
    # run_on_reference_driver), not this check's: the reference driver runs at normal priority, and beside
    # the stress script's busy loops it published 3551-3641 of 4000 samples (docs/driver.md, "Rate and
    # priority"); the run regulated all the same
    assert "a stop latched" not in str(report["verdict"]), report["verdict"]
    f_r = float(result.f_r[-1])
    assert abs(mean - f_r) <= FORCE_TOLERANCE * abs(f_r), f"mean force over the last {LAST_S} s: {mean} N"
    assert result.t[-1] >= sc.duration - 0.1, f"the run covered {result.t[-1]} s of {sc.duration} s"
    # every topic of the graph, the driver's and the controllers'
    recorded: dict[str, int] = {}
    negative = 0
    for m in read_bag(bag):
        recorded[m.topic] = recorded.get(m.topic, 0) + 1
        if m.topic != "/rosout" and raw_stamp_ns(m.raw) < 0:
            negative += 1
    expected = [
        topics.JOINT_STATES, topics.WRENCH, topics.ACTUATOR_STATES, topics.DIAGNOSTICS, topics.SAFETY_STATE,
        topics.TASK_REFERENCE, topics.POSITION_REFERENCE, topics.JOINT_SETPOINT, topics.VALVE_COMMAND,
        topics.CONTROLLER_DIAGNOSTICS, topics.ENVIRONMENT_ESTIMATE,
    ]  # fmt: skip
    missing = [t for t in expected if f"{namespace}/{t}" not in recorded]
    assert missing == [], f"bag lacks {missing}; has {sorted(recorded)}"
    assert negative == 0, f"{negative} messages stamped before 1970"
    # the driver's samples over the run, in the bag
    end = first + round(sc.duration * 1e9)
    run = {s for s in published if first <= s <= end}
    in_bag = {raw_stamp_ns(m.raw) for m in read_bag(bag, [f"{namespace}/{topics.JOINT_STATES}"])}
    kept = len(run & in_bag) / len(run)
    assert kept >= SAMPLES_KEPT, f"bag holds {kept:.2%} of the driver's {len(run)} samples of the run"
    # the driver's diagnostics (volatile, beside the nodes' transient-local ones) were recorded
    hardware = {
        s.hardware_id
        for _t, _ts, msg in read_bag_decoded(bag, [f"{namespace}/{topics.DIAGNOSTICS}"])
        for s in msg.status
    }
    assert "reference-arm-0" in hardware, hardware
    return mean


def test_the_controllers_regulate_force_on_a_driver_written_from_the_contract(tmp_path: Path) -> None:
    """The README's bring-up command as written: the packaged benchmark at the driver's 5 ms (--period)."""
    scenario = _scenario(tmp_path)  # the same scenario at 5 ms, for the checks
    report, published = run_on_reference_driver(
        tmp_path, ROOT / "scenarios" / "benchmark.yaml", tmp_path / "bag",
        run_args=("--period", str(PERIOD_S)),
    )  # fmt: skip
    assert report["driver"] == "external"
    assert "/reference_driver" in str(report["driver_nodes"])
    # one status line a second while it ran: the driver's rate, answered share, force, safety, trips
    status = [line for line in report["stderr_lines"] if "samples in 1 s" in line]  # type: ignore[attr-defined]
    assert len(status) >= 5 and "answered" in status[-1] and "watchdog trip" in status[-1], status[-3:]
    check_run(report, published, scenario)


#: An arm that is not the simulator's: it starts 8.7 cm higher and 4 cm nearer the base (tool at x = 0.0431 m
#: along the force axis against the simulator's 0.13 m), its plate 6.9 mm below the tool (the simulator's
#: touches it at the start) and softer (42 000 N/m against 70 000 N/m).
ELSEWHERE_START = [0.0, 0.16, 1.2]
ELSEWHERE_PLATE = (0.05, 42000.0)


def test_the_scenario_s_positions_move_with_an_arm_that_starts_elsewhere(tmp_path: Path) -> None:
    """The benchmark's plate estimate x_e_hat_0 = 0.11 m is 2 cm above the simulator's start: on this arm it
    is 2 cm above the arm's start (0.0231 m), not the simulator's absolute 0.11 m, 6 cm inside this arm's
    plate. The run regulates and never pushes far beyond the set-point: without the relocation
    (``frame_origin`` unset) the first references drive the tool into the plate."""
    scenario = _scenario(tmp_path)
    report, published = run_on_reference_driver(
        tmp_path, scenario, tmp_path / "bag", plate=ELSEWHERE_PLATE, start=ELSEWHERE_START
    )
    check_run(report, published, scenario)
    bag = Path(str(report["bag"]))
    result = result_from_bag(bag, load_scenario(scenario), "", int(str(report["first_stamp_ns"])))
    assert float(np.max(result.f)) <= PEAK_BOUND_N, float(np.max(result.f))
    # the first estimate: 2 cm above the arm's first tool position (within an encoder count's worth)
    first = next(msg for _t, _ts, msg in read_bag_decoded(bag, [f"/{topics.ENVIRONMENT_ESTIMATE}"]))
    expected = tool_x(ELSEWHERE_START) - 0.02
    assert abs(first.location - expected) <= 1e-3, (first.location, expected)


def tool_x(q: list[float]) -> float:
    """The tool's position along the force axis at joints ``q`` [m] (the benchmark's a2)."""
    from hydro.impedance.force_axis import force_axis_state
    from hydro.scenario.wiring import resolve

    a2 = resolve(load_scenario(ROOT / "scenarios" / "benchmark.yaml")).params.a2
    return float(force_axis_state(np.array(q, dtype=float), np.zeros(3), a2)[0])


#: Simulated seconds of the lockstep external run: the benchmark's approach, contact and first hunts.
LOCKSTEP_S = 3.0


def test_a_lockstep_external_driver_gets_the_in_process_loop_from_its_measured_start(tmp_path: Path) -> None:
    """``--driver external --mode lockstep`` on hydro_sim started apart, as a user starts a driver with
    simulated time: the graph computes, bit for bit, what the in-process loop computes from the start the
    driver measured — the hold reference at the tool position of the first ``joint_states`` (encoder
    counts), not the simulator's exact start (they differ by up to half a count: 0.07 mm here), which the
    controllers cannot know on an arm."""
    from dataclasses import replace

    from hydro.graph.compose import graph_for, kept_readers, subscribed
    from hydro.graph.external import controller_nodes
    from hydro.graph.processes import Graph
    from hydro.impedance.force_axis import AXIS, SIGN, force_axis_state, tool_state
    from hydro.loops.build import run_scenario
    from hydro.modifiers import default_parameters
    from hydro.modifiers.registry import location_keys, relocated
    from hydro.scenario.wiring import resolve

    data = yaml.safe_load((ROOT / "scenarios" / "benchmark.yaml").read_text())
    data["duration"] = LOCKSTEP_S
    path = tmp_path / "benchmark.yaml"
    path.write_text(yaml.safe_dump(data))
    scenario = load_scenario(path)
    run = hydro_run(path, "--graph", "--driver", "external", "--mode", "lockstep", "--bag", tmp_path / "bag",
                    "--json")  # fmt: skip
    lines = Lines(run)
    # the simulator as any lockstep driver: its own process, the scenario's plate and start, and holding
    # sample t_0 until the graph reads its topics (`expected_subscribers` of joint_states, `start_gate`
    # for the others: the controllers that read each, the recorder, the watch) — else the chain answers the
    # first samples before the recorder has matched, the run counts from the recorder's first sample (0.1 s
    # in, measured under the stress script) and the bag lacks the start the task took its hold from
    controllers = controller_nodes(scenario, "lockstep")

    def readers(topic: str, watch: int) -> int:
        # the controllers', robot_state's (hydro run starts it in every graph), the recorder's, the watch's
        ours = sum(topic in subscribed(n.executable) for n in controllers)
        return ours + (topic in subscribed("robot_state")) + 1 + watch

    gate = [
        f"{topics.WRENCH}={readers(topics.WRENCH, 1)}",
        f"{topics.ACTUATOR_STATES}={readers(topics.ACTUATOR_STATES, 0)}",
        # every controller has heard the driver's state before t_0 (else it holds: hydro.safety.hold.Freeze)
        f"{topics.SAFETY_STATE}={kept_readers(controllers)[topics.SAFETY_STATE]}",
    ]
    gated = {"expected_subscribers": readers(topics.JOINT_STATES, 1), "start_gate": gate}
    driver = [
        replace(n, parameters={**n.parameters, **gated})
        for n in graph_for(scenario, "lockstep")
        if n.name == "hydro_sim"
    ]
    try:
        assert lines.wait_for("waiting for a driver", DEADLINE_S), "".join(lines.lines)
        with Graph(driver, tmp_path / "driver"):
            out, _ = run.communicate(timeout=DEADLINE_S + 60.0)
    finally:
        if run.poll() is None:
            run.kill()
            run.wait()
    assert run.returncode == 0, "".join(lines.lines[-30:])
    report = json.loads(out)
    assert report["mode"] == "lockstep" and report["driver"] == "external"
    assert report["first_stamp_ns"] == 0, report["first_stamp_ns"]  # the run and the bag from t_0
    graph = result_from_bag(Path(str(report["bag"])), scenario, "", 0)
    # the in-process loop with the hold at the measured start ("fixed" at the first sample's tool position)
    a2 = resolve(scenario).params.a2
    measured = tool_state(np.array(report["first_joints"]), np.zeros(3), a2)[0]
    data["task"]["position"] = {"profile": "fixed", "xyz": [float(v) for v in measured]}
    # and the modifier's locations moved as the node moved them: by the first sample's force-axis tool
    # position less the simulator's start (hydro.modifiers.registry.relocated, frame_origin)
    name = data["modifier"]["name"]
    offset = float(force_axis_state(np.array(report["first_joints"]), np.zeros(3), a2)[0]) - SIGN * float(
        resolve(scenario).origin[AXIS]
    )
    chosen = {**default_parameters(name), **data["modifier"]["parameters"]}
    moved = relocated(name, chosen, offset)
    data["modifier"]["parameters"].update({k: moved[k] for k in location_keys(name) if moved[k] is not None})
    path.write_text(yaml.safe_dump(data))
    loop = run_scenario(load_scenario(path)).f
    assert len(graph.f) == len(loop) == scenario.n_steps, (len(graph.f), len(loop))
    assert np.array_equal(graph.f, loop), float(np.max(np.abs(graph.f - loop)))
    # and it is not the simulator's own start: the external graph was not handed the simulator's pose
    assert not np.array_equal(measured, np.array(resolve(scenario).origin))


def test_no_driver_is_a_clear_error_after_the_timeout(tmp_path: Path) -> None:
    run = hydro_run(_scenario(tmp_path), "--graph", "--driver", "external", "--mode", "realtime",
                    "--driver-timeout", "2", "--bag", tmp_path / "bag")  # fmt: skip
    _out, err = run.communicate(timeout=DEADLINE_S + 60.0)
    assert run.returncode == 2, err
    assert "waiting for a driver on /joint_states" in err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith("hydro: error: no driver within 2 s"), last


@pytest.mark.parametrize(
    "driver",
    [
        REFERENCE,  # as a user would start a script
        f"{ROOT / 'install/hydro_sim/lib/hydro_sim/driver'} --ros-args -p mode:=realtime "
        "-p watchdog_timeout:=0.05 -p command_max_age:=1.0 -p force_limit:=800.0",
    ],
    ids=["reference_driver", "hydro_sim"],
)
def test_hydro_conformance_passes_a_driver_that_keeps_the_contract(driver: str) -> None:
    run = subprocess.run(
        [sys.executable, "-m", "hydro.cli", "conformance", "--driver", driver, "--json"],
        capture_output=True, text=True, timeout=30 * 60,
    )  # fmt: skip
    checks = json.loads(run.stdout)
    failed = [c for c in checks if not c["passed"]]
    assert run.returncode == 0 and not failed, failed or run.stderr
    names = {c["check"] for c in checks}
    for check in (
        "joint_states_are_quantised_on_the_declared_encoder_resolution",
        "watchdog_closes_the_valves_when_commands_stop",
        "estop_latches_the_valves_closed_until_reset",
        "every_diagnostics_status_carries_a_hardware_id",
        "force_limit_latches_within_a_sample_and_holds_the_valves_closed",
        "a_command_answering_a_sample_older_than_command_max_age_is_refused_and_counted",
        "a_command_for_a_sample_not_yet_published_is_refused_and_counted",
        "every_watchdog_trip_is_counted",
        "every_latched_stop_is_counted",
        "safety_limits_are_read_only_while_the_driver_runs",
        "heartbeat_mode_starts_latched_and_latches_when_the_input_falls_silent",
    ):
        assert check in names, names


def test_conformance_of_a_driver_lacking_one_parameter_fails_exactly_the_checks_that_need_it() -> None:
    """The reference driver without ``watchdog_timeout`` declared (it keeps its 50 ms watchdog): exactly
    the checks that read the parameter fail, each naming it; every other check still runs and passes
    (issue 24: 14 identical zip() errors)."""
    run = subprocess.run(
        [sys.executable, "-m", "hydro.cli", "conformance", "--json", "--driver",
         f"{REFERENCE} -p undeclared:=watchdog_timeout"],
        capture_output=True, text=True, timeout=30 * 60,
    )  # fmt: skip
    checks = json.loads(run.stdout)
    failed = {c["check"]: c.get("message", "") for c in checks if not c["passed"]}
    needing = {
        "watchdog_closes_the_valves_when_commands_stop",
        "safety_limits_are_read_only_while_the_driver_runs",
    }
    assert set(failed) == needing, (failed, run.stderr[-2000:])
    unnamed = {name: why for name, why in failed.items() if "watchdog_timeout" not in why}
    assert not unnamed, unnamed
    assert run.returncode == 1


def test_conformance_of_a_driver_that_exits_ends_at_once_naming_its_exit_code() -> None:
    """``/bin/false`` as the driver: every check fails with the driver's exit code, not a wait for topics
    that never come (issue 24: still waiting at 45 s)."""
    run = subprocess.run(
        [sys.executable, "-m", "hydro.cli", "conformance", "--driver", "/bin/false", "--json"],
        capture_output=True, text=True, timeout=30 * 60,
    )  # fmt: skip
    checks = json.loads(run.stdout)
    assert run.returncode == 1 and checks, (run.returncode, run.stderr[-2000:])
    assert all(not c["passed"] for c in checks), [c for c in checks if c["passed"]]
    said = [c for c in checks if c["outcome"] == "failed" and "the driver exited with code 1" in c["message"]]
    assert len(said) == len(checks), [c.get("message") for c in checks]
