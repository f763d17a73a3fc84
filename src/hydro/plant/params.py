"""Physical parameters of the simulated Unimate MK-II 2000 and their validated loader.

All constants live in ``unimate.yaml`` next to this module, one ``{value, unit, source}`` entry each.
:func:`load_params` checks that every expected key is present and no other, that each unit is the
one the simulator works in (SI), and the sign and ordering rules (``ValueError`` naming the key and
the rule), and returns a frozen :class:`PlantParams`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hydro.base import checks
from hydro.plant.pseudo_inertia import LINK_FIELDS

DEFAULT_PATH = Path(__file__).with_name("unimate.yaml")

JOINTS = ("joint_1", "joint_2", "joint_3")
LINKS = ("link_1", "link_2", "link_3")
#: An encoder's resolution [rad or m]: at least 1e-9 — finer than any encoder (a 32-bit count per
#: revolution is 1.5e-9 rad; a 1 nm linear scale) and the gain bounds divide by it (1e-300 accepted a
#: k_p of 3e300 V/rad) — and at most 1e-2: one count of 0.57° or 1 cm cannot resolve the thesis's 0.05°
#: steady-state target (the Unimate's are 4.9e-4 rad and 1.05e-4 m).
ENCODER_RESOLUTION_RANGE = (1e-9, 1e-2)

Rule = Callable[[float], bool]
_POS: tuple[str, Rule] = ("> 0", lambda v: v > 0.0)
#: :data:`ENCODER_RESOLUTION_RANGE`, with its reason
_ENCODER: tuple[str, Rule] = (
    f"in [{ENCODER_RESOLUTION_RANGE[0]:g}, {ENCODER_RESOLUTION_RANGE[1]:g}] (finer than any encoder is a "
    "unit mistake and the gain bounds divide by it; coarser cannot resolve the thesis's 0.05°)",
    lambda v: ENCODER_RESOLUTION_RANGE[0] <= v <= ENCODER_RESOLUTION_RANGE[1],
)
_NONNEG: tuple[str, Rule] = (">= 0", lambda v: v >= 0.0)
_ANY: tuple[str, Rule] = ("finite", lambda v: True)

#: section -> key -> (unit, rule); ``joints`` and ``links`` entries repeat for every joint / link.
_SCHEMA: dict[str, dict[str, tuple[str, tuple[str, Rule]]]] = {
    "integrator": {"dt": ("s", _POS)},
    "gravity": {"g": ("m/s^2", _NONNEG)},
    "geometry": {"a2": ("m", _NONNEG), "d2": ("m", _ANY)},
    "supply": {
        "p_s": ("Pa", _POS),
        "p_r": ("Pa", _NONNEG),
        "ripple_amplitude": ("Pa", _NONNEG),
        "ripple_frequency": ("Hz", _POS),
    },
    "fluid": {"rho": ("kg/m^3", _POS), "beta": ("Pa", _POS), "laminar_dp": ("Pa", _POS)},
    "valve": {
        "r1": ("m", _POS),
        "r2": ("m", _POS),
        "k_sp": ("m/V", _POS),
        "overlap": ("m", _NONNEG),
        "max_stroke": ("m", _POS),
        "u_max": ("V", _POS),
        "tau": ("s", _NONNEG),
        "C_d": ("1", _POS),
    },
    "sensor": {
        "range": ("N", _POS),
        "noise": ("N", _NONNEG),
        "k_s": ("N/m", _NONNEG),
        "c_s": ("N*s/m", _NONNEG),
        "velocity_filter_tau": ("s", _NONNEG),
    },
    "plate": {
        "x_e": ("m", _ANY),
        "k_e": ("N/m", _NONNEG),
        "c_e": ("N*s/m", _NONNEG),
        "m_e": ("kg", _NONNEG),
    },
}

_LINK_UNITS = {"m": "kg", "x_bar": "m", "y_bar": "m", "z_bar": "m"}
_LINK_KEYS = ("m", "x_bar", "y_bar", "z_bar", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")

#: joint key -> (unit of a revolute joint, unit of the prismatic joint_3, rule)
_JOINT_SCHEMA: dict[str, tuple[str, str, tuple[str, Rule]]] = {
    "moment_arm": ("m", "m/m", _POS),
    "area_a": ("m^2", "m^2", _POS),
    "area_b": ("m^2", "m^2", _POS),
    "q_min": ("rad", "m", _ANY),
    "q_max": ("rad", "m", _ANY),
    "dead_volume_a": ("m^3", "m^3", _POS),
    "dead_volume_b": ("m^3", "m^3", _POS),
    "actuator_inertia": ("kg*m^2", "kg", _NONNEG),
    "static_friction": ("N*m", "N", _NONNEG),
    "coulomb_friction": ("N*m", "N", _NONNEG),
    "viscous_friction": ("N*m*s/rad", "N*s/m", _NONNEG),
    "stribeck_velocity": ("rad/s", "m/s", _POS),
    "leakage": ("m^3/(s*Pa)", "m^3/(s*Pa)", _NONNEG),
    "encoder_resolution": ("rad", "m", _ENCODER),
}


@dataclass(frozen=True, eq=False)
class PlantParams:
    """Validated plant constants (SI). Per-joint arrays are ordered joint_1, joint_2, joint_3."""

    dt: float
    g: float
    a2: float
    d2: float
    links: np.ndarray  # (3, 10), LINK_FIELDS layout
    actuator_inertia: np.ndarray
    p_s: float
    p_r: float
    ripple_amplitude: float
    ripple_frequency: float
    rho: float
    beta: float
    laminar_dp: float
    r1: float
    r2: float
    k_sp: float
    overlap: float
    max_stroke: float
    u_max: float
    valve_tau: float
    C_d: float
    moment_arm: np.ndarray
    area_a: np.ndarray
    area_b: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    dead_volume_a: np.ndarray
    dead_volume_b: np.ndarray
    static_friction: np.ndarray
    coulomb_friction: np.ndarray
    viscous_friction: np.ndarray
    stribeck_velocity: np.ndarray
    leakage: np.ndarray
    encoder_resolution: np.ndarray
    sensor_range: float
    sensor_noise: float
    k_s: float
    c_s: float
    velocity_filter_tau: float
    x_e: float
    k_e: float
    c_e: float
    m_e: float
    plate_normal: np.ndarray
    sources: Mapping[str, str] = dataclasses.field(default_factory=dict, repr=False)

    @property
    def deadband_v(self) -> float:
        """Half-width of the spool-overlap deadband in volts."""
        return self.overlap / self.k_sp

    def steps_in(self, duration: float, key: str = "duration") -> int:
        """Return how many integrator steps ``dt`` make ``duration`` [s].

        Raises ValueError naming ``key`` unless ``duration`` is a positive whole number of them.
        """
        steps = float(duration) / self.dt
        n = round(steps) if math.isfinite(steps) else 0
        if n < 1 or abs(steps - n) > 1e-6:
            raise ValueError(
                f"{key} must be a positive whole number of integrator steps (dt = {self.dt} s), "
                f"got {duration}"
            )
        return n

    def replace(self, **changes: Any) -> PlantParams:
        """A copy with some fields changed, validated again."""
        new = dataclasses.replace(self, **changes)
        _check_relations(new)
        return new


def load_params(path: str | Path | None = None) -> PlantParams:
    """Load and validate a plant parameter file (default: the packaged ``unimate.yaml``)."""
    file = Path(path) if path is not None else DEFAULT_PATH
    raw = checks.yaml_file(file, "plant parameter file")
    try:
        return params_from_mapping(raw)
    except ValueError as exc:
        raise ValueError(f"{file}: {exc}") from None


def params_from_mapping(raw: object) -> PlantParams:
    """Validate a parsed parameter tree (same layout as ``unimate.yaml``)."""
    tree = _mapping(raw, "<root>")
    sections = set(_SCHEMA) | {"links", "joints"}
    _exact_keys(tree, sections, "")
    sources: dict[str, str] = {}
    flat: dict[str, float] = {}
    for section, keys in _SCHEMA.items():
        node = _mapping(tree[section], section)
        expected = set(keys) | ({"normal"} if section == "plate" else set())
        _exact_keys(node, expected, section + ".")
        for key, (unit, rule) in keys.items():
            flat[f"{section}.{key}"] = _scalar(node[key], f"{section}.{key}", unit, rule, sources)
    normal = _vector(_mapping(tree["plate"], "plate")["normal"], "plate.normal", sources)

    links_node = _mapping(tree["links"], "links")
    _exact_keys(links_node, set(LINKS), "links.")
    links = np.zeros((3, len(LINK_FIELDS)))
    for row, link in enumerate(LINKS):
        node = _mapping(links_node[link], f"links.{link}")
        _exact_keys(node, set(_LINK_KEYS), f"links.{link}.")
        for col, key in enumerate(_LINK_KEYS):
            rule = _POS if key == "m" else _ANY
            links[row, col] = _scalar(
                node[key], f"links.{link}.{key}", _LINK_UNITS.get(key, "kg*m^2"), rule, sources
            )

    joints_node = _mapping(tree["joints"], "joints")
    _exact_keys(joints_node, set(JOINTS), "joints.")
    per_joint: dict[str, np.ndarray] = {key: np.zeros(3) for key in _JOINT_SCHEMA}
    for index, joint in enumerate(JOINTS):
        node = _mapping(joints_node[joint], f"joints.{joint}")
        _exact_keys(node, set(_JOINT_SCHEMA), f"joints.{joint}.")
        for key, (unit_revolute, unit_prismatic, rule) in _JOINT_SCHEMA.items():
            unit = unit_prismatic if index == 2 else unit_revolute
            per_joint[key][index] = _scalar(node[key], f"joints.{joint}.{key}", unit, rule, sources)

    params = PlantParams(
        dt=flat["integrator.dt"],
        g=flat["gravity.g"],
        a2=flat["geometry.a2"],
        d2=flat["geometry.d2"],
        links=links,
        actuator_inertia=per_joint["actuator_inertia"],
        p_s=flat["supply.p_s"],
        p_r=flat["supply.p_r"],
        ripple_amplitude=flat["supply.ripple_amplitude"],
        ripple_frequency=flat["supply.ripple_frequency"],
        rho=flat["fluid.rho"],
        beta=flat["fluid.beta"],
        laminar_dp=flat["fluid.laminar_dp"],
        r1=flat["valve.r1"],
        r2=flat["valve.r2"],
        k_sp=flat["valve.k_sp"],
        overlap=flat["valve.overlap"],
        max_stroke=flat["valve.max_stroke"],
        u_max=flat["valve.u_max"],
        valve_tau=flat["valve.tau"],
        C_d=flat["valve.C_d"],
        moment_arm=per_joint["moment_arm"],
        area_a=per_joint["area_a"],
        area_b=per_joint["area_b"],
        q_min=per_joint["q_min"],
        q_max=per_joint["q_max"],
        dead_volume_a=per_joint["dead_volume_a"],
        dead_volume_b=per_joint["dead_volume_b"],
        static_friction=per_joint["static_friction"],
        coulomb_friction=per_joint["coulomb_friction"],
        viscous_friction=per_joint["viscous_friction"],
        stribeck_velocity=per_joint["stribeck_velocity"],
        leakage=per_joint["leakage"],
        encoder_resolution=per_joint["encoder_resolution"],
        sensor_range=flat["sensor.range"],
        sensor_noise=flat["sensor.noise"],
        k_s=flat["sensor.k_s"],
        c_s=flat["sensor.c_s"],
        velocity_filter_tau=flat["sensor.velocity_filter_tau"],
        x_e=flat["plate.x_e"],
        k_e=flat["plate.k_e"],
        c_e=flat["plate.c_e"],
        m_e=flat["plate.m_e"],
        plate_normal=normal,
        sources=sources,
    )
    _check_relations(params)
    return params


def _check_relations(p: PlantParams) -> None:
    """Rules between constants (the per-key sign rules are checked while reading)."""
    _require(p.p_s > p.p_r, "supply.p_s", f"must be > supply.p_r ({p.p_r}), got {p.p_s}")
    _require(p.r2 < p.r1, "valve.r2", f"must be < valve.r1 ({p.r1}), got {p.r2}")
    stroke = p.k_sp * p.u_max
    _require(
        p.overlap < stroke,
        "valve.overlap",
        f"must be < the commanded stroke k_sp·u_max ({stroke}), got {p.overlap}",
    )
    _require(
        stroke <= p.max_stroke, "valve.max_stroke", f"must be >= k_sp·u_max ({stroke}), got {p.max_stroke}"
    )
    for i, joint in enumerate(JOINTS):
        key = f"joints.{joint}."
        _require(p.q_min[i] < p.q_max[i], key + "q_max", f"must be > q_min ({p.q_min[i]}), got {p.q_max[i]}")
        _require(
            p.area_b[i] <= p.area_a[i],
            key + "area_b",
            f"must be <= area_a (rod side of a single-rod cylinder), got {p.area_b[i]}",
        )
        _require(
            p.coulomb_friction[i] <= p.static_friction[i],
            key + "coulomb_friction",
            f"must be <= static_friction ({p.static_friction[i]}), got {p.coulomb_friction[i]}",
        )
    _require(p.m_e == 0.0 or p.k_s > 0.0, "plate.m_e", "> 0 needs a compliant sensor (sensor.k_s > 0)")
    plate_ok, rule = plate_mass_resolvable(p.m_e, p.k_s, p.k_e, p.dt)
    _require(plate_ok, "plate.m_e", rule)
    _require(
        abs(float(np.linalg.norm(p.plate_normal)) - 1.0) < 1e-9,
        "plate.normal",
        f"must be a unit vector, got {p.plate_normal.tolist()}",
    )
    for name in ("dt", "g", "p_s", "beta", "k_e", "x_e"):
        _require(math.isfinite(getattr(p, name)), name, "must be finite")


def plate_mass_resolvable(m_e: float, k_s: float, k_e: float, dt: float) -> tuple[bool, str]:
    """Whether the fixed step resolves the plate-mass mode: ω·dt = √((k_s + k_e)/m_e)·dt <= 0.5."""
    if m_e <= 0.0:
        return True, ""
    omega_dt = math.sqrt((k_s + k_e) / m_e) * dt
    return (
        omega_dt <= 0.5,
        f"is too small for the step: sqrt((k_s + k_e)/m_e)·dt must be <= 0.5, got {omega_dt:.3g}",
    )


def _require(ok: bool, key: str, rule: str) -> None:
    if not ok:
        raise ValueError(f"{key} {rule}")


def _mapping(node: object, key: str) -> Mapping[str, Any]:
    if not isinstance(node, Mapping):
        raise ValueError(f"{key} must be a mapping, got {type(node).__name__}")
    return node


def _exact_keys(node: Mapping[str, Any], expected: set[str], prefix: str) -> None:
    missing = sorted(expected - set(node))
    if missing:
        raise ValueError(f"{prefix}{missing[0]} is missing")
    unknown = sorted(set(node) - expected)
    if unknown:
        raise ValueError(f"{prefix}{unknown[0]} is not a known parameter")


def _entry(node: object, key: str, unit: str, sources: dict[str, str]) -> object:
    entry = _mapping(node, key)
    _exact_keys(entry, {"value", "unit", "source"}, key + ".")
    if str(entry["unit"]) != unit:
        raise ValueError(f"{key} must be given in {unit}, got unit {entry['unit']!r}")
    source = entry["source"]
    if not isinstance(source, str) or not source.startswith(("thesis", "assumed: ")):
        raise ValueError(f"{key}.source must cite the thesis or say 'assumed: why', got {source!r}")
    sources[key] = source
    return entry["value"]


def _scalar(node: object, key: str, unit: str, rule: tuple[str, Rule], sources: dict[str, str]) -> float:
    value = _entry(node, key, unit, sources)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{key} must be a number, got {value!r}")
    number = float(value)
    text, check = rule
    if not math.isfinite(number) or not check(number):
        raise ValueError(f"{key} must be {text}, got {number}")
    return number


def _vector(node: object, key: str, sources: dict[str, str]) -> np.ndarray:
    value = _entry(node, key, "1", sources)
    if not isinstance(value, list) or len(value) != 3:
        raise ValueError(f"{key} must be a list of 3 numbers, got {value!r}")
    if not all(isinstance(v, int | float) and not isinstance(v, bool) for v in value):
        raise ValueError(f"{key} must be a list of 3 numbers, got {value!r}")
    vector = np.array(value, dtype=float)
    if not np.all(np.isfinite(vector)):
        raise ValueError(f"{key} must be finite, got {value!r}")
    return vector
