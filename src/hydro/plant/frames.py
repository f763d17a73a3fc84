"""The arm's coordinate frames for a viewer.

The URDF of the Unimate MK-II's three joints and the plate, and the transforms of its frames for a joint
vector (what ``/tf`` carries; docs/live.md, docs/conventions.md).

Frames (REP-105 names the base ``base_link``; ROS-Industrial the flange ``tool0``), parent first:

- ``base_link``: the DH base frame of table 3.1 (:mod:`hydro.plant.kinematics`): z up along the waist axis,
  the origin at the shoulder centre;
- ``waist_link``: turned by θ1 about z (``joint_1``);
- ``shoulder_link``: turned by θ2 about the waist's y (``joint_2``; θ2 > 0 tilts the boom down);
- ``boom_link``: moved by d3 along the shoulder's x, a2 above the shoulder axis (``joint_3``): its origin is
  the tool point p = FK(q) of (3.8), its x axis the boom's;
- ``tool0``: the tool, fixed to the boom (the same point and axes);
- ``force_sensor``: the wrench's frame (the driver's ``frame_id``): at the tool, z = the gauge's sensing axis
  from the tool into the environment — the plate's inward normal −n (the simulated gauge measures along it:
  the wrench has ``force.z`` = f only), x along the boom's direction in the plate's plane. It keeps that
  orientation whatever the boom's pitch, so its transform from ``tool0`` moves with θ2 and is not in the URDF;
- ``plate``: the plate's surface (the plant file's ``plate.x_e`` and ``plate.normal``, or a scenario's
  plate), centred under the middle of the boom's stroke.

Every length comes from the plant parameters (``a2``, the joints' ranges, the plate); the only other numbers
are the drawing's thicknesses (:data:`DRAWING`), which no computation uses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from xml.sax.saxutils import quoteattr

import numpy as np
from numpy.typing import NDArray

from hydro.plant.kinematics import forward_kinematics
from hydro.plant.params import PlantParams

__all__ = [
    "BASE_FRAME",
    "FRAMES",
    "PLATE_FRAME",
    "SENSOR_FRAME",
    "TOOL_FRAME",
    "Transform",
    "joint_transforms",
    "urdf",
]

BASE_FRAME = "base_link"
WAIST_FRAME = "waist_link"
SHOULDER_FRAME = "shoulder_link"
BOOM_FRAME = "boom_link"
TOOL_FRAME = "tool0"
#: the driver's wrench frame (hydro_bringup.messages stamps hydro_sim's wrench with it)
SENSOR_FRAME = "force_sensor"
PLATE_FRAME = "plate"
#: every frame of the tree, parent before child
FRAMES = (BASE_FRAME, WAIST_FRAME, SHOULDER_FRAME, BOOM_FRAME, TOOL_FRAME, SENSOR_FRAME, PLATE_FRAME)

#: the drawing's thicknesses [m] (looks only: no computation reads them)
DRAWING = {"column_radius": 0.12, "column_length": 0.5, "housing": 0.22, "boom_radius": 0.05, "plate": 0.04}

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Transform:
    """``child``'s pose in ``parent``: translation [m] and rotation as a unit quaternion (x, y, z, w)."""

    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]


def _about(axis: int, angle: float) -> tuple[float, float, float, float]:
    q = [0.0, 0.0, 0.0, math.cos(angle / 2.0)]
    q[axis] = math.sin(angle / 2.0)
    return (q[0], q[1], q[2], q[3])


