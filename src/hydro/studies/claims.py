"""The thesis's stated results as data, measured: ``claims_ch4.yaml`` and ``claims_ch5.yaml`` beside it.

Each claim carries where the thesis states it (section, figure, equation), the thesis's words, and the check
that decides it (``check``). The check is measured on the study's runs and gives a measured value and a
verdict; a claim that does not hold keeps its entry, and ``measured_miss`` (the measured reason, with the
commit it was measured at) makes its test a strict expected failure. A claim is never redefined until it
passes: the thesis's words decide what is measured, the tolerance comes from the thesis, the encoder or the
study's 2 % target (each check says which).

Chapter 5's claims are measured on cases of the force study (``cases:`` of ``claims_ch5.yaml``: variants of
``scenarios/benchmark.yaml``); chapter 4's on the position study's ranking checks
(:func:`hydro.studies.position.ranking_claims`, matched by ``ranking``) and on the impedance study's metrics.

Check kinds (``check.kind``), all on the time series of the named cases:

- ``below`` / ``above``: ``metric`` of ``case`` (``abs: true``: its magnitude) against ``limit`` (or
  ``limit_fraction`` of f_r);
- ``within``: |metric − ``value``| ≤ ``tolerance`` (or ``rel_tolerance``·|value|);
- ``is``: a boolean metric equals ``value``;
- ``compare``: metric(``case``) ``op`` (``>`` or ``<``) ``factor``·metric(``other``) (+ ``margin_fraction``
  of f_r); a rise time that never came counts as infinitely late;
- ``close``: |metric(``case``) − metric(``other``)| ≤ ``limit`` (or ``limit_fraction`` of f_r): "no
  significant effect" on one metric (a transient's overshoot, a steady state's error);
- ``insensitive``: RMS of f(``case``) − f(``reference``) over the run ≤ ``limit_fraction``·f_r, for every
  case of ``cases``;
- ``differ``: max |f(``case``) − f(``reference``)| ≥ ``min_fraction``·f_r;
- ``sensitive``: some case of ``cases`` has an RMS force difference from ``reference`` above
  ``limit_fraction``·f_r;
- ``more_sensitive``: the largest RMS force difference of ``cases`` from ``reference`` exceeds that of
  ``than``;
- ``ranking``: a check of the position study's ranking (:func:`hydro.studies.position.ranking_claims`)
  whose text starts with ``text``;
- ``all``: every check of ``checks`` holds.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from hydro.base import checks as rules
from hydro.scenario.result import ScenarioResult
from hydro.studies.cases import fmt
from hydro.studies.series import run_metrics

HERE = Path(__file__).resolve().parent
CHAPTER_FILES: dict[str, Path] = {"4": HERE / "claims_ch4.yaml", "5": HERE / "claims_ch5.yaml"}


@dataclass(frozen=True)
class Claim:
    """One stated result of the thesis and how it is decided."""

    id: str
    chapter: str
    study: str  #: "position", "impedance" or "force"
    source: str  #: thesis section / figure / equation
    thesis: str  #: the thesis's words
    metric: str  #: what decides it, in words
    check: Mapping[str, Any]
    measured_miss: str | None = None  #: measured reason it does not hold (strict xfail), with the commit


@dataclass(frozen=True)
class Verdict:
    """A claim's verdict: whether it holds (None: not measured) and what was measured."""

    claim: Claim
    holds: bool | None  #: None: a case it reads was not run (a study run on a subset of its cases)
    measured: str

    def as_json(self) -> dict[str, Any]:
        """Return the verdict with its claim as a ``claims.json`` entry."""
        c = self.claim
        return {
            "id": c.id,
            "chapter": c.chapter,
            "study": c.study,
            "source": c.source,
            "thesis": c.thesis,
            "metric": c.metric,
            "measured": self.measured,
            "holds": self.holds,
            "known_miss": c.measured_miss,
        }


@cache
def _chapter_file(chapter: str) -> dict[str, Any]:
    path = CHAPTER_FILES[chapter]
    loaded = rules.mapping(str(path), yaml.safe_load(path.read_text(encoding="utf-8")))
    return dict(loaded)


