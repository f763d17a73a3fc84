"""Figures of the design tools, as real matplotlib PNGs (Agg).

Heat maps of a robustness map (one panel per start: stiffness × set-point), the "which scheme for which
job" chart of every scheme's stable region, and force traces of tuned against thesis gains.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Rectangle

from hydro.design.grid import MapResult
from hydro.design.verdict import VERDICTS, is_stable

VERDICT_COLOURS: dict[str, str] = {
    "regulated": "#2ca02c",
    "offset": "#f2d13a",
    "hunting": "#ff9f1c",
    "no contact": "#c7c7c7",
    "saturated": "#9467bd",
    "lost contact": "#d62728",
    "diverged": "#222222",
    "infeasible": "#ffffff",
}
SCHEME_COLOURS: dict[str, str] = {
    "none": "#7f7f7f",
    "known_environment": "#17becf",
    "offline_identification": "#8c564b",
    "indirect_adaptive": "#1f77b4",
    "direct_adaptive": "#d62728",
    "integral": "#2ca02c",
    "rate_varying_integral": "#9467bd",
}


def _edges(values: Sequence[float]) -> np.ndarray:
    """Cell edges of a log-spaced axis: geometric midpoints, extended by half a step at both ends."""
    v = np.log10(np.asarray(values, dtype=float))
    if v.size == 1:
        return np.asarray(10.0 ** np.array([v[0] - 0.5, v[0] + 0.5]))
    mid = 0.5 * (v[1:] + v[:-1])
    return np.asarray(10.0 ** np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]]))


def _row_of(force: Sequence[float], f_r: float) -> float | None:
    """Position of set-point ``f_r`` on the categorical set-point axis (interpolated), None outside it."""
    values = list(force)
    if f_r in values:
        return float(values.index(f_r))
    if len(values) < 2 or not values[0] <= f_r <= values[-1]:
        return None
    return float(np.interp(f_r, values, np.arange(len(values))))


#: Heat maps: file stem → (title, colour-bar label, value of a cell row or None).
def _pct(name: str, absolute: bool = False) -> Callable[[dict[str, Any]], float | None]:
    def value(row: dict[str, Any]) -> float | None:
        v = row.get("metrics", {}).get(name)
        if v is None or not row.get("f_r"):
            return None
        v = abs(v) if absolute else v
        return 100.0 * float(v) / float(row["f_r"])

    return value


def _settling(row: dict[str, Any]) -> float | None:
    v = row.get("settling_time_band_s")
    return None if v is None else float(v)


def _hunting_counts(row: dict[str, Any]) -> float | None:
    v = row.get("metrics", {}).get("hunting_amplitude_n")
    count = row.get("count_force_n")
    if v is None or not count:
        return None
    return max(0.0, float(v) - float(row.get("sensor_noise_n") or 0.0)) / float(count)


HEATMAPS: dict[str, tuple[str, str, Callable[[dict[str, Any]], float | None]]] = {
    "steady_state_error": ("|steady-state error|", "% of f_r", _pct("steady_state_error_n", absolute=True)),
    "overshoot": ("overshoot", "% of f_r", _pct("overshoot_n")),
    "settling_time": ("settling time into ±max(2 % f_r, one count)", "s (blank: not settled)", _settling),
    "hunting": (
        "hunting amplitude (half peak-to-peak, final window)",
        "encoder counts at the tool",
        _hunting_counts,
    ),
}


def _panels(result: MapResult, title: str) -> tuple[Any, list[Any]]:
    spec = result.spec
    n = len(spec.starts)
    fig, axes = plt.subplots(
        1, n, figsize=(4.6 * n + 1.2, 0.55 * len(spec.force) + 2.4), squeeze=False, constrained_layout=True
    )
    fig.suptitle(title, fontsize=10)
    return fig, list(axes[0])


def _mark_thesis(ax: Any, result: MapResult, start: str, annotate: bool = True) -> None:
    for point in result.thesis:
        if point["start"] != start:
            continue
        y = _row_of(result.spec.force, point["f_r"])
        if y is None:
            continue
        marker = "o" if point["kind"] == "simulation" else "s"
        ax.plot(
            point["k_e"],
            y,
            marker=marker,
            ms=9,
            mfc=VERDICT_COLOURS[point["verdict"]],
            mec="k",
            mew=1.4,
            ls="none",
            zorder=5,
        )
        if annotate:
            ax.annotate(
                point["figure"].replace("Fig. ", "").replace("Figs ", ""),
                (point["k_e"], y),
                xytext=(4, 6),
                textcoords="offset points",
                fontsize=6,
                zorder=6,
            )


def _axes_style(ax: Any, result: MapResult, start: str) -> None:
    spec = result.spec
    ax.set_xscale("log")
    ax.set_yticks(range(len(spec.force)))
    ax.set_yticklabels([f"{f:g} N" for f in spec.force])
    ax.set_xlabel("plate stiffness k_e (N/m)")
    ax.set_title(start.replace("_", " "), fontsize=9)


def _thesis_handles() -> list[Any]:
    return [
        Line2D([], [], marker="o", ls="none", mfc="w", mec="k", label="thesis simulation"),
        Line2D(
            [], [], marker="s", ls="none", mfc="w", mec="k", label="thesis experiment\n(run touching, ±10 N)"
        ),
    ]


def verdict_figure(result: MapResult, path: Path) -> Path:
    """Draw the verdict of every cell of a map, the thesis's tested points marked, to ``path``; return it."""
    spec = result.spec
    fig, axes = _panels(
        result,
        f"{spec.modifier}: verdict per cell (markers: the thesis's tested points, "
        "filled with their own verdict)",
    )
    cmap = ListedColormap([VERDICT_COLOURS[v] for v in VERDICTS])
    norm = BoundaryNorm(np.arange(len(VERDICTS) + 1) - 0.5, cmap.N)
    x_edges = _edges(spec.stiffness)
    y_edges = np.arange(len(spec.force) + 1) - 0.5
    for ax, start in zip(axes, spec.starts, strict=True):
        grid = np.array(
            [
                [VERDICTS.index(result.cell(k, f, start)["verdict"]) for k in spec.stiffness]
                for f in spec.force
            ]
        )
        ax.pcolormesh(x_edges, y_edges, grid, cmap=cmap, norm=norm, edgecolors="0.85", linewidth=0.4)
        _axes_style(ax, result, start)
        _mark_thesis(ax, result, start)
    handles = [Patch(facecolor=VERDICT_COLOURS[v], edgecolor="0.5", label=v) for v in VERDICTS]
    fig.legend(handles=handles + _thesis_handles(), loc="outside right center", fontsize=7, frameon=False)
    return _save(fig, path)


