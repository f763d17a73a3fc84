"""The simulated Unimate MK-II 2000 (thesis ch. 3).

``from hydro.plant import Plant, load_params`` — the names load lazily, so importing the package (for
example from the command line's registry) does not import numba and the kernels: a measured start-up cost
of 0.7 s for ``hydro.plant.unimate`` against 0.06 s for Python itself (median of 5 on the 2-core VM at
load average 15, CPU time).
"""

from __future__ import annotations

from typing import Any

__all__ = ["Measurement", "Plant", "PlantParams", "load_params"]


def __getattr__(name: str) -> Any:
    if name in ("Plant", "Measurement"):
        from hydro.plant import unimate

        return getattr(unimate, name)
    if name in ("PlantParams", "load_params"):
        from hydro.plant import params

        return getattr(params, name)
    raise AttributeError(f"module 'hydro.plant' has no attribute {name!r}")
