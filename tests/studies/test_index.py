"""``hydro study all``'s index: the claims tally per chapter from what the studies wrote."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hydro.studies import claims as thesis
from hydro.studies.index import REPORT, chapter_tally, write_index


def _claim(id_: str, chapter: str, study: str, miss: str | None = None) -> thesis.Claim:
    return thesis.Claim(id_, chapter, study, "Fig. x", "words", "metric",
                        {"kind": "below", "case": "a", "metric": "m", "limit": 1.0}, miss)  # fmt: skip


def _write(out: Path, study: str, verdicts: list[thesis.Verdict]) -> None:
    (out / study).mkdir(parents=True)
    thesis.write_claims_json(verdicts, out / study / "claims.json")


def test_the_index_counts_holds_known_misses_regressions_and_stale_misses(tmp_path: Path) -> None:
    _write(tmp_path, "position", [
        thesis.Verdict(_claim("p1", "4", "position"), True, "0.1"),
        thesis.Verdict(_claim("p2", "4", "position", "measured at abc: too small"), False, "0.5"),
    ])  # fmt: skip
    _write(tmp_path, "impedance", [thesis.Verdict(_claim("i1", "4", "impedance"), None, "not measured")])
    _write(tmp_path, "force", [
        thesis.Verdict(_claim("f1", "5", "force"), False, "2.0"),  # a regression: no reason recorded
        thesis.Verdict(_claim("f2", "5", "force", "measured at abc: misses"), True, "0.2"),  # stale
        thesis.Verdict(_claim("f3", "5", "force"), True, "0.3"),
    ])  # fmt: skip
    tally = write_index(tmp_path, {"position": 1.0, "impedance": 2.0, "force": 3.0}, "cmd", "machine")
    assert tally["4"] == {"listed": 3, "hold": 1, "known_miss": 1, "not_measured": 1, "regressions": 0,
                          "stale_misses": 0}  # fmt: skip
    assert tally["5"] == {"listed": 3, "hold": 2, "known_miss": 1, "not_measured": 0, "regressions": 1,
                          "stale_misses": 1}  # fmt: skip
    merged = json.loads((tmp_path / "claims.json").read_text(encoding="utf-8"))
    assert [c["id"] for c in merged["claims"]] == ["p1", "p2", "i1", "f1", "f2", "f3"]
    report = (tmp_path / REPORT).read_text(encoding="utf-8")
    assert "| 4 | 3 | 1 | 1 | 1 | 0 | 0 | 33 |" in report
    assert "| 5 | 3 | 2 | 1 | 0 | 1 | 1 | 67 |" in report
    assert "**f1**" in report and "a regression" in report
    assert "measured at abc: too small" in report
    assert f"[force/{REPORT}](force/{REPORT})" in report


def test_the_index_refuses_a_study_that_wrote_no_claims(tmp_path: Path) -> None:
    _write(tmp_path, "position", [thesis.Verdict(_claim("p1", "4", "position"), True, "0.1")])
    with pytest.raises(ValueError, match=r"impedance.*did not finish"):
        write_index(tmp_path, {"position": 1.0, "impedance": 1.0})


def test_a_claim_whose_case_was_not_run_is_not_measured_not_failed() -> None:
    claim = _claim("x", "5", "force")
    (verdict,) = thesis.judge([claim], thesis.Measurements())
    assert verdict.holds is None and "not measured" in verdict.measured
    assert thesis.tally([verdict])["5"] == {"holds": 0, "does_not_hold": 0, "not_measured": 1, "total": 1}
    assert chapter_tally([verdict.as_json()])["5"]["not_measured"] == 1
