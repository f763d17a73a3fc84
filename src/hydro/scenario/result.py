"""The time series of one scenario run, however it ran.

It ran in process (``hydro.loops.build``) or through the node graph, read back from its bag
(``hydro.graph.run.result_from_bag``); the metrics are defined once on it (``hydro.scenario.metrics``).
Axis and signs: docs/conventions.md.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np

from hydro.scenario.metrics import Metrics, force_metrics


@dataclass(frozen=True)
class ScenarioResult:
    """Time series of one scenario run, one row per control period k (sample t_k, set-points for it)."""

    t: np.ndarray  #: (n,) s
    f: np.ndarray  #: (n,) measured force, N (≥ 0 in compression)
    f_r: np.ndarray  #: (n,) force set-point of the task, N
    f_ref: np.ndarray  #: (n,) force set-point fed to the filter (pre-amplified / identification phases), N
    x: np.ndarray  #: (n,) true tool position on the force axis (x = −z), m
    x_r: np.ndarray  #: (n,) position reference on the force axis, m
    x_d: np.ndarray  #: (n,) filter output X_d on the force axis, m
    p: np.ndarray  #: (n, 3) true tool position, base frame, m
    reference: np.ndarray  #: (n, 3) position reference of the free axes, base frame, m
    q: np.ndarray  #: (n, 3) encoder joint positions
    q_d: np.ndarray  #: (n, 3) joint set-points
    u: np.ndarray  #: (n, 3) valve commands, V
    x_e_hat: np.ndarray  #: (n,) plate location estimate, m (NaN without one)
    k_e_hat: np.ndarray  #: (n,) plate stiffness estimate, N/m (NaN without one)
    status: np.ndarray  #: (n,) joint set-point status bits (clamping)
    x_e: float  #: true plate location at the end, m
    k_e: float  #: true plate stiffness at the end, N/m
    sensor_noise: float  #: sensor noise amplitude, N
    settle_from: float  #: time the last set-point change starts (step/sine start), s

    def save_npz(self, path: str | Path) -> Path:
        """Write every field to a compressed ``.npz`` at ``path``; return the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, Any] = {f.name: np.asarray(getattr(self, f.name)) for f in fields(self)}
        np.savez_compressed(path, **arrays)
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> ScenarioResult:
        """Read a result written by :meth:`save_npz`."""
        with np.load(path) as data:
            values: dict[str, Any] = {}
            for f in fields(cls):
                value = data[f.name]
                values[f.name] = float(value) if value.ndim == 0 else value
            return cls(**values)

    def metrics(self) -> Metrics:
        """Force metrics of the run (:func:`hydro.scenario.metrics.force_metrics`)."""
        return force_metrics(self)
