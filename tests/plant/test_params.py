"""The parameter file: every constant sourced, and the loader refuses bad keys and values by name."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import pytest
import yaml

from hydro.plant.params import DEFAULT_PATH, load_params, params_from_mapping


@pytest.fixture
def raw() -> dict[str, Any]:
    with DEFAULT_PATH.open(encoding="utf-8") as stream:
        tree: dict[str, Any] = yaml.safe_load(stream)
    return tree


def test_packaged_file_loads_and_every_constant_cites_a_source() -> None:
    params = load_params()
    assert params.links.shape == (3, 10)
    assert params.actuator_inertia.shape == (3,)
    assert len(params.sources) > 100
    assert all(s.startswith(("thesis", "assumed:", "prismatic")) for s in params.sources.values())


def test_thesis_constants_are_the_thesis_values() -> None:
    p = load_params()
    assert p.p_s == 7.0e6  # §3.1
    assert p.u_max == 3.0  # §3.1
    assert p.r1 == pytest.approx(0.125 * 0.0254) and p.r2 == pytest.approx(0.11 * 0.0254)  # (3.19)
    assert p.encoder_resolution[:2] == pytest.approx([0.028 * 3.141592653589793 / 180] * 2, rel=1e-6)
    assert p.encoder_resolution[2] == pytest.approx(0.105e-3)


def test_loader_reads_a_file_path(tmp_path: Path, raw: dict[str, Any]) -> None:
    raw["plate"]["k_e"]["value"] = 42000.0
    file = tmp_path / "plant.yaml"
    file.write_text(yaml.safe_dump(raw, allow_unicode=True), encoding="utf-8")
    assert load_params(file).k_e == 42000.0


def _set(tree: dict[str, Any], dotted: str, value: object) -> dict[str, Any]:
    tree = copy.deepcopy(tree)
    *path, last = dotted.split(".")
    node = tree
    for key in path:
        node = node[key]
    node[last] = value
    return tree


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("links.link_3.m.value", -45.0, r"links\.link_3\.m must be > 0"),
        ("fluid.beta.value", 0.0, r"fluid\.beta must be > 0"),
        ("supply.p_s.value", -1.0, r"supply\.p_s must be > 0"),
        ("joints.joint_2.area_a.value", -1e-3, r"joints\.joint_2\.area_a must be > 0"),
        ("joints.joint_1.viscous_friction.value", -5.0, r"joints\.joint_1\.viscous_friction must be >= 0"),
        ("integrator.dt.value", float("nan"), r"integrator\.dt must be > 0"),
        ("valve.k_sp.value", "fast", r"valve\.k_sp must be a number"),
        ("joints.joint_1.q_min.unit", "deg", r"joints\.joint_1\.q_min must be given in rad"),
        ("fluid.rho.source", "made up", r"fluid\.rho\.source must cite the thesis"),
        ("plate.normal.value", [0.0, 0.0, 2.0], r"plate\.normal must be a unit vector"),
    ],
)
def test_loader_refuses_bad_values_naming_the_key(
    raw: dict[str, Any], key: str, value: object, message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        params_from_mapping(_set(raw, key, value))


def test_loader_refuses_supply_not_above_return(raw: dict[str, Any]) -> None:
    tree = _set(raw, "supply.p_r.value", 7.0e6)
    with pytest.raises(ValueError, match=r"supply\.p_s must be > supply\.p_r"):
        params_from_mapping(tree)


def test_loader_refuses_coulomb_above_static_friction(raw: dict[str, Any]) -> None:
    tree = _set(raw, "joints.joint_3.coulomb_friction.value", 500.0)
    with pytest.raises(ValueError, match=r"joints\.joint_3\.coulomb_friction must be <= static_friction"):
        params_from_mapping(tree)


def test_loader_refuses_a_missing_key(raw: dict[str, Any]) -> None:
    tree = copy.deepcopy(raw)
    del tree["valve"]["overlap"]
    with pytest.raises(ValueError, match=r"valve\.overlap is missing"):
        params_from_mapping(tree)


def test_loader_refuses_an_unknown_key(raw: dict[str, Any]) -> None:
    tree = _set(raw, "fluid.bulk_modulus", {"value": 1e9, "unit": "Pa", "source": "assumed: typo"})
    with pytest.raises(ValueError, match=r"fluid\.bulk_modulus is not a known parameter"):
        params_from_mapping(tree)


def test_replace_validates_again() -> None:
    with pytest.raises(ValueError, match=r"supply\.p_s must be > supply\.p_r"):
        load_params().replace(p_r=8.0e6)
