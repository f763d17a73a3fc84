"""Controller gains: the packaged ``gains.yaml`` read, validated and converted to SI, and their bounds.

The thesis prints its gains without units; the header of ``gains.yaml`` says in which units they are read
and why. Here every value becomes SI (angles in rad, velocities in rad/s, α in (rad/s)², k_a in s²).
A controller's gains are bounded by physics at start (:func:`gain_bounds`) and retuned while running only
within :data:`RETUNE_FACTOR` of their start value (:func:`check_retune`).
"""

from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass, fields, replace
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from hydro.plant.params import load_params

#: Names of the control laws, in the order of thesis ch. 4.2; the index is the law id of the kernels.
LAWS: tuple[str, ...] = (
    "p",
    "pi",
    "pi_antiwindup",
    "rate_varying",
    "modified_rate_varying",
    "modified_rate_varying_alpha",
    "deadband_comp",
    "deadband_hysteresis",
    "npi",
)

GAINS_FILE = Path(__file__).with_name("gains.yaml")

_DEG = math.pi / 180.0
#: Factor from the unit written in ``gains.yaml`` to SI.
UNIT_TO_SI: dict[str, float] = {
    "V/rad": 1.0,
    "V/(rad*s)": 1.0,
    "V/m": 1.0,
    "V/(m*s)": 1.0,
    "(m/s)^2": 1.0,
    "m/s": 1.0,
    "1/s": 1.0,
    "(deg/s)^2": _DEG**2,
    "deg/s": _DEG,
    "ms^2": 1e-6,
    "V": 1.0,
    "s": 1.0,
    "1": 1.0,
}


