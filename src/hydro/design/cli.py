"""``hydro batch``, ``hydro map``, ``hydro tune``: the design tools on the command line.

A command module (``hydro --help`` imports it to register the sub-commands): the design modules are
imported by the command that runs them, not here — a measured start-up cost of 1.8 s CPU for
``hydro.design.map`` and ``hydro.design.tune`` (the compiled loop, matplotlib, optuna) against 0.09 s for
the whole ``hydro --help`` with them deferred (median of 3, 2-core VM at load 5).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from collections import Counter
from pathlib import Path
from typing import Any


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--workers", type=int, default=2, help="local worker processes (default 2)")
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the cases on this Dask distributed scheduler (tcp://host:port) instead of local processes",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")


def _sets(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scenario key (dotted: plant.sensor_noise=10, modifier.parameters.gamma=1e-4)",
    )


def register(commands: Any, groups: dict[str, Any]) -> None:
    """Add ``hydro batch``, ``hydro map`` and ``hydro tune`` to the command line's ``commands``."""
    batch = commands.add_parser("batch", help="run many scenarios in parallel → one table row per case")
    batch.add_argument("scenarios", nargs="*", type=Path, help="scenario files, one case each")
    batch.add_argument("--base", type=Path, default=None, help="base scenario for --grid")
    batch.add_argument(
        "--grid",
        action="append",
        default=[],
        metavar="KEY=V1,V2,...",
        help="a grid axis over a dotted scenario key (repeat for a cartesian product)",
    )
    _sets(batch)
    batch.add_argument("--out", type=Path, required=True, help="folder: results store and table")
    _common(batch)
    batch.set_defaults(run=batch_command)

    robustness = commands.add_parser(
        "map", help="robustness map of a scheme over plate stiffness x set-point x start"
    )
    robustness.add_argument("--modifier", default=None, help="the scheme (hydro.modifiers)")
    robustness.add_argument(
        "--compare", action="store_true", help="every scheme's map and the 'which scheme for which job' chart"
    )
    robustness.add_argument("--stiffness", default=None, help="LO:HI:N log grid or list [N/m] (1e3:1e6:12)")
    robustness.add_argument("--force", default=None, help="LO:HI:N linear grid or list [N] (150,500,1000)")
    robustness.add_argument("--start", default=None, help="comma list (touching,gap_7cm,penetrated_3cm)")
    robustness.add_argument("--params-file", type=Path, default=None, help="gains (hydro tune output)")
    robustness.add_argument(
        "--base", type=Path, default=None, help="base scenario (scenarios/benchmark.yaml)"
    )
    robustness.add_argument("--duration", type=float, default=None, help="simulated seconds per cell (20)")
    _sets(robustness)
    robustness.add_argument("--out", type=Path, required=True, help="output folder")
    robustness.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    robustness.add_argument(
        "--profile",
        action="store_true",
        help="print the wall and CPU time of each phase (always in report.md, 'Timing')",
    )
    _common(robustness)
    robustness.set_defaults(run=map_command)

    tune = commands.add_parser(
        "tune", help="search a scheme's gains for the worst case over a stiffness range"
    )
    tune.add_argument("--modifier", required=True, help="the scheme")
    tune.add_argument("--stiffness", required=True, help="LO:HI (4 log points) or LO:HI:N [N/m]")
    tune.add_argument("--start", default="touching", help="comma list of starts (touching)")
    tune.add_argument("--force", default="1000", help="set-points [N] (1000)")
    tune.add_argument("--trials", type=int, default=40, help="trials (40)")
    tune.add_argument("--seed", type=int, default=0, help="sampler seed (0)")
    tune.add_argument("--weights", default="1,0.1,0.2", help="w_settling,w_overshoot,w_hunting (1,0.1,0.2)")
    tune.add_argument("--force-limit", type=float, default=None, help="hard force limit [N] (2500)")
    tune.add_argument("--duration", type=float, default=20.0, help="simulated seconds per case (20)")
    _sets(tune)
    tune.add_argument("--out", type=Path, required=True, help="gains file to write (gains.yaml)")
    tune.add_argument("--report", type=Path, default=None, help="report folder (<out stem>_report/)")
    tune.add_argument("--no-map", action="store_true", help="skip the whole-map comparison")
    tune.add_argument("--map-stiffness", default=None, help="map grid of the comparison (1e3:1e6:12)")
    tune.add_argument("--map-force", default=None, help="map set-points of the comparison (150,500,1000)")
    tune.add_argument("--map-start", default=None, help="map starts of the comparison (all three)")
    tune.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    _common(tune)
    tune.set_defaults(run=tune_command)


