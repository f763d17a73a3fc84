"""The driver's safety layer (README.md): what reaches the valves, whatever the controllers ask.

Rules, in priority order, evaluated every control period:

1. A latched stop (e-stop input, or contact force above ``force_limit``) closes the valves (0 V) until reset.
2. A command older than ``watchdog_timeout`` (or none yet) closes the valves; a fresh command reopens them.
3. Otherwise the command, saturated at ±``u_max`` (the thesis's 3 V).

Closed valves are the hydraulic arm's safe state: a closed-centre valve at 0 V holds the actuator
(thesis ch. 3.3).
The same block runs in the driver node and in the in-process runner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class SafetyConfig:
    u_max: float = 3.0  # V, thesis ch. 3.1
    watchdog_timeout: float = 0.05  # s of missing commands before the valves close
    force_limit: float = 2500.0  # N; the thesis's simulations reach ~2000 N (3 cm into 70 kN/m)

    def __post_init__(self) -> None:
        for name in ("u_max", "watchdog_timeout", "force_limit"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be a finite number > 0, got {value}")


@dataclass
class SafetyState:
    latched: str = ""  # reason of a latched stop ("" = none)
    last_command: np.ndarray = field(default_factory=lambda: np.zeros(3))
    last_command_time: float = -math.inf
    watchdog_tripped: bool = True  # no command yet
    saturated: np.ndarray = field(default_factory=lambda: np.zeros(3, dtype=bool))


class Safety:
    """Decides the applied valve voltages from the last command, the time and the measured force."""

    def __init__(self, config: SafetyConfig) -> None:
        self.config = config
        self.state = SafetyState()

    def command(self, u: np.ndarray, t: float) -> None:
        """A valve command arrived at time ``t`` [s] (validated finite and 3-long by the caller)."""
        self.state.last_command = np.asarray(u, dtype=float).copy()
        self.state.last_command_time = t

    def estop(self, reason: str = "e-stop input") -> None:
        if not self.state.latched:
            self.state.latched = reason

    def reset(self) -> str:
        """Clear a latched stop; returns the reason that was cleared ("" if none)."""
        reason, self.state.latched = self.state.latched, ""
        return reason

    def applied(self, t: float, force: float) -> np.ndarray:
        """Valve voltages to apply over the period starting at ``t`` given the measured contact ``force``."""
        s, c = self.state, self.config
        if force > c.force_limit:
            self.estop(f"contact force {force:.0f} N above the limit {c.force_limit:.0f} N")
        s.watchdog_tripped = t - s.last_command_time > c.watchdog_timeout
        if s.latched or s.watchdog_tripped:
            s.saturated = np.zeros(3, dtype=bool)
            return np.zeros(3)
        s.saturated = np.abs(s.last_command) > c.u_max
        result: np.ndarray = np.clip(s.last_command, -c.u_max, c.u_max)
        return result
