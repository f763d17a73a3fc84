"""Joint position controllers (thesis ch. 4.2).

``from hydro.control import JointControllers, LAWS, load_gains`` — names load lazily, so importing the
package (for example from the command line's registry) does not import numba and the kernels: a measured
start-up cost of 0.7 s for ``hydro.control.controller`` (median of 5 on the 2-core VM at load average 15,
CPU time).
"""

from __future__ import annotations

from typing import Any

__all__ = ["LAWS", "Gains", "JointControllers", "load_gains"]


def __getattr__(name: str) -> Any:
    if name == "JointControllers":
        from hydro.control import controller

        return controller.JointControllers
    if name in ("LAWS", "Gains", "load_gains"):
        from hydro.control import gains

        return getattr(gains, name)
    raise AttributeError(f"module 'hydro.control' has no attribute {name!r}")
