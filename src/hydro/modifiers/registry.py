"""Modifiers by name, with their defaults from ``modifiers.yaml`` (value, unit, source per entry)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import Any

import yaml

from hydro.base.clock import CONTROL_PERIOD
from hydro.modifiers.base import Modifier
from hydro.modifiers.direct_adaptive import DirectAdaptive
from hydro.modifiers.indirect_adaptive import IndirectAdaptive
from hydro.modifiers.integral import Integral, RateVaryingIntegral
from hydro.modifiers.offline_identification import OfflineIdentification
from hydro.modifiers.static import KnownEnvironment, PlainPbic

DEFAULTS_PATH = Path(__file__).with_name("modifiers.yaml")

MODIFIERS: dict[str, type[Modifier]] = {
    cls.name: cls
    for cls in (
        PlainPbic,
        KnownEnvironment,
        OfflineIdentification,
        IndirectAdaptive,
        DirectAdaptive,
        Integral,
        RateVaryingIntegral,
    )
}


@cache
def _defaults_file() -> dict[str, dict[str, dict[str, Any]]]:
    with DEFAULTS_PATH.open(encoding="utf-8") as stream:
        loaded: dict[str, dict[str, dict[str, Any]]] = yaml.safe_load(stream)
    return loaded


def parameter_entries(name: str) -> dict[str, dict[str, Any]]:
    """Return the ``modifiers.yaml`` entries of modifier ``name`` as written (copies).

    Per parameter: its ``value``, ``unit``, ``source`` and tune bounds.
    """
    if name not in MODIFIERS:
        raise ValueError(f"unknown modifier {name!r}; known: {sorted(MODIFIERS)}")
    return {key: dict(entry) for key, entry in _defaults_file().get(name, {}).items()}


def default_parameters(name: str) -> dict[str, Any]:
    """The YAML defaults of modifier ``name`` as plain values (units and sources stripped)."""
    return {key: entry["value"] for key, entry in parameter_entries(name).items()}


def location_keys(name: str) -> tuple[str, ...]:
    """Return the parameters of modifier ``name`` that are positions along the force axis.

    They are marked ``location: true`` in ``modifiers.yaml``: positions in the simulator's frame (its start,
    its plate), which move with the arm on another driver (:func:`relocated`).
    """
    return tuple(key for key, entry in parameter_entries(name).items() if entry.get("location"))


def relocated(name: str, values: Mapping[str, Any], offset: float) -> dict[str, Any]:
    """Return ``values`` with every location of modifier ``name`` moved by ``offset`` [m].

    ``offset`` is the arm's first force-axis tool position less the scenario's start (an external driver:
    the scenario's plate estimate "2 cm below the start" stays 2 cm below the arm's start). A null location
    stays null (it is taken from the arm at the reset anyway); a pair (bounds) moves as a whole; the other
    values are returned unchanged. ValueError if ``offset`` is not finite.
    """
    if not math.isfinite(offset):
        raise ValueError(f"a location offset must be finite, got {offset!r}")
    moved = dict(values)
    for key in location_keys(name):
        value = moved.get(key)
        if value is None:
            continue
        if isinstance(value, list | tuple):
            moved[key] = [float(v) + offset for v in value]
        else:
            moved[key] = float(value) + offset
    return moved


def regulation_start(name: str, parameters: Mapping[str, Any] | None = None) -> float:
    """Return when modifier ``name`` with ``parameters`` (defaults when None) starts regulating f_r [s]."""
    return MODIFIERS[name].regulation_start({**default_parameters(name), **(parameters or {})})


def make_modifier(
    name: str,
    overrides: dict[str, Any] | None = None,
    *,
    period: float = CONTROL_PERIOD,
    target_stiffness: float | None = None,
) -> Modifier:
    """Build modifier ``name`` from its defaults updated with ``overrides``.

    ``target_stiffness``: the filter's K along the force axis [N/m]; it replaces the YAML value for the
    modifiers that need it unless ``overrides`` names it. Unknown names or keys, and values that break a
    rule, raise ``ValueError`` with the reason.
    """
    parameters = default_parameters(name)
    overrides = dict(overrides or {})
    unknown = set(overrides) - set(parameters)
    if unknown:
        raise ValueError(
            f"unknown parameters {sorted(unknown)} for modifier {name!r}; known: {sorted(parameters)}"
        )
    needs_stiffness = "target_stiffness" in parameters and "target_stiffness" not in overrides
    if target_stiffness is not None and needs_stiffness:
        parameters["target_stiffness"] = target_stiffness
    parameters.update(overrides)
    try:
        return MODIFIERS[name](period=period, **parameters)
    except TypeError as error:  # a wrong type deep in a rule, reported as a parameter problem
        raise ValueError(f"bad parameters for modifier {name!r}: {error}") from error
