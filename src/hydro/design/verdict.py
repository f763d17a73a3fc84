"""Stability verdict of one force-regulation run, from the physics of the arm and the plate.

One verdict per run, the first that applies in this order (each with its threshold and why):

``infeasible``
    The case cannot start: the plant refuses the start (e.g. 3 cm into 10⁶ N/m is 30 kN, more than the
    shoulder actuator can hold with the supply pressure) or the scenario is invalid. The reason is kept.
``diverged``
    A signal became non-finite, or the force-axis reference x_r ended more than ``RUNAWAY_M`` = 1 m from the
    tool. 1 m is more than the arm can move along the force axis at all (boom stroke 0.76 m; the shoulder's
    ±34° at 1.28 m sweeps ±0.72 m), so a reference that far away is the modifier's state running off, not a
    position the arm is trying to reach.
``lost contact``
    After the first contact (f above 1 N + 5a, a the sensor-noise amplitude), f fell back to the contact
    threshold of :mod:`hydro.scenario.metrics` (1 N + a) or below at any later sample: the tool left the
    plate: a bounce, or a limit cycle whose trough opens the contact (with noise, the true force fell from
    above 1 N + 4a to at most 1 N + 2a, which noise alone cannot do). Force control has no authority in
    free flight and the next impact is uncontrolled; the tuner treats this as a hard constraint.
``saturated``
    Over more than half of the final window (the metrics' last 10 % of the run, ≥ 0.5 s) a joint set-point
    is clamped at a joint limit or unreachable (status bits of the joint set-point block), or a valve command
    sits at the ±u_max limit (0.1 % of u_max tolerance), or the force sensor reads its full range on any
    sample: the task asks for more than the arm, its valves or its sensor can give.
``no contact``
    The tool never touched the plate.
``hunting``
    A limit cycle larger than the arm can avoid: the hunting amplitude (half peak-to-peak of f over the
    final window, less the sensor-noise amplitude) exceeds the hunting band
    ``max(2 % of f_r, k_e·δ)``. δ is one joint-2 encoder count seen at the tool along the force axis,
    |∂x/∂θ2|·Δθ2 at the start pose (0.028° × ≈ 1.29 m ≈ 0.63 mm): the NPI positioner sees the arm only
    through the encoder, so it cannot hold the tool closer than one count, and stick-slip makes it hunt
    across it; on a plate of stiffness k_e that is k_e·δ newtons (44 N on 70 000 N/m, 630 N on 10⁶ N/m).
    Hunting within one count is the resolution limit the thesis expects on stiff plates (5.7.3), not a
    defect of the scheme.
``offset``
    Steady (within the hunting band) and in contact, but the mean force over the final window misses f_r by
    more than 2 % of f_r (the steady-state target of the thesis study): plain PBIC's (4.15) error by design,
    or a scheme too slow to get there within the run.
``regulated``
    In contact throughout after first contact, mean force within 2 % of f_r, hunting within the band.

Derived values that go with the verdict (all in the batch table): ``count_force_n`` = k_e·δ,
``hunting_band_n``, ``peak_after_setpoint_n`` (largest f after f first reached f_r),
``settling_time_band_s`` (time from the set-point change after which
|f − f_r| stays within the hunting band plus the noise amplitude to the end; None if it leaves the band in
the final window), ``lost_contact_at_s``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hydro.design.scenario_api import (
    CONTACT_THRESHOLD_N,
    SETTLING_BAND,
    Scenario,
    ScenarioResult,
    final_window,
    start_joints,
)
from hydro.impedance.joint_setpoint import JOINT_LIMIT, UNREACHABLE
from hydro.plant.kinematics import jacobian
from hydro.plant.params import load_params

VERDICTS: tuple[str, ...] = (
    "regulated",
    "offset",
    "hunting",
    "no contact",
    "saturated",
    "lost contact",
    "diverged",
    "infeasible",
)
#: Distance of the reference from the tool beyond which the run is called diverged [m] (see the docstring).
RUNAWAY_M = 1.0
#: Contact counts as made, for the loss test, once f exceeded 1 N + 5·a (a: sensor-noise amplitude): a later
#: f ≤ 1 N + a then means the true force fell from above 1 N + 4a to at most 1 N + 2a, which noise alone
#: cannot fake.
FIRM_NOISE_FACTOR = 5.0
#: Share of the final window at a limit that makes a run saturated.
SATURATED_FRACTION = 0.5
#: Joint set-point status bits that mean "clamped" (the reference was out of reach or past a joint limit).
CLAMPED_BITS = UNREACHABLE | JOINT_LIMIT


def count_at_tool(scenario: Scenario) -> float:
    """One joint-2 encoder count seen at the tool along the force axis at the start pose [m]."""
    params = load_params(scenario.plant.params)
    q0 = start_joints(scenario, params.a2)
    column = jacobian(np.ascontiguousarray(q0), params.a2)[:, 1]
    return abs(float(column[2])) * float(params.encoder_resolution[1])


def settling_time_band(t: np.ndarray, f: np.ndarray, f_r: float, band: float, start: float) -> float | None:
    """Return the time from ``start`` after which |f − f_r| ≤ ``band`` to the end.

    None if it leaves it in the final window (not settled).
    """
    outside = np.nonzero(np.abs(f - f_r) > band)[0]
    if outside.size == 0:
        return 0.0
    last = int(outside[-1])
    if final_window(t)[last]:
        return None
    return max(0.0, float(t[last + 1] - t[0]) - start)


def peak_after_setpoint(f: np.ndarray, f_r: float) -> float | None:
    """Return the largest force after f first reached f_r (None if it never did).

    Reached from below, or from above for a start pressed past it. The force a start into the plate begins
    with is the plate's, not the controller's.
    """
    crossed = np.nonzero(f <= f_r)[0] if f[0] > f_r else np.nonzero(f >= f_r)[0]
    return float(np.max(f[crossed[0] :])) if crossed.size else None


def judge(scenario: Scenario, result: ScenarioResult, metrics: dict[str, Any]) -> dict[str, Any]:
    """Verdict, its reason and the derived values of one run (see the module docstring)."""
    params = load_params(scenario.plant.params)
    t, f = np.asarray(result.t), np.asarray(result.f)
    f_r = float(result.f_r[-1])
    noise = float(result.sensor_noise)
    delta = count_at_tool(scenario)
    count_force = scenario.plate.k_e * delta
    band = max(SETTLING_BAND * abs(f_r), count_force)
    window = final_window(t)
    threshold = CONTACT_THRESHOLD_N + noise
    contact = np.nonzero(f > threshold)[0]
    firm = np.nonzero(f > CONTACT_THRESHOLD_N + FIRM_NOISE_FACTOR * noise)[0]
    lost_at = None
    if firm.size:
        after = np.nonzero(f[firm[0] :] <= threshold)[0]
        if after.size:
            lost_at = float(t[firm[0] + after[0]] - t[0])
    derived: dict[str, Any] = {
        "count_at_tool_m": delta,
        "count_force_n": count_force,
        "hunting_band_n": band,
        "settling_time_band_s": settling_time_band(t, f, f_r, band + noise, float(result.settle_from)),
        "lost_contact_at_s": lost_at,
        "peak_after_setpoint_n": peak_after_setpoint(f, f_r),
    }

    def verdict(name: str, reason: str) -> dict[str, Any]:
        return {"verdict": name, "reason": reason, **derived}

    signals = (f, np.asarray(result.x), np.asarray(result.x_r))
    if not all(np.all(np.isfinite(s)) for s in signals):
        return verdict("diverged", "a signal became non-finite")
    gap = float(np.max(np.abs(result.x_r[window] - result.x[window])))
    if gap > RUNAWAY_M:
        return verdict("diverged", f"the reference ended {gap:.2f} m from the tool (> {RUNAWAY_M} m)")
    if lost_at is not None:
        return verdict(
            "lost contact",
            f"f fell to {threshold:.0f} N or below at t = {lost_at:.3f} s after "
            f"first contact at {t[firm[0]] - t[0]:.3f} s",
        )
    clamped = float(np.mean((np.asarray(result.status)[window] & CLAMPED_BITS) != 0))
    at_limit = np.abs(np.asarray(result.u)[window]) >= 0.999 * params.u_max
    valve = float(np.max(np.mean(at_limit, axis=0)))
    if clamped > SATURATED_FRACTION:
        return verdict(
            "saturated", f"joint set-points clamped at a joint limit over {clamped:.0%} of the final window"
        )
    if valve > SATURATED_FRACTION:
        return verdict("saturated", f"a valve at ±{params.u_max:g} V over {valve:.0%} of the final window")
    if float(np.max(f[window])) >= 0.999 * params.sensor_range:
        return verdict("saturated", f"the force sensor at its {params.sensor_range:.0f} N range")
    if not contact.size:
        return verdict("no contact", "the tool never touched the plate")
    hunting = float(metrics["hunting_amplitude_n"]) - noise
    if hunting > band:
        return verdict(
            "hunting",
            f"±{hunting:.0f} N limit cycle, beyond the band ±{band:.0f} N "
            f"(one count = {count_force:.0f} N here)",
        )
    error = float(metrics["steady_state_error_n"])
    if not abs(error) <= SETTLING_BAND * abs(f_r):
        return verdict(
            "offset",
            f"mean force {f_r - error:.1f} N misses {f_r:.0f} N by {error:+.1f} N (> {SETTLING_BAND:.0%})",
        )
    return verdict(
        "regulated",
        f"mean force {f_r - error:.1f} N, hunting ±{max(hunting, 0.0):.0f} N within ±{band:.0f} N",
    )


def is_stable(verdict: str) -> bool:
    """The stable region of a map: regulated runs."""
    return verdict == "regulated"


def finite_or_none(value: Any) -> Any:
    """Return ``value``, or None for a float that is not finite."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