def heatmap_figure(result: MapResult, stem: str, path: Path) -> Path:
    """Draw the heat map ``stem`` (one of :data:`HEATMAPS`) of a map to ``path``; return it."""
    title, unit, value = HEATMAPS[stem]
    spec = result.spec
    fig, axes = _panels(result, f"{spec.modifier}: {title}")
    x_edges = _edges(spec.stiffness)
    y_edges = np.arange(len(spec.force) + 1) - 0.5
    grids = {
        start: np.array(
            [
                [_nan(value({**result.cell(k, f, start), "f_r": f})) for k in spec.stiffness]
                for f in spec.force
            ]
        )
        for start in spec.starts
    }
    finite = np.concatenate([g[np.isfinite(g)] for g in grids.values()] + [np.zeros(1)])
    vmax = float(np.percentile(finite, 95)) if finite.size > 1 else 1.0
    vmax = vmax if vmax > 0 else 1.0
    mesh = None
    for ax, start in zip(axes, spec.starts, strict=True):
        grid = grids[start]
        ax.set_facecolor("#f4f4f4")
        mesh = ax.pcolormesh(
            x_edges,
            y_edges,
            np.ma.masked_invalid(grid),
            cmap="viridis",
            vmin=0.0,
            vmax=vmax,
            edgecolors="0.85",
            linewidth=0.4,
        )
        centres = np.sqrt(x_edges[1:] * x_edges[:-1])
        for i in range(len(spec.force)):
            for j, x in enumerate(centres):
                v = grid[i, j]
                text = "—" if not math.isfinite(v) else (f"{v:.0f}" if abs(v) >= 10 else f"{v:.1f}")
                colour = "k" if not math.isfinite(v) or v > 0.6 * vmax else "w"
                # inside its cell: left out of the layout, which measured every one of them
                ax.text(x, i, text, ha="center", va="center", fontsize=5.5, color=colour, in_layout=False)
        _axes_style(ax, result, start)
        _mark_thesis(ax, result, start, annotate=False)
    if mesh is not None:
        fig.colorbar(mesh, ax=axes, label=unit, shrink=0.9, extend="max")
    fig.legend(handles=_thesis_handles(), loc="outside lower center", ncol=2, fontsize=7, frameon=False)
    return _save(fig, path)


def _nan(value: float | None) -> float:
    return float("nan") if value is None else float(value)


#: A figure to draw: (figure function, its arguments).
FigureJob = tuple[Callable[..., Path], tuple[Any, ...]]