@dataclass(frozen=True)
class Gains:
    """Gains of every law of ch. 4.2, in SI. One set serves all laws; each law reads the ones it uses.

    Angles are rad for the revolute joints; for the prismatic joint 3 read m wherever rad is written.
    """

    k_p: float  #: proportional gain, V/rad
    k_i: float  #: integral gain of the nonlinear laws (4.6)-(4.12), V/(rad·s)
    k_i_pi: float  #: integral gain of the linear PI law (Figs 4.9-4.12), V/(rad·s)
    k_t: float  #: tracking anti-wind-up gain of (4.5), 1/s
    alpha_morse: float  #: α of Morse's rate-varying factor (4.7), (rad/s)²
    alpha: float  #: fixed α of the modified factor (4.8), (rad/s)²
    alpha_max: float  #: α_max of (4.9), (rad/s)²
    theta_dot_max: float  #: tuning velocity θ̇_max of (4.9), rad/s
    gamma: float  #: γ of (4.9): α at rest = γ·α_max
    beta: float  #: selectivity β of the stiction-induced velocity-error estimate (4.10)
    e_dot_min: float  #: detection threshold ė_min of (4.11), rad/s
    u_lower: float  #: U_lower of (4.11), V
    u_upper: float  #: U_upper of (4.11), V
    k_a: float  #: braking-acceleration gain of (4.12), s²
    u_min: float  #: U_min of the deadband augmentation (Fig. 4.30), V
    u_0: float  #: U_0 of the deadband augmentation (Figs 4.30, 4.32), V
    u_sat: float  #: output saturation, V

    def __post_init__(self) -> None:
        for name in ("k_p", "u_sat", "alpha_morse", "alpha", "alpha_max", "theta_dot_max", "gamma"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be > 0, got {value}")
        for name in ("k_i", "k_i_pi", "k_t", "beta", "e_dot_min", "k_a", "u_min", "u_0"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be >= 0, got {value}")
        for name in ("u_lower", "u_upper", "u_0"):
            value = getattr(self, name)
            if value > self.u_sat:
                raise ValueError(f"{name} must be <= u_sat = {self.u_sat} V, got {value}")
        if self.u_min > self.u_0:
            raise ValueError(f"u_min must be <= u_0 = {self.u_0} V, got {self.u_min}")

    def with_(self, **changes: float) -> Gains:
        """A copy with some gains changed (validated again)."""
        return replace(self, **changes)


GAIN_NAMES: tuple[str, ...] = tuple(f.name for f in fields(Gains))


#: libyaml's safe loader when PyYAML has it (the pure-Python one costs ~0.5 s per file on a busy core)
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _entries(path: Path | None) -> dict[str, Any]:
    with open(path or GAINS_FILE, encoding="utf-8") as stream:
        data = copy.deepcopy(_parsed(stream.read()))
    if not isinstance(data, dict):
        raise ValueError(f"{path or GAINS_FILE}: expected a mapping of gain sets")
    return data


@functools.lru_cache(maxsize=16)
def _parsed(text: str) -> Any:
    """A gains file's text parsed once per distinct text (every case of a batch reads the same file)."""
    return yaml.load(text, Loader=_LOADER)


def _si(key: str, entry: Any) -> float:
    if not isinstance(entry, dict) or not {"value", "unit", "source"} <= set(entry):
        raise ValueError(f"{key} must have value, unit and source, got {entry!r}")
    unit = str(entry["unit"])
    if unit not in UNIT_TO_SI:
        raise ValueError(f"{key}: unknown unit {unit!r} (known: {', '.join(UNIT_TO_SI)})")
    return float(entry["value"]) * UNIT_TO_SI[unit]


@cache
def valve_range() -> float:
    """u_max of the packaged plant's valves [V] (``unimate.yaml``, ``valve.u_max``)."""
    return load_params(None).u_max


def load_gains(
    gain_set: str = "simulation", path: str | Path | None = None, u_max: float | None = None
) -> Gains:
    """Return the gains of ``gain_set`` from ``path``.

    The sets are "simulation", "experiment" (joint 2, thesis), "waist" and "extension" (joints 1 and 3,
    assumed).

    ``path`` defaults to the packaged gains.yaml. The output saturation ``u_sat`` is the valves' input
    range ``u_max`` [V] (default: the packaged plant's ``valve.u_max``); a set may not give it itself.
    """
    data = _entries(Path(path) if path is not None else None)
    if gain_set not in data or gain_set == "velocity_estimate":
        sets = [k for k in data if k != "velocity_estimate"]
        raise ValueError(f"gain_set must be one of {sets}, got {gain_set!r}")
    entries = data[gain_set]
    names = [name for name in GAIN_NAMES if name != "u_sat"]
    missing = [name for name in names if name not in entries]
    if missing:
        raise ValueError(f"{gain_set}: missing gains {missing}")
    if "u_sat" in entries:
        raise ValueError(
            f"{gain_set}.u_sat is the plant's valve.u_max (unimate.yaml), not a gain of the file"
        )
    values = {name: _si(f"{gain_set}.{name}", entries[name]) for name in names}
    return Gains(**values, u_sat=valve_range() if u_max is None else float(u_max))


def load_velocity_window(path: str | Path | None = None) -> float:
    """Window (s) of the encoder-edge velocity estimate."""
    data = _entries(Path(path) if path is not None else None)
    window = _si("velocity_estimate.window", data["velocity_estimate"]["window"])
    if not window > 0.0:
        raise ValueError(f"velocity_estimate.window must be > 0, got {window}")
    return window


def law_id(law: str) -> int:
    """Index of ``law`` in :data:`LAWS`; ``ValueError`` for an unknown name."""
    if law not in LAWS:
        raise ValueError(f"law must be one of {', '.join(LAWS)}, got {law!r}")
    return LAWS.index(law)


def gains_vector(gains: Gains) -> np.ndarray:
    """The gains as the float64 vector the kernels read (order of :data:`GAIN_NAMES`)."""
    return np.array([getattr(gains, name) for name in GAIN_NAMES], dtype=np.float64)


#: A running controller's gain may be retuned within this factor of the value it started with (either
#: way); a gain that started at 0 (a term switched off) stays 0. Larger changes need a restart, which
#: applies the start-up bounds (:func:`gain_bounds`): nobody on the domain can loosen a controller to an
#: absurd value at run time (k_p = 1e12 was accepted).
RETUNE_FACTOR = 4.0


def check_retune(name: str, start: float, value: float, factor: float = RETUNE_FACTOR) -> None:
    """ValueError unless ``value`` is within ``factor`` of ``start`` (both ways; 0 stays 0)."""
    start, value = float(start), float(value)
    if value == start:
        return
    if start == 0.0:
        raise ValueError(f"{name} started at 0 (switched off) and stays 0 while running, got {value:g}")
    low, high = sorted((start / factor, start * factor))
    if not (math.isfinite(value) and low <= value <= high):
        raise ValueError(
            f"{name} may be retuned at run time within {factor:g}x of its start value {start:g}: "
            f"[{low:g}, {high:g}], got {value:g} (restart the node for more)"
        )


def gain_bounds(
    resolution: float, period: float, u_max: float | None = None
) -> dict[str, tuple[float, float]]:
    """Physical upper bounds of a joint's position-control gains (``hydro.control.gains.Gains`` names).

    - k_p ≤ u_max / one encoder count: above it a single count of error saturates the valve, the loop is
      bang-bang (joint 2: 3 V / 0.028° = 6139 V/rad; the thesis runs 950-1200);
    - k_i, k_i_pi ≤ u_max / (one count · one period): above it one count of error held for one period swings
      the integral term over the valve's whole range (joint 2 at 2 ms: 3.1e6; the thesis runs 38 000);
    - voltages ≤ u_max.

    ``u_max`` defaults to the packaged plant's valves' (:func:`valve_range`); :func:`gain_rule` says each
    rule in words.
    """
    u_max = valve_range() if u_max is None else u_max
    count = float(resolution)
    return {
        "k_p": (0.0, u_max / count),
        "k_i": (0.0, u_max / (count * period)),
        "k_i_pi": (0.0, u_max / (count * period)),
        **{name: (0.0, u_max) for name in ("u_lower", "u_upper", "u_min", "u_0", "u_sat")},
    }


def gain_rule(name: str, u_max: float | None = None) -> str:
    """The physical rule behind :func:`gain_bounds`' bound of gain ``name``, in words."""
    u_max = valve_range() if u_max is None else u_max
    per_period = f"one encoder count of error over one control period may move the output at most {u_max:g} V"
    rules = {"k_p": f"one encoder count of error may ask for at most {u_max:g} V", "k_i": per_period,
             "k_i_pi": per_period}  # fmt: skip
    return rules.get(name, f"at most the valves' rated {u_max:g} V")
