"""Readings of the direct adaptive law (5.61) and of the rate-varying integral (5.70) against ch. 5's claims.

Run: ``PYTHONPATH=src python scripts/readings_sweep.py [--scheme direct|rv|all] [--json OUT]`` (issue 26
item 1). A reading is a set of modifier parameters (``src/hydro/modifiers/modifiers.yaml``) that selects
how the thesis's text is read, never a gain: the thesis's gains stay as ``claims_ch5.yaml``'s cases give
them. For each reading every case of ``claims_ch5.yaml`` of that scheme is run with the reading's
parameters merged under the case's own, and every ch. 5 claim that reads such a case is decided by its own
check (the other schemes' cases as packaged). Also measured per reading, beyond the claims: the direct
adaptive scheme from 7 cm (samples at 0 N after the first touch, contact losses, peak, x_r lead) and on
140 000 N/m from touching (contact losses). Deterministic; one line per reading and claim on stdout.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from hydro.base.paths import SCENARIOS
from hydro.modifiers.direct_adaptive import P_RATE_STIFFNESS, DirectAdaptive
from hydro.scenario.spec import load_scenario
from hydro.studies import claims as thesis
from hydro.studies import series
from hydro.studies.cases import Case, load_result, run_cases
from hydro.studies.force import thesis_scenario

SCHEMES = {"direct": "direct_adaptive", "rv": "rate_varying_integral"}
#: marks the reading of ẋ positive up (D5): the core refuses a negative rate_stiffness, so this script
#: flips the sign of the law's k_ė after the block is built (:func:`upward_velocity`)
UPWARD = "upward_velocity"
#: name → (scheme, parameters, what it reads)
READINGS: dict[str, tuple[str, dict[str, Any], str]] = {
    "D1": ("direct", {"rate_stiffness": 1.0, "contact_only": False},
           "(5.61) literal: x_dot in m/s in q, k_v and the x_r term; law on from the first tick"),
    "D2": ("direct", {"rate_stiffness": 70000.0, "contact_only": False},
           "gains are (5.58)'s on the force rate: v = k_e x_dot (benchmark k_e) everywhere x_dot stands"),
    "D3": ("direct", {"rate_stiffness": 1.0, "contact_only": True},
           "D1, the law adapting only in contact (f > contact_force)"),
    "D4": ("direct", {"rate_stiffness": 70000.0, "contact_only": True},
           "D2, the law adapting only in contact (f > contact_force)"),
    "D5": ("direct", {"rate_stiffness": 70000.0, "contact_only": True, UPWARD: True},
           "D4 with x_dot read positive up (the thesis's figure axis, 5.5.2 remark): v = -k_e x_dot"),
    "R1": ("rv", {"varying_gain": False, "velocity_scale": 1.0},
           "(5.70) as printed: factor on the whole sum every tick, x_dot in m/s"),
    "R2": ("rv", {"varying_gain": True, "velocity_scale": 1.0},
           "factor on the increment (rate-varying gain), x_dot in m/s"),
    "R3": ("rv", {"varying_gain": True, "velocity_scale": 1000.0},
           "factor on the increment, x_dot in mm/s"),
    "R4": ("rv", {"varying_gain": False, "velocity_scale": 1000.0},
           "factor on the whole sum every tick, x_dot in mm/s"),
}  # fmt: skip


def upward_velocity() -> None:
    """Build every direct adaptive block with v = −k_ė·ẋ (reading D5; the runs fork after this)."""
    original = DirectAdaptive.__init__

    def flipped(self: DirectAdaptive, **kwargs: Any) -> None:
        original(self, **kwargs)
        self.kernel_parameters[P_RATE_STIFFNESS] = -self.rate_stiffness

    DirectAdaptive.__init__ = flipped  # type: ignore[method-assign]


def contact_figures(result: Any) -> dict[str, float]:
    """Samples at 0 N after the first touch, contact losses, peak force [N], largest x_r lead [m]."""
    touched = np.flatnonzero(result.f > series.TOUCH_N + result.sensor_noise)
    zero = int(np.count_nonzero(result.f[touched[0] :] <= series.CONTACT_N)) if touched.size else -1
    return {
        "zero_samples": zero,
        "losses": series.contact_losses(result),
        "peak_n": float(np.max(result.f)),
        "lead_m": float(np.max(result.x_r - result.x)),
    }


def run_reading(name: str, out: Path) -> dict[str, Any]:
    """Run every case and claim of the reading's scheme; return its verdicts and contact figures."""
    scheme, parameters, _ = READINGS[name]
    modifier = SCHEMES[scheme]
    if parameters.get(UPWARD):
        upward_velocity()
        parameters = {k: v for k, v in parameters.items() if k != UPWARD}
    specs = thesis.case_specs("5")
    mine = {k for k, v in specs.items() if v["modifier"] == modifier}
    claims = [c for c in thesis.load_claims("5") if thesis.cases_of(c.check) & mine]
    needed = set().union(*(thesis.cases_of(c.check) for c in claims))
    if modifier == "direct_adaptive":
        needed |= {"direct_gap", "direct_140k"}
    base = load_scenario(SCENARIOS / "benchmark.yaml")
    cases = []
    for case in sorted(needed):
        spec = dict(specs[case])
        if case in mine:
            spec["parameters"] = {**parameters, **spec.get("parameters", {})}
        cases.append(Case(("reading", case), thesis_scenario(base, spec), case, figure="none"))
    run_cases(cases, out, workers=2, figures=False, progress=False)
    measured = thesis.Measurements()
    for case in cases:
        result = load_result(out, case.key)
        if result is None:
            measured.add_error(case.key[1], "no run")
        else:
            measured.add(case.key[1], result)
    verdicts = {c.id: thesis.decide(measured, c.check) for c in claims}
    extra = {}
    if modifier == "direct_adaptive":
        extra = {k: contact_figures(measured.results[k]) for k in ("direct_gap", "direct_140k")}
    return {"verdicts": verdicts, "contact": extra}


def main() -> None:
    """Run the readings asked for and print one line per claim."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scheme", choices=["direct", "rv", "all"], default="all")
    parser.add_argument("--only", nargs="*", help="reading names")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    names = [n for n, (s, _, _) in READINGS.items() if args.scheme in (s, "all")]
    if args.only:
        names = [n for n in names if n in args.only]
    found: dict[str, Any] = {}
    names.sort(key=lambda n: bool(READINGS[n][1].get(UPWARD)))  # the flip stays for the rest of the run
    for name in names:
        with tempfile.TemporaryDirectory() as tmp:
            found[name] = run_reading(name, Path(tmp))
        held = sum(h for h, _ in found[name]["verdicts"].values())
        print(f"## {name}: {READINGS[name][2]} — {held} of {len(found[name]['verdicts'])} claims hold")
        for cid, (holds, text) in found[name]["verdicts"].items():
            print(f"{name} {cid} {'HOLDS' if holds else 'no'}: {text}")
        for case, figures in found[name]["contact"].items():
            print(f"{name} {case} {figures}")
    if args.json:
        args.json.write_text(json.dumps(found, indent=1, default=str) + "\n", encoding="utf-8")


if __name__ == "__main__":
    main()
