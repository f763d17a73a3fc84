"""The safety limits and the value bounds every input is checked by at start, from the arm's parameters.

The driver's limits (:data:`LIMITS`: valve voltage, watchdog, force limit, command age, e-stop heartbeat)
are bounded at start and read-only while running (:class:`SafetyConfig`); the values a scenario or a node
is given are bounded by the arm's physics (:func:`check_force_setpoint`, :func:`check_reference_rate_gain`,
:func:`check_adaptation_rate`, :func:`check_encoder_resolution`). The facts they are bounded by (the
valves' rated input, the force sensor's range, the boom's stroke) are read once from the plant file through
its validated loader (:func:`hydro.plant.params.load_params`). The controllers' gain bounds are
:func:`hydro.control.gains.gain_bounds`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from hydro.plant.params import ENCODER_RESOLUTION_RANGE, load_params

#: The arm's parameters (the packaged ``unimate.yaml``), where the facts the limits are bounded by are
#: written once with unit and source.
_ARM = load_params(None)

#: The servo-valves' rated input [V]: the controllers' output saturates at ±u_max (``valve.u_max``, thesis
#: ch. 3.1: the control signals saturate at 3 V).
U_RATED_V = _ARM.u_max
#: The force sensor's range [N] (``sensor.range``): a force limit above it could never trip.
SENSOR_RANGE_N = _ARM.sensor_range


@dataclass(frozen=True)
class Limit:
    """A safety limit: default, the range allowed at start, unit, and why."""

    name: str
    default: float
    low: float
    high: float
    unit: str
    why: str

    def check(self, value: float) -> float:
        """Return ``value`` as a float; ValueError unless it is finite and within [low, high]."""
        value = float(value)
        if not (math.isfinite(value) and self.low <= value <= self.high):
            raise ValueError(
                f"{self.name} must be within [{self.low:g}, {self.high:g}] {self.unit}, got {value:g}"
            )
        return value


#: The driver's safety limits (read-only parameters of the same names).
LIMITS: dict[str, Limit] = {
    limit.name: limit
    for limit in (
        Limit(
            "u_max", U_RATED_V, 0.1, U_RATED_V, "V",
            f"valve voltage limit: commands are saturated here; at most the valves' rated {U_RATED_V:g} V "
            "(thesis ch. 3.1)",
        ),
        Limit(
            "watchdog_timeout", 0.05, 0.004, 0.2, "s",
            "wall time without an accepted valve command before the valves close. 50 ms: the graph's "
            "chain latency on this 2-core machine is p50 0.3-0.4 ms, p99 1.4-4.4 ms at T = 5 ms, so a "
            "healthy chain answers ten times faster; stalls of 10-45 ms were measured under CPU steal "
            "(docs/graph.md), which must not close the valves. At most 0.2 s: at the extension's saturated "
            "0.1 m/s an unchecked arm travels 20 mm in 0.2 s (1400 N into the 70 kN/m plate)",
        ),
        Limit(
            "force_limit", 2500.0, 1.0, SENSOR_RANGE_N, "N",
            f"contact force that latches a stop; at most the force sensor's {SENSOR_RANGE_N:g} N range "
            "(unimate.yaml): a "
            "limit the sensor cannot read never trips. 2500 N: the thesis's runs reach ~2100 N "
            "(3 cm into 70 kN/m)",
        ),
        Limit(
            "command_max_age", 0.02, 0.001, 1.0, "s",
            "realtime: a valve command answering a sample published longer ago than this (on the driver's "
            "clock), or a sample not yet published, is refused and counted. 20 ms: 5-15x the chain's p99 "
            "latency; a command that old was computed from a state the arm has left (2 mm at 0.1 m/s)",
        ),
        Limit(
            "estop_heartbeat", 0.0, 0.0, 10.0, "s",
            "heartbeat mode (0 = off): the e-stop input must be heard at least this often (true or false, "
            "e.g. a physical button node every 50 ms); a silent one latches a stop",
        ),
    )
}  # fmt: skip


@dataclass(frozen=True)
class SafetyConfig:
    """The driver's safety limits, each checked against its :data:`LIMITS` range."""

    u_max: float = LIMITS["u_max"].default  # V
    watchdog_timeout: float = LIMITS["watchdog_timeout"].default  # s on the loop's clock
    force_limit: float = LIMITS["force_limit"].default  # N
    command_max_age: float = LIMITS["command_max_age"].default  # s
    estop_heartbeat: float = LIMITS["estop_heartbeat"].default  # s, 0 = off

    def __post_init__(self) -> None:
        for name, limit in LIMITS.items():
            limit.check(getattr(self, name))

    def with_period(self, period: float) -> SafetyConfig:
        """Return the config checked against the control period ``period`` [s].

        The watchdog must allow more than two periods between commands (else a healthy chain would trip it
        every period), and ``command_max_age`` must be at least one period.
        """
        if not self.watchdog_timeout > 2.0 * period:
            raise ValueError(
                f"watchdog_timeout must exceed two control periods ({2.0 * period:g} s), "
                f"got {self.watchdog_timeout:g}"
            )
        if not self.command_max_age >= period:
            raise ValueError(
                f"command_max_age must be at least one control period ({period:g} s), "
                f"got {self.command_max_age:g}"
            )
        return self


