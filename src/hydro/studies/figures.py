"""Figures of the force studies in the thesis's layout (ch. 4.3 / ch. 5).

Stacked panels over time — force and reference, position on the force axis, control voltage, and the
estimates where there are any.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from hydro.scenario.result import ScenarioResult


def save(fig: Figure, path: Path, title: str | None = None) -> Path:
    """Write a figure as a PNG (with its title above the panels, if any) and close it."""
    if title is not None:
        fig.suptitle(title, fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def run_figure(result: ScenarioResult, title: str, path: Path) -> Path:
    """Force & set-point, position (x, x_r, x_d, plate), valve voltages, estimates (if any)."""
    has_estimates = bool(np.any(np.isfinite(result.k_e_hat)))
    rows = 4 if has_estimates else 3
    fig, axes = plt.subplots(rows, 1, figsize=(7.0, 2.1 * rows + 0.6), sharex=True, constrained_layout=True)
    t = result.t
    axes[0].plot(t, result.f_r, "k--", lw=1.0, label="set-point f_r")
    if np.any(result.f_ref != result.f_r):
        axes[0].plot(t, result.f_ref, color="0.6", ls=":", lw=0.9, label="filter set-point")
    axes[0].plot(t, result.f, "k-", lw=0.8, label="force f")
    axes[0].set_ylabel("force (N)")
    axes[0].legend(loc="best", fontsize=7, framealpha=0.8)
    axes[1].plot(t, 1e3 * result.x, "k-", lw=0.8, label="x (tool)")
    axes[1].plot(t, 1e3 * result.x_d, color="0.45", lw=0.8, ls="-.", label="x_d (filter)")
    axes[1].plot(t, 1e3 * result.x_r, "k--", lw=0.8, label="x_r (reference)")
    axes[1].axhline(1e3 * result.x_e, color="0.6", lw=0.7, ls=":", label="plate x_e")
    axes[1].set_ylabel("position x = −z (mm)")
    axes[1].legend(loc="best", fontsize=7, framealpha=0.8)
    axes[2].plot(t, result.u[:, 1], "k-", lw=0.6, label="u joint 2")
    axes[2].plot(t, result.u[:, 2], color="0.55", lw=0.6, label="u joint 3")
    axes[2].set_ylim(-3.3, 3.3)
    axes[2].set_ylabel("control u (V)")
    axes[2].legend(loc="best", fontsize=7, framealpha=0.8)
    if has_estimates:
        estimates_panel(axes[3], result)
    axes[-1].set_xlabel("time (s)")
    return save(fig, path, title)


def estimates_panel(ax: Axes, result: ScenarioResult, thesis_axes: bool = False) -> None:
    """k̂_e and x̂_e over time with the truths they estimate drawn and labelled."""
    t = result.t
    ax.plot(t, result.k_e_hat / 1e3, "k-", lw=0.9, label="k̂_e")
    ax.axhline(result.k_e / 1e3, color="k", lw=0.6, ls=":", label=f"true k_e = {result.k_e / 1e3:.0f} kN/m")
    ax.set_ylabel("k̂_e (kN/m)")
    twin = ax.twinx()
    x_e_hat, x_e = (
        position_axis(result.x_e_hat, result, thesis_axes),
        position_axis(result.x_e, result, thesis_axes),
    )
    unit = "m, up" if thesis_axes else "mm"
    twin.plot(t, x_e_hat, color="0.5", lw=0.9, ls="--", label="x̂_e")
    twin.axhline(
        float(x_e), color="0.5", lw=0.6, ls="-.", label=f"true x_e = {float(x_e):.4g} {unit.split(',')[0]}"
    )
    twin.set_ylabel(f"x̂_e ({unit})")
    lines = ax.get_lines() + twin.get_lines()
    ax.legend(lines, [str(line.get_label()) for line in lines], loc="best", fontsize=7, framealpha=0.8)


def position_axis(x: np.ndarray | float, result: ScenarioResult, thesis_axes: bool) -> np.ndarray:
    """Return a force-axis position as drawn.

    It is drawn in mm along x = −z (into the plate), or with ``thesis_axes`` metres positive up, mirrored
    about the plate so that its location keeps the thesis's value (x_e = 0.13 m; the thesis's 0.1446 m
    estimate is 0.1154 m here).
    """
    x = np.asarray(x, dtype=np.float64)
    return 2.0 * result.x_e - x if thesis_axes else 1e3 * x


def thesis_figure(
    runs: Sequence[tuple[str, ScenarioResult]], title: str, path: Path, thesis_axes: bool = False
) -> Path:
    """Draw one thesis figure of ``runs`` into ``path``; return the path.

    One thesis figure: force with its set-point, position (tool, reference, plate) and the estimates
    where there are any; the first run is the figure's own, any others are drawn dashed for comparison.
    """
    main = runs[0][1]
    has_estimates = bool(np.any(np.isfinite(main.k_e_hat)))
    rows = 3 if has_estimates else 2
    fig, axes = plt.subplots(rows, 1, figsize=(7.0, 2.2 * rows + 0.6), sharex=True, constrained_layout=True)
    unit = "m, positive up" if thesis_axes else "mm, x = −z into the plate"
    for i, (label, result) in enumerate(runs):
        style = {"lw": 0.9, "color": "k"} if i == 0 else {"lw": 0.8, "ls": "--", "color": f"C{i}"}
        axes[0].plot(result.t, result.f, label=f"f: {label}", **style)
        axes[1].plot(result.t, position_axis(result.x, result, thesis_axes), label=f"x: {label}", **style)
    axes[0].plot(main.t, main.f_r, color="0.5", ls=":", lw=1.0, label="set-point f_r")
    if np.any(main.f_ref != main.f_r):
        axes[0].plot(main.t, main.f_ref, color="0.7", ls="-.", lw=0.8, label="filter set-point")
    axes[1].plot(main.t, position_axis(main.x_r, main, thesis_axes), color="0.4", ls="-.", lw=0.8,
                 label=f"x_r: {runs[0][0]}")  # fmt: skip
    axes[1].axhline(float(position_axis(main.x_e, main, thesis_axes)), color="0.6", lw=0.7, ls=":",
                    label="plate x_e")  # fmt: skip
    axes[0].set_ylabel("force (N)")
    axes[1].set_ylabel(f"position ({unit})", fontsize=8)
    for ax in axes[:2]:
        ax.legend(loc="best", fontsize=7, framealpha=0.8)
    if has_estimates:
        estimates_panel(axes[2], main, thesis_axes)
    axes[-1].set_xlabel("time (s)")
    return save(fig, path, title)


def overlay_figure(
    results: Sequence[tuple[str, ScenarioResult]], title: str, path: Path, f_r: float | None = None
) -> Path:
    """Force responses of several runs on one axis (gain-sensitivity sweeps)."""
    fig, ax = plt.subplots(figsize=(7.0, 3.6), constrained_layout=True)
    for label, result in results:
        ax.plot(result.t, result.f, lw=0.8, label=label)
    if f_r is not None:
        ax.axhline(f_r, color="k", ls="--", lw=0.8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("force (N)")
    ax.legend(loc="best", fontsize=7, framealpha=0.8)
    ax.set_title(title, fontsize=9)
    return save(fig, path)


def free_space_figure(result: ScenarioResult, target: np.ndarray, title: str, path: Path) -> Path:
    """Draw the free-space force step (thesis Fig. 4.52) into ``path``; return the path.

    The tool's displacement, the filter's output and the target impedance's own response, scaled to the
    response; the force set-point beneath.
    """
    fig, axes = plt.subplots(2, 1, figsize=(7.0, 5.0), sharex=True, constrained_layout=True,
                             gridspec_kw={"height_ratios": [3, 1]})  # fmt: skip
    t = result.t
    axes[0].plot(t, 1e3 * target, color="C1", lw=1.6, alpha=0.8, label="target impedance (own response)")
    axes[0].plot(t, 1e3 * (result.x - result.x[0]), "k-", lw=0.9, label="tool x − x0")
    axes[0].plot(
        t, 1e3 * (result.x_d - result.x_d[0]), color="0.5", ls="--", lw=0.8, label="filter x_d − x_d0"
    )
    span = 1e3 * float(np.max(np.abs(np.concatenate((target, result.x - result.x[0])))))
    axes[0].set_ylim(-0.1 * span, 1.15 * span)
    axes[0].set_ylabel("displacement along the force axis (mm)")
    axes[0].legend(loc="lower right", fontsize=7, framealpha=0.8)
    axes[1].plot(t, result.f_r, "k--", lw=0.9, label="force set-point f_r")
    axes[1].set_ylabel("f_r (N)")
    axes[1].set_xlabel("time (s)")
    axes[1].legend(loc="lower right", fontsize=7, framealpha=0.8)
    return save(fig, path, title)


def circle_figure(result: ScenarioResult, title: str, path: Path) -> Path:
    """Interrupted trajectory (thesis Fig. 4.56): reference and tool path in the XZ plane, force."""
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.8), constrained_layout=True)
    axes[0].plot(1e3 * result.reference[:, 0], 1e3 * result.reference[:, 2], "k--", lw=0.8, label="reference")
    axes[0].plot(1e3 * result.p[:, 0], 1e3 * result.p[:, 2], "k-", lw=0.9, label="tool")
    axes[0].axhline(-1e3 * result.x_e, color="0.6", lw=1.2, label="plate surface")
    axes[0].set_xlabel("x (mm)")
    axes[0].set_ylabel("z (mm)")
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].legend(loc="best", fontsize=7, framealpha=0.8)
    axes[1].plot(result.t, result.f, "k-", lw=0.8)
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("force (N)")
    return save(fig, path, title)
