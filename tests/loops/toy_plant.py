"""A deliberately crude stand-in plant for runner tests (NOT the Unimate model of ``hydro.plant``).

Per joint: velocity = k_v·(|u| − deadband)·sign(u) outside the deadband, else 0; positions are integrated
exactly and read through an encoder of resolution ``res``. Enough to exercise the runner's wiring.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ToyMeasurement:
    t: float
    q: np.ndarray


class ToyPlant:
    def __init__(self, res: np.ndarray, deadband: float = 0.9, k_v: float = 0.116) -> None:
        self.res = res
        self.deadband = deadband
        self.k_v = k_v
        self.q = np.zeros(len(res))
        self.time = 0.0

    def reset(self, q0: np.ndarray) -> None:
        self.q = np.array(q0, dtype=float)
        self.time = 0.0

    def advance(self, u: np.ndarray, duration: float) -> None:
        u = np.clip(u, -3.0, 3.0)
        speed = np.where(np.abs(u) > self.deadband, self.k_v * (u - np.sign(u) * self.deadband), 0.0)
        self.q = self.q + speed * duration
        self.time += duration

    def measure(self) -> ToyMeasurement:
        return ToyMeasurement(self.time, np.floor(self.q / self.res) * self.res)

    @property
    def true_state(self) -> np.ndarray:
        return self.q.copy()
