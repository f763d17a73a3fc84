"""Figures of the ch. 4 study in the style of thesis Figs 4.5–4.48: set-point and response, error, voltage."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.ticker import NullFormatter

from hydro.control.gains import valve_range
from hydro.control.setpoints import Benchmark
from hydro.loops.runner import RunResult
from hydro.studies.position_metrics import METRICS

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


#: half-height of the error panel (deg): the 0.2° tracking target fits with room; a large step's transient
#: (up to the step's size) is clipped and its extent written in the panel, as it would hide the tracking error
ERROR_VIEW_DEG = 0.3


def run_figure(result: RunResult, bench: Benchmark, law: str, name: str, joint: int, path: Path) -> Path:
    """Three stacked panels over time: θ_d and θ (deg), e_θ (deg), u (V), as thesis Figs 4.5–4.48."""
    q0 = result.q_d[0, joint] - bench.q_d[0]
    t = result.t
    q_d = np.degrees(result.q_d[:, joint] - q0)
    q = np.degrees(result.q[:, joint] - q0)
    e = q_d - q
    fig, axes = plt.subplots(3, 1, figsize=(7.0, 7.5), sharex=True)
    # a fixed layout: constrained_layout costs seconds per figure on a busy core
    fig.subplots_adjust(left=0.11, right=0.98, top=0.95, bottom=0.07, hspace=0.08)
    axes[0].plot(t, q_d, "k--", lw=1.0, label="set-point θ_d")
    axes[0].plot(t, q, "k-", lw=0.9, label="response θ (encoder)")
    axes[0].set_ylabel("joint 2 angle θ (deg)")
    axes[0].legend(loc="best", fontsize=8, frameon=False)
    for i, (a, b) in enumerate(bench.tracking):
        label = "tracking window (max/RMS error)" if i == 0 else None
        axes[1].axvspan(a, b, color="0.92", lw=0, label=label)
    for i, (a, b) in enumerate(bench.regulation):
        label = "regulation window (steady state: its end)" if i == 0 else None
        axes[1].axvspan(a, b, color="#dde8f4", lw=0, label=label)
    axes[1].plot(t, e, "k-", lw=0.8)
    peak = float(np.max(np.abs(e))) if e.size else 0.0
    limit = ERROR_VIEW_DEG if peak > ERROR_VIEW_DEG else max(1.15 * peak, 0.06)
    axes[1].set_ylim(-limit, limit)
    if peak > ERROR_VIEW_DEG:
        axes[1].text(
            0.01, 0.03, f"clipped at ±{ERROR_VIEW_DEG}°; |e_θ| peaks at {peak:.2f}°",
            transform=axes[1].transAxes, fontsize=7, color="0.3",
        )  # fmt: skip
    for level, color, text in ((0.2, "r", "±0.2° tracking target"), (0.05, "b", "±0.05° regulation target")):
        if level < limit:  # drawn only where it falls inside the panel
            axes[1].axhline(level, color=color, lw=0.6, ls=":", label=text)
            axes[1].axhline(-level, color=color, lw=0.6, ls=":")
    axes[1].set_ylabel("error e_θ = θ_d − θ (deg)")
    axes[1].legend(loc="upper right", fontsize=7, frameon=True, framealpha=0.85, edgecolor="none", ncol=2)
    axes[2].plot(t, result.u[:, joint], "k-", lw=0.7)
    u_max = valve_range()
    for sign in (1.0, -1.0):
        label = f"±{u_max:g} V saturation" if sign > 0 else None
        axes[2].axhline(sign * u_max, color="0.5", lw=0.6, ls="--", label=label)
    axes[2].legend(loc="upper right", fontsize=7, frameon=False)
    axes[2].set_ylabel("control voltage u (V)")
    axes[2].set_ylim(-(u_max + 0.4), u_max + 0.4)
    axes[2].set_xlabel("time t (s)")
    axes[2].set_xlim(t[0], t[-1])
    fig.suptitle(
        f"{name.replace('_', ' ')} input, {TITLES.get(law, law)} controller (simulation, joint 2)",
        fontsize=10,
    )
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


#: thesis targets drawn in the summary (the other metrics have none)
TARGETS = {"steady_state_error_deg": 0.05, "max_tracking_error_deg": 0.2}
#: floor of the log-scaled panels (deg); a metric of exactly 0 is marked "0" there instead of a bar
FLOOR_DEG = 1e-3


def summary_figure(metrics: dict[str, dict[str, dict[str, float | None]]], path: Path) -> Path:
    """One panel per metric: bars per law, grouped by input (log scale for the angle metrics)."""
    laws = list(metrics)
    inputs = list(next(iter(metrics.values()))) if metrics else []
    fig, axes = plt.subplots(3, 2, figsize=(11.0, 10.5))
    fig.subplots_adjust(left=0.07, right=0.99, top=0.93, bottom=0.14, hspace=0.6, wspace=0.2)
    width = 0.8 / max(1, len(inputs))
    x = np.arange(len(laws))
    shades = ["0.1", "0.4", "0.65", "0.85"]
    for ax, metric in zip(axes.flat, METRICS, strict=True):
        log = metric.endswith("_deg")
        for i, name in enumerate(inputs):
            values = [metrics[law][name].get(metric) for law in laws]
            pos = x + (i - (len(inputs) - 1) / 2) * width
            heights = [math.nan if v is None or (log and v <= 0.0) else v for v in values]
            ax.bar(pos, heights, width, label=name, color=shades[i % len(shades)], edgecolor="k", lw=0.4)
            for xi, v in zip(pos, values, strict=True):
                if v is not None and log and v <= 0.0:
                    ax.text(xi, FLOOR_DEG * 1.15, "0", ha="center", va="bottom", fontsize=6)
                elif v is None:
                    ax.text(xi, FLOOR_DEG * 1.15 if log else 0.0, "–", ha="center", va="bottom", fontsize=6)
        ax.set_title(metric, fontsize=9)
        ax.set_xticks(x, laws, rotation=35, ha="right", fontsize=7)
        ax.set_ylabel("s" if metric.endswith("_s") else "deg", fontsize=8)
        if log:
            ax.set_yscale("log")
            ax.set_ylim(bottom=FLOOR_DEG)
            ax.yaxis.set_minor_formatter(NullFormatter())
        if metric in TARGETS:
            ax.axhline(TARGETS[metric], color="r", lw=0.7, ls=":", label="NPI target (thesis)")
            ax.set_ylim(top=max(ax.get_ylim()[1], 1.5 * TARGETS[metric]))
        ax.set_xlim(-0.6, len(laws) - 0.4)
    handles, labels = axes.flat[1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8, frameon=False)
    fig.suptitle(
        "ch. 4 position-control study, joint 2 (simulation); "
        "log panels: '0' marks an exact zero, '–' no window for that metric",
        fontsize=10,
    )
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
