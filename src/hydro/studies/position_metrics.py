"""Position-control metrics of the ch. 4 study — each defined here once.

All take the sample times ``t`` (s), the set-point ``q_d`` and the response ``q`` (rad, the encoder reading,
as the thesis's figures plot it) and the windows of a :class:`~hydro.control.setpoints.Benchmark`; all
return degrees (or seconds), ``None`` where the input has no window the metric applies to.

* ``steady_state_error_deg`` — largest |e| in the final second (at most the last half) of every regulation
  window (set-point at rest after moving); the thesis's "steady-state positioning error".
* ``max_tracking_error_deg`` — largest |e| inside the tracking windows (set-point moving; for sines only while
  the peak-to-peak amplitude exceeds 0.2°), after the breakaway allowance.
* ``rms_tracking_error_deg`` — root mean square of e over the same tracking windows.
* ``overshoot_deg`` — largest travel of the response beyond the set-point's value at a stop (step done, ramp
  end, sine extreme) in the direction the set-point had been moving, until the next stop; ≥ 0.
* ``settling_time_s`` — largest, over the regulation windows, time from the window's start until |e| stays
  within :data:`SETTLING_BAND_DEG` to the window's end; ``None`` if it never does.
* ``hunting_amplitude_deg`` — largest half peak-to-peak of the response over the final two seconds (at most
  the last half) of every regulation window (a stuck joint with a constant error has none; a stick-slip limit
  cycle does; a decaying transient, e.g. PI's wind-up, that has died out by then is not hunting).

One more, on the control voltage u rather than the angle (:func:`control_jumps_per_s`):

* ``control_jumps_per_s`` — control periods per second, inside the tracking windows, in which u changes by
  more than :data:`JUMP_V` (the "rapid bang-bang action" of thesis Fig. 4.31; one encoder count changes
  k_p·e by 0.46 V, so proportional action alone stays below it).
"""

from __future__ import annotations

import math

import numpy as np

from hydro.control.setpoints import Benchmark

METRICS: tuple[str, ...] = (
    "steady_state_error_deg",
    "max_tracking_error_deg",
    "rms_tracking_error_deg",
    "overshoot_deg",
    "settling_time_s",
    "hunting_amplitude_deg",
)

#: Settling band: the thesis's regulation accuracy, 0.05° (about two encoder counts).
SETTLING_BAND_DEG = 0.05
#: Longest final span of a regulation window taken as "steady state".
STEADY_SPAN_S = 1.0
#: span (s) at the end of a regulation window in which hunting is measured: long enough for a stick-slip
#: cycle of up to ~2 s, late enough that a decaying transient has died out
HUNTING_SPAN_S = 2.0
#: A change of u within one control period larger than this counts as a jump (V).
JUMP_V = 1.0


def _mask(t: np.ndarray, windows: tuple[tuple[float, float], ...]) -> np.ndarray:
    mask = np.zeros(t.shape, dtype=bool)
    for a, b in windows:
        mask |= (t >= a) & (t < b)
    return mask


def steady_state_error_deg(t: np.ndarray, q_d: np.ndarray, q: np.ndarray, bench: Benchmark) -> float | None:
    """Return ``steady_state_error_deg`` of the module docstring [deg]."""
    values = []
    for a, b in bench.regulation:
        start = max(a + 0.5 * (b - a), b - STEADY_SPAN_S)
        window = (t >= start) & (t < b)
        if window.any():
            values.append(float(np.max(np.abs(q_d[window] - q[window]))))
    return math.degrees(max(values)) if values else None


def max_tracking_error_deg(t: np.ndarray, q_d: np.ndarray, q: np.ndarray, bench: Benchmark) -> float | None:
    """Return ``max_tracking_error_deg`` of the module docstring [deg]."""
    mask = _mask(t, bench.tracking)
    return math.degrees(float(np.max(np.abs(q_d[mask] - q[mask])))) if mask.any() else None


def rms_tracking_error_deg(t: np.ndarray, q_d: np.ndarray, q: np.ndarray, bench: Benchmark) -> float | None:
    """Return ``rms_tracking_error_deg`` of the module docstring [deg]."""
    mask = _mask(t, bench.tracking)
    return math.degrees(float(np.sqrt(np.mean((q_d[mask] - q[mask]) ** 2)))) if mask.any() else None


def overshoot_deg(t: np.ndarray, q_d: np.ndarray, q: np.ndarray, bench: Benchmark) -> float | None:
    """Return ``overshoot_deg`` of the module docstring [deg]."""
    if not bench.events:
        return None
    worst = 0.0
    for event in bench.events:
        window = (t >= event.t) & (t < event.until)
        if window.any():
            target = float(np.interp(event.t, t, q_d))
            worst = max(worst, float(np.max(event.direction * (q[window] - target))))
    return math.degrees(worst)


def settling_time_s(t: np.ndarray, q_d: np.ndarray, q: np.ndarray, bench: Benchmark) -> float | None:
    """Return ``settling_time_s`` of the module docstring [s]."""
    band = math.radians(SETTLING_BAND_DEG)
    worst = 0.0
    for a, b in bench.regulation:
        window = (t >= a) & (t < b)
        if not window.any():
            continue
        outside = np.abs(q_d[window] - q[window]) > band
        if outside[-1]:
            return None
        last_out = np.flatnonzero(outside)
        settled_at = float(t[window][last_out[-1] + 1]) if last_out.size else a
        worst = max(worst, settled_at - a)
    return worst


def hunting_amplitude_deg(t: np.ndarray, q_d: np.ndarray, q: np.ndarray, bench: Benchmark) -> float | None:
    """Return ``hunting_amplitude_deg`` of the module docstring [deg]."""
    values = []
    for a, b in bench.regulation:
        window = (t >= max(a + 0.5 * (b - a), b - HUNTING_SPAN_S)) & (t < b)
        if window.any():
            values.append(0.5 * float(np.ptp(q[window])))
    return math.degrees(max(values)) if values else None


def control_jumps_per_s(t: np.ndarray, u: np.ndarray, bench: Benchmark) -> float | None:
    """Return ``control_jumps_per_s`` of the module docstring, from the control voltage ``u``."""
    mask = _mask(t, bench.tracking)
    if not mask.any():
        return None
    jumps = (np.abs(np.diff(u)) > JUMP_V) & mask[1:]
    span = sum(b - a for a, b in bench.tracking)
    return float(np.count_nonzero(jumps)) / span


def all_metrics(t: np.ndarray, q_d: np.ndarray, q: np.ndarray, bench: Benchmark) -> dict[str, float | None]:
    """Every metric of :data:`METRICS` for one run."""
    functions = {
        "steady_state_error_deg": steady_state_error_deg,
        "max_tracking_error_deg": max_tracking_error_deg,
        "rms_tracking_error_deg": rms_tracking_error_deg,
        "overshoot_deg": overshoot_deg,
        "settling_time_s": settling_time_s,
        "hunting_amplitude_deg": hunting_amplitude_deg,
    }
    return {name: functions[name](t, q_d, q, bench) for name in METRICS}
