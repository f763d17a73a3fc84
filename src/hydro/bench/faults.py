"""``hydro bench faults``: every fault the graph must survive, and how each is judged.

Each fault is injected into a running graph.

The cases run in the ``fault_bench`` executable of ``hydro_bringup`` (:mod:`hydro_bringup.fault_bench`,
whose docstring lists them): they talk to the graph through an rclpy node, and the core imports no node
package. :func:`run_bench` checks the options and starts that executable (:mod:`hydro.bench.tools`), its
output the command's own. What the cases are
judged by is here, without ROS: the hunting band a reset is held to (:func:`reset_within_band`, the
scenario's own in process: :func:`scenario_band`) and the loss a recorder kill may cost
(:func:`recorder_kill_case`).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from hydro.bench.graph import REALTIME_PERIOD_S
from hydro.bench.recorder_kill import recorder_kill_loss
from hydro.bench.tools import run_node_tool
from hydro.loops.stops import force_band, run_with_stops
from hydro.scenario.spec import load_scenario

SETTLE_S = 4.0  #: simulated time after which the benchmark regulates (1000 N within its hunting band)

#: Simulated time of the undisturbed in-process run whose hunting band judges a reset [s]. The hunting
#: comes in bursts: the benchmark at T = 5 ms hunts to 44.8 N over 4-30 s but to 59.3 N over 4-120 s
#: (its largest error of a second passes 44.8 N in 3.5 % of the seconds, first at 51 s) — the band of
#: 4-30 s, used until a reset that added nothing "failed" at 57.0 N, was too short a sample of it.
SCENARIO_BAND_S = 120.0

#: Simulated seconds compared after the first applied command of a start (a late node's, a restarted
#: driver's): the benchmark's approach and first hunt.
START_S = 3.0
#: How far the graph's peak force may exceed the in-process run's over the same start [N]: a tenth of the
#: set-point, for the realtime chain's commands that apply a sample late on a loaded machine (at T = 5 ms
#: the benchmark's first contact rises ~120 N per period; the same benchmark realtime hunts within ±45 N:
#: hydro bench faults). A filter that integrated while the arm stood still pushed 2513 N (CI, the NPI 30 s
#: late; the in-process peak is 1044 N); an NPI answering 0 V while held, whose first real command came
#: 1-3 samples after the filter stepped on, 1195-1424 N at 5 ms (idle; with trial steps: 1042-1045 N).
START_MARGIN_N = 100.0


def scenario_band(scenario: Path, period: float) -> float:
    """Return the scenario's hunting band at ``period``.

    It is max |f − f_r| of the undisturbed run in process, from the settling to :data:`SCENARIO_BAND_S`.
    """
    run = run_with_stops(load_scenario(scenario).with_(duration=SCENARIO_BAND_S, control_period=period))
    return force_band(run, SETTLE_S, SCENARIO_BAND_S)


def reset_within_band(reset: dict[str, Any], healthy_band: float | None) -> dict[str, Any]:
    """Judge the ``reset_under_windup`` case against the hunting band (``hunting_band_n``).

    The band is the largest of the scenario's in process (:data:`SCENARIO_BAND_S`), the run's own over the
    4 s before the stop and, given ``healthy_band``, the healthy realtime graph's over its whole run — the
    same scenario, whose timing jitter moves the bursts of its hunting: in three healthy 120 s runs at
    T = 5 ms its largest |f − f_r| was 56.7, 59.3 and 64.1 N (in process 59.3 N), with no stop or reset at
    all.
    """
    bands = [reset["hunting_band_of_the_scenario_n"], reset["hunting_band_before_the_stop_n"]]
    if healthy_band is not None and math.isfinite(healthy_band):
        reset = {**reset, "hunting_band_of_the_healthy_realtime_graph_n": healthy_band}
        bands.append(healthy_band)
    band = max(bands)
    handled = bool(
        reset["reset_accepted"]
        and reset["reset_transient_n"] <= band
        and reset["contact_lost_samples"] == 0
        and reset["reference_moved_during_hold_m"] == 0.0
        and reset["integrals_moved_during_hold"] == 0.0
    )
    return {**reset, "hunting_band_n": band, "handled": handled}


def recorder_kill_case(scenario: Path, kills: int, period: float) -> dict[str, Any]:
    """Run the ``kill_recorder`` case: :func:`hydro.bench.recorder_kill.recorder_kill_loss`.

    It is handled when the worst kill lost at most 1 s of what the recorder had written and no bag has a
    hole.
    """
    loss = recorder_kill_loss(scenario, kills=kills, mode="realtime", period=period)
    worst = loss["lost_written_s"]["max"]
    return {
        **{k: v for k, v in loss.items() if k != "runs"},
        "handled": bool(worst <= 1.0 and loss["holes"] == 0),
    }


def check_arguments(args: argparse.Namespace) -> None:
    """Check the options of ``hydro bench faults`` (:func:`hydro.bench.cli.faults_arguments`).

    The default period is filled in; a bad option is a ValueError naming it.
    """
    if args.period is None:
        args.period = REALTIME_PERIOD_S
    if not 0.0 < args.period <= 0.1 or args.hold_seconds <= 0 or args.spurious_seconds <= 0:
        raise ValueError("--period must be in (0, 0.1] s, --hold-seconds and --spurious-seconds > 0")
    if args.recorder_kills < 1:
        raise ValueError(f"--recorder-kills must be >= 1, got {args.recorder_kills}")


def run_bench(args: argparse.Namespace) -> int:
    """Run ``hydro bench faults`` (registered by :mod:`hydro.bench.cli`); return its exit code.

    The options are checked here, the cases run by ``hydro_bringup``'s ``fault_bench`` with the same
    options; the exit code is 0 when all were handled.
    """
    check_arguments(args)
    argv = [
        "--scenario", str(args.scenario), "--period", repr(args.period),
        "--hold-seconds", repr(args.hold_seconds), "--spurious-seconds", repr(args.spurious_seconds),
        "--recorder-kills", str(args.recorder_kills), *(["--only", *args.only] if args.only else []),
        *(["--json"] if args.json else []),
    ]  # fmt: skip
    return run_node_tool("fault_bench", argv)