def load_claims(chapter: str, study: str | None = None) -> list[Claim]:
    """The claims of thesis chapter ``chapter`` ("4" or "5"), optionally of one study only."""
    data = _chapter_file(chapter)
    found = []
    for entry in data["claims"]:
        claim = Claim(
            id=str(entry["id"]),
            chapter=chapter,
            study=str(entry["study"]),
            source=str(entry["source"]),
            thesis=str(entry["thesis"]),
            metric=str(entry["metric"]),
            check=dict(entry["check"]),
            measured_miss=entry.get("measured_miss"),
        )
        if study is None or claim.study == study:
            found.append(claim)
    ids = [c.id for c in found]
    if len(set(ids)) != len(ids):
        raise ValueError(f"claims_ch{chapter}.yaml: duplicate claim ids")
    return found


def case_specs(chapter: str = "5") -> dict[str, dict[str, Any]]:
    """The named force-study cases the chapter's claims are measured on (``cases:`` of its file)."""
    return {str(k): dict(v) for k, v in _chapter_file(chapter).get("cases", {}).items()}


def figure_cases(chapter: str = "5") -> dict[str, list[str]]:
    """Thesis figure number → the cases drawn on it (the first is the figure's own run)."""
    return {str(k): [str(c) for c in v] for k, v in _chapter_file(chapter).get("figures", {}).items()}


def cases_of(check: Mapping[str, Any]) -> set[str]:
    """Every case a check reads."""
    found: set[str] = set()
    for key in ("case", "other", "reference"):
        if key in check:
            found.add(str(check[key]))
    for key in ("cases", "than"):
        found.update(str(c) for c in check.get(key, ()))
    for sub in check.get("checks", ()):
        found |= cases_of(sub)
    return found


# --- deciding a check ----------------------------------------------------------------------------------


@dataclass
class Measurements:
    """What the checks read: per case its metrics and (for the trace comparisons) its run."""

    metrics: dict[str, Mapping[str, Any]] = field(default_factory=dict)
    results: dict[str, ScenarioResult] = field(default_factory=dict)
    ranking: dict[str, tuple[bool, str]] = field(default_factory=dict)  #: ch. 4 ranking text → verdict

    def add(self, name: str, result: ScenarioResult) -> None:
        """Add the run of case ``name`` and its metrics."""
        self.results[name] = result
        self.metrics[name] = run_metrics(result)

    def add_error(self, name: str, error: str) -> None:
        """Record that case ``name`` failed with ``error``."""
        self.metrics[name] = {"error": error}


def _value(m: Measurements, case: str, metric: str) -> Any:
    metrics = m.metrics.get(case)
    if metrics is None:
        raise KeyError(f"case {case!r} was not measured")
    if "error" in metrics:
        raise ValueError(f"case {case} could not run: {metrics['error']}")
    return metrics.get(metric)


def _number(value: Any, late: bool) -> float:
    """A metric as a number; None (never reached) is +inf for times when ``late``."""
    if value is None:
        return math.inf if late else math.nan
    return float(value)


def _f_r(m: Measurements, case: str) -> float:
    return float(_value(m, case, "f_r_n"))


def _rms_difference(m: Measurements, case: str, reference: str) -> float:
    a, b = m.results[case], m.results[reference]
    n = min(a.f.size, b.f.size)
    return float(np.sqrt(np.mean((a.f[:n] - b.f[:n]) ** 2)))


