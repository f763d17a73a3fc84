"""Joint-2 friction and valve-deadband candidates against ch. 4's stick-slip claims and the NPI targets.

Run: ``PYTHONPATH=src python scripts/friction_sweep.py [--json OUT]`` (issue 15 item 3). For each candidate
(overrides of ``src/hydro/plant/unimate.yaml``, written to a temporary parameter file) it measures exactly
what ``tests/studies/test_position_targets.py`` measures: the P-loop probe at k_p = 950 V/rad, the NPI's
steady-state and tracking errors, and every ch. 4 position claim decided by its own check from
``claims_ch4.yaml`` (same runs, cuts and metrics). Then, for Fig. 4.35, the breakaway law's command with
joint 2 held (stiction far above the stall torque): when it crosses 0.9 V and reaches the 3 V rail; and
the breakaway time alone for static friction up to the stall torque and for valve deadbands up to the 3 V
rail. Deterministic (seed 0); one line per candidate on stdout.
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import yaml

from hydro.control.gains import LAWS, load_gains
from hydro.control.setpoints import benchmark, shortened
from hydro.plant.params import DEFAULT_PATH
from hydro.studies import claims as thesis
from hydro.studies.position import (
    BREAKAWAY_LAW,
    JOINT,
    breakaway_time_s,
    claim_measurements,
    cosine_bench,
    default_plant_setup,
    extra_claim_metrics,
    joint_metrics,
    p_loop_oscillation_deg,
    ranking_claims,
    run_one,
    setpoint_rms_deg,
)

DT = 0.002
UNTIL = {"large_step_ramp": 11.0, "small_step_ramp": 11.0, "large_sine": 13.0, "small_sine": 6.0}
J2 = "joints.joint_2."
#: name -> overrides (dotted key -> value, SI as in unimate.yaml); the packaged values are static 200 N·m,
#: Coulomb 100 N·m, Stribeck 0.005 rad/s, overlap 2.268e-4 m (0.9 V of command)
CANDIDATES: dict[str, dict[str, float]] = {
    "packaged": {},
    "s500_c250": {J2 + "static_friction": 500.0, J2 + "coulomb_friction": 250.0},
    "s1000_c500": {J2 + "static_friction": 1000.0, J2 + "coulomb_friction": 500.0},
    "s200_c40": {J2 + "coulomb_friction": 40.0},
    "s600_c100": {J2 + "static_friction": 600.0, J2 + "coulomb_friction": 100.0},
    "s1000_c200": {J2 + "static_friction": 1000.0, J2 + "coulomb_friction": 200.0},
    "vs_0.001": {J2 + "stribeck_velocity": 0.001},
    "vs_0.02": {J2 + "stribeck_velocity": 0.02},
    "overlap_1.1V": {"valve.overlap": 2.772e-4},
    "overlap_1.5V": {"valve.overlap": 3.78e-4},
    "s1000_c200_overlap_1.1V": {
        J2 + "static_friction": 1000.0,
        J2 + "coulomb_friction": 200.0,
        "valve.overlap": 2.772e-4,
    },
    "s2000_c400": {J2 + "static_friction": 2000.0, J2 + "coulomb_friction": 400.0},
    "s2000_c1000": {J2 + "static_friction": 2000.0, J2 + "coulomb_friction": 1000.0},
    "s2100_c210": {J2 + "static_friction": 2100.0, J2 + "coulomb_friction": 210.0},
    "s2200_c220": {J2 + "static_friction": 2200.0, J2 + "coulomb_friction": 220.0},
    "s2300_c230": {J2 + "static_friction": 2300.0, J2 + "coulomb_friction": 230.0},
    "s2500_c250": {J2 + "static_friction": 2500.0, J2 + "coulomb_friction": 250.0},
    "s3000_c300": {J2 + "static_friction": 3000.0, J2 + "coulomb_friction": 300.0},
    "s3000_c1500": {J2 + "static_friction": 3000.0, J2 + "coulomb_friction": 1500.0},
    "s4000_c400": {J2 + "static_friction": 4000.0, J2 + "coulomb_friction": 400.0},
    # the rest of the exploration: near the first hunting sets, Coulomb ratios, Stribeck, viscous, deadband
    **{
        f"s{f:.0f}_c{c:.0f}": {J2 + "static_friction": f, J2 + "coulomb_friction": c}
        for f, c in (
            (300.0, 150.0),
            (400.0, 200.0),
            (500.0, 100.0),
            (2000.0, 200.0),
            (2200.0, 110.0),
            (2200.0, 440.0),
            (2500.0, 500.0),
            (2500.0, 1250.0),
            (2800.0, 700.0),
            (3500.0, 350.0),
        )
    },
    "s500_c250_viscous_1750": {
        J2 + "static_friction": 500.0,
        J2 + "coulomb_friction": 250.0,
        J2 + "viscous_friction": 1750.0,
    },
    "s1000_c200_vs_0.02": {
        J2 + "static_friction": 1000.0,
        J2 + "coulomb_friction": 200.0,
        J2 + "stribeck_velocity": 0.02,
    },
    "s2200_c220_vs_0.002": {
        J2 + "static_friction": 2200.0,
        J2 + "coulomb_friction": 220.0,
        J2 + "stribeck_velocity": 0.002,
    },
    "s3000_c300_vs_0.02": {
        J2 + "static_friction": 3000.0,
        J2 + "coulomb_friction": 300.0,
        J2 + "stribeck_velocity": 0.02,
    },
    **{
        f"s{f:.0f}_c{c:.0f}_overlap_1.1V": {
            J2 + "static_friction": f,
            J2 + "coulomb_friction": c,
            "valve.overlap": 2.772e-4,
        }
        for f, c in ((1500.0, 300.0), (2000.0, 200.0), (2500.0, 250.0))
    },
}
#: joint 2 held: stiction far above the ≈ 6 kN·m stall torque (7 MPa × A_a × r)
HELD = {J2 + "static_friction": 1.0e6}
#: Fig. 4.35's breakaway time alone, up to the stall torque and up to a deadband just inside the 3 V rail
#: (overlap = k_sp × volts, k_sp = 2.52e-4 m/V)
BREAKAWAY_ONLY: dict[str, dict[str, float]] = {
    **{f"static_{f:.0f}": {J2 + "static_friction": f} for f in (1000.0, 3000.0, 5000.0, 6300.0, 6400.0)},
    **{f"overlap_{v}V": {"valve.overlap": 2.52e-4 * v} for v in (1.5, 2.0, 2.5, 2.9)},
}


def parameter_file(directory: Path, name: str, overrides: dict[str, float]) -> Path:
    tree = yaml.safe_load(DEFAULT_PATH.read_text())
    for key, value in overrides.items():
        node = tree
        *parents, leaf = key.split(".")
        for part in parents:
            node = node[part]
        node[leaf]["value"] = value
    path = directory / f"{name}.yaml"
    path.write_text(yaml.safe_dump(tree, allow_unicode=True))
    return path


def measure(path: Path) -> dict[str, object]:
    setup = default_plant_setup(params_path=path)
    gains = load_gains("simulation")
    metrics: dict[str, dict[str, dict[str, float | None]]] = {law: {} for law in LAWS}
    sine_rms, benches = {}, {}
    for name, until in UNTIL.items():
        bench = shortened(benchmark(name, DT), until)
        benches[name] = bench
        if name.endswith("sine"):
            sine_rms[name] = setpoint_rms_deg(bench)
        for law in LAWS:
            metrics[law][name] = joint_metrics(run_one(setup, law, bench, gains, DT), bench)
    measured = claim_measurements(
        {**metrics, **extra_claim_metrics(setup, benches, DT)}, ranking_claims(metrics, sine_rms)
    )
    decided = {c.id: thesis.decide(measured, c.check)[0] for c in thesis.load_claims("4", "position")}
    return {
        "p_loop_p2p_deg": p_loop_oscillation_deg(setup, gains.k_p, DT),
        "npi_steady_state_deg": max(
            float(metrics["npi"][n]["steady_state_error_deg"] or math.inf)
            for n in ("large_step_ramp", "small_step_ramp")
        ),
        "npi_max_tracking_deg": max(
            float(metrics["npi"][n]["max_tracking_error_deg"] or math.inf) for n in UNTIL
        ),
        "hunting_small_step_deg": {
            law: metrics[law]["small_step_ramp"]["hunting_amplitude_deg"] for law in LAWS
        },
        "rms_small_sine_deg": {law: metrics[law]["small_sine"]["rms_tracking_error_deg"] for law in LAWS},
        "breakaway_s": measured.metrics["fig_4_35:cosine"]["breakaway_s"],
        "claims": decided,
    }


def held_command_times(path: Path) -> dict[str, float | None]:
    """Fig. 4.35's run with joint 2 held: first times the breakaway law's command reaches 0.9 V and 3 V."""
    setup = default_plant_setup(params_path=path)
    bench = cosine_bench(DT)
    u = run_one(setup, BREAKAWAY_LAW, bench, load_gains("simulation"), DT).u[:, JOINT]
    out: dict[str, float | None] = {}
    for level in (0.9, 3.0):
        reached = u >= level - 1e-9
        out[f"u_{level}V_s"] = float(bench.t[np.argmax(reached)]) if reached.any() else None
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", type=Path, help="also write every figure to this file")
    args = parser.parse_args()
    results: dict[str, object] = {}
    with tempfile.TemporaryDirectory() as tmp:
        directory = Path(tmp)
        held = held_command_times(parameter_file(directory, "held", HELD))
        print(
            f"Fig. 4.35 with joint 2 held: u reaches 0.9 V at {held['u_0.9V_s']} s, "
            f"3 V at {held['u_3.0V_s']} s"
        )
        results["held"] = held
        for name, overrides in BREAKAWAY_ONLY.items():
            t_b = breakaway_time_s(
                default_plant_setup(params_path=parameter_file(directory, name, overrides)), DT
            )
            results[name] = {"overrides": overrides, "breakaway_s": t_b}
            print(f"{name:24s} Fig. 4.35 breakaway {t_b} s", flush=True)
        for name, overrides in CANDIDATES.items():
            r = measure(parameter_file(directory, name, overrides))
            results[name] = {"overrides": overrides, **r}
            claims = r["claims"]
            assert isinstance(claims, dict)
            hunt = r["hunting_small_step_deg"]
            assert isinstance(hunt, dict)
            fails = [k.removeprefix("c4.") for k, holds in claims.items() if not holds]
            print(
                f"{name:24s} claims {len(claims) - len(fails)}/{len(claims)}"
                f"  P-loop p2p {r['p_loop_p2p_deg']:.3f}°  NPI ss {r['npi_steady_state_deg']:.3f}°"
                f"  NPI track {r['npi_max_tracking_deg']:.3f}°  breakaway {r['breakaway_s']} s"
                f"  hunting aw {hunt['pi_antiwindup']:.3f}° fixed-α {hunt['modified_rate_varying']:.3f}°"
                f" α(θ̇_d) {hunt['modified_rate_varying_alpha']:.3f}° npi {hunt['npi']:.3f}°"
                f"  not holding: {', '.join(fails)}",
                flush=True,
            )
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
