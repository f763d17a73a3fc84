"""The one door of :mod:`hydro.design` into the scenario API.

Everything the design tools use of the scenario layer (loading and validating a scenario mapping, running it
in process, its force metrics, the start pose) is imported here and nowhere else in the package, so a move
of those modules is a one-line change in this file.
"""

from __future__ import annotations

from hydro.base.paths import SCENARIOS
from hydro.loops.build import run_scenario
from hydro.scenario.metrics import CONTACT_THRESHOLD_N, SETTLING_BAND, final_window
from hydro.scenario.result import ScenarioResult
from hydro.scenario.spec import STARTS, Scenario, load_scenario, scenario_from_mapping
from hydro.scenario.wiring import start_joints

#: The thesis benchmark (``scenarios/benchmark.yaml``): the default base.
BENCHMARK = SCENARIOS / "benchmark.yaml"

__all__ = [
    "BENCHMARK",
    "CONTACT_THRESHOLD_N",
    "SCENARIOS",
    "SETTLING_BAND",
    "STARTS",
    "Scenario",
    "ScenarioResult",
    "final_window",
    "load_scenario",
    "run_scenario",
    "scenario_from_mapping",
    "start_joints",
]