def _rotation_z(angle: float) -> FloatArray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rotation_y(angle: float) -> FloatArray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def quaternion_of(rotation: FloatArray) -> tuple[float, float, float, float]:
    """Return the unit quaternion (x, y, z, w) of a rotation matrix.

    Shepperd's method: from its largest component, accurate to round-off for every rotation.
    """
    m = np.asarray(rotation, float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = ((m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4.0)
    elif m[0, 0] >= m[1, 1] and m[0, 0] >= m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = (s / 4.0, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s)
    elif m[1, 1] >= m[2, 2]:
        s = 2.0 * math.sqrt(1.0 - m[0, 0] + m[1, 1] - m[2, 2])
        q = ((m[0, 1] + m[1, 0]) / s, s / 4.0, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 - m[0, 0] - m[1, 1] + m[2, 2])
        q = ((m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, s / 4.0, (m[1, 0] - m[0, 1]) / s)
    sign = -1.0 if q[3] < 0.0 else 1.0
    n = sign * math.sqrt(sum(c * c for c in q))
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def rotation_of(q: tuple[float, float, float, float]) -> FloatArray:
    """The rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


def sensor_axes(q: FloatArray, normal: FloatArray) -> FloatArray:
    """Return the ``force_sensor`` axes in ``base_link`` (columns x, y, z) at joints ``q``.

    z = −normal, x the boom's direction in the plate's plane (the base's x there when the boom stands along
    the normal).
    """
    z = -np.asarray(normal, float) / float(np.linalg.norm(normal))
    boom = _rotation_z(float(q[0])) @ _rotation_y(float(q[1])) @ np.array([1.0, 0.0, 0.0])
    x = boom - (boom @ z) * z
    if np.linalg.norm(x) < 1e-9:
        x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def plate_origin(params: PlantParams, x_e: float | None = None) -> tuple[float, float, float]:
    """Return the ``plate`` frame's origin in ``base_link``.

    It lies on the surface (x = x_e along the inward normal), under the middle of the boom's stroke.
    """
    x_e = params.x_e if x_e is None else x_e
    reach = 0.5 * float(params.q_min[2] + params.q_max[2])
    n = np.asarray(params.plate_normal, float)
    point = np.array([reach, 0.0, 0.0]) - x_e * n
    return (float(point[0]), float(point[1]), float(point[2]))


def _plate_rotation(params: PlantParams) -> tuple[float, float, float, float]:
    """The plate frame's rotation: its z axis is the plate's outward normal."""
    n = np.asarray(params.plate_normal, float)
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(z, n)
    s, c = float(np.linalg.norm(axis)), float(z @ n)
    if s < 1e-12:
        return (0.0, 0.0, 0.0, 1.0) if c > 0 else (1.0, 0.0, 0.0, 0.0)
    axis = axis / s
    half = math.atan2(s, c) / 2.0
    return (axis[0] * math.sin(half), axis[1] * math.sin(half), axis[2] * math.sin(half), math.cos(half))


def joint_transforms(q: FloatArray, params: PlantParams, x_e: float | None = None) -> list[Transform]:
    """Every transform of the tree at joints ``q = [θ1, θ2, d3]`` (``/tf``'s content), parent before child.

    The boom's origin is the tool point of (3.8): composed, the transforms put ``tool0`` at
    ``hydro.plant.kinematics.forward_kinematics(q, a2)`` (tests/plant/test_frames.py). ``x_e``: the plate's
    location (default the parameters' plate).
    """
    theta1, theta2, d3 = float(q[0]), float(q[1]), float(q[2])
    a2 = params.a2
    tool = forward_kinematics(np.ascontiguousarray(q, dtype=float), a2)
    # the tool point in the shoulder frame: (d3, 0, a2) by the DH table, here from (3.8)
    in_shoulder = (_rotation_z(theta1) @ _rotation_y(theta2)).T @ tool
    tool_axes = _rotation_z(theta1) @ _rotation_y(theta2)
    sensor = tool_axes.T @ sensor_axes(np.array([theta1, theta2, d3]), params.plate_normal)
    zero = (0.0, 0.0, 0.0)
    identity = (0.0, 0.0, 0.0, 1.0)
    return [
        Transform(BASE_FRAME, WAIST_FRAME, zero, _about(2, theta1)),
        Transform(WAIST_FRAME, SHOULDER_FRAME, zero, _about(1, theta2)),
        Transform(SHOULDER_FRAME, BOOM_FRAME, (float(in_shoulder[0]), 0.0, float(in_shoulder[2])), identity),
        Transform(BOOM_FRAME, TOOL_FRAME, zero, identity),
        Transform(TOOL_FRAME, SENSOR_FRAME, zero, quaternion_of(sensor)),
        Transform(BASE_FRAME, PLATE_FRAME, plate_origin(params, x_e), _plate_rotation(params)),
    ]


def compose(transforms: list[Transform], child: str) -> tuple[FloatArray, FloatArray]:
    """``child``'s position and rotation matrix in the root of ``transforms``."""
    by_child = {t.child: t for t in transforms}
    position, rotation = np.zeros(3), np.eye(3)
    while child in by_child:
        t = by_child[child]
        r = rotation_of(t.rotation)
        position = r @ position + np.array(t.translation)
        rotation = r @ rotation
        child = t.parent
    return position, rotation


def _f(*values: float) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def urdf(params: PlantParams, x_e: float | None = None, name: str = "unimate_mk2") -> str:
    """The URDF of the arm (waist, shoulder, extension) and the plate at ``x_e`` (default the parameters').

    Joint limits are the plant's ``q_min``/``q_max``; the shoulder offset is ``a2``; the boom is drawn as
    long as its longest extension; the plate as wide as the boom's stroke. ``force_sensor`` is not a link
    (its transform from ``tool0`` moves with θ2): ``/tf`` carries it.
    """
    d = DRAWING
    lo, hi = params.q_min, params.q_max
    boom = float(hi[2])
    stroke = float(hi[2] - lo[2])
    plate_xyz = plate_origin(params, x_e)
    qx, qy, qz, qw = _plate_rotation(params)
    plate_rpy = _rpy((qx, qy, qz, qw))

    def material(colour: str, rgba: str) -> str:
        return f'<material name="{colour}"><color rgba="{rgba}"/></material>'

    Floats = tuple[float, ...]

    def link(link_name: str, geometry: str, xyz: Floats, rpy: Floats, colour: str) -> str:
        return (
            f'  <link name="{link_name}">\n    <visual>\n      <origin xyz="{_f(*xyz)}" rpy="{_f(*rpy)}"/>\n'
            f"      <geometry>{geometry}</geometry>\n      <material name=\"{colour}\"/>\n    </visual>\n"
            "  </link>\n"
        )

    def joint(joint_name: str, kind: str, parent: str, child: str, xyz: tuple[float, ...], more: str) -> str:
        return (
            f'  <joint name="{joint_name}" type="{kind}">\n    <parent link="{parent}"/>\n'
            f'    <child link="{child}"/>\n    <origin xyz="{_f(*xyz)}" rpy="0 0 0"/>\n{more}  </joint>\n'
        )

    def limits(axis: str, k: int) -> str:
        bounds = f'lower="{lo[k]:.9g}" upper="{hi[k]:.9g}"'
        return f'    <axis xyz="{axis}"/>\n    <limit {bounds} effort="0" velocity="0"/>\n'

    half_pi = math.pi / 2.0
    parts = [
        '<?xml version="1.0"?>\n',
        f"<robot name={quoteattr(name)}>\n",
        "  " + material("steel", "0.55 0.57 0.6 1") + "\n",
        "  " + material("orange", "0.95 0.45 0.1 1") + "\n",
        "  " + material("plate", "0.35 0.5 0.75 0.8") + "\n",
        '  <link name="base_link"/>\n',
        link(WAIST_FRAME, f'<cylinder radius="{d["column_radius"]}" length="{d["column_length"]}"/>',
             (0.0, 0.0, -d["column_length"] / 2.0), (0.0, 0.0, 0.0), "steel"),
        link(SHOULDER_FRAME, f'<box size="{_f(d["housing"], d["housing"], d["housing"] + params.a2)}"/>',
             (0.0, 0.0, params.a2 / 2.0), (0.0, 0.0, 0.0), "steel"),
        link(BOOM_FRAME, f'<cylinder radius="{d["boom_radius"]}" length="{boom:.9g}"/>',
             (-boom / 2.0, 0.0, 0.0), (0.0, half_pi, 0.0), "orange"),
        f'  <link name="{TOOL_FRAME}"/>\n',
        link(PLATE_FRAME, f'<box size="{_f(stroke, stroke, d["plate"])}"/>',
             (0.0, 0.0, -d["plate"] / 2.0), (0.0, 0.0, 0.0), "plate"),
        joint("joint_1", "revolute", BASE_FRAME, WAIST_FRAME, (0.0, 0.0, 0.0), limits("0 0 1", 0)),
        joint("joint_2", "revolute", WAIST_FRAME, SHOULDER_FRAME, (0.0, 0.0, 0.0), limits("0 1 0", 1)),
        joint("joint_3", "prismatic", SHOULDER_FRAME, BOOM_FRAME, (0.0, 0.0, params.a2), limits("1 0 0", 2)),
        joint("tool0_fixed", "fixed", BOOM_FRAME, TOOL_FRAME, (0.0, 0.0, 0.0), ""),
        joint("plate_fixed", "fixed", BASE_FRAME, PLATE_FRAME, plate_xyz, "").replace(
            'rpy="0 0 0"', f'rpy="{_f(*plate_rpy)}"'
        ),
        "</robot>\n",
    ]  # fmt: skip
    return "".join(parts)


def _rpy(q: tuple[float, float, float, float]) -> tuple[float, float, float]:
    """Roll, pitch, yaw (URDF's fixed-axis x-y-z) of a unit quaternion."""
    m = rotation_of(q)
    pitch = math.asin(max(-1.0, min(1.0, -m[2, 0])))
    roll = math.atan2(m[2, 1], m[2, 2])
    yaw = math.atan2(m[1, 0], m[0, 0])
    return (roll, pitch, yaw)
