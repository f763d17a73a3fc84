"""The benchmark set-points of thesis ch. 4.2 for joint 2, with analytic velocity and acceleration.

Four inputs (names used everywhere, e.g. in ``metrics.json``): ``large_step_ramp``, ``small_step_ramp``,
``large_sine``, ``small_sine``. Each :class:`Benchmark` carries, besides the sampled set-point, the windows
the metrics are taken over, so a metric is computed the same way for every law. Amplitudes and durations the
thesis omits are in ``benchmarks.yaml`` with their reasons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

INPUTS: tuple[str, ...] = ("large_step_ramp", "small_step_ramp", "large_sine", "small_sine")
BENCHMARKS_FILE = Path(__file__).with_name("benchmarks.yaml")


@dataclass(frozen=True)
class Event:
    """The set-point stops (step done, ramp end, sine extreme) at ``t`` after moving in ``direction``."""

    t: float  #: s
    direction: float  #: +1 or -1
    until: float  #: end of the window in which overshoot/settling are judged (s)


@dataclass(frozen=True)
class Benchmark:
    """A sampled joint set-point and the windows its metrics use. Angles relative to the start angle (rad)."""

    name: str
    t: np.ndarray  #: sample times, s (k·dt)
    q_d: np.ndarray  #: set-point, rad (relative to the start angle)
    qd_d: np.ndarray  #: set-point velocity, rad/s
    qdd_d: np.ndarray  #: set-point acceleration, rad/s²
    tracking: tuple[tuple[float, float], ...]  #: windows where the set-point moves (tracking error)
    regulation: tuple[tuple[float, float], ...]  #: windows where the set-point rests after moving
    events: tuple[Event, ...] = field(default=())  #: stops (overshoot, settling)
    steps: tuple[float, ...] = field(default=())  #: times of set-point steps

    @property
    def duration(self) -> float:
        """The time of the last sample [s]."""
        return float(self.t[-1])


#: libyaml's safe loader when PyYAML has it (the pure-Python one costs ~0.5 s per file on a busy core)
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _load(path: Path | None = None) -> dict[str, Any]:
    with open(path or BENCHMARKS_FILE, encoding="utf-8") as stream:
        data: dict[str, Any] = yaml.load(stream, Loader=_LOADER)
    return data


def _value(entry: dict[str, Any]) -> float:
    return float(entry["value"])


def step_ramp(name: str, scale: float, dt: float, spec: dict[str, Any], allowance: float) -> Benchmark:
    """Rest, ramp up, hold, step back, settle (large: 10° at 2 °/s, then a −10° step at t = 8 s)."""
    rest, ramp_t, hold, settle = (_value(spec[k]) for k in ("rest", "ramp_duration", "hold", "settle"))
    ramp_a = math.radians(_value(spec["ramp_amplitude_large"])) * scale
    step_a = math.radians(_value(spec["step_large"])) * scale
    t_ramp_end = rest + ramp_t
    t_step = t_ramp_end + hold
    t_end = t_step + settle
    t = np.arange(round(t_end / dt) + 1) * dt
    rate = ramp_a / ramp_t
    ramping = (t >= rest) & (t < t_ramp_end)
    q_d = rate * np.clip(t - rest, 0.0, ramp_t)
    q_d = np.where(t >= t_ramp_end, ramp_a, q_d)
    q_d = np.where(t >= t_step, ramp_a + step_a, q_d)
    qd_d = np.where(ramping, rate, 0.0)
    qdd_d = np.zeros_like(t)
    return Benchmark(
        name=name, t=t, q_d=q_d, qd_d=qd_d, qdd_d=qdd_d,
        tracking=((rest + allowance, t_ramp_end),),
        regulation=((t_ramp_end, t_step), (t_step, t_end)),
        events=(
            Event(t_ramp_end, math.copysign(1.0, ramp_a), t_step),
            Event(t_step, math.copysign(1.0, step_a), t_end),
        ),
        steps=(t_step,),
    )  # fmt: skip


def diminishing_sine(
    name: str, scale: float, dt: float, spec: dict[str, Any], allowance: float, peak_to_peak_min: float
) -> Benchmark:
    """θ_d = A(t)·sin(2πf(t − t0)), A falling linearly from A0 to 0 over ``cycles`` periods, then rest."""
    rest, freq, cycles, settle = (_value(spec[k]) for k in ("rest", "frequency", "cycles", "settle"))
    a0 = math.radians(_value(spec["amplitude_large"])) * scale
    t_sine = cycles / freq
    t_end = rest + t_sine + settle
    t = np.arange(round(t_end / dt) + 1) * dt
    tau = np.clip(t - rest, 0.0, t_sine)
    on = (t >= rest) & (t < rest + t_sine)
    w = 2.0 * math.pi * freq
    amp = a0 * (1.0 - tau / t_sine)
    amp_d = -a0 / t_sine
    q_d = np.where(on, amp * np.sin(w * tau), 0.0)
    qd_d = np.where(on, amp_d * np.sin(w * tau) + amp * w * np.cos(w * tau), 0.0)
    qdd_d = np.where(on, 2.0 * amp_d * w * np.cos(w * tau) - amp * w * w * np.sin(w * tau), 0.0)
    # peak-to-peak 2A(t) stays above the threshold until tau = t_sine·(1 − p2p/(2·A0))
    tau_visible = t_sine * max(0.0, 1.0 - peak_to_peak_min / (2.0 * a0))
    tracking = ((rest + allowance, rest + tau_visible),) if tau_visible > allowance else ()
    # extremes of the set-point (θ̇_d = 0) inside the tracking window: overshoot is judged half a period on
    turns = np.flatnonzero((np.sign(qd_d[1:]) != np.sign(qd_d[:-1])) & on[1:] & on[:-1])
    events = tuple(
        Event(float(t[k + 1]), 1.0 if qd_d[k] > 0 else -1.0, float(t[k + 1]) + 0.5 / freq)
        for k in turns
        if tracking and tracking[0][0] <= t[k + 1] <= tracking[0][1]
    )
    return Benchmark(
        name=name, t=t, q_d=q_d, qd_d=qd_d, qdd_d=qdd_d, tracking=tracking,
        regulation=((rest + t_sine, t_end),), events=events,
    )  # fmt: skip


def benchmark(name: str, dt: float, path: str | Path | None = None) -> Benchmark:
    """The benchmark input ``name`` (one of :data:`INPUTS`) sampled at ``dt``."""
    if name not in INPUTS:
        raise ValueError(f"input must be one of {', '.join(INPUTS)}, got {name!r}")
    if not dt > 0.0:
        raise ValueError(f"dt must be > 0, got {dt}")
    data = _load(Path(path) if path is not None else None)
    scale = _value(data["small_scale"]) if name.startswith("small") else 1.0
    allowance = _value(data["tracking_allowance"])
    if name.endswith("step_ramp"):
        return step_ramp(name, scale, dt, data["step_ramp"], allowance)
    p2p = math.radians(_value(data["peak_to_peak_min"]))
    return diminishing_sine(name, scale, dt, data["sine"], allowance, p2p)


def shortened(bench: Benchmark, until: float) -> Benchmark:
    """``bench`` cut at ``until`` s (windows clipped) — for tests that cannot afford the whole run."""
    keep = bench.t <= until + 1e-12

    def clip(windows: tuple[tuple[float, float], ...]) -> tuple[tuple[float, float], ...]:
        return tuple((a, min(b, until)) for a, b in windows if a < until)

    return Benchmark(
        name=bench.name, t=bench.t[keep], q_d=bench.q_d[keep], qd_d=bench.qd_d[keep], qdd_d=bench.qdd_d[keep],
        tracking=clip(bench.tracking), regulation=clip(bench.regulation),
        events=tuple(Event(e.t, e.direction, min(e.until, until)) for e in bench.events if e.t < until),
        steps=tuple(s for s in bench.steps if s < until),
    )  # fmt: skip
