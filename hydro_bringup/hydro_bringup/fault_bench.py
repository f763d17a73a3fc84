"""``hydro bench faults``: every fault the graph must survive, injected into a running graph.

This module is the ``fault_bench`` executable that :mod:`hydro.bench.faults` starts.

Each case starts the benchmark scenario's graph in realtime at ``period`` (5 ms: what a realtime graph runs at
on two cores; ``hydro.bench.graph.REALTIME_PERIOD_S``), waits until it regulates, injects the fault and
measures how the graph handled it, on one clock (CLOCK_MONOTONIC: the driver reports when its valves closed on
``diagnostics``) and from the samples themselves (stamps of the force, the valve commands, the driver's
safety state):

- ``kill_<node>``: SIGKILL of each node of the chain (NPI, filter, modifier, task, the driver): time from the
  kill to the valves closed (the driver's watchdog; for the driver itself, to the NPI commanding 0 V), peak
  force after the kill;
- ``kill_recorder``: bag seconds lost on a recorder SIGKILL
  (``hydro.bench.recorder_kill.recorder_kill_loss``);
- ``estop_best_effort``: an e-stop from a best-effort publisher: time to valves closed; a reset while it is
  still asserted (refused, with the reason);
- ``reset_under_windup``: after ``hold_s`` of e-stop in contact, release and reset: the force transient (max
  |f − f_r| over the first second, and when in it) against the hunting band — the largest of the
  scenario's in process over 4-120 s, the run's own over the 4 s before the stop and, when the
  ``watchdog`` case runs too, the healthy realtime graph's over its whole run (:func:`reset_within_band`) —
  contact lost, how far the modifier's reference and the NPI's integrals moved during the hold; the force
  around it in ``estop/force.csv``;
- ``force_limit``: the force limit below the set-point: peak force against the first sample over the limit
  plus the largest rise in one period before the trip; the reset refused while the force stays above;
- ``stale_and_future_commands``: commands stamped 1 h old, 1 h ahead and at the latest time a ROS stamp can
  hold (2038; the year 2100 does not fit an int32 and wraps into the past), from the probe beside the NPI:
  refused and counted (as foreign: one commander), none applied;
- ``loosened_limits``: the driver's limits (read-only) and an absurd gain (k_p = 1e12) refused at run time, a
  gain retuned within the factor accepted;
- ``estop_heartbeat``: heartbeat mode: a button node that goes silent latches a stop; the reset is refused
  until it is heard again;
- ``sigstop_<node>``: SIGSTOP of each node of the chain for 0.3 s and for 5 s, then SIGCONT: per stop the time
  to valves closed (a controller's; a stopped driver: the NPI's 0 V command), the time from SIGCONT to
  voltages applied again, the peak force and the transient after the graph commands again
  (:func:`hydro_bringup.fault_cases.sigstop_case`);
- intruders on the domain, on one graph (:mod:`hydro_bringup.fault_rogues`): ``rogue_commander`` (a second
  ``valve_command`` publisher: refused count, foreign samples applied, peak force), ``reordered_commands``
  (the commander's older command after a newer: ``refused_reordered``, applied), ``rogue_estop_clear`` (a
  second node's false and reset while the button is pressed: refused, valves closed throughout),
  ``rogue_setpoint`` (a second ``task_reference`` at 2 x f_r: peak force, whether a stop latched, the
  controllers' refused counts where their statuses have them);
- ``driver_restart``: hydro_sim SIGKILLed in regulation and started again 1 s later: the time to the first
  applied command, the peak force against the in-process start's plus the start margin, the hunting once
  settled, no stop latched, every controller re-initialised (:mod:`hydro_bringup.fault_restart`);
- ``watchdog``: trip time at the default ``watchdog_timeout``, and spurious trips and stalls of a healthy
  graph over ``spurious_s`` (10 min by default) with the longest stall and its cause
  (:mod:`hydro.bench.stall_analysis`), and that graph's hunting band (max |f − f_r| from the settling on).

"handled" is each case's pass/fail against its rule (the rules of a reset and of a recorder kill:
:mod:`hydro.bench.faults`). The cases (:mod:`hydro_bringup.fault_cases`) talk to the graph through a
:class:`hydro_bringup.fault_probe.Probe`, an rclpy node that publishes, subscribes and calls services like an
operator's tools would.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from hydro.base.timing import cpu_times, machine, steal_percent
from hydro.bench.cli import faults_arguments
from hydro.bench.faults import (
    check_arguments,
    recorder_kill_case,
    reset_within_band,
)
from hydro.bench.graph import REALTIME_PERIOD_S, StealSampler
from hydro.safety.limits import LIMITS, SafetyConfig
from hydro.scenario.spec import write_copy
from hydro_bringup.fault_cases import (
    KILLED,
    estop_and_windup_cases,
    force_limit_case,
    heartbeat_case,
    kill_case,
    sigstop_case,
    watchdog_case,
)
from hydro_bringup.fault_restart import driver_restart_case
from hydro_bringup.fault_rogues import ROGUE_CASES, rogue_cases


def bench_faults(
    scenario: Path,
    period: float = REALTIME_PERIOD_S,
    hold_s: float = 10.0,
    spurious_s: float = 600.0,
    recorder_kills: int = 3,
    only: tuple[str, ...] = (),
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Every case of the module docstring (``only``: those whose name starts with one of these)."""
    folder = Path(tempfile.mkdtemp(prefix="hydro-faults-"))
    copy = write_copy(scenario, folder, 600.0, period)  # runs until stopped
    started = cpu_times()
    cases: dict[str, dict[str, Any]] = {}

    def wanted(name: str) -> bool:
        return not only or any(name.startswith(o) for o in only)

    def run(name: str, case: Callable[[], dict[str, Any]], report: bool = True) -> None:
        with StealSampler() as sampler:
            began = time.monotonic()
            try:
                result = case()
            except (TimeoutError, RuntimeError, ValueError) as exc:
                result = {"handled": False, "error": str(exc)}
        result["cpu_steal_percent"] = sampler.steal_percent()
        result["wall_s"] = round(time.monotonic() - began, 1)
        result["load_average"] = round(os.getloadavg()[0], 2)
        cases[name] = result
        if progress and report:
            progress(f"{name}: {json.dumps(result)}")

    def run_together(first: str, group: Callable[[], dict[str, dict[str, Any]]]) -> None:
        """Run cases that share one graph.

        Each gets the run's steal, wall time and load; ``first`` holds the run's error when the group gave
        no case.
        """
        found: dict[str, dict[str, Any]] = {}

        def together() -> dict[str, Any]:
            found.update(group())
            return {"handled": all(c.get("handled") for c in found.values())}

        run(first, together, report=False)  # each case is reported below, with its own figures
        shared = cases.pop(first)
        for name, case in found.items():
            cases[name] = {**case, **{k: v for k, v in shared.items() if k != "handled"}}
        if not found:
            cases[first] = shared
        if progress:
            for name in found or [first]:
                progress(f"{name}: {json.dumps(cases[name])}")

    for name in KILLED:
        if wanted(f"kill_{name}"):
            run(f"kill_{name}", lambda name=name: kill_case(copy, folder, name))  # type: ignore[misc]
    if wanted("kill_recorder"):
        run("kill_recorder", lambda: recorder_kill_case(scenario, recorder_kills, period))
    if any(wanted(n) for n in ("stale", "loosened", "estop_best", "reset")):
        run_together("estop_best_effort", lambda: estop_and_windup_cases(copy, folder, hold_s))
    for name in KILLED:
        if wanted(f"sigstop_{name}"):
            run(f"sigstop_{name}", lambda name=name: sigstop_case(copy, folder, name))  # type: ignore[misc]
    rogues = tuple(n for n in ROGUE_CASES if wanted(n))
    if rogues:
        run_together(rogues[0], lambda: rogue_cases(copy, folder, rogues))
    if wanted("driver_restart"):
        run("driver_restart", lambda: driver_restart_case(copy, folder))
    if wanted("force_limit"):
        run("force_limit", lambda: force_limit_case(copy, folder))
    if wanted("estop_heartbeat"):
        run("estop_heartbeat", lambda: heartbeat_case(copy, folder))
    if wanted("watchdog"):
        kill_npi = cases.get("kill_npi_controller", {})
        run("watchdog", lambda: watchdog_case(scenario, folder, spurious_s, kill_npi))
        if "reset_under_windup" in cases and "hunting_band_n" in cases["watchdog"]:
            cases["reset_under_windup"] = reset_within_band(
                cases["reset_under_windup"], cases["watchdog"]["hunting_band_n"]
            )
    limits = SafetyConfig()
    return {
        "scenario": str(scenario),
        "mode": "realtime",
        "control_period_s": period,
        "limits": {name: getattr(limits, name) for name in LIMITS},
        "cases": cases,
        "all_handled": all(c.get("handled") for c in cases.values()),
        "machine": machine(),
        "cpu_steal_percent": steal_percent(started, cpu_times()),
        "folder": str(folder),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hydro bench faults``: the JSON on stdout, each case's line on stderr as it ends.

    :mod:`hydro.bench.cli` parses and checks the same options, then starts this executable with them.
    """
    parser = argparse.ArgumentParser(prog="hydro bench faults", description=__doc__.splitlines()[0])
    faults_arguments(parser)
    args = parser.parse_args(argv)
    try:
        check_arguments(args)
        result = bench_faults(
            args.scenario, args.period, args.hold_seconds, args.spurious_seconds, args.recorder_kills,
            tuple(args.only), progress=lambda line: print(line, file=sys.stderr, flush=True),
        )  # fmt: skip
    except (ValueError, TimeoutError) as exc:  # as the hydro command reports them
        print(f"hydro: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # the running case's graph has been stopped on the way out
        print("hydro: interrupted: no figures (the cases' folders are kept)", file=sys.stderr)
        return 130
    print(json.dumps(result, indent=2))
    return 0 if result["all_handled"] else 1


if __name__ == "__main__":
    sys.exit(main())
