"""The numba decorator of the plant's per-step kernels, typed so mypy still checks their signatures."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable, Sequence
from pathlib import Path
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


def inline_kernel(function: _F) -> _F:
    """:func:`kernel` inlined into its compiled callers (``inline="always"``, numba's IR inlining).

    For the helpers of the step loop: a call that is not inlined costs the reference counting of every
    array it is passed (an atomic increment and decrement each) and stops LLVM from sharing work across it;
    inlined, :func:`hydro.plant.simulator.advance_steps` is one function. The arithmetic is the same
    (no fast-math; LLVM does not reorder floating-point operations without it), so are the floats.
    The callers here are ``error_model="numpy"`` kernels too, so division semantics do not change.
    """
    return cast(_F, numba.njit(cache=True, error_model="numpy", inline="always")(function))


def step_kernel(function: _F) -> _F:
    """:func:`kernel` without numba's reference counting (``_nrt=False``), for a loop that allocates nothing.

    numba counts references to every array a compiled function binds, with an atomic increment and
    decrement (``NRT_incref``/``NRT_decref``) each time an array is passed to an inlined helper: in the
    plant's step loop, dozens per step, as much as its hydraulics. Without the runtime the function cannot
    allocate (compilation fails if it tries) nor return an array; it reads and writes the caller's arrays,
    whose references the caller holds. Its helpers must be inlined (:func:`inline_kernel`) to be compiled
    the same way. ``_nrt`` is a numba compiler option (``numba.core.options``), not in its documented API.
    """
    options: dict[str, Any] = {"cache": True, "error_model": "numpy", "_nrt": False}
    return cast(_F, numba.njit(**options)(function))


def loop_kernel(function: _F) -> _F:
    """Compile the closed loop ``function`` without numba's reference counting.

    A compiled closed loop without numba's reference counting (``_nrt=False``, as :func:`step_kernel`),
    with numba's default error model (a division by zero raises, as in the blocks it runs; they are
    inlined into it, ``inline="always"``, and compiled with the loop's options). It allocates nothing:
    the caller passes every array, scratch included.
    """
    options: dict[str, Any] = {"cache": True, "_nrt": False}
    return cast(_F, numba.njit(**options)(function))


def drop_stale_cache(module: Path, sources: Sequence[Path]) -> None:
    """Delete ``module``'s numba cache when one of ``sources`` (every file its kernels compile in) changed.

    numba invalidates a cached function only when its own source file changes, not when a jitted callee
    in another file does; a stale cache would silently run old code. The stamp is a hash of ``sources``.
    Under ``NUMBA_CACHE_DIR`` (numba's own layout, keyed by scripts/env.sh) nothing is done.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    try:
        digest = hashlib.sha256(b"".join(f.read_bytes() for f in sources)).hexdigest()
        cache = module.parent / "__pycache__"
        stamp = cache / f"{module.stem}.kernels.sha256"
        if stamp.is_file() and stamp.read_text(encoding="ascii") == digest:
            return
        for stale in cache.glob(f"{module.stem}.*.nb[ic]"):
            stale.unlink(missing_ok=True)
        cache.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest, encoding="ascii")
    except OSError:  # read-only install: numba then caches elsewhere or not at all
        return
