"""The thesis's target impedances by study name, from ``impedance.yaml`` (value, unit, source per entry)."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import yaml

from hydro.impedance.target import FORMS, TargetImpedance

DEFAULTS_PATH = Path(__file__).with_name("impedance.yaml")


@cache
def _defaults_file() -> dict[str, dict[str, Any]]:
    with DEFAULTS_PATH.open(encoding="utf-8") as stream:
        loaded: dict[str, dict[str, Any]] = yaml.safe_load(stream)
    return loaded


def target_names() -> list[str]:
    """The named target impedances of ``impedance.yaml``, sorted."""
    return sorted(_defaults_file()["targets"])


def target_values(name: str) -> dict[str, Any]:
    """The entries of target ``name`` as plain values (``form``, ``M``, ``K``, ``zeta`` or ``C``)."""
    targets = _defaults_file()["targets"]
    if name not in targets:
        raise ValueError(f"unknown target impedance {name!r}; known: {sorted(targets)}")
    return {key: entry["value"] for key, entry in targets[name].items()}


def study_target(name: str, form: str | None = None) -> TargetImpedance:
    """Return the target impedance of study ``name``, optionally with another ``form``.

    ``name`` is one of ``free_space``, ``force_tracking``, ``interrupted_circle``, ``force_regulation``.
    """
    values = target_values(name)
    if form is not None:
        values["form"] = form
    return TargetImpedance.from_mapping(values)


def regulation_form(modifier: str) -> str:
    """The target impedance form the thesis pairs with force-reference modifier ``modifier`` in ch. 5."""
    forms = _defaults_file()["regulation_forms"]
    if modifier not in forms:
        raise ValueError(f"unknown modifier {modifier!r}; known: {sorted(forms)}")
    form = str(forms[modifier]["value"])
    assert form in FORMS
    return form
