"""The scenario file: one force/impedance run of the core, as validated frozen dataclasses.

The format is documented in ``scenarios/README.md``; :func:`load_scenario` reads a YAML file and refuses
bad input with a ``ValueError`` naming the key and the rule (``plate.k_e must be >= 0, got -1``).
:func:`run_scenario` runs it in process (:mod:`hydro.scenario.core`).

Top-level keys: ``name``, ``description``, ``duration`` [s], ``control_period`` [s] (default 0.002),
``seed``, ``plant``, ``plate``, ``controller``, ``impedance``, ``modifier``, ``task``, ``events``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from hydro.scenario.profiles import FORCE_PROFILES, POSITION_PROFILES, ForceProfile, PositionProfile

if TYPE_CHECKING:
    from hydro.impedance.target import TargetImpedance
    from hydro.scenario.core import ScenarioResult

#: Named starts relative to the plate: the force-axis offset x − x_e of the tool [m] (x positive into the
#: plate): just touching, 7 cm away, 3 cm into the surface (thesis 5.3.2).
STARTS: dict[str, float] = {"touching": 0.0, "gap_7cm": -0.07, "penetrated_3cm": 0.03}
GAIN_SETS: tuple[str, ...] = ("simulation", "experiment")
DEFAULT_PERIOD = 0.002
#: Horizontal distance of the tool from the waist axis for the named starts [m] (assumed: the arm
#: extended as in the thesis's force tests, d3 ≈ 1.25 m, SPEC §3).
DEFAULT_REACH = 1.25


@dataclass(frozen=True)
class PlantSpec:
    """Plant: parameter file (None = packaged), sensor noise [N] (None = file's), start."""

    params: Path | None = None
    sensor_noise: float | None = None
    start: str = "touching"  #: a key of STARTS, "q" or "xyz"
    start_q: tuple[float, float, float] | None = None  #: joints (rad, rad, m) when start == "q"
    start_xyz: tuple[float, float, float] | None = None  #: tool position [m] when start == "xyz"
    reach: float = DEFAULT_REACH


@dataclass(frozen=True)
class PlateSpec:
    """The plate (5.1): surface at x_e [m] on the force axis, stiffness k_e [N/m], damping c_e [N s/m]."""

    x_e: float = 0.13
    k_e: float = 70_000.0
    c_e: float = 0.0


@dataclass(frozen=True)
class ControllerSpec:
    """Joint positioners: law for joints 1–2 (joint 3 uses the same law with the ``extension`` gains),
    gain set, and per-gain overrides in SI (fields of ``hydro.control.gains.Gains``) for joints 1–2."""

    law: str = "npi"
    gains: str = "simulation"
    overrides: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class ImpedanceSpec:
    """Target impedance: a named study target (``hydro.impedance.targets``) with optional overrides, or a
    full explicit one. ``form`` None = the form the thesis pairs with the modifier."""

    target: str | None = "force_regulation"
    form: str | None = None
    M: Any = None
    zeta: Any = None
    C: Any = None
    K: Any = None


@dataclass(frozen=True)
class ModifierSpec:
    """Force-reference modifier by name with parameter overrides (``hydro.modifiers``)."""

    name: str = "none"
    parameters: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TaskSpec:
    """Force set-point profile and position reference of the free axes."""

    force: ForceProfile = field(default_factory=ForceProfile)
    position: PositionProfile = field(default_factory=PositionProfile)


@dataclass(frozen=True)
class EventSpec:
    """At time ``t`` [s] change the plate (any of x_e, k_e, c_e; None = unchanged)."""

    t: float
    x_e: float | None = None
    k_e: float | None = None
    c_e: float | None = None


@dataclass(frozen=True)
class Scenario:
    name: str
    duration: float
    description: str = ""
    control_period: float = DEFAULT_PERIOD
    seed: int = 0
    plant: PlantSpec = PlantSpec()
    plate: PlateSpec = PlateSpec()
    controller: ControllerSpec = ControllerSpec()
    impedance: ImpedanceSpec = ImpedanceSpec()
    modifier: ModifierSpec = ModifierSpec()
    task: TaskSpec = TaskSpec()
    events: tuple[EventSpec, ...] = ()

    @property
    def n_steps(self) -> int:
        return round(self.duration / self.control_period)

    def target_impedance(self) -> TargetImpedance:
        """The target impedance this scenario runs with (validated)."""
        from hydro.impedance.target import TargetImpedance
        from hydro.impedance.targets import _defaults_file, regulation_form

        spec = self.impedance
        values: dict[str, Any] = {}
        if spec.target is not None:
            values = {k: e["value"] for k, e in _defaults_file()["targets"][spec.target].items()}
        if spec.form is not None:
            values["form"] = spec.form
        elif spec.target in (None, "force_regulation"):
            values["form"] = regulation_form(self.modifier.name)
        for key in ("M", "K"):
            if getattr(spec, key) is not None:
                values[key] = getattr(spec, key)
        if spec.zeta is not None:
            values.pop("C", None)
            values["zeta"] = spec.zeta
        if spec.C is not None:
            values.pop("zeta", None)
            values["C"] = spec.C
        try:
            return TargetImpedance.from_mapping(values)
        except ValueError as error:
            raise ValueError(f"impedance: {error}") from error

    def with_(self, **changes: Any) -> Scenario:
        """A copy with top-level fields replaced (e.g. ``duration``), validated again."""
        import dataclasses

        new = dataclasses.replace(self, **changes)
        _check_scenario(new)
        return new


def run_scenario(scenario: Scenario) -> ScenarioResult:
    """Run ``scenario`` in process (plant + positioners + impedance filter + modifier)."""
    from hydro.scenario.core import run_scenario as run

    return run(scenario)


# ------------------------------------------------------------------------------------------------ loading
def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; relative ``plant.params`` paths are relative to the file."""
    file = Path(path)
    with file.open(encoding="utf-8") as stream:
        raw = yaml.safe_load(stream)
    return scenario_from_mapping(raw, base=file.parent)


def scenario_from_mapping(raw: object, base: Path | None = None) -> Scenario:
    top = _mapping(raw, "scenario")
    _keys(top, {"name", "description", "duration", "control_period", "seed", "plant", "plate",
                "controller", "impedance", "modifier", "task", "events"}, "")  # fmt: skip
    if "name" not in top or not isinstance(top["name"], str) or not top["name"]:
        raise ValueError("name must be a non-empty string")
    if "duration" not in top:
        raise ValueError("duration is required (s)")
    scenario = Scenario(
        name=top["name"],
        description=str(top.get("description", "")),
        duration=_positive(top["duration"], "duration"),
        control_period=_positive(top.get("control_period", DEFAULT_PERIOD), "control_period"),
        seed=_int(top.get("seed", 0), "seed"),
        plant=_plant(top.get("plant", {}), base),
        plate=_plate(top.get("plate", {})),
        controller=_controller(top.get("controller", {})),
        impedance=_impedance(top.get("impedance", {})),
        modifier=_modifier(top.get("modifier", {})),
        task=_task(top.get("task", {})),
        events=_events(top.get("events", [])),
    )
    _check_scenario(scenario)
    return scenario


def _check_scenario(s: Scenario) -> None:
    steps = s.duration / s.control_period
    if abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
        raise ValueError(
            f"duration must be a whole number (>= 1) of control periods ({s.control_period} s), "
            f"got {s.duration}"
        )
    for i, event in enumerate(s.events):
        if event.t > s.duration:
            raise ValueError(f"events[{i}].t must be <= duration ({s.duration} s), got {event.t}")
    s.target_impedance()  # validates the impedance section against the modifier
    from hydro.modifiers import make_modifier

    try:
        make_modifier(s.modifier.name, dict(s.modifier.parameters), period=s.control_period)
    except ValueError as error:
        raise ValueError(f"modifier: {error}") from error


def _plant(node: object, base: Path | None) -> PlantSpec:
    d = _mapping(node, "plant")
    _keys(d, {"params", "sensor_noise", "start", "reach"}, "plant.")
    params = None
    if d.get("params") is not None:
        params = Path(str(d["params"]))
        if not params.is_absolute() and base is not None:
            params = base / params
        if not params.is_file():
            raise ValueError(f"plant.params must name an existing file, got {str(params)!r}")
    noise = None if d.get("sensor_noise") is None else _nonnegative(d["sensor_noise"], "plant.sensor_noise")
    start = d.get("start", "touching")
    common: dict[str, Any] = {
        "params": params,
        "sensor_noise": noise,
        "reach": _positive(d.get("reach", DEFAULT_REACH), "plant.reach"),
    }
    if isinstance(start, str):
        if start not in STARTS:
            raise ValueError(
                f"plant.start must be one of {sorted(STARTS)} or {{q: [..]}} / {{xyz: [..]}}, got {start!r}"
            )
        return PlantSpec(start=start, **common)
    s = _mapping(start, "plant.start")
    if set(s) == {"q"}:
        return PlantSpec(start="q", start_q=_triple(s["q"], "plant.start.q"), **common)
    if set(s) == {"xyz"}:
        return PlantSpec(start="xyz", start_xyz=_triple(s["xyz"], "plant.start.xyz"), **common)
    raise ValueError(f"plant.start must be a named start or exactly one of q, xyz, got keys {sorted(s)}")


def _plate(node: object) -> PlateSpec:
    d = _mapping(node, "plate")
    _keys(d, {"x_e", "k_e", "c_e"}, "plate.")
    return PlateSpec(
        x_e=_finite(d.get("x_e", 0.13), "plate.x_e"),
        k_e=_nonnegative(d.get("k_e", 70_000.0), "plate.k_e"),
        c_e=_nonnegative(d.get("c_e", 0.0), "plate.c_e"),
    )


def _controller(node: object) -> ControllerSpec:
    from hydro.control.gains import GAIN_NAMES, LAWS

    d = _mapping(node, "controller")
    _keys(d, {"law", "gains", "overrides"}, "controller.")
    law = d.get("law", "npi")
    if law not in LAWS:
        raise ValueError(f"controller.law must be one of {list(LAWS)}, got {law!r}")
    gains = d.get("gains", "simulation")
    if gains not in GAIN_SETS:
        raise ValueError(f"controller.gains must be one of {list(GAIN_SETS)}, got {gains!r}")
    overrides = _mapping(d.get("overrides", {}), "controller.overrides")
    _keys(overrides, set(GAIN_NAMES), "controller.overrides.")
    values = {k: _finite(v, f"controller.overrides.{k}") for k, v in overrides.items()}
    from hydro.control.gains import load_gains

    try:
        load_gains(gains).with_(**values)
    except ValueError as error:
        raise ValueError(f"controller.overrides: {error}") from error
    return ControllerSpec(law, gains, values)


def _impedance(node: object) -> ImpedanceSpec:
    from hydro.impedance.targets import _defaults_file

    d = _mapping(node, "impedance")
    _keys(d, {"target", "form", "M", "zeta", "C", "K"}, "impedance.")
    named = sorted(_defaults_file()["targets"])
    target = d.get("target", "force_regulation" if not {"M", "K"} <= set(d) else None)
    if target is not None and target not in named:
        raise ValueError(f"impedance.target must be one of {named}, got {target!r}")
    if "zeta" in d and "C" in d:
        raise ValueError("impedance: give zeta or C, not both")
    if target is None and not ({"M", "K"} <= set(d) and ({"zeta", "C"} & set(d))):
        raise ValueError("impedance: without a named target give M, K and one of zeta, C")
    form = d.get("form")
    if form is not None and form not in ("a", "b", "c"):
        raise ValueError(f"impedance.form must be one of a, b, c (thesis 2.4a/b/c), got {form!r}")
    return ImpedanceSpec(target, form, d.get("M"), d.get("zeta"), d.get("C"), d.get("K"))


def _modifier(node: object) -> ModifierSpec:
    from hydro.modifiers import MODIFIERS

    d = _mapping(node, "modifier")
    _keys(d, {"name", "parameters"}, "modifier.")
    name = d.get("name", "none")
    if name not in MODIFIERS:
        raise ValueError(f"modifier.name must be one of {sorted(MODIFIERS)}, got {name!r}")
    return ModifierSpec(name, dict(_mapping(d.get("parameters", {}), "modifier.parameters")))


def _task(node: object) -> TaskSpec:
    d = _mapping(node, "task")
    _keys(d, {"force", "position"}, "task.")
    f = _mapping(d.get("force", {}), "task.force")
    _keys(f, {"profile", "value", "amplitude", "frequency", "start_time"}, "task.force.")
    kind = f.get("profile", "constant")
    if kind not in FORCE_PROFILES:
        raise ValueError(f"task.force.profile must be one of {list(FORCE_PROFILES)}, got {kind!r}")
    force = ForceProfile(
        kind=kind,
        value=_finite(f.get("value", 0.0), "task.force.value"),
        amplitude=_finite(f.get("amplitude", 0.0), "task.force.amplitude"),
        frequency=_nonnegative(f.get("frequency", 0.0), "task.force.frequency"),
        start_time=_nonnegative(f.get("start_time", 0.0), "task.force.start_time"),
    )
    if kind == "sine" and not force.frequency > 0.0:
        raise ValueError("task.force.frequency must be > 0 for a sine profile")
    p = _mapping(d.get("position", {}), "task.position")
    _keys(p, {"profile", "xyz", "center", "radius", "period", "phase_deg", "start_time"}, "task.position.")
    pkind = p.get("profile", "hold")
    if pkind not in POSITION_PROFILES:
        raise ValueError(f"task.position.profile must be one of {list(POSITION_PROFILES)}, got {pkind!r}")
    position = PositionProfile(kind=pkind)
    if pkind == "fixed":
        if "xyz" not in p:
            raise ValueError("task.position.xyz is required for the fixed profile")
        position = PositionProfile(kind=pkind, xyz=_triple(p["xyz"], "task.position.xyz"))
    elif pkind == "circle":
        if "center" not in p or "radius" not in p or "period" not in p:
            raise ValueError("task.position: the circle profile needs center, radius and period")
        position = PositionProfile(
            kind=pkind,
            center=_triple(p["center"], "task.position.center"),
            radius=_positive(p["radius"], "task.position.radius"),
            period=_positive(p["period"], "task.position.period"),
            phase=math.radians(_finite(p.get("phase_deg", 90.0), "task.position.phase_deg")),
            start_time=_nonnegative(p.get("start_time", 0.0), "task.position.start_time"),
        )
    return TaskSpec(force, position)


def _events(node: object) -> tuple[EventSpec, ...]:
    if not isinstance(node, list):
        raise ValueError(f"events must be a list, got {type(node).__name__}")
    events = []
    for i, item in enumerate(node):
        d = _mapping(item, f"events[{i}]")
        _keys(d, {"t", "x_e", "k_e", "c_e"}, f"events[{i}].")
        if "t" not in d or len(d) < 2:
            raise ValueError(f"events[{i}] needs t and at least one of x_e, k_e, c_e")
        events.append(
            EventSpec(
                t=_nonnegative(d["t"], f"events[{i}].t"),
                x_e=None if "x_e" not in d else _finite(d["x_e"], f"events[{i}].x_e"),
                k_e=None if "k_e" not in d else _nonnegative(d["k_e"], f"events[{i}].k_e"),
                c_e=None if "c_e" not in d else _nonnegative(d["c_e"], f"events[{i}].c_e"),
            )
        )
    return tuple(sorted(events, key=lambda e: e.t))


# ------------------------------------------------------------------------------------------------ rules
def _mapping(node: object, key: str) -> Mapping[str, Any]:
    if node is None:
        return {}
    if not isinstance(node, Mapping):
        raise ValueError(f"{key} must be a mapping, got {type(node).__name__}")
    return node


def _keys(node: Mapping[str, Any], allowed: set[str], prefix: str) -> None:
    unknown = sorted(set(node) - allowed)
    if unknown:
        raise ValueError(f"{prefix}{unknown[0]} is not a known key (known: {', '.join(sorted(allowed))})")


def _finite(value: object, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{key} must be a number, got {value!r}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{key} must be finite, got {value!r}")
    return number


def _positive(value: object, key: str) -> float:
    number = _finite(value, key)
    if not number > 0.0:
        raise ValueError(f"{key} must be > 0, got {number}")
    return number


def _nonnegative(value: object, key: str) -> float:
    number = _finite(value, key)
    if number < 0.0:
        raise ValueError(f"{key} must be >= 0, got {number}")
    return number


def _int(value: object, key: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"{key} must be a non-negative integer, got {value!r}")
    return value


def _triple(value: object, key: str) -> tuple[float, float, float]:
    if not isinstance(value, list | tuple) or len(value) != 3:
        raise ValueError(f"{key} must be a list of 3 numbers, got {value!r}")
    a, b, c = (_finite(v, f"{key}[{i}]") for i, v in enumerate(value))
    return (a, b, c)