def map_figure_jobs(result: MapResult, folder: Path) -> dict[str, FigureJob]:
    """Return the figures of a map as jobs, name → (figure function, its arguments).

    Each can be drawn in any process (:func:`hydro.design.phases.timed_call`).
    """
    jobs: dict[str, FigureJob] = {"verdict": (verdict_figure, (result, folder / "verdict.png"))}
    for stem in HEATMAPS:
        jobs[stem] = (heatmap_figure, (result, stem, folder / f"{stem}.png"))
    return jobs


def map_figures(result: MapResult, folder: Path) -> dict[str, Path]:
    """The verdict map and the heat maps of ``result`` in ``folder``, drawn here."""
    return {name: function(*args) for name, (function, args) in map_figure_jobs(result, folder).items()}


def compare_figure(
    results: Sequence[MapResult], path: Path, labels: Sequence[str] | None = None, title: str | None = None
) -> Path:
    """Draw every scheme's regulated cells on one figure.

    One panel per start; per scheme a band of set-point rows over the stiffness axis, filled where
    regulated, hatched where it hunts in contact.
    """
    names = list(labels) if labels is not None else [r.spec.modifier for r in results]
    starts = results[0].spec.starts
    forces = results[0].spec.force
    stiffness = results[0].spec.stiffness
    edges = _edges(stiffness)
    n = len(starts)
    fig, axes = plt.subplots(
        1,
        n,
        figsize=(4.4 * n + 1.5, 0.32 * len(results) * len(forces) + 2.0),
        squeeze=False,
        sharey=True,
        constrained_layout=True,
    )
    fig.suptitle(
        title
        or "Which scheme for which job: regulated cells (filled) and hunting within contact (hatched), "
        "thesis gains",
        fontsize=10,
    )
    tick_labels, ticks = [], []
    for ax, start in zip(axes[0], starts, strict=True):
        for s, result in enumerate(results):
            colour = SCHEME_COLOURS.get(names[s], f"C{s}")
            for i, f_r in enumerate(forces):
                y = s * (len(forces) + 1) + i
                for j, k_e in enumerate(stiffness):
                    verdict = result.cell(k_e, f_r, start)["verdict"]
                    width = edges[j + 1] - edges[j]
                    if is_stable(verdict):
                        ax.add_patch(Rectangle((edges[j], y - 0.45), width, 0.9, facecolor=colour, lw=0))
                    elif verdict == "hunting":
                        ax.add_patch(
                            Rectangle(
                                (edges[j], y - 0.45),
                                width,
                                0.9,
                                facecolor="none",
                                edgecolor=colour,
                                hatch="////",
                                lw=0.0,
                            )
                        )
                if ax is axes[0][0]:
                    ticks.append(y)
                    tick_labels.append(f"{names[s]}  {f_r:g} N" if i == len(forces) // 2 else f"{f_r:g} N")
        ax.set_xscale("log")
        ax.set_xlim(edges[0], edges[-1])
        ax.set_ylim(-1, len(results) * (len(forces) + 1) - 1)
        ax.invert_yaxis()
        ax.set_xlabel("plate stiffness k_e (N/m)")
        ax.set_title(start.replace("_", " "), fontsize=9)
        ax.grid(axis="x", which="major", color="0.85", lw=0.5)
    axes[0][0].set_yticks(ticks)
    axes[0][0].set_yticklabels(tick_labels, fontsize=7)
    return _save(fig, path)


def traces_figure(traces: Sequence[tuple[str, Sequence[tuple[str, Any]]]], path: Path) -> Path:
    """Force against time: one panel per case, one line per gain set (label, ScenarioResult)."""
    n = len(traces)
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.2 * cols, 2.8 * rows), squeeze=False, constrained_layout=True
    )
    for ax, (title, runs) in zip(axes.flat, traces, strict=False):
        for (label, run), style in zip(runs, ("-", "-"), strict=False):
            ax.plot(run.t, run.f, style, lw=0.8, label=label)
        ax.plot(runs[0][1].t, runs[0][1].f_r, "k--", lw=0.8, label="set-point")
        ax.set_title(title, fontsize=8)
        ax.set_xlabel("t (s)")
        ax.set_ylabel("force (N)")
        ax.legend(fontsize=6, frameon=False)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    return _save(fig, path)


def _save(fig: Any, path: Path) -> Path:
    """Save ``fig`` as a PNG.

    Every figure here is laid out by constrained layout, which already keeps titles, labels and outside
    legends in the figure: ``bbox_inches="tight"`` only trimmed a few pixels of margin at the price of
    laying out the whole figure once more.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return path
