"""Two complete graphs side by side, in two namespaces, each with its own parameters, plate and clock.

Each lockstep graph (``hydro run --graph --namespace NS``: hydro_sim, the controllers and a recorder of its
own) must compute exactly what the in-process run of its own scenario computes — a parameter file that did
not apply under the namespace (the runner's were keyed by bare node names: the nodes ran on defaults), a
shared ``/clock`` or a recorder hearing the other graph would each break that — and both regulate their
different plates to the set-point.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from hydro import topics
from hydro.bag import read_bag
from hydro.graph.run import GraphRun, result_from_bag, run_graph
from hydro.graph.verdict import run_verdict
from hydro.loops.build import run_scenario
from hydro.scenario.spec import load_scenario

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
#: 4 s of the benchmark: long enough that both plates are regulated (in process: 998.9 N on 70 kN/m,
#: 1001.7 N on 35 kN/m over the last second)
DURATION_S = 4.0
PLATES = {"arm_a": 70000.0, "arm_b": 35000.0}
#: The mean force over the last second within 3 % of the 1000 N set-point (the issue's tolerance).
FORCE_TOLERANCE = 0.03


def _scenario(tmp_path: Path, name: str, k_e: float) -> Path:
    data = yaml.safe_load((ROOT / "scenarios" / "benchmark.yaml").read_text())
    data["duration"], data["plate"]["k_e"], data["name"] = DURATION_S, k_e, name
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_two_graphs_in_two_namespaces_each_regulate_their_own_plate(tmp_path: Path) -> None:
    paths = {ns: _scenario(tmp_path, ns, k_e) for ns, k_e in PLATES.items()}
    runs: dict[str, GraphRun] = {}
    errors: dict[str, BaseException] = {}

    def run(ns: str) -> None:
        try:
            runs[ns] = run_graph(paths[ns], "lockstep", bag=tmp_path / f"bag_{ns}", namespace=ns)
        except BaseException as exc:
            errors[ns] = exc

    threads = [threading.Thread(target=run, args=(ns,)) for ns in PLATES]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    for ns in PLATES:
        scenario = load_scenario(paths[ns])
        graph = result_from_bag(runs[ns].bag, scenario, f"/{ns}")
        core = run_scenario(scenario)
        # its own parameters and plate: exactly what its scenario computes in process
        assert len(graph.t) == len(core.t)
        assert np.max(np.abs(graph.f - core.f)) <= 1e-6, ns
        assert np.array_equal(graph.u, core.u), ns
        last = graph.t >= graph.t[-1] - 1.0
        assert abs(float(np.mean(graph.f[last])) - 1000.0) <= FORCE_TOLERANCE * 1000.0, ns
        assert runs[ns].missing == {}, runs[ns].missing
        verdict = run_verdict(runs[ns].bag, scenario, f"/{ns}")  # every sample, answered, no stop
        assert verdict.ok and verdict.driver_samples == verdict.bag_samples == len(core.t), verdict
        # its own clock and only its own topics
        recorded: dict[str, Any] = {}
        for m in read_bag(runs[ns].bag):
            recorded[m.topic] = recorded.get(m.topic, 0) + 1
        assert f"/{ns}{topics.CLOCK}" in recorded, sorted(recorded)
        assert all(t.startswith(f"/{ns}/") for t in recorded), sorted(recorded)
