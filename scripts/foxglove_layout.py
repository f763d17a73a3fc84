#!/usr/bin/env python3
"""Write docs/foxglove/hydro.json, the Foxglove layout of a hydro graph, with the SDK's layout API
(foxglove.layouts): the same panels for a bag (``hydro run --graph --bag …``) and a live graph (``--live``),
topic names as both carry them (docs/live.md). Run after a change of topics:
``python scripts/foxglove_layout.py``.
"""

from __future__ import annotations

from pathlib import Path

import foxglove.layouts as fl

OUT = Path(__file__).resolve().parents[1] / "docs" / "foxglove" / "hydro.json"
WRENCH = "/force_torque_sensor_broadcaster/wrench"


def plot(title: str, series: list[tuple[str, str, str]]) -> fl.PlotPanel:
    return fl.PlotPanel(
        title=title,
        config=fl.PlotConfig(
            paths=[fl.PlotSeries(value=path, label=label, color=colour, timestamp_method="headerStamp")
                   for path, label, colour in series],
            show_legend=True, legend_display="top", is_synced=True,
        ),
    )  # fmt: skip


def layout() -> fl.Layout:
    force = plot("force vs set-point [N]", [
        (f"{WRENCH}.wrench.force.z", "f (sensor)", "#d62728"),
        ("/task_reference.force.z", "-f_r (task set-point)", "#1f5fbf"),
        ("/position_reference.force.z", "-f_r as the filter uses it", "#7f7f7f"),
    ])  # fmt: skip
    estimates = fl.SplitContainer(direction="row", items=[
        fl.SplitItem(content=plot("x̂_e [m]", [("/environment_estimate.location", "x̂_e", "#2ca02c")])),
        fl.SplitItem(content=plot("k̂_e [N/m]", [("/environment_estimate.stiffness", "k̂_e", "#9467bd")])),
    ])  # fmt: skip
    joint_errors = plot("joint errors e = θ_d − θ [rad, rad, m]", [
        (f"/controller_diagnostics.position_error[{i}]", f"joint_{i + 1}", colour)
        for i, colour in enumerate(("#1f77b4", "#ff7f0e", "#2ca02c"))
    ])  # fmt: skip
    valves = plot("valve voltages [V]", [
        (f"/valve_command.voltage[{i}]", f"joint_{i + 1}", colour)
        for i, colour in enumerate(("#1f77b4", "#ff7f0e", "#2ca02c"))
    ])  # fmt: skip
    safety = fl.StateTransitionsPanel(
        title="safety state",
        config=fl.StateTransitionsConfig(paths=[
            fl.StateTransitionsSeries(value="/safety_state.valves_closed", label="valves closed"),
            fl.StateTransitionsSeries(value="/safety_state.latched", label="stop latched"),
            fl.StateTransitionsSeries(value="/safety_state.cause", label="cause"),
        ], is_synced=True),
    )  # fmt: skip
    arm = fl.ThreeDeePanel(
        title="the arm",
        config=fl.ThreeDeeConfig(
            follow_tf="base_link",
            layers={"urdf": fl.BaseRendererUrdfLayerSettings(
                layer_id="foxglove.Urdf", label="Unimate MK-II (robot_description)", source_type="topic",
                topic="/robot_description", instance_id="urdf",
            )},
            topics={"/contact_force": fl.BaseRendererRosMarkerTopicSettings(visible=True)},
        ),
    )  # fmt: skip
    left = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=force, proportion=2),
        fl.SplitItem(content=estimates),
        fl.SplitItem(content=joint_errors),
        fl.SplitItem(content=valves),
    ])  # fmt: skip
    right = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=arm, proportion=3),
        fl.SplitItem(content=safety),
    ])  # fmt: skip
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(content=left, proportion=3), fl.SplitItem(content=right, proportion=2),
    ]))  # fmt: skip


if __name__ == "__main__":
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(layout().to_json() + "\n")
    print(OUT)