def _assignments(items: list[str]) -> list[tuple[str, Any]]:
    from hydro.design.batch import parse_assignment

    return [parse_assignment(item) for item in items]


def _command_line() -> str:
    return "hydro " + " ".join(shlex.quote(a) for a in sys.argv[1:])


def _workers(args: argparse.Namespace) -> int:
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    return int(args.workers)


def batch_command(args: argparse.Namespace) -> int:
    """Run ``hydro batch``: the cases of the files or grid, then their table in ``--out``; return 0."""
    from hydro.design import batch

    sets = dict(_assignments(args.set))
    cases = []
    for path in args.scenarios:  # one case per file; the table names the file
        case = batch.make_case(batch.load_base(path), sets)
        cases.append(batch.Case(case.mapping, {"file": str(path)}))
    if args.grid:
        if args.base is None:
            raise ValueError("--grid needs --base SCENARIO")
        grid: dict[str, list[Any]] = {}
        for item in args.grid:
            key, sep, values = item.partition("=")
            if not sep or not values:
                raise ValueError(f"--grid takes KEY=V1,V2,..., got {item!r}")
            grid[key.strip()] = [batch.parse_value(v.strip()) for v in values.split(",")]
        base = batch.with_overrides(batch.load_base(args.base), sets)
        cases += batch.grid_cases(base, grid)
    elif args.base is not None:
        case = batch.make_case(batch.load_base(args.base), sets)
        cases.append(batch.Case(case.mapping, {"file": str(args.base)}))
    if not cases:
        raise ValueError("give scenario files, or --base (with --grid axes)")
    rows = batch.run_batch(
        cases, args.out, workers=_workers(args), scheduler=args.scheduler, progress=not args.no_progress
    )
    csv_path, json_path = batch.write_table(rows, args.out)
    counts = Counter(r["verdict"] for r in rows)
    print(f"{len(rows)} cases: " + ", ".join(f"{v} {n}" for v, n in counts.most_common()))
    print(f"wrote {csv_path}, {json_path}")
    return 0


def _spec_args(args: argparse.Namespace) -> dict[str, Any]:
    from hydro.design import grid

    out: dict[str, Any] = {
        "stiffness": args.stiffness or grid.DEFAULT_STIFFNESS,
        "force": args.force or grid.DEFAULT_FORCE,
        "starts": args.start or grid.DEFAULT_STARTS,
        "sets": _assignments(args.set),
        "base": args.base,
    }
    if args.duration is not None:
        out["duration"] = args.duration
    return out


def map_command(args: argparse.Namespace) -> int:
    """Run ``hydro map``: one scheme's robustness map, or every scheme's with ``--compare``; return 0."""
    from hydro.design.phases import Phases

    phases = Phases()
    with phases("imports: the design tools, the compiled loop, matplotlib"):
        from hydro.design import grid
        from hydro.design import map as robustness
        from hydro.design.report import intervals_text

    workers = _workers(args)
    progress = not args.no_progress
    parameters = grid.read_parameters(args.params_file) if args.params_file else {}
    if args.compare:
        if args.modifier or parameters:
            raise ValueError(
                "--compare maps every scheme with the thesis's gains: drop --modifier/--params-file"
            )
        specs = [grid.default_spec(m, **_spec_args(args)) for m in grid.MODIFIER_NAMES]
        results = robustness.run_compare(
            specs,
            args.out,
            workers=workers,
            scheduler=args.scheduler,
            figures=not args.no_figures,
            progress=progress,
            phases=phases,
        )
        for result in results:
            regulated = sum(1 for c in result.cells if c["verdict"] == "regulated")
            print(f"{result.spec.modifier:24s} regulated in {regulated:3d} of {len(result.cells)} cells")
        _timing(args, phases, results[0].wall_s)
        print(f"wrote {args.out / 'report.md'}")
        return 0
    if not args.modifier:
        raise ValueError("--modifier NAME is required (or --compare)")
    spec = grid.default_spec(args.modifier, parameters=parameters, **_spec_args(args))
    result = robustness.run_map(
        spec, args.out, workers=workers, scheduler=args.scheduler, progress=progress, phases=phases
    )
    paths = robustness.write_map(
        result, args.out, figures=not args.no_figures, workers=workers, phases=phases
    )
    for start in spec.starts:
        for f_r in spec.force:
            stable = intervals_text(grid.stable_intervals(result, f_r, start))
            print(f"{start:15s} {f_r:6g} N: regulated on {stable} N/m")
    _timing(args, phases, result.wall_s)
    print(f"wrote {paths['json']}, {paths['csv']}, {paths['report']}")
    return 0


