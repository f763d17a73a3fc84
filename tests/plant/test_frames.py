"""The arm's frames: /tf's transforms put the tool where (3.8) does, the sensor's z into the plate, and the
URDF's lengths are the plant file's."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from hydro.plant import frames
from hydro.plant.kinematics import forward_kinematics
from hydro.plant.params import load_params

PARAMS = load_params()


@pytest.mark.parametrize("seed", range(5))
def test_the_composed_transforms_put_the_tool_at_the_forward_kinematics(seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = rng.uniform(PARAMS.q_min, PARAMS.q_max)
    transforms = frames.joint_transforms(q, PARAMS)
    position, rotation = frames.compose(transforms, frames.TOOL_FRAME)
    assert np.allclose(position, forward_kinematics(q, PARAMS.a2), atol=1e-12)
    # the tool's x axis is the boom's: the direction d3 moves the tool along (the Jacobian's third column)
    assert np.allclose(rotation[:, 0], [math.cos(q[0]) * math.cos(q[1]), math.sin(q[0]) * math.cos(q[1]),
                                        -math.sin(q[1])], atol=1e-12)  # fmt: skip
    sensor_position, sensor = frames.compose(transforms, frames.SENSOR_FRAME)
    assert np.allclose(sensor_position, position, atol=1e-12)
    assert np.allclose(sensor[:, 2], -PARAMS.plate_normal, atol=1e-12)  # into the plate, whatever θ2
    assert np.allclose(sensor.T @ sensor, np.eye(3), atol=1e-12)
    assert [t.child for t in transforms] == list(frames.FRAMES[1:])


def test_the_plate_frame_is_on_the_plate_surface() -> None:
    transforms = frames.joint_transforms(np.array([0.0, 0.1, 1.28]), PARAMS, x_e=0.2)
    position, rotation = frames.compose(transforms, frames.PLATE_FRAME)
    assert -position @ PARAMS.plate_normal == pytest.approx(0.2)  # x = -z = x_e
    assert np.allclose(rotation[:, 2], PARAMS.plate_normal)


def test_the_urdf_takes_its_lengths_and_limits_from_the_plant_file() -> None:
    params = PARAMS.replace(a2=0.2)
    robot = ET.fromstring(frames.urdf(params))
    links = {link.get("name") for link in robot.iter("link")}
    assert {"base_link", "waist_link", "shoulder_link", "boom_link", "tool0", "plate"} <= links
    joints = {j.get("name"): j for j in robot.iter("joint")}
    for k, name in enumerate(("joint_1", "joint_2", "joint_3")):
        limit = joints[name].find("limit")
        assert limit is not None
        assert float(limit.get("lower", "nan")) == pytest.approx(params.q_min[k])
        assert float(limit.get("upper", "nan")) == pytest.approx(params.q_max[k])
    origin = joints["joint_3"].find("origin")
    assert origin is not None and origin.get("xyz") == "0 0 0.2"
    assert joints["joint_3"].get("type") == "prismatic"
    plate = joints["plate_fixed"].find("origin")
    assert plate is not None
    assert float(plate.get("xyz", "").split()[2]) == pytest.approx(-params.x_e)


def test_quaternions_round_trip() -> None:
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        back = frames.quaternion_of(frames.rotation_of((q[0], q[1], q[2], q[3])))
        assert np.allclose(np.abs(np.dot(back, q)), 1.0)
