"""What ``hydro tune`` minimises: the search space, the objective and its hard constraints.

Also what a tuning run is and returns (:class:`TuneSpec`, :class:`TuneResult`). The search itself is
:mod:`hydro.design.tune`; :mod:`hydro.design.report` reads these to write the tuning report.

Search space: the gains of the scheme that carry ``tune`` bounds in ``modifiers.yaml`` (log or linear, each
with its reason). Not searched, on purpose: initial estimates and initial conditions (``x_e_hat_0``,
``k_e_hat_0``, ``g_0``) — they describe where the arm and plate are, not how the loop reacts, and tuning them
to the tuning cases would fit the start rather than the scheme — and the environment of
``known_environment`` (no gains: it is the plate).

Cases of one trial: stiffnesses ``--stiffness LO:HI[:N]`` (N log-spaced points, default 4: both ends and two
inside) × ``--start`` × ``--force``; the rest is the map's cell (:mod:`hydro.design.grid`).

Objective (minimised), per case with f_r its set-point:

    J = w_t·t_s + w_o·100·overshoot/f_r + w_h·100·hunting/f_r          [s]

t_s the settling time into the hunting band (``settling_time_band_s`` of :mod:`hydro.design.verdict`), or,
not settled, the run's duration plus 100·|steady-state error|/f_r seconds (any settled case ranks better);
overshoot and hunting (half peak-to-peak over the final window, less the noise amplitude) in % of f_r.
Default weights w = (1 s/s, 0.1 s/%, 0.2 s/%): 10 % overshoot costs as much as 1 s of settling, ±5 % hunting
as 1 s. A trial's value is the worst J over its cases. Hard constraints, each case: no loss of contact after
first contact, no divergence, a start the plant accepts, and no force above ``--force-limit`` (default the
driver's safety stop, ``hydro.safety.limits.SafetyConfig.force_limit`` = 2500 N: above it the graph latches a
stop) after f first reached f_r (a penetrated start begins above the set-point by the plate, not by the
controller). A trial that breaks any scores 1000 per broken case plus its worst J, above every feasible one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from hydro.design.batch import Row
from hydro.design.grid import MapSpec, default_spec, parse_grid, parse_starts
from hydro.modifiers.registry import default_parameters, parameter_entries
from hydro.safety.limits import SafetyConfig

DEFAULT_WEIGHTS = (1.0, 0.1, 0.2)
VIOLATION_COST = 1000.0
DEFAULT_POINTS = 4


@dataclass(frozen=True)
class Bound:
    """A searched gain: its name, bounds, whether log-scaled, and the reason given for the bounds."""

    name: str
    low: float
    high: float
    log: bool
    source: str


def bounds(modifier: str) -> list[Bound]:
    """The searched gains of ``modifier`` with their bounds from ``modifiers.yaml``."""
    out = []
    for name, entry in parameter_entries(modifier).items():  # refuses an unknown name with the list
        tune = entry.get("tune")
        if tune:
            low, high = (float(v) for v in tune["bounds"])
            out.append(Bound(name, low, high, tune["scale"] == "log", str(tune["source"])))
    if not out:
        raise ValueError(
            f"--modifier {modifier}: the scheme has no gains to tune (no tune bounds in modifiers.yaml)"
        )
    return out


def force_limit_default() -> float:
    """Return the driver's safety stop force [N], the default ``--force-limit``."""
    return float(SafetyConfig().force_limit)


@dataclass(frozen=True)
class TuneSpec:
    """What a tuning run searches: scheme, cases (stiffness × start × force), trials, seed, objective."""

    modifier: str
    stiffness: tuple[float, ...]
    starts: tuple[str, ...]
    force: tuple[float, ...]
    trials: int = 40
    seed: int = 0
    weights: tuple[float, float, float] = DEFAULT_WEIGHTS
    force_limit: float = field(default_factory=force_limit_default)
    duration: float = 20.0
    sets: Mapping[str, Any] = field(default_factory=dict)

    def map_spec(self, parameters: Mapping[str, Any]) -> MapSpec:
        """Return the map of the tuning cases with gains ``parameters`` (no thesis points)."""
        return MapSpec(
            self.modifier,
            self.stiffness,
            self.force,
            self.starts,
            dict(parameters),
            dict(self.sets),
            duration=self.duration,
            thesis=False,
        )


def parse_stiffness_range(text: str) -> tuple[float, ...]:
    """``LO:HI`` (4 log points) or ``LO:HI:N`` or a list."""
    if text.count(":") == 1:
        text = f"{text}:{DEFAULT_POINTS}"
    return tuple(parse_grid(text, "stiffness", log=True))


def make_spec(
    modifier: str,
    stiffness: str,
    starts: str = "touching",
    force: str = "1000",
    trials: int = 40,
    seed: int = 0,
    weights: Sequence[float] = DEFAULT_WEIGHTS,
    force_limit: float | None = None,
    duration: float = 20.0,
    sets: Sequence[tuple[str, Any]] = (),
) -> TuneSpec:
    """Return the :class:`TuneSpec` of the command-line values, each checked (ValueError if one is bad)."""
    bounds(modifier)
    if trials < 1:
        raise ValueError(f"--trials must be >= 1, got {trials}")
    if len(weights) != 3 or not all(math.isfinite(w) and w >= 0 for w in weights):
        raise ValueError(f"--weights takes three numbers >= 0 (settling, overshoot, hunting), got {weights}")
    limit = force_limit_default() if force_limit is None else float(force_limit)
    if not (math.isfinite(limit) and limit > 0):
        raise ValueError(f"--force-limit must be > 0 N, got {force_limit}")
    map_spec = default_spec(modifier, starts=starts, sets=sets, duration=duration)  # validates sets/duration
    forces = tuple(parse_grid(force, "force", log=False))
    if max(forces) >= limit:
        raise ValueError(f"--force-limit ({limit:g} N) must be above every set-point (max {max(forces):g} N)")
    return TuneSpec(
        modifier,
        parse_stiffness_range(stiffness),
        tuple(parse_starts(starts)),
        forces,
        trials,
        seed,
        (float(weights[0]), float(weights[1]), float(weights[2])),
        limit,
        duration,
        dict(map_spec.sets),
    )