def _check_below_above(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    case, metric = str(c["case"]), str(c["metric"])
    raw = _value(m, case, metric)
    value = _number(raw, late=metric.endswith("_s"))
    if c.get("abs"):
        value = abs(value)
    limit = float(c["limit"]) if "limit" in c else float(c["limit_fraction"]) * _f_r(m, case)
    holds = value < limit if c["kind"] == "below" else value > limit
    sign = "<" if c["kind"] == "below" else ">"
    return holds, f"{case}: {metric} = {fmt(raw)} (needs {sign} {limit:.4g})"


def _check_within(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    case, metric = str(c["case"]), str(c["metric"])
    raw = _value(m, case, metric)
    expected = float(c["value"])
    tol = float(c["tolerance"]) if "tolerance" in c else float(c["rel_tolerance"]) * abs(expected)
    holds = raw is not None and abs(float(raw) - expected) <= tol
    return holds, f"{case}: {metric} = {fmt(raw)} (thesis {expected:.6g} ± {tol:.3g})"


def _check_is(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    case, metric = str(c["case"]), str(c["metric"])
    raw = _value(m, case, metric)
    extra = ""
    if metric == "loses_contact":
        extra = f", {_value(m, case, 'contact_losses')} losses, peak {fmt(_value(m, case, 'peak_force_n'))} N"
    return raw == c["value"], f"{case}: {metric} = {fmt(raw)}{extra} (needs {fmt(c['value'])})"


def _check_compare(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    case, other, metric = str(c["case"]), str(c["other"]), str(c["metric"])
    late = metric.endswith("_s")
    a_raw, b_raw = _value(m, case, metric), _value(m, other, metric)
    a, b = _number(a_raw, late), _number(b_raw, late)
    factor = float(c.get("factor", 1.0))
    if "margin" in c:
        margin = float(c["margin"])
    else:
        margin = float(c["margin_fraction"]) * _f_r(m, case) if "margin_fraction" in c else 0.0
    if c["op"] == ">":
        holds = a > factor * b + margin
    elif c["op"] == "<":
        holds = a < factor * b - margin
    else:
        raise ValueError(f"compare op must be > or <, got {c['op']!r}")
    sign = "+" if c["op"] == ">" else "−"
    rhs = (f"{factor:g} × " if factor != 1.0 else "") + other + (f" {sign} {margin:.4g}" if margin else "")
    return holds, f"{metric}: {case} {fmt(a_raw)}, {other} {fmt(b_raw)} (needs {case} {c['op']} {rhs})"


def _check_close(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    case, other, metric = str(c["case"]), str(c["other"]), str(c["metric"])
    a_raw, b_raw = _value(m, case, metric), _value(m, other, metric)
    a, b = _number(a_raw, late=False), _number(b_raw, late=False)
    limit = float(c["limit"]) if "limit" in c else float(c["limit_fraction"]) * _f_r(m, case)
    holds = abs(a - b) <= limit
    return holds, f"{metric}: {case} {fmt(a_raw)}, {other} {fmt(b_raw)} (needs |difference| ≤ {limit:.4g})"


def _check_insensitive(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    reference = str(c["reference"])
    limit = float(c["limit_fraction"]) * _f_r(m, reference)
    parts, holds = [], True
    for case in c["cases"]:
        for name in (str(case), reference):
            _value(m, name, "f_r_n")
        rms = _rms_difference(m, str(case), reference)
        holds &= rms <= limit
        parts.append(f"{case} {rms:.1f} N")
    return holds, f"RMS force difference from {reference}: {', '.join(parts)} (needs ≤ {limit:.4g} N)"


def _check_differ(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    case, reference = str(c["case"]), str(c["reference"])
    _value(m, case, "f_r_n"), _value(m, reference, "f_r_n")
    a, b = m.results[case], m.results[reference]
    n = min(a.f.size, b.f.size)
    diff = float(np.max(np.abs(a.f[:n] - b.f[:n])))
    limit = float(c["min_fraction"]) * _f_r(m, case)
    return diff >= limit, f"max |f({case}) − f({reference})| = {diff:.4g} N (needs ≥ {limit:.4g} N)"


def _check_sensitive(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    reference = str(c["reference"])
    limit = float(c["limit_fraction"]) * _f_r(m, reference)
    rms = {}
    for case in c["cases"]:
        _value(m, str(case), "f_r_n")
        rms[str(case)] = _rms_difference(m, str(case), reference)
    worst = max(rms, key=lambda k: rms[k])
    return rms[worst] > limit, (f"largest RMS force difference from {reference}: {worst} {rms[worst]:.1f} N "
                                f"of {len(rms)} cases (needs > {limit:.4g} N)")  # fmt: skip


def _check_more_sensitive(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    reference = str(c["reference"])
    for name in [*c["cases"], *c["than"], reference]:
        _value(m, str(name), "f_r_n")
    mine = {str(k): _rms_difference(m, str(k), reference) for k in c["cases"]}
    theirs = {str(k): _rms_difference(m, str(k), reference) for k in c["than"]}
    text = ", ".join(f"{k} {v:.1f} N" for k, v in {**mine, **theirs}.items())
    return max(mine.values()) > max(theirs.values()), f"RMS force difference from {reference}: {text}"


def _check_ranking(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    """A check of :func:`hydro.studies.position.ranking_claims`, by the start of its text."""
    found = [(text, v) for text, v in m.ranking.items() if text.startswith(str(c["text"]))]
    if not found:
        raise KeyError(f"ranking check {c['text']!r} was not made (its laws or inputs were not run)")
    if len(found) != 1:
        raise ValueError(f"ranking check {c['text']!r} matched {len(found)} of the study's checks")
    holds, evidence = found[0][1]
    return holds, evidence


def _check_all(m: Measurements, c: Mapping[str, Any]) -> tuple[bool, str]:
    outcomes = [decide(m, sub) for sub in c["checks"]]
    return all(h for h, _ in outcomes), "; ".join(text for _, text in outcomes)


CHECKS: dict[str, Callable[[Measurements, Mapping[str, Any]], tuple[bool, str]]] = {
    "below": _check_below_above,
    "above": _check_below_above,
    "within": _check_within,
    "is": _check_is,
    "compare": _check_compare,
    "close": _check_close,
    "insensitive": _check_insensitive,
    "differ": _check_differ,
    "more_sensitive": _check_more_sensitive,
    "sensitive": _check_sensitive,
    "ranking": _check_ranking,
    "all": _check_all,
}


def decide(m: Measurements, check: Mapping[str, Any]) -> tuple[bool, str]:
    """(holds, measured value in words) of one check; a case that could not run fails it, saying so."""
    kind = str(check["kind"])
    if kind not in CHECKS:
        raise ValueError(f"unknown check kind {kind!r}; known: {sorted(CHECKS)}")
    try:
        return CHECKS[kind](m, check)
    except ValueError as error:
        return False, str(error)


def judge(claims: Iterable[Claim], m: Measurements) -> list[Verdict]:
    """A verdict per claim; a claim reading a case that was not run is "not measured" (holds None)."""
    verdicts = []
    for c in claims:
        try:
            verdicts.append(Verdict(c, *decide(m, c.check)))
        except KeyError as missing:
            verdicts.append(Verdict(c, None, f"not measured: {missing.args[0]}"))
    return verdicts


# --- outputs --------------------------------------------------------------------------------------------


def tally(verdicts: Iterable[Verdict]) -> dict[str, dict[str, int]]:
    """{chapter: {"holds": n, "does_not_hold": n, "not_measured": n, "total": n}}."""
    out: dict[str, dict[str, int]] = {}
    for v in verdicts:
        row = out.setdefault(v.claim.chapter, {"holds": 0, "does_not_hold": 0, "not_measured": 0, "total": 0})
        row["not_measured" if v.holds is None else "holds" if v.holds else "does_not_hold"] += 1
        row["total"] += 1
    return out


def write_claims_json(verdicts: list[Verdict], path: Path) -> Path:
    """Write ``verdicts`` and their tally to ``path`` as JSON; return the path."""
    data = {"tally": tally(verdicts), "claims": [v.as_json() for v in verdicts]}
    path.write_text(json.dumps(data, indent=2, ensure_ascii=False) + "\n", encoding="utf-8")
    return path


_HOLDS = {True: "yes", False: "**no**", None: "not measured"}


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def claims_section(verdicts: list[Verdict], title: str = "Thesis claims") -> list[str]:
    """A markdown section: the tally, then one row per claim."""
    lines = [f"## {title}", ""]
    for chapter, row in sorted(tally(verdicts).items()):
        share = 100.0 * row["holds"] / max(row["total"], 1)
        unmeasured = f", {row['not_measured']} not measured in this run" if row["not_measured"] else ""
        lines.append(f"Chapter {chapter}: {row['holds']} of {row['total']} hold ({share:.0f} %){unmeasured}.")
    lines += [
        "",
        "Each claim in the thesis's words, the metric that decides it, the value measured here "
        "(`claims.json`; the claims are data in `src/hydro/studies/claims_ch*.yaml`).",
        "",
        "| id | thesis | claim | metric | measured | holds |",
        "|---|---|---|---|---|---|",
    ]
    for v in verdicts:
        c = v.claim
        lines.append(
            f"| {c.id} | {_cell(c.source)} | {_cell(c.thesis)} | {_cell(c.metric)} | {_cell(v.measured)} | "
            f"{_HOLDS[v.holds]} |"
        )
    misses = [v for v in verdicts if v.holds is False]
    if misses:
        lines += ["", "Claims that do not hold, and why (as measured):", ""]
        for v in misses:
            reason = v.claim.measured_miss or "(no measured reason recorded yet)"
            lines.append(f"- **{v.claim.id}** ({v.claim.source}): {_cell(reason)}")
    lines.append("")
    return lines