#: The boom's extension stroke [m] (joint_3 ``q_max`` − ``q_min`` of unimate.yaml): the farthest a
#: reference can sensibly move along the force axis.
EXTENSION_STROKE_M = float(_ARM.q_max[2]) - float(_ARM.q_min[2])


def check_force_setpoint(key: str, peak: float) -> None:
    """ValueError unless the largest force set-point ``peak`` [N] is within the force sensor's range."""
    if not (math.isfinite(peak) and abs(peak) <= SENSOR_RANGE_N):
        raise ValueError(
            f"{key} must be within ±{SENSOR_RANGE_N:g} N, the force sensor's range (unimate.yaml "
            f"sensor.range: a force the sensor cannot read cannot be regulated), got {peak:g}"
        )


def check_reference_rate_gain(key: str, gamma: float, period: float) -> None:
    """Refuse a reference rate gain Γ that could move the reference beyond the boom's stroke in a period.

    ValueError unless Γ [m/(N·s)] moves the reference, in one control period ``period`` of a force
    error as large as the sensor's range, by at most the boom's extension stroke.
    """
    high = EXTENSION_STROKE_M / (SENSOR_RANGE_N * period)
    if not (math.isfinite(gamma) and gamma <= high):
        raise ValueError(
            f"{key} must be <= {high:.3g} m/(N s) (one control period of a {SENSOR_RANGE_N:g} N force error "
            f"may move the reference at most the boom's {EXTENSION_STROKE_M:g} m stroke), got {gamma:g}"
        )


def check_adaptation_rate(key: str, rate: float, period: float, unit: str, lever: str = "") -> None:
    """Refuse an estimator's gain ``rate`` whose Euler step per control period exceeds 2.

    ValueError unless an estimator's gain ``rate`` [1/s, at a unit lever] makes one Euler step per
    control period of at most 2: beyond it the discrete update (5.35) diverges whatever the error.
    """
    high = 2.0 / period
    if not (math.isfinite(rate) and rate <= high):
        raise ValueError(
            f"{key} must be <= {high:g} {unit} (rate × control period <= 2{lever}: beyond it the Euler step "
            f"of the estimate's update overshoots and diverges), got {rate:g}"
        )


def check_encoder_resolution(key: str, values: Any) -> np.ndarray:
    """The 3 encoder resolutions [rad, rad, m] within :data:`ENCODER_RESOLUTION_RANGE` (ValueError)."""
    low, high = ENCODER_RESOLUTION_RANGE
    res = np.asarray(values, dtype=np.float64)
    if res.shape != (3,) or not np.all((res >= low) & (res <= high)):
        raise ValueError(
            f"{key} must be 3 values in [{low:g}, {high:g}] rad or m (finer than any encoder is a unit "
            f"mistake, and the gain bounds divide by it; coarser cannot resolve the thesis's 0.05°), "
            f"got {res.tolist()}"
        )
    return res


def config_from(values: dict[str, float]) -> SafetyConfig:
    """A :class:`SafetyConfig` from parameter ``values`` named as :data:`LIMITS` (others ignored)."""
    return replace(SafetyConfig(), **{k: float(values[k]) for k in LIMITS if k in values})
