"""``report.md`` of the ch. 4 study: metric definitions, the results table, the ranking checks."""

from __future__ import annotations

import math
from typing import Any

from hydro.control.gains import GAINS_FILE
from hydro.control.setpoints import Benchmark
from hydro.studies import position_metrics as metric_module
from hydro.studies.position_metrics import METRICS

COLUMNS = (*METRICS, "control_jumps_per_s")


def _cell(value: float | None) -> str:
    if value is None or not math.isfinite(value):
        return "—"
    return f"{value:.3f}"


def _gain_units() -> str:
    """The header of gains.yaml: in which units the thesis's gains are read, and why."""
    lines = []
    for line in GAINS_FILE.read_text(encoding="utf-8").splitlines():
        if not line.startswith("#"):
            break
        lines.append(line[2:] if line.startswith("# ") else line[1:])
    return "\n".join(lines)


def _definitions() -> str:
    doc = metric_module.__doc__ or ""
    lines = [line for line in doc.splitlines() if line.startswith(("* ``", "  "))]
    return "\n".join(line.replace("* ``", "- ``") for line in lines)


#: where each ranking claim that fails on our plant is pinned as a strict expected failure
XFAIL_TESTS = "tests/studies/test_position_targets.py"


def _npi_targets(
    metrics: dict[str, dict[str, dict[str, float | None]]],
) -> list[tuple[str, float | None, float]]:
    """(description, value, limit) of the issue's NPI targets on joint 2."""
    npi = metrics.get("npi", {})
    rows: list[tuple[str, float | None, float]] = []
    for name in ("large_step_ramp", "small_step_ramp"):
        if name in npi:
            rows.append(
                (
                    f"steady-state error after the steps, `{name}`",
                    npi[name].get("steady_state_error_deg"),
                    0.05,
                )
            )
    for name in npi:
        value = npi[name].get("max_tracking_error_deg")
        if value is not None:
            rows.append((f"max tracking error, `{name}`", value, 0.2))
    return rows


def _verdict(metrics: dict[str, dict[str, dict[str, float | None]]], claims: list[Any]) -> list[str]:
    rows = _npi_targets(metrics)
    met = [value is not None and value <= limit for _, value, limit in rows]
    lines = []
    if rows:
        missed = [text for (text, _, _), ok in zip(rows, met, strict=True) if not ok]
        tail = " — NOT met: " + ", ".join(missed) + "." if missed else "."
        lines.append(f"NPI targets on joint 2: {sum(met)} of {len(rows)} met{tail}")
    failed = [c for c in claims if not c.holds]
    lines.append(
        f"Ranking of ch. 4: {len(claims) - len(failed)} of {len(claims)} claims hold on this plant."
        + (" Where it does not:" if failed else "")
    )
    lines.append("")
    for claim in failed:
        lines.append(f"- **does not hold** — {claim.text}: {claim.evidence}")
    if failed:
        lines += [
            "",
            "Each of these is pinned as a strict expected failure (with the measured reason) in "
            f"`{XFAIL_TESTS}`, so a plant or controller change that makes it hold fails the tests until "
            "the mark is removed.",
        ]
    return lines


def report_markdown(
    metrics: dict[str, dict[str, dict[str, float | None]]],
    claims: list[Any],
    benches: dict[str, Benchmark],
    simulated_s: float,
    elapsed_s: float,
    extra: str = "",
) -> str:
    """The report text."""
    out = ["# Joint position control, thesis ch. 4.2 — simulation study (joint 2)", ""]
    out.append(
        f"Every law on every benchmark input: {simulated_s:.0f} s simulated in {elapsed_s:.1f} s wall clock "
        f"({simulated_s / max(elapsed_s, 1e-9):.0f}× real time, figures and files included). "
        "Control period T = 2 ms; gains: the thesis's simulation set (`src/hydro/control/gains.yaml`, units "
        "and reasons in its header). Joints 1 and 3 hold their start positions under the NPI law with the "
        "`waist` and `extension` gain sets (not the thesis's: it tested joint 2 alone; tuning in gains.yaml)."
    )
    out += ["", "## Verdict", ""]
    out += _verdict(metrics, claims)
    out += ["", "## Inputs", ""]
    for name, b in benches.items():
        tracking = ", ".join(f"{a:.2f}–{c:.2f} s" for a, c in b.tracking) or "none"
        regulation = ", ".join(f"{a:.2f}–{c:.2f} s" for a, c in b.regulation)
        out.append(
            f"- `{name}`: {b.duration:.1f} s; tracking windows {tracking}; regulation windows {regulation}."
        )
    out += [
        "",
        "Amplitudes and durations: `src/hydro/control/benchmarks.yaml` (what the thesis omits is marked "
        "'assumed' there with the reason).",
        "",
        "## Metric definitions",
        "",
        "All on joint 2, the response being the encoder reading (what the thesis's figures plot), "
        "relative to the start angle.",
        "",
        _definitions(),
        "",
    ]
    for name in next(iter(metrics.values()), {}):
        out += [f"## Results: `{name}`", ""]
        out.append("| law | " + " | ".join(COLUMNS) + " |")
        out.append("|---|" + "---|" * len(COLUMNS))
        for law, by in metrics.items():
            row = by.get(name, {})
            out.append(f"| `{law}` | " + " | ".join(_cell(row.get(m)) for m in COLUMNS) + " |")
        out.append("")
    out += ["## Units of the thesis's gains", "", "From the header of `src/hydro/control/gains.yaml`:", "",
            "```", _gain_units(), "```", ""]  # fmt: skip
    out += ["## The qualitative ranking of ch. 4", ""]
    for claim in claims:
        out.append(
            f"- {'**holds**' if claim.holds else '**does not hold**'} — {claim.text}: {claim.evidence}"
        )
    out += ["", "## Thesis targets for the NPI (simulation, joint 2)", ""]
    for text, value, limit in _npi_targets(metrics):
        ok = value is not None and value <= limit
        out.append(f"- {text}: {_cell(value)}° (target ≤ {limit}°: {'met' if ok else 'NOT met'})")
    if extra:
        out += ["", extra]
    return "\n".join(out) + "\n"
