"""docs/foxglove/hydro.json: every message path it plots names a field of its topic's message, and the file is
what scripts/foxglove_layout.py writes."""

from __future__ import annotations

import json
import re
import runpy
from pathlib import Path
from typing import Any

from hydro.bag import typestore_with

ROOT = Path(__file__).resolve().parents[2]
LAYOUT = ROOT / "docs" / "foxglove" / "hydro.json"
TYPES = {
    "/force_torque_sensor_broadcaster/wrench": "geometry_msgs/msg/WrenchStamped",
    "/task_reference": "hydro_msgs/msg/CartesianReference",
    "/position_reference": "hydro_msgs/msg/CartesianReference",
    "/environment_estimate": "hydro_msgs/msg/EnvironmentEstimate",
    "/controller_diagnostics": "hydro_msgs/msg/ControllerDiagnostics",
    "/valve_command": "hydro_msgs/msg/ValveCommand",
    "/safety_state": "hydro_msgs/msg/SafetyState",
}


def _paths(node: Any) -> list[str]:
    if isinstance(node, dict):
        value = node.get("value")
        found = [value] if isinstance(value, str) and value.startswith("/") else []
        return found + [p for v in node.values() for p in _paths(v)]
    if isinstance(node, list):
        return [p for v in node for p in _paths(v)]
    return []


def test_every_plotted_path_is_a_field_of_its_topic() -> None:
    store = typestore_with({"hydro_msgs": ROOT / "hydro_msgs" / "msg"})
    paths = _paths(json.loads(LAYOUT.read_text()))
    assert len(paths) >= 12
    for path in paths:
        topic = next(t for t in TYPES if path.startswith(t + "."))
        msgtype = TYPES[topic]
        for name in path[len(topic) + 1 :].split("."):
            name = re.sub(r"\[\d+\]$", "", name)
            fields = dict((f[0], f[1]) for f in store.fielddefs[msgtype][1])
            assert name in fields, f"{path}: {msgtype} has no field {name}"
            kind, detail = fields[name]
            if kind.name == "NAME":  # a nested message: the path goes on in it
                msgtype = detail
            elif kind.name in ("ARRAY", "SEQUENCE") and detail[0][0].name == "NAME":
                msgtype = detail[0][1]

def test_the_layout_is_what_the_script_writes(tmp_path: Path) -> None:
    script = runpy.run_path(str(ROOT / "scripts" / "foxglove_layout.py"))
    assert json.loads(script["layout"]().to_json()) == json.loads(LAYOUT.read_text())
