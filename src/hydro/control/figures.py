"""Figures of the ch. 4 study in the style of thesis Figs 4.5–4.48: set-point and response, error, voltage."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hydro.control.metrics import METRICS
from hydro.control.setpoints import Benchmark
from hydro.scenario.runner import RunResult

TITLES = {
    "p": "proportional",
    "pi": "PI",
    "pi_antiwindup": "anti-wind-up integral",
    "rate_varying": "rate-varying integral (Morse)",
    "modified_rate_varying": "modified rate-varying integral",
    "modified_rate_varying_alpha": "modified rate-varying integral, α(θ̇_d)",
    "deadband_comp": "modified rate-varying + deadband compensation",
    "deadband_hysteresis": "modified rate-varying + deadband comp. with hysteresis",
    "npi": "NPI",
}


def run_figure(result: RunResult, bench: Benchmark, law: str, name: str, joint: int, path: Path) -> Path:
    """Three stacked panels over time: θ_d and θ (deg), e_θ (deg), u (V)."""
    q0 = result.q_d[0, joint] - bench.q_d[0]
    t = result.t
    q_d = np.degrees(result.q_d[:, joint] - q0)
    q = np.degrees(result.q[:, joint] - q0)
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.5), sharex=True, constrained_layout=True)
    axes[0].plot(t, q_d, "k--", lw=1.0, label="set-point θ_d")
    axes[0].plot(t, q, "k-", lw=0.9, label="response θ (encoder)")
    axes[0].set_ylabel("joint 2 angle (deg)")
    axes[0].legend(loc="best", fontsize=8, frameon=False)
    axes[1].plot(t, q_d - q, "k-", lw=0.8)
    axes[1].axhline(0.05, color="0.6", lw=0.6, ls=":")
    axes[1].axhline(-0.05, color="0.6", lw=0.6, ls=":")
    axes[1].set_ylabel("error e_θ (deg)")
    axes[2].plot(t, result.u[:, joint], "k-", lw=0.7)
    axes[2].set_ylabel("control u (V)")
    axes[2].set_ylim(-3.3, 3.3)
    axes[2].set_xlabel("time (s)")
    for a, b in bench.tracking:
        axes[1].axvspan(a, b, color="0.92", lw=0)
    fig.suptitle(
        f"{name.replace('_', ' ')} input, {TITLES.get(law, law)} controller (simulation)", fontsize=10
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def summary_figure(metrics: dict[str, dict[str, dict[str, float | None]]], path: Path) -> Path:
    """One panel per metric: bars per law, grouped by input (log scale for the angle metrics)."""
    laws = list(metrics)
    inputs = list(next(iter(metrics.values()))) if metrics else []
    fig, axes = plt.subplots(3, 2, figsize=(11.0, 10.0), constrained_layout=True)
    width = 0.8 / max(1, len(inputs))
    x = np.arange(len(laws))
    shades = ["0.1", "0.4", "0.65", "0.85"]
    for ax, metric in zip(axes.flat, METRICS, strict=True):
        for i, name in enumerate(inputs):
            values = [metrics[law][name].get(metric) for law in laws]
            heights = [math.nan if v is None else max(v, 1e-4) for v in values]
            ax.bar(
                x + (i - (len(inputs) - 1) / 2) * width,
                heights,
                width,
                label=name,
                color=shades[i % len(shades)],
                edgecolor="k",
                lw=0.4,
            )
        ax.set_title(metric, fontsize=9)
        ax.set_xticks(x, laws, rotation=35, ha="right", fontsize=7)
        if metric.endswith("_deg"):
            ax.set_yscale("log")
            ax.axhline(0.2 if "tracking" in metric else 0.05, color="r", lw=0.6, ls=":")
    axes.flat[0].legend(fontsize=7, frameon=False)
    fig.suptitle(
        "ch. 4 position-control study, joint 2 (simulation); dotted: thesis targets; zeros drawn at 1e-4",
        fontsize=10,
    )
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