# ------------------------------------------------------------------------------------------ objective
def violations(row: Row, force_limit: float) -> list[str]:
    """The hard constraints a case breaks."""
    broken = []
    if row["verdict"] in ("lost contact", "diverged", "infeasible"):
        broken.append(row["verdict"])
    peak = row.get("peak_after_setpoint_n")
    if peak is not None and peak > force_limit:
        broken.append(f"force {peak:.0f} N above the {force_limit:.0f} N limit")
    return broken


def case_cost(row: Row, weights: Sequence[float], duration: float) -> float:
    """J of one case (see the module docstring) [s]."""
    m = row.get("metrics", {})
    if not m:
        return duration + 100.0
    f_r = float(row["f_r_n"])
    settling = row.get("settling_time_band_s")
    if settling is None:
        settling = duration + 100.0 * abs(float(m["steady_state_error_n"])) / f_r
    noise = float(row.get("sensor_noise_n") or 0.0)
    hunting = max(0.0, float(m["hunting_amplitude_n"]) - noise)
    overshoot = max(0.0, float(m.get("overshoot_n") or 0.0))
    w_t, w_o, w_h = weights
    return float(w_t * settling + w_o * 100.0 * overshoot / f_r + w_h * 100.0 * hunting / f_r)


def score(rows: Sequence[Row], spec: TuneSpec) -> tuple[float, list[str]]:
    """(trial value, broken constraints) of a trial's rows."""
    costs = [case_cost(r, spec.weights, spec.duration) for r in rows]
    broken: list[str] = []
    for row in rows:
        broken += [
            f"k_e = {row['k_e_n_per_m']:.0f}, {row['start']}, {row['f_r_n']:g} N: {v}"
            for v in violations(row, spec.force_limit)
        ]
    n_broken = sum(1 for r in rows if violations(r, spec.force_limit))
    return VIOLATION_COST * n_broken + max(costs), broken


# ------------------------------------------------------------------------------------------------ search
@dataclass
class Trial:
    """One trial of the search: its gains, objective value, broken constraints and worst case."""

    number: int
    parameters: dict[str, float]
    value: float
    broken: list[str]
    worst: str


@dataclass
class TuneResult:
    """What a tuning run returns: thesis and best gains, every trial, and their cases' rows."""

    spec: TuneSpec
    thesis: dict[str, float]
    best: dict[str, float]
    trials: list[Trial]
    thesis_rows: list[Row]
    best_rows: list[Row]
    wall_s: float
    check_thesis: list[Row] = field(default_factory=list)
    check_tuned: list[Row] = field(default_factory=list)

    @property
    def best_trial(self) -> Trial:
        """The trial with the lowest objective value (the first of equal ones)."""
        return min(self.trials, key=lambda t: (t.value, t.number))


def seed_trials(modifier: str) -> list[tuple[str, dict[str, float]]]:
    """Trials enqueued after the thesis's gains, with the reason for each.

    Direct adaptive (5.61) contains the integral law (5.67): with the k_p and k_v adaptation off
    (k_p(0) = β1 = β2 = 0, k_v(0) = λ1 = λ2 = 0, ω_v = 0, α2 = 0) it is x_r = g(0) + α1·ω_p·∫e dt, the
    integral law with Γ = α1·ω_p. The seed is that corner inside the search bounds (each of those gains at
    its lower bound) with α1·ω_p = the thesis's integral gain Γ = 7e-5 (5.6.2, α1 kept at the thesis's 2);
    the search then explores from a scheme known to regulate as the integral law does.
    """
    if modifier != "direct_adaptive":
        return []
    space = {b.name: b for b in bounds(modifier)}
    seed = {name: b.low for name, b in space.items()}
    alpha_1 = float(default_parameters(modifier)["alpha_1"])
    seed["alpha_1"] = alpha_1
    seed["omega_p"] = float(default_parameters("integral")["gamma"]) / alpha_1
    return [
        (
            "integral corner of (5.61): k_p, k_v adaptation at their lower bounds, alpha_1 omega_p = the "
            "integral law's Gamma",
            seed,
        )
    ]


def thesis_gains(modifier: str) -> dict[str, float]:
    """Return the thesis's values (the defaults) of the searched gains of ``modifier``."""
    defaults = default_parameters(modifier)
    return {b.name: float(defaults[b.name]) for b in bounds(modifier)}


THESIS_STIFFNESSES = (7_000.0, 70_000.0, 140_000.0)


def check_stiffness(stiffness: Sequence[float]) -> tuple[float, ...]:
    """Return the stiffnesses where tuned and thesis gains are checked after the search.

    They are the range's ends and the thesis's simulation stiffnesses inside it (the issue's acceptance:
    7 000, 70 000 and 140 000 N/m).
    """
    lo, hi = min(stiffness), max(stiffness)
    return tuple(sorted({lo, hi, *(k for k in THESIS_STIFFNESSES if lo <= k <= hi)}))
