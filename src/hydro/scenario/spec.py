"""The scenario file: one force/impedance run of the core, as validated frozen dataclasses.

The format is documented in ``scenarios/README.md``; :func:`load_scenario` reads a YAML file and refuses
bad input with a one-line ``ValueError`` naming the file, the key and the rule
(``benchmark.yaml: plate.k_e must be >= 0, got -1.0``). What a scenario wires together — plant, blocks,
task, events — is resolved once by :func:`hydro.scenario.wiring.resolve`.

Top-level keys: ``name``, ``description``, ``duration`` [s], ``control_period`` [s] (default
``hydro.base.clock.CONTROL_PERIOD``), ``seed``, ``plant``, ``plate``, ``controller``, ``impedance``,
``modifier``, ``task``, ``events``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hydro.base import checks
from hydro.base.clock import CONTROL_PERIOD, PERIOD_RANGE
from hydro.control.gains import GAIN_NAMES, LAWS, load_gains
from hydro.impedance.force_axis import AXIS
from hydro.impedance.target import FORMS, TargetImpedance
from hydro.impedance.targets import regulation_form, target_names, target_values
from hydro.modifiers.registry import MODIFIERS, default_parameters, make_modifier
from hydro.plant.params import load_params
from hydro.scenario.events import EventSpec, parse_events
from hydro.scenario.profiles import (
    FORCE_PROFILES,
    POSITION_PROFILES,
    ForceProfile,
    PositionProfile,
    check_force_profile,
)

#: Named starts relative to the plate: the force-axis offset x − x_e of the tool [m] (x positive into the
#: plate): just touching, 7 cm away, 3 cm into the surface (thesis 5.3.2).
STARTS: dict[str, float] = {"touching": 0.0, "gap_7cm": -0.07, "penetrated_3cm": 0.03}
#: Largest ``plant.start: {gap: d}`` [m] (assumed: 1 m is far more than any thesis test asks for — 7 cm,
#: 5.6.2 — and catches a value written in cm; not a limit of the plant: IK refuses an unreachable start).
MAX_START_GAP = 1.0
GAIN_SETS: tuple[str, ...] = ("simulation", "experiment")
#: Horizontal distance of the tool from the waist axis for the named starts [m] (assumed: the arm
#: extended as in the thesis's force tests, d3 ≈ 1.25 m; docs/assumptions.md).
DEFAULT_REACH = 1.25
#: Longest run a scenario may ask for, in control periods: one hour at T = 2 ms. An in-process run keeps
#: about 650 B of signals per sample (measured: 2000 s of the benchmark peaked at 0.8 GB, 200 s at
#: 0.22 GB), so this is ≈ 1.2 GB; a longer run would rather be split.
MAX_SAMPLES = 1_800_000


@dataclass(frozen=True)
class PlantSpec:
    """Plant: parameter file (None = packaged), sensor noise [N] (None = file's), start."""

    params: Path | None
    sensor_noise: float | None
    start: str  #: a key of STARTS, "q", "xyz" or "gap"
    start_q: tuple[float, float, float] | None  #: joints (rad, rad, m) when start == "q"
    start_xyz: tuple[float, float, float] | None  #: tool position [m] when start == "xyz"
    reach: float
    start_gap: float | None = None  #: distance of the tool above the plate [m] when start == "gap"


@dataclass(frozen=True)
class PlateSpec:
    """The plate (5.1): surface at x_e [m] on the force axis, stiffness k_e [N/m], damping c_e [N s/m].

    Keys the file omits are the plant parameter file's ``plate`` section (the thesis's benchmark plate).
    """

    x_e: float
    k_e: float
    c_e: float


@dataclass(frozen=True)
class ControllerSpec:
    """Joint positioners: law, gain set and per-gain overrides.

    The law is for joints 1–2 (joint 3 uses the same law with the ``extension`` gains); the per-gain
    overrides are in SI (fields of ``hydro.control.gains.Gains``) for joints 1–2.
    """

    law: str
    gains: str
    overrides: Mapping[str, float]


#: A target impedance entry as the file gives it: one value for the three axes or one per axis.
AxisValues = float | tuple[float, ...]


@dataclass(frozen=True)
class ImpedanceSpec:
    """Target impedance: a named study target with optional overrides, or a full explicit one.

    The named study targets are ``hydro.impedance.targets``. ``form`` None = the form the thesis pairs
    with the modifier.
    """

    target: str | None
    form: str | None
    M: AxisValues | None
    zeta: AxisValues | None
    C: AxisValues | None
    K: AxisValues | None


#: A modifier parameter as a file gives it (``modifiers.yaml``: numbers, a flag, [lower, upper], null).
ParameterValue = float | bool | tuple[float, ...] | list[float] | None


@dataclass(frozen=True)
class ModifierSpec:
    """Force-reference modifier by name with parameter overrides (``hydro.modifiers``)."""

    name: str
    parameters: Mapping[str, ParameterValue]


@dataclass(frozen=True)
class TaskSpec:
    """Force set-point profile and position reference of the free axes."""

    force: ForceProfile
    position: PositionProfile


@dataclass(frozen=True)
class Scenario:
    """A validated scenario: plant, plate, controllers, impedance, modifier, task and events."""

    name: str
    duration: float
    description: str
    control_period: float
    seed: int
    plant: PlantSpec
    plate: PlateSpec
    controller: ControllerSpec
    impedance: ImpedanceSpec
    modifier: ModifierSpec
    task: TaskSpec
    events: tuple[EventSpec, ...]

    @property
    def n_steps(self) -> int:
        """The number of control periods in ``duration``."""
        return round(self.duration / self.control_period)

    def target_impedance(self) -> TargetImpedance:
        """The target impedance this scenario runs with (validated)."""
        spec = self.impedance
        values: dict[str, Any] = {}
        if spec.target is not None:
            values = target_values(spec.target)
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

    def modifier_parameters(self) -> dict[str, ParameterValue] | None:
        """Return the modifier's complete parameters, or None when the scenario has no modifier block.

        The parameters are ``modifiers.yaml``'s defaults, the filter's K along the force axis where the law
        needs it, the scenario's overrides — or None: the scenario has no modifier block. That is plain
        PBIC (``none``) with a moving position reference: the filter then follows the reference on all
        three axes and the force error acts along z (thesis 4.3.3).
        """
        name = self.modifier.name
        if name == "none" and self.task.position.kind != "hold":
            if self.modifier.parameters:
                raise ValueError(
                    "modifier.parameters: plain PBIC following a moving position reference takes none"
                )
            return None
        parameters: dict[str, ParameterValue] = dict(default_parameters(name))
        if "target_stiffness" in parameters:
            parameters["target_stiffness"] = float(self.target_impedance().K[AXIS])
        parameters.update(self.modifier.parameters)
        return parameters

    def with_(self, **changes: Any) -> Scenario:
        """A copy with top-level fields replaced (e.g. ``duration``), validated again."""
        new = dataclasses.replace(self, **changes)
        _check_scenario(new)
        return new


# ------------------------------------------------------------------------------------------------ loading
def write_copy(
    source: Path, folder: Path, duration: float | None = None, period: float | None = None
) -> Path:
    """Write scenario file ``source`` into ``folder``, its ``duration`` and/or ``control_period`` replaced.

    Return the copy's path (``T<period>ms-<name>`` when the period is replaced). Nothing is checked here:
    load the copy to apply the scenario's rules.
    """
    import yaml

    data = yaml.safe_load(source.read_text())
    if duration is not None:
        data["duration"] = float(duration)
    if period is not None:
        data["control_period"] = float(period)
    path = folder / f"{'' if period is None else f'T{period * 1e3:g}ms-'}{source.name}"
    path.write_text(yaml.safe_dump(data))
    return path


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file; relative ``plant.params`` paths are relative to the file.

    Every problem — no such file, a directory, unreadable, not YAML, a bad value — is one ``ValueError``
    line that names the file.
    """
    file = Path(path)
    raw = checks.yaml_file(file, "scenario file")
    try:
        return scenario_from_mapping(raw, base=file.parent)
    except ValueError as exc:
        raise ValueError(f"{file}: {exc}") from None


def scenario_from_mapping(raw: object, base: Path | None = None) -> Scenario:
    """Validate a parsed scenario file ``raw``; relative ``plant.params`` paths are relative to ``base``."""
    top = checks.mapping("scenario", raw)
    checks.known_keys(top, {"name", "description", "duration", "control_period", "seed", "plant", "plate",
                            "controller", "impedance", "modifier", "task", "events"}, "")  # fmt: skip
    if "name" not in top or not isinstance(top["name"], str) or not top["name"]:
        raise ValueError("name must be a non-empty string")
    if "duration" not in top:
        raise ValueError("duration is required (s)")
    plant = _plant(top.get("plant", {}), base)
    scenario = Scenario(
        name=top["name"],
        description=str(top.get("description", "")),
        duration=checks.positive("duration", top["duration"]),
        control_period=_period(top.get("control_period", CONTROL_PERIOD)),
        seed=checks.count("seed", top.get("seed", 0)),
        plant=plant,
        plate=_plate(top.get("plate", {}), plant.params),
        controller=_controller(top.get("controller", {})),
        impedance=_impedance(top.get("impedance", {})),
        modifier=_modifier(top.get("modifier", {})),
        task=_task(top.get("task", {})),
        events=parse_events(top.get("events", []), "events"),
    )
    _check_scenario(scenario)
    return scenario


def samples_in(key: str, seconds: float, period: float) -> int:
    """Return how many control periods of ``period`` [s] a run of ``seconds`` holds.

    Refused (ValueError naming ``key``) unless > 0 and at most :data:`MAX_SAMPLES` — checked before
    anything is built.
    """
    if not (math.isfinite(seconds) and seconds > 0.0) or seconds / period > MAX_SAMPLES:
        raise ValueError(
            f"{key} must be > 0 and at most {MAX_SAMPLES} control periods ({MAX_SAMPLES * period:g} s "
            f"at T = {period} s: about 650 B of signals per sample in process), got {seconds:g} s"
        )
    return max(1, round(seconds / period))


def _check_scenario(s: Scenario) -> None:
    samples_in("duration", s.duration, s.control_period)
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
    parameters = s.modifier_parameters()
    if parameters is not None:
        try:
            make_modifier(s.modifier.name, parameters, period=s.control_period)
        except ValueError as error:
            raise ValueError(f"modifier: {error}") from error


def _period(value: object) -> float:
    period = checks.positive("control_period", value)
    low, high = PERIOD_RANGE
    if not low <= period <= high:
        raise ValueError(f"control_period must be in [{low:g}, {high:g}] s, got {period:g}")
    return period


def _plant(node: object, base: Path | None) -> PlantSpec:
    d = checks.mapping("plant", node)
    checks.known_keys(d, {"params", "sensor_noise", "start", "reach"}, "plant.")
    params = None
    if d.get("params") is not None:
        params = Path(str(d["params"]))
        if not params.is_absolute() and base is not None:
            params = base / params
        if not params.is_file():
            raise ValueError(f"plant.params must name an existing file, got {str(params)!r}")
    noise = (
        None if d.get("sensor_noise") is None else checks.nonnegative("plant.sensor_noise", d["sensor_noise"])
    )
    start = d.get("start", "touching")
    reach = checks.positive("plant.reach", d.get("reach", DEFAULT_REACH))
    if isinstance(start, str):
        if start not in STARTS:
            raise ValueError(
                f"plant.start must be one of {sorted(STARTS)} or {{q: [..]}} / {{xyz: [..]}} / {{gap: m}}, "
                f"got {start!r}"
            )
        return PlantSpec(params, noise, start, None, None, reach)
    s = checks.mapping("plant.start", start)
    if set(s) == {"q"}:
        return PlantSpec(params, noise, "q", checks.triple("plant.start.q", s["q"]), None, reach)
    if set(s) == {"xyz"}:
        return PlantSpec(params, noise, "xyz", None, checks.triple("plant.start.xyz", s["xyz"]), reach)
    if set(s) == {"gap"}:
        return PlantSpec(params, noise, "gap", None, None, reach, _start_gap(s["gap"]))
    raise ValueError(f"plant.start must be a named start or exactly one of q, xyz, gap, got keys {sorted(s)}")


def _start_gap(value: object) -> float:
    """Return ``plant.start.gap``, validated.

    The tool this far above the plate surface along the force axis [m], ≥ 0 and at most
    :data:`MAX_START_GAP` (a start inside the plate is ``penetrated_3cm``, or ``q`` / ``xyz``).
    """
    gap = checks.finite("plant.start.gap", value)
    if not 0.0 <= gap <= MAX_START_GAP:
        raise ValueError(
            f"plant.start.gap must be in [0, {MAX_START_GAP:g}] m (the tool's distance above the plate), "
            f"got {gap:g}"
        )
    return gap


def _plate(node: object, plant_file: Path | None) -> PlateSpec:
    d = checks.mapping("plate", node)
    checks.known_keys(d, {"x_e", "k_e", "c_e"}, "plate.")
    plant = load_params(plant_file) if set(d) != {"x_e", "k_e", "c_e"} else None
    return PlateSpec(
        x_e=checks.finite("plate.x_e", d["x_e"] if "x_e" in d or plant is None else plant.x_e),
        k_e=checks.nonnegative("plate.k_e", d["k_e"] if "k_e" in d or plant is None else plant.k_e),
        c_e=checks.nonnegative("plate.c_e", d["c_e"] if "c_e" in d or plant is None else plant.c_e),
    )


def _controller(node: object) -> ControllerSpec:
    d = checks.mapping("controller", node)
    checks.known_keys(d, {"law", "gains", "overrides"}, "controller.")
    law = d.get("law", "npi")
    if law not in LAWS:
        raise ValueError(f"controller.law must be one of {list(LAWS)}, got {law!r}")
    gains = d.get("gains", "simulation")
    if gains not in GAIN_SETS:
        raise ValueError(f"controller.gains must be one of {list(GAIN_SETS)}, got {gains!r}")
    overrides = checks.mapping("controller.overrides", d.get("overrides", {}))
    checks.known_keys(overrides, set(GAIN_NAMES), "controller.overrides.")
    values = {k: checks.finite(f"controller.overrides.{k}", v) for k, v in overrides.items()}
    try:
        load_gains(gains).with_(**values)
    except ValueError as error:
        raise ValueError(f"controller.overrides: {error}") from error
    return ControllerSpec(law, gains, values)


def _impedance(node: object) -> ImpedanceSpec:
    d = checks.mapping("impedance", node)
    checks.known_keys(d, {"target", "form", "M", "zeta", "C", "K"}, "impedance.")
    named = target_names()
    target = d.get("target", "force_regulation" if not {"M", "K"} <= set(d) else None)
    if target is not None and target not in named:
        raise ValueError(f"impedance.target must be one of {named}, got {target!r}")
    if "zeta" in d and "C" in d:
        raise ValueError("impedance: give zeta or C, not both")
    if target is None and not ({"M", "K"} <= set(d) and ({"zeta", "C"} & set(d))):
        raise ValueError("impedance: without a named target give M, K and one of zeta, C")
    form = d.get("form")
    if form is not None and form not in FORMS:
        raise ValueError(f"impedance.form must be one of a, b, c (thesis 2.4a/b/c), got {form!r}")
    values = {key: _axis_values(f"impedance.{key}", d.get(key)) for key in ("M", "zeta", "C", "K")}
    return ImpedanceSpec(target, form, **values)


def _axis_values(key: str, value: object) -> AxisValues | None:
    """One number or one per axis [x, y, z] (the rules of each quantity: ``TargetImpedance``)."""
    if value is None:
        return None
    if isinstance(value, list | tuple):
        if len(value) != 3:
            raise ValueError(f"{key} must be a number or a list of 3 numbers (x, y, z), got {value!r}")
        return tuple(checks.finite(f"{key}[{i}]", v) for i, v in enumerate(value))
    return checks.finite(key, value)


def _modifier(node: object) -> ModifierSpec:
    d = checks.mapping("modifier", node)
    checks.known_keys(d, {"name", "parameters"}, "modifier.")
    name = d.get("name", "none")
    if name not in MODIFIERS:
        raise ValueError(f"modifier.name must be one of {sorted(MODIFIERS)}, got {name!r}")
    return ModifierSpec(name, dict(checks.mapping("modifier.parameters", d.get("parameters", {}))))


def _task(node: object) -> TaskSpec:
    d = checks.mapping("task", node)
    checks.known_keys(d, {"force", "position"}, "task.")
    f = checks.mapping("task.force", d.get("force", {}))
    checks.known_keys(f, {"profile", "value", "amplitude", "frequency", "start_time"}, "task.force.")
    kind = f.get("profile", "constant")
    if kind not in FORCE_PROFILES:
        raise ValueError(f"task.force.profile must be one of {list(FORCE_PROFILES)}, got {kind!r}")
    force = ForceProfile(
        kind=kind,
        value=checks.finite("task.force.value", f.get("value", 0.0)),
        amplitude=checks.finite("task.force.amplitude", f.get("amplitude", 0.0)),
        frequency=checks.nonnegative("task.force.frequency", f.get("frequency", 0.0)),
        start_time=checks.nonnegative("task.force.start_time", f.get("start_time", 0.0)),
    )
    if kind == "sine" and not force.frequency > 0.0:
        raise ValueError("task.force.frequency must be > 0 for a sine profile")
    check_force_profile(force, "task.force.")
    p = checks.mapping("task.position", d.get("position", {}))
    checks.known_keys(
        p, {"profile", "xyz", "center", "radius", "period", "phase_deg", "start_time"}, "task.position."
    )
    pkind = p.get("profile", "hold")
    if pkind not in POSITION_PROFILES:
        raise ValueError(f"task.position.profile must be one of {list(POSITION_PROFILES)}, got {pkind!r}")
    position = PositionProfile(kind=pkind)
    if pkind == "fixed":
        if "xyz" not in p:
            raise ValueError("task.position.xyz is required for the fixed profile")
        position = PositionProfile(kind=pkind, xyz=checks.triple("task.position.xyz", p["xyz"]))
    elif pkind == "circle":
        if "center" not in p or "radius" not in p or "period" not in p:
            raise ValueError("task.position: the circle profile needs center, radius and period")
        position = PositionProfile(
            kind=pkind,
            center=checks.triple("task.position.center", p["center"]),
            radius=checks.positive("task.position.radius", p["radius"]),
            period=checks.positive("task.position.period", p["period"]),
            phase=math.radians(checks.finite("task.position.phase_deg", p.get("phase_deg", 90.0))),
            start_time=checks.nonnegative("task.position.start_time", p.get("start_time", 0.0)),
        )
    return TaskSpec(force, position)
