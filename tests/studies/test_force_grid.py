"""Issue-5 target on the real closed loop: every modifier except ``none`` on 7 000 / 70 000 / 140 000 N/m
from the three starts at f_r = 1000 N (thesis ch. 5 gains, 20 s; 30 s for the off-line identification).

Each case is pinned to what the study measures (``hydro study force``, report.md states why) on the plant
of commit c47a208f (damped oil-column modes), with the controllers on t_k = k·T; a plant retune moves cases
between the classes (integral-70000-touching sits at the edge: overshoot 44.8 N, settling 17.8 s):

- ``regulates``: |mean error| < 2 % of f_r and hunting < 2 % of f_r;
- ``hunts``: |mean error| < 2 % but a stick-slip limit cycle larger than the ±20 N band (stiff plates: one
  joint-2 encoder count is ≈ 0.63 mm at the tool, 44 N on 70 000 and 88 N on 140 000 N/m — the thesis
  expects hunting there);
- ``misses``: |mean error| ≥ 2 % (identification from 7 cm away never touches; direct adaptive on the soft
  and the stiff plate).

Issue 15 moved the direct adaptive cases (its velocity gains now reach the law, acting on v = k_ė·ẋ with the
benchmark's k_ė = 70 000 N/m): on 70 000 N/m it now regulates from touching and from 3 cm in; on 7 000 N/m,
where v is ten times the true force rate, it overshoots by ≈ 1.1–2.1 kN and ends 35–56 N short in 20 s.

Issue 26 read (5.61) as adapting in contact only and (5.70)'s factor as a rate-varying gain on the increment
(docs/assumptions.md, "Reading the direct adaptive law (5.61) and the rate-varying integral (5.70)"): direct
adaptive now regulates from all three starts on 70 000 N/m (from 7 cm too) and bounces on 140 000 N/m
(±0.9–1.0 kN); the rate-varying integral no longer leaks: it regulates on 7 000 N/m and hunts by one or two
encoder counts on the stiff plates, from every start.
"""

from __future__ import annotations

import pytest

from hydro.base.paths import SCENARIOS
from hydro.loops.build import run_scenario
from hydro.scenario.spec import load_scenario
from hydro.studies.force import passes, steady, variant

R, H, X = "regulates", "hunts", "misses"
STARTS = ("touching", "gap_7cm", "penetrated_3cm")
#: modifier → {stiffness: (touching, gap_7cm, penetrated_3cm)}
EXPECTED: dict[str, dict[float, tuple[str, str, str]]] = {
    "known_environment": {7_000: (R, R, R), 70_000: (R, R, R), 140_000: (H, H, H)},
    "offline_identification": {7_000: (R, X, R), 70_000: (R, X, R), 140_000: (H, X, H)},
    "indirect_adaptive": {7_000: (R, R, R), 70_000: (H, H, H), 140_000: (H, H, H)},
    "direct_adaptive": {7_000: (X, X, X), 70_000: (R, R, R), 140_000: (X, X, X)},
    "integral": {7_000: (R, R, R), 70_000: (R, R, H), 140_000: (H, H, H)},
    "rate_varying_integral": {7_000: (R, R, R), 70_000: (H, H, H), 140_000: (H, H, H)},
}
CASES = [
    (modifier, k_e, start, outcomes[i])
    for modifier, table in EXPECTED.items()
    for k_e, outcomes in table.items()
    for i, start in enumerate(STARTS)
]


@pytest.mark.slow
@pytest.mark.parametrize(("modifier", "k_e", "start", "expected"), CASES,
                         ids=[f"{m}-{k:.0f}-{s}" for m, k, s, _ in CASES])  # fmt: skip
def test_modifier_regulates_or_fails_as_documented(
    modifier: str, k_e: float, start: str, expected: str
) -> None:
    base = load_scenario(SCENARIOS / "benchmark.yaml")
    result = run_scenario(variant(base, modifier, float(k_e), start))
    metrics = {**result.metrics(), "f_r_n": 1000.0, "sensor_noise_n": 0.0}
    outcome = R if passes(metrics) and steady(metrics) else H if passes(metrics) else X
    assert outcome == expected, metrics
    if modifier == "offline_identification" and start == "gap_7cm":
        assert metrics["ke_hat_n_per_m"] is None  # the probe never reached the plate
