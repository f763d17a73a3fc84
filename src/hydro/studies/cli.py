"""``hydro run SCENARIO --core|--graph``, ``hydro study position|impedance|force|all`` and ``hydro identify``.

Each command imports what it runs when it runs, not when it is registered: ``hydro --help`` imports every
command module, and the loops pull in numba, the compiled kernels, rosbags and matplotlib — a measured
start-up cost: ``hydro --help`` takes 0.11 s this way, importing ``hydro.loops.build``, ``hydro.graph.run``
and the studies with their figures takes 1.3 s (median of 5 on the 2-core VM at load average 15, CPU
time).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    """Add ``hydro run`` to ``commands``, then the study commands (:func:`register_studies`)."""
    parser = commands.add_parser("run", help="run a scenario file (scenarios/*.yaml) and print its metrics")
    parser.add_argument("scenario", type=Path, help="scenario YAML file (format: scenarios/README.md)")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--core", action="store_true", help="run in process (plant + controllers, no ROS)")
    where.add_argument("--graph", action="store_true", help="run the ROS 2 node graph, one process per node")
    parser.add_argument(
        "--mode", choices=("lockstep", "realtime"), default=None, help="graph clock mode (default lockstep)"
    )
    parser.add_argument("--bag", type=Path, default=None, help="graph: record the run to this rosbag2 (MCAP)")
    parser.add_argument(
        "--compose",
        action="store_true",
        help="graph: the controller nodes share one process (faster on 2 cores)",
    )
    parser.add_argument(
        "--realtime-priority",
        type=int,
        default=None,
        help="graph: SCHED_FIFO priority of the driver and controller nodes, 0 = normal scheduling "
        "(default 20; refused without CAP_SYS_NICE: normal scheduling, with a warning)",
    )
    parser.add_argument(
        "--driver",
        choices=("sim", "external"),
        default=None,
        help="graph: sim = start hydro_sim (default); external = start no driver, wait for one on the "
        "contract topics (docs/driver.md), run the scenario's duration from its first sample",
    )
    parser.add_argument(
        "--namespace", default=None, help="graph: run every node in this ROS namespace (e.g. arm1)"
    )
    parser.add_argument(
        "--driver-timeout",
        type=float,
        default=None,
        help="graph, external driver: wall seconds to wait for the driver's first sample (default 120)",
    )
    parser.add_argument(
        "--encoder-resolution",
        type=float,
        nargs=3,
        default=None,
        metavar=("J1", "J2", "J3"),
        help="graph, external driver: its encoder resolution [rad rad m] (default: the plant file's)",
    )
    parser.add_argument(
        "--live",
        nargs="?",
        const="127.0.0.1:8765",
        default=None,
        metavar="HOST:PORT",
        help="graph: serve the running graph to Foxglove (WebSocket, foxglove.sdk.v1) on HOST:PORT "
        "(default 127.0.0.1:8765) and a page on PORT+1 (docs/live.md)",
    )
    parser.add_argument(
        "--period",
        type=float,
        default=None,
        metavar="SECONDS",
        help="run the scenario at this control period instead of its own (an external driver: its declared "
        "control_period, e.g. 0.005; docs/driver.md, \"Rate and priority\")",
    )
    parser.add_argument(
        "--plots", type=Path, default=None, help="write the run's figure (PNG) into this folder"
    )
    parser.add_argument("--json", action="store_true", help="print the metrics and duration_s as JSON")
    parser.add_argument("--out", type=Path, default=None, help="also write the time series (.npz)")
    parser.set_defaults(run=run_command)
    register_studies(commands, groups)


#: ``hydro run`` options that only a graph run uses (refused with ``--core``).
GRAPH_ONLY = (
    "mode", "bag", "compose", "realtime_priority", "driver", "namespace", "driver_timeout",
    "encoder_resolution", "live",
)  # fmt: skip


def run_command(args: argparse.Namespace) -> int:
    """Run ``hydro run``: one scenario, in process or through the node graph; print its metrics."""
    from hydro.loops.build import run_scenario
    from hydro.scenario.spec import load_scenario

    if args.core:
        graph_only = [
            f"--{name.replace('_', '-')}" for name in GRAPH_ONLY if getattr(args, name) not in (None, False)
        ]
        if graph_only:
            raise ValueError(f"{', '.join(graph_only)}: graph options, not for --core (use --graph)")
    args.mode = args.mode or "lockstep"
    if args.period is not None:
        args.scenario = at_period(args.scenario, args.period)
    scenario = load_scenario(args.scenario)
    extra: dict[str, Any] = {}
    if args.graph:
        from hydro.graph import external
        from hydro.graph.external import DRIVER_TIMEOUT_S
        from hydro.graph.run import result_from_bag, run_graph
        from hydro.graph.verdict import run_verdict

        driver = args.driver or "sim"
        if driver == "sim" and (args.driver_timeout is not None or args.encoder_resolution is not None):
            raise ValueError("--driver-timeout, --encoder-resolution: only with --driver external")
        if args.driver_timeout is not None and not (
            math.isfinite(args.driver_timeout) and args.driver_timeout > 0.0
        ):
            raise ValueError(f"--driver-timeout must be a positive time [s], got {args.driver_timeout}")
        external.check_encoder_resolution(args.encoder_resolution)
        graph_run = run_graph(  # node logs and parameter files in <bag>.logs, next to the bag
            args.scenario, mode=args.mode, bag=args.bag, compose=args.compose,
            realtime_priority=args.realtime_priority, driver=driver, namespace=args.namespace or "",
            driver_timeout=DRIVER_TIMEOUT_S if args.driver_timeout is None else args.driver_timeout,
            encoder_resolution=args.encoder_resolution, live=args.live,
            progress=lambda text: print(text, file=sys.stderr, flush=True),
        )  # fmt: skip
        seen = graph_run.driver
        first = None if seen is None else seen.first_stamp_ns
        result = result_from_bag(graph_run.bag, scenario, graph_run.namespace, first)
        verdict = run_verdict(graph_run.bag, scenario, graph_run.namespace, first)
        extra = {
            "bag": str(graph_run.bag),
            "wall_s": round(graph_run.wall_s, 3),
            "mode": args.mode,
            "driver": driver,
            "processes": len(graph_run.exit_codes),
            "driver_samples": verdict.driver_samples,
            "bag_samples": verdict.bag_samples,
            "answered_samples": verdict.answered_samples,
            "watchdog_trips": verdict.watchdog_trips,
            "verdict": "ok" if verdict.ok else "FAILED: " + " | ".join(verdict.failures),
        }
        if graph_run.namespace:
            extra["namespace"] = graph_run.namespace
        if seen is not None:
            extra.update(driver_nodes=", ".join(seen.driver), driver_samples_heard_by_watch=seen.samples,
                         first_stamp_ns=first, first_joints=list(seen.first_position))  # fmt: skip
        if graph_run.missing:  # the figures then come from an incomplete record: say so, loudly
            extra["bag_missing_samples"] = {t: len(ks) for t, ks in graph_run.missing.items()}
            print(f"WARNING: the bag lacks samples the graph computed: {extra['bag_missing_samples']}",
                  file=sys.stderr)  # fmt: skip
    else:
        result = run_scenario(scenario)
    metrics: dict[str, Any] = dict(result.metrics())
    if args.out is not None:
        result.save_npz(args.out)
    if args.plots is not None:
        from hydro.studies.figures import run_figure

        args.plots.mkdir(parents=True, exist_ok=True)
        where = f"graph, {args.mode}" if args.graph else "in process"
        extra["figure"] = str(
            run_figure(result, f"{scenario.name} ({where})", args.plots / f"{scenario.name}.png")
        )
    failed = str(extra.get("verdict", "ok")) != "ok"  # a graph run that stopped, tripped or lagged
    if failed:
        print(f"hydro: run {extra['verdict']}", file=sys.stderr)
    if args.json:
        print(json.dumps({**metrics, "duration_s": scenario.duration, **extra}, indent=2, sort_keys=True))
        return 1 if failed else 0
    print(f"scenario {scenario.name}: {scenario.description}")
    print(f"  simulated {scenario.duration:g} s at T = {scenario.control_period * 1e3:g} ms")
    for key, value in {**metrics, **extra}.items():
        if isinstance(value, str):
            text = value
        elif value is None:
            text = "—"
        elif isinstance(value, list | tuple):
            text = ", ".join(f"{v:.6g}" for v in value)
        else:
            text = f"{value:.6g}"
        print(f"  {key:24s} {text}")
    return 1 if failed else 0


def at_period(source: Path, period: float) -> Path:
    """Return a copy of scenario ``source`` at control period ``period`` [s] (ValueError: the rule broken).

    The copy goes to a folder of its own, kept (a graph's bag names it); the scenario's rules apply to it
    as to any file (``hydro.scenario.spec``: a period from 0.1 ms to 100 ms, at most an hour of periods).
    """
    import shutil
    import tempfile

    from hydro.scenario.spec import load_scenario, write_copy

    original = load_scenario(source)  # the source's own errors first, naming it
    if not math.isfinite(period) or period <= 0.0:
        raise ValueError(f"--period must be a positive number of seconds, got {period!r}")
    copy = write_copy(source, Path(tempfile.mkdtemp(prefix="hydro-period-")), period=period)
    try:
        load_scenario(copy)
    except ValueError as exc:
        shutil.rmtree(copy.parent, ignore_errors=True)
        raise ValueError(f"--period {period:g}: {original.name} cannot run so: {exc}") from exc
    return copy


def register_studies(commands: Any, groups: dict[str, Any]) -> None:
    """Add ``hydro study position|impedance|force|all`` and ``hydro identify``."""
    study = groups["study"].add_parser("position", help="ch. 4: every position-control law on every input")
    study.add_argument("--out", type=Path, required=True, help="output directory")
    study.add_argument("--laws", nargs="+", default=None, help="subset of laws (default: all)")
    study.add_argument("--inputs", nargs="+", default=None, help="subset of inputs (default: all four)")
    study.add_argument("--until", type=float, default=None, help="cut every input at this time (s)")
    study.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    study.add_argument(
        "--gain-set", default="simulation", help="gain set of gains.yaml for joint 2 (simulation, experiment)"
    )
    study.add_argument(
        "--params", type=Path, default=None, help="plant parameter file (default: unimate.yaml)"
    )
    study.add_argument(
        "--set", action="append", default=[], metavar="GAIN=VALUE",
        help="override a joint-2 gain of the simulation set, in SI (e.g. k_p=500); repeatable",
    )  # fmt: skip
    study.set_defaults(run=study_position)
    for name, helptext in (
        ("impedance", "ch. 4.3: free-space step, 150 N regulation, 0.1 Hz tracking, interrupted circle"),
        ("force", "ch. 5: every modifier x 3 stiffnesses x 3 starts, experiment-like runs, gain sweeps"),
    ):
        study = groups["study"].add_parser(name, help=helptext)
        study.add_argument("--out", type=Path, required=True, help="output directory")
        study.add_argument("--quick", action="store_true", help="reduced set, shortened runs")
        study.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
        study.add_argument("--no-figures", action="store_true", help="skip the PNGs")
        if name == "force":
            study.add_argument(
                "--thesis-axes", action="store_true",
                help="thesis figures in the thesis's axes: positions in metres, positive up (mirrored about "
                "the plate, so x_e stays 0.13 m)",
            )  # fmt: skip
        study.set_defaults(run=study_impedance if name == "impedance" else study_force)
    every = groups["study"].add_parser(
        "all", help="every study (position, impedance, force) into DIR/<study>, one index report.md in DIR"
    )
    every.add_argument("--out", type=Path, required=True, help="output directory")
    every.add_argument("--quick", action="store_true", help="impedance/force: reduced set, shortened runs")
    every.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    every.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    every.add_argument("--thesis-axes", action="store_true", help="force study: thesis figures in metres, up")
    every.set_defaults(run=study_all)
    identify = commands.add_parser("identify", help="off-line identification (5.16-5.22) on the benchmark")
    identify.add_argument("--json", action="store_true", help="print the result as JSON")
    identify.add_argument("--scenario", type=Path, default=None, help="plate/plant from this scenario file")
    identify.set_defaults(run=identify_command)


def _progress() -> Callable[[int, int, str, str, float], None]:
    """Return the position study's progress callback.

    It drives the studies' bar (:func:`hydro.studies.cases.progress_bar`), opened at the first run that
    ends and closed at the last.
    """
    from hydro.studies.cases import advance, progress_bar

    bars: list[Any] = []

    def progress(done: int, total: int, law: str, name: str, seconds: float) -> None:
        if not bars:
            bars.append(progress_bar(total, "run"))
        advance(bars[0], f"{law} × {name}", seconds)
        if done == total:
            bars.pop().close()

    return progress


def study_position(args: argparse.Namespace) -> int:
    """Run ``hydro study position``: the chosen laws on the chosen inputs, into ``args.out``."""
    if args.until is not None and not (math.isfinite(args.until) and args.until > 0.0):
        raise ValueError(f"--until must be a positive time in seconds, got {args.until}")
    from hydro.control.gains import GAIN_NAMES, LAWS, law_id, load_gains
    from hydro.control.setpoints import INPUTS
    from hydro.studies.position import default_plant_setup, write_study

    laws = args.laws or list(LAWS)
    for law in laws:
        law_id(law)  # refuse unknown names before running anything
    inputs = args.inputs or list(INPUTS)
    for name in inputs:
        if name not in INPUTS:
            raise ValueError(f"input must be one of {', '.join(INPUTS)}, got {name!r}")
    changes = {}
    for item in args.set:
        name, _, value = item.partition("=")
        if name not in GAIN_NAMES or not value:
            raise ValueError(f"--set must be GAIN=VALUE, GAIN one of {', '.join(GAIN_NAMES)}; got {item!r}")
        changes[name] = float(value)
    gains = load_gains(args.gain_set).with_(**changes)
    note = f"Gains changed from the thesis's set for this run (SI): {changes}." if changes else ""
    if args.gain_set != "simulation":
        note += f"\n\nJoint-2 gains: the `{args.gain_set}` set of gains.yaml."
    if args.params is not None:
        note += f"\n\nPlant parameters from `{args.params}` (not the packaged unimate.yaml)."
    setup = default_plant_setup(params_path=args.params)  # a bad file is refused before anything runs
    sys.stderr.write(f"hydro study position: {len(laws)} laws × {len(inputs)} inputs → {args.out}\n")
    summary = write_study(
        args.out, laws=laws, inputs=inputs, until=args.until, figures=not args.no_figures,
        progress=_progress(), gains=gains, extra_report=note, setup=setup,
    )  # fmt: skip
    held = sum(c.holds for c in summary["claims"])
    print(
        f"wrote {args.out / 'metrics.json'} and {args.out / 'report.md'}; "
        f"ranking claims holding: {held}/{len(summary['claims'])}; {claims_line(args.out)}"
    )
    return 0


def study_impedance(args: argparse.Namespace) -> int:
    """Run ``hydro study impedance`` into ``args.out``."""
    from hydro.studies.impedance import run_impedance_study

    metrics = run_impedance_study(args.out, args.quick, args.workers, not args.no_figures)
    failed = [name for name, m in metrics.items() if "error" in m]
    print(
        f"wrote {args.out / 'metrics.json'}, {args.out / 'report.md'}"
        + (f"; failed: {failed}" if failed else "")
        + "; "
        + claims_line(args.out)
    )
    return 0


def study_force(args: argparse.Namespace) -> int:
    """Run ``hydro study force`` into ``args.out``."""
    from hydro.studies.force import run_force_study

    run_force_study(args.out, args.quick, args.workers, not args.no_figures, args.thesis_axes)
    print(f"wrote {args.out / 'metrics.json'}, {args.out / 'sweeps.json'}, {args.out / 'report.md'}; "
          + claims_line(args.out))  # fmt: skip
    return 0


def study_all(args: argparse.Namespace) -> int:
    """Run ``hydro study all``: every study into ``args.out``/<study>, then the index report."""
    import time

    from hydro.base.timing import cpu_times, machine, steal_percent
    from hydro.studies.index import STUDIES, write_index

    out: Path = args.out
    elapsed: dict[str, float] = {}
    before = cpu_times()
    runners = {
        "position": lambda: study_position(argparse.Namespace(
            out=out / "position", laws=None, inputs=None, until=None, no_figures=args.no_figures,
            gain_set="simulation", params=None, set=[])),
        "impedance": lambda: study_impedance(argparse.Namespace(
            out=out / "impedance", quick=args.quick, workers=args.workers, no_figures=args.no_figures)),
        "force": lambda: study_force(argparse.Namespace(
            out=out / "force", quick=args.quick, workers=args.workers, no_figures=args.no_figures,
            thesis_axes=args.thesis_axes)),
    }  # fmt: skip
    for study in STUDIES:
        started = time.perf_counter()
        runners[study]()
        elapsed[study] = time.perf_counter() - started
    flags = [flag for flag in ("quick", "no_figures", "thesis_axes") if getattr(args, flag)]
    command = "hydro study all --out DIR" + "".join(f" --{flag.replace('_', '-')}" for flag in flags)
    where = f"Measured on {machine()}, CPU steal {steal_percent(before, cpu_times())} % over the studies."
    tally = write_index(out, elapsed, command, where)
    print(f"wrote {out / 'report.md'}, {out / 'claims.json'}; " + ", ".join(
        f"ch. {chapter}: {row['hold']}/{row['listed']} hold, {row['known_miss']} known misses"
        for chapter, row in sorted(tally.items())
    ))  # fmt: skip
    return 0


def claims_line(out: Path) -> str:
    """The thesis-claims tally of a study's ``claims.json``, in one line."""
    tally = json.loads((out / "claims.json").read_text(encoding="utf-8"))["tally"]
    return "thesis claims holding: " + ", ".join(
        f"ch. {chapter} {row['holds']}/{row['total']}" for chapter, row in sorted(tally.items())
    )


def identify_command(args: argparse.Namespace) -> int:
    """Run ``hydro identify``: the off-line identification (5.16-5.22); 1 if it finds no estimate."""
    import dataclasses

    from hydro.base.paths import SCENARIOS
    from hydro.loops.build import build
    from hydro.loops.force import run_force_loop
    from hydro.modifiers.offline_identification import OfflineIdentification
    from hydro.scenario.spec import ModifierSpec, load_scenario

    base = load_scenario(args.scenario or SCENARIOS / "benchmark.yaml")
    # a scenario of the off-line identification brings its own probe (depth, x_ei, phases, force); any
    # other scenario gives its plate and plant to the thesis's probe (2 cm from touching, 10 s steps)
    own = base.modifier.name == "offline_identification"
    overrides = dict(base.modifier.parameters) if own else {"probe_depth": 0.02}
    probe = dataclasses.replace(base, modifier=ModifierSpec("offline_identification", overrides))
    phase = float(probe.modifier_parameters()["phase_duration"])  # type: ignore[index, arg-type]
    probe = probe.with_(duration=2.0 * phase + 0.5)  # the two steps (Fig. 5.2), then a little regulation
    plant, controllers, source = build(probe)
    run_force_loop(plant, controllers, source, probe.control_period)
    modifier = source.controller.modifier
    assert isinstance(modifier, OfflineIdentification)
    state = modifier.state
    estimate = modifier.estimate
    result: dict[str, float | str | None] = {
        "f2_n": state["f_2"],
        "f1_plus_f2_n": state["f_total"],
        "xe_hat_m": None if estimate is None else estimate.x_e_hat,
        "ke_hat_n_per_m": None if estimate is None else estimate.k_e_hat,
        "xe_true_m": base.plate.x_e,
        "ke_true_n_per_m": base.plate.k_e,
        "x_ei_m": state["x_ei"],
    }
    if modifier.failure:
        result["failure"] = modifier.failure
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for key, value in result.items():
            print(f"{key:16s} {value}")
    return 0 if estimate is not None else 1
