"""Figures of the force studies in the thesis's layout (ch. 4.3 / ch. 5): stacked panels over time —
force and reference, position on the force axis, control voltage, and the estimates where there are any."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hydro.scenario.result import ScenarioResult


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
    axes[0].legend(loc="best", fontsize=7, frameon=False)
    axes[1].plot(t, 1e3 * result.x, "k-", lw=0.8, label="x (tool)")
    axes[1].plot(t, 1e3 * result.x_d, color="0.45", lw=0.8, ls="-.", label="x_d (filter)")
    axes[1].plot(t, 1e3 * result.x_r, "k--", lw=0.8, label="x_r (reference)")
    axes[1].axhline(1e3 * result.x_e, color="0.6", lw=0.7, ls=":", label="plate x_e")
    axes[1].set_ylabel("position x = −z (mm)")
    axes[1].legend(loc="best", fontsize=7, frameon=False)
    axes[2].plot(t, result.u[:, 1], "k-", lw=0.6, label="u joint 2")
    axes[2].plot(t, result.u[:, 2], color="0.55", lw=0.6, label="u joint 3")
    axes[2].set_ylim(-3.3, 3.3)
    axes[2].set_ylabel("control u (V)")
    axes[2].legend(loc="best", fontsize=7, frameon=False)
    if has_estimates:
        ax = axes[3]
        ax.plot(t, result.k_e_hat / 1e3, "k-", lw=0.9, label="k̂_e")
        ax.axhline(result.k_e / 1e3, color="k", lw=0.6, ls=":")
        ax.set_ylabel("k̂_e (kN/m)")
        twin = ax.twinx()
        twin.plot(t, 1e3 * result.x_e_hat, color="0.5", lw=0.9, ls="--", label="x̂_e")
        twin.axhline(1e3 * result.x_e, color="0.5", lw=0.6, ls=":")
        twin.set_ylabel("x̂_e (mm)")
        lines = ax.get_lines()[:1] + twin.get_lines()[:1]
        ax.legend(lines, [str(line.get_label()) for line in lines], loc="best", fontsize=7, frameon=False)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(title, fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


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
    ax.legend(loc="best", fontsize=7, frameon=False)
    ax.set_title(title, fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def circle_figure(result: ScenarioResult, title: str, path: Path) -> Path:
    """Interrupted trajectory (thesis Fig. 4.56): reference and tool path in the XZ plane, force."""
    fig, axes = plt.subplots(1, 2, figsize=(9.0, 3.8), constrained_layout=True)
    axes[0].plot(1e3 * result.reference[:, 0], 1e3 * result.reference[:, 2], "k--", lw=0.8, label="reference")
    axes[0].plot(1e3 * result.p[:, 0], 1e3 * result.p[:, 2], "k-", lw=0.9, label="tool")
    axes[0].axhline(-1e3 * result.x_e, color="0.6", lw=1.2, label="plate surface")
    axes[0].set_xlabel("x (mm)")
    axes[0].set_ylabel("z (mm)")
    axes[0].set_aspect("equal", adjustable="datalim")
    axes[0].legend(loc="best", fontsize=7, frameon=False)
    axes[1].plot(result.t, result.f, "k-", lw=0.8)
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("force (N)")
    fig.suptitle(title, fontsize=9)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
