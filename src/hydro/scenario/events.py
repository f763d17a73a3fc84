"""Plate events: the plate (5.1) changing during a run — how they are written and when they act.

A scenario file lists them under ``events`` (``[{t: s, x_e: …, k_e: …, c_e: …}]``, scenarios/README.md);
the simulated driver takes the same list as JSON in its ``plate_events`` parameter. Both are read by
:func:`parse_events`, the one set of rules. An event at time t acts from sample :func:`sample_at` (t) on:
it is applied when the plant is advanced from that sample (the force of that sample was measured on
the old plate), in the in-process loops and in the driver alike.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass

from hydro.base import checks
from hydro.base.clock import sample_at, sample_time

#: What an event may change: plate location x_e [m], stiffness k_e [N/m], damping c_e [N s/m].
PLATE_KEYS: tuple[str, ...] = ("x_e", "k_e", "c_e")


@dataclass(frozen=True)
class PlateChange:
    """New plate values: location x_e [m], stiffness k_e [N/m], damping c_e [N s/m]; None = unchanged."""

    x_e: float | None = None
    k_e: float | None = None
    c_e: float | None = None

    @property
    def changes(self) -> dict[str, float]:
        """The plate values the event sets, by key (:data:`PLATE_KEYS`)."""
        values = {"x_e": self.x_e, "k_e": self.k_e, "c_e": self.c_e}
        return {key: value for key, value in values.items() if value is not None}


@dataclass(frozen=True, kw_only=True)
class EventSpec(PlateChange):
    """At time ``t`` [s] change the plate."""

    t: float


@dataclass(frozen=True, kw_only=True)
class PlateEvent(PlateChange):
    """An event placed on the sample grid: applied before the plant advances from sample ``sample``."""

    sample: int


def parse_events(node: object, key: str = "events") -> tuple[EventSpec, ...]:
    """A list of ``{t, x_e?, k_e?, c_e?}`` mappings → events in time order (ValueError naming ``key``)."""
    if not isinstance(node, list):
        raise ValueError(
            f"{key} must be a list of {{t, x_e?, k_e?, c_e?}} entries, got {type(node).__name__}"
        )
    events = []
    for i, item in enumerate(node):
        where = f"{key}[{i}]"
        d = checks.mapping(where, item)
        unknown = sorted(set(d) - {"t", *PLATE_KEYS})
        if unknown:
            raise ValueError(f"{where}.{unknown[0]} is not a known key: an event holds t and at least one of "
                             f"{', '.join(PLATE_KEYS)}")  # fmt: skip
        if "t" not in d or len(d) < 2:
            raise ValueError(f"{where} needs t and at least one of {', '.join(PLATE_KEYS)}, got {dict(d)!r}")
        t = checks.finite(f"{where}.t", d["t"])
        if t < 0.0:
            raise ValueError(f"{where} needs t >= 0 [s], got {t}")
        values = {k: checks.finite(f"{where}.{k}", d[k]) for k in PLATE_KEYS if k in d}
        if values.get("k_e", 0.0) < 0.0 or values.get("c_e", 0.0) < 0.0:
            raise ValueError(f"{where}: k_e and c_e must be >= 0, got {dict(d)!r}")
        events.append(EventSpec(t=t, **values))
    return tuple(sorted(events, key=lambda e: e.t))


def events_from_json(text: str, key: str = "plate_events") -> tuple[EventSpec, ...]:
    """The driver's ``plate_events`` parameter (JSON text) → events, by the rules of :func:`parse_events`."""
    try:
        node = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{key} is not JSON: {exc}") from exc
    if not isinstance(node, list):
        raise ValueError(
            f"{key} must be a JSON list of {{t, x_e?, k_e?, c_e?}} objects, got {type(node).__name__}"
        )
    return parse_events(node, key)


def on_samples(events: Iterable[EventSpec], period: float) -> tuple[PlateEvent, ...]:
    """Each event at the sample it acts from (:func:`hydro.base.clock.sample_at`), in order."""
    return tuple(PlateEvent(x_e=e.x_e, k_e=e.k_e, c_e=e.c_e, sample=sample_at(e.t, period)) for e in events)


def events_to_json(events: Iterable[PlateEvent], period: float) -> str:
    """Events on the sample grid as the driver's ``plate_events`` parameter (t = the sample's t_k)."""
    return json.dumps([{"t": sample_time(e.sample, period), **e.changes} for e in events])