def _timing(args: argparse.Namespace, phases: Any, runs_wall: float) -> None:
    """One line of wall and CPU time; with ``--profile`` the report's whole timing table."""
    if args.profile:
        print("\n".join(phases.lines()))
    total = phases.summary()
    print(
        f"wall time {total['wall_s']:.1f} s (runs {runs_wall:.1f} s), CPU {total['cpu_s']:.1f} s here + "
        f"{total['worker_cpu_s']:.1f} s in workers; load {total['load_start']:.1f} → "
        f"{total['load_end']:.1f}, steal {total['steal_percent']:.1f} %"
    )


def tune_command(args: argparse.Namespace) -> int:
    """Run ``hydro tune``: the gain search, its files, maps and figures, and the tuning report; return 0."""
    from hydro.design import figures, grid, objective, tune
    from hydro.design import map as robustness
    from hydro.design.report import tune_report

    workers = _workers(args)
    try:
        weights = [float(w) for w in args.weights.split(",")]
    except ValueError:
        raise ValueError(f"--weights takes three numbers, got {args.weights!r}") from None
    spec = objective.make_spec(
        args.modifier,
        args.stiffness,
        starts=args.start,
        force=args.force,
        trials=args.trials,
        seed=args.seed,
        weights=weights,
        force_limit=args.force_limit,
        duration=args.duration,
        sets=_assignments(args.set),
    )
    report_dir = args.report or args.out.with_name(f"{args.out.stem}_report")
    command = _command_line()
    result = tune.tune(
        spec, report_dir, workers=workers, scheduler=args.scheduler, progress=not args.no_progress
    )
    paths = tune.save(result, args.out, report_dir, command)
    maps = []
    if not args.no_map:
        axes = {
            "stiffness": args.map_stiffness or grid.DEFAULT_STIFFNESS,
            "force": args.map_force or grid.DEFAULT_FORCE,
            "starts": args.map_start or grid.DEFAULT_STARTS,
            "sets": _assignments(args.set),
            "duration": args.duration,
        }
        for label, gains in (("thesis gains", {}), ("tuned gains", result.best)):
            spec_map = grid.default_spec(args.modifier, parameters=gains, **axes)
            folder = report_dir / ("map_thesis" if not gains else "map_tuned")
            m = robustness.run_map(
                spec_map,
                folder,
                workers=workers,
                scheduler=args.scheduler,
                store=report_dir,
                progress=not args.no_progress,
            )
            robustness.write_map(m, folder, figures=not args.no_figures, workers=workers)
            paths[label] = folder
            maps.append(m)
    if not args.no_figures:
        paths["traces"] = figures.traces_figure(tune.traces(result), report_dir / "traces.png")
        if maps:
            paths["compare"] = figures.compare_figure(
                maps,
                report_dir / "compare.png",
                labels=["thesis gains", "tuned gains"],
                title=f"{args.modifier}: regulated cells (filled), hunting in contact (hatched)",
            )
    paths["report"] = report_dir / "report.md"
    paths["report"].write_text(tune_report(result, maps, paths, command), encoding="utf-8")
    best = result.best_trial
    thesis_value, _ = objective.score(result.thesis_rows, spec)
    print(f"tuned objective {best.value:.3f} (trial {best.number}), thesis gains {thesis_value:.3f}")
    for row in result.check_tuned:
        print(
            f"  k_e = {row['k_e_n_per_m']:8.0f} N/m {row['start']:15s} {row['f_r_n']:6g} N: {row['verdict']}"
        )
    print(f"wrote {args.out}, {paths['report']}")
    return 0
