"""``hydro study all``: every study into one folder, and one index of them with the thesis-claims tally.

The index reads what the studies wrote (each study's ``claims.json``), so it says exactly what their reports
say: per thesis chapter how many claims are listed, how many hold, how many are known misses (a measured
reason in ``claims_ch*.yaml``: a strict expected failure in the tests), and two counts that should be zero —
a claim that does not hold without a recorded reason (a regression) and a known miss that holds today (its
entry is out of date).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

#: the file name of every study's report and of the index (a run's output, not a document of the repository)
REPORT = "report.md"
#: the studies in the order ``hydro study all`` runs them: folder → what it covers
STUDIES: dict[str, str] = {
    "position": "ch. 4.2: every position-control law on every input (joint 2)",
    "impedance": "ch. 4.3: free-space steps, 150 N regulation, 0.1 Hz tracking, interrupted circle",
    "force": "ch. 5: every modifier × 3 stiffnesses × 3 starts, the thesis's figures and sweeps",
}


def read_claims(out: Path, studies: Sequence[str]) -> list[dict[str, Any]]:
    """Every claim verdict the studies wrote, in study order (a study without ``claims.json`` is refused)."""
    found: list[dict[str, Any]] = []
    for study in studies:
        path = out / study / "claims.json"
        if not path.is_file():
            raise ValueError(f"{path}: missing (the {study} study did not finish)")
        found += json.loads(path.read_text(encoding="utf-8"))["claims"]
    return found


def chapter_tally(claims: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, int]]:
    """{chapter: {listed, hold, known_miss, not_measured, regressions, stale_misses}}."""
    out: dict[str, dict[str, int]] = {}
    for c in claims:
        row = out.setdefault(
            str(c["chapter"]),
            {"listed": 0, "hold": 0, "known_miss": 0, "not_measured": 0, "regressions": 0, "stale_misses": 0},
        )
        row["listed"] += 1
        known = c.get("known_miss") is not None
        row["known_miss"] += known
        if c["holds"] is None:
            row["not_measured"] += 1
        elif c["holds"]:
            row["hold"] += 1
            row["stale_misses"] += known
        else:
            row["regressions"] += not known
    return out


def index_markdown(
    claims: Sequence[Mapping[str, Any]], elapsed: Mapping[str, float], command: str, machine: str
) -> str:
    """Return the index report.md text: the studies run, the claims tally per chapter, the misses."""
    tally = chapter_tally(claims)
    lines = [
        "# hydro studies: chapters 4 and 5 of the thesis on the simulated Unimate",
        "",
        f"Command: `{command}`. {machine}",
        "",
        "| study | covers | report | claims | wall time (s) |",
        "|---|---|---|---|---|",
    ]
    for study, covers in STUDIES.items():
        if study in elapsed:
            n = sum(1 for c in claims if c["study"] == study)
            link = f"[{study}/{REPORT}]({study}/{REPORT})"
            lines.append(f"| {study} | {covers} | {link} | {n} | {elapsed[study]:.0f} |")
    lines += [
        "",
        "## Thesis claims per chapter",
        "",
        "Listed: every result the thesis states for a simulation of the chapter "
        "(`src/hydro/studies/claims_ch*.yaml`); known miss: does not hold on this plant, with the measured "
        "reason (a strict expected failure in the tests). Regressions (does not hold, no reason recorded) "
        "and stale misses (a known miss that holds) should both be 0.",
        "",
        "| chapter | listed | hold | known misses (xfail) | not measured | regressions | stale misses "
        "| hold (%) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for chapter, row in sorted(tally.items()):
        share = 100.0 * row["hold"] / max(row["listed"], 1)
        lines.append(
            f"| {chapter} | {row['listed']} | {row['hold']} | {row['known_miss']} | {row['not_measured']} | "
            f"{row['regressions']} | {row['stale_misses']} | {share:.0f} |"
        )
    misses = [c for c in claims if c["holds"] is False]
    if misses:
        lines += ["", "## Claims that do not hold, and why (as measured)", ""]
        for c in misses:
            reason = c.get("known_miss") or "**no measured reason recorded: a regression**"
            lines.append(f"- **{c['id']}** ({c['source']}; {c['study']}): {c['measured']}. {reason}")
    lines.append("")
    return "\n".join(lines)


def write_index(
    out: Path, elapsed: Mapping[str, float], command: str = "hydro study all", machine: str = ""
) -> dict[str, dict[str, int]]:
    """Write the index report.md and claims.json in ``out``; return the tally.

    claims.json holds every claim and the tally per chapter.
    """
    claims = read_claims(out, [s for s in STUDIES if s in elapsed])
    tally = chapter_tally(claims)
    (out / "claims.json").write_text(
        json.dumps({"tally": tally, "claims": claims}, indent=2, ensure_ascii=False) + "\n", encoding="utf-8"
    )
    (out / REPORT).write_text(index_markdown(claims, elapsed, command, machine), encoding="utf-8")
    return tally
