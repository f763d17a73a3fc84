"""Set-point profiles of a scenario as pure functions of the sample time t_k.

A task node (ROS) and the in-process runner compute bit-identical set-points by calling the same
function on the same t_k. The scenario runner evaluates them at t_k = k·T (k the control period index,
T the control period); a node that receives a time stamp should form k = round(t/T) and t_k = k·T the
same way (:func:`hydro.base.clock.sample_time`), so stamp rounding cannot change a set-point.

Force set-point f_r(t) [N] (:class:`ForceProfile`):

- ``constant``: f_r = value;
- ``step``: f_r = value for t < start_time, value + amplitude from start_time on;
- ``sine``: f_r = value + amplitude·sin(2π·frequency·(t − start_time)) from start_time on, value before.

Position reference of the axes without force control, base frame [m] (:class:`PositionProfile`):

- ``hold``: the tool position at the start (``origin``, filled in by the runner);
- ``fixed``: ``xyz``;
- ``circle``: in the vertical XZ plane through ``center``, radius ``radius``, one revolution per
  ``period`` s, starting at angle ``phase`` (rad, 0 = +x, π/2 = top) at ``start_time``; before that it
  holds the start point of the circle. Thesis 4.3.3 (interrupted trajectory).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from hydro.base.clock import sample_time
from hydro.safety.limits import check_force_setpoint

FORCE_PROFILES: tuple[str, ...] = ("constant", "step", "sine")
POSITION_PROFILES: tuple[str, ...] = ("hold", "fixed", "circle")


@dataclass(frozen=True)
class ForceProfile:
    """Force set-point profile (see the module docstring); values in N, Hz, s."""

    kind: str = "constant"
    value: float = 0.0
    amplitude: float = 0.0
    frequency: float = 0.0
    start_time: float = 0.0


@dataclass(frozen=True)
class PositionProfile:
    """Position reference profile (see the module docstring); SI."""

    kind: str = "hold"
    xyz: tuple[float, float, float] | None = None
    center: tuple[float, float, float] | None = None
    radius: float = 0.0
    period: float = 1.0
    phase: float = 0.5 * math.pi
    start_time: float = 0.0


def force_peak(profile: ForceProfile) -> float:
    """The largest |f_r| [N] the profile asks for."""
    if profile.kind == "step":
        return max(abs(profile.value), abs(profile.value + profile.amplitude))
    if profile.kind == "sine":
        return abs(profile.value) + abs(profile.amplitude)
    return abs(profile.value)


def check_force_profile(profile: ForceProfile, prefix: str) -> ForceProfile:
    """Return ``profile`` unless its largest set-point is beyond the force sensor's range.

    The profile is refused (ValueError naming ``<prefix>value``) when its largest set-point is beyond the
    force sensor's range (:func:`hydro.safety.limits.check_force_setpoint`).
    """
    key = f"{prefix}value" if profile.kind == "constant" else f"{prefix}value + {prefix}amplitude"
    check_force_setpoint(key, force_peak(profile))
    return profile


def force_setpoint(t: float, profile: ForceProfile) -> float:
    """f_r(t) [N] of ``profile``."""
    if profile.kind == "constant" or t < profile.start_time:
        return float(profile.value)
    if profile.kind == "step":
        return float(profile.value + profile.amplitude)
    if profile.kind == "sine":
        angle = 2.0 * math.pi * profile.frequency * (t - profile.start_time)
        return float(profile.value + profile.amplitude * math.sin(angle))
    raise ValueError(f"force profile must be one of {FORCE_PROFILES}, got {profile.kind!r}")


def relocated_profile(profile: PositionProfile, offset: tuple[float, float, float]) -> PositionProfile:
    """Return ``profile`` with its base-frame positions (``xyz``, ``center``) moved by ``offset`` [m].

    ``offset`` is the arm's first tool position less the scenario's start: on another driver a fixed point
    or a circle keeps its place relative to where the arm starts (``hold`` has no position of its own).
    ValueError if ``offset`` is not three finite numbers.
    """
    if len(offset) != 3 or not all(math.isfinite(v) for v in offset):
        raise ValueError(f"a position offset must be three finite numbers [m], got {list(offset)}")

    def moved(p: tuple[float, float, float] | None) -> tuple[float, float, float] | None:
        return None if p is None else (p[0] + offset[0], p[1] + offset[1], p[2] + offset[2])

    return replace(profile, xyz=moved(profile.xyz), center=moved(profile.center))


def position_reference(
    t: float, profile: PositionProfile, origin: tuple[float, float, float]
) -> tuple[float, float, float]:
    """Base-frame position reference [m] at t; ``origin`` is the tool position at the start (``hold``)."""
    if profile.kind == "hold":
        return (float(origin[0]), float(origin[1]), float(origin[2]))
    if profile.kind == "fixed":
        assert profile.xyz is not None
        return (float(profile.xyz[0]), float(profile.xyz[1]), float(profile.xyz[2]))
    if profile.kind == "circle":
        assert profile.center is not None
        elapsed = max(0.0, t - profile.start_time)
        angle = profile.phase + 2.0 * math.pi * elapsed / profile.period
        cx, cy, cz = profile.center
        return (
            float(cx + profile.radius * math.cos(angle)),
            float(cy),
            float(cz + profile.radius * math.sin(angle)),
        )
    raise ValueError(f"position profile must be one of {POSITION_PROFILES}, got {profile.kind!r}")


def force_series(profile: ForceProfile, n: int, period: float) -> np.ndarray:
    """f_r(t_k) for k = 0 … n−1, element for element what :func:`force_setpoint` returns."""
    if profile.kind == "constant":  # the same value at every sample: n calls cost ~2 ms of a 20 s run
        return np.full(n, force_setpoint(0.0, profile), dtype=np.float64)
    return np.array([force_setpoint(sample_time(k, period), profile) for k in range(n)], dtype=np.float64)


def position_series(
    profile: PositionProfile, origin: tuple[float, float, float], n: int, period: float
) -> np.ndarray:
    """Position reference rows (n, 3) at t_k = k·T, each what :func:`position_reference` returns."""
    if profile.kind in ("hold", "fixed"):  # one row for every sample: n calls cost ~5 ms of a 20 s run
        row = np.array(position_reference(0.0, profile, origin), dtype=np.float64)
        return np.tile(row, (n, 1))
    rows = [position_reference(sample_time(k, period), profile, origin) for k in range(n)]
    return np.array(rows, dtype=np.float64).reshape(n, 3)
