"""The numba decorator of the plant's per-step kernels, typed so mypy still checks their signatures."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

_F = TypeVar("_F", bound=Callable[..., Any])


def kernel(function: _F) -> _F:
    """``numba.njit(cache=True, error_model="numpy")``: compiled once, cached on disk.

    ``error_model="numpy"`` drops the zero-division checks numba adds to every float division (they
    cost a third of a plant step); the kernels divide only by quantities that are positive by
    construction (volumes, β/V conductance terms, determinants of a positive-definite matrix).
    """
    return cast(_F, numba.njit(cache=True, error_model="numpy")(function))
