"""Modifiers by name, defaults from modifiers.yaml, and refusal of bad parameters with the reason."""

from __future__ import annotations

import math
from typing import Any

import pytest

from hydro.modifiers import MODIFIERS, default_parameters, make_modifier
from hydro.modifiers.registry import DEFAULTS_PATH

EXPECTED = {
    "none",
    "known_environment",
    "offline_identification",
    "indirect_adaptive",
    "direct_adaptive",
    "integral",
    "rate_varying_integral",
}


def test_every_scheme_is_registered_and_builds_from_its_defaults() -> None:
    assert set(MODIFIERS) == EXPECTED
    for name in EXPECTED:
        assert make_modifier(name).name == name


def test_every_default_has_value_unit_and_source() -> None:
    import yaml

    with DEFAULTS_PATH.open(encoding="utf-8") as stream:
        defaults = yaml.safe_load(stream)
    for name, entries in defaults.items():
        for key, entry in entries.items():
            known = {"value", "unit", "source", "tune", "location"}
            assert {"value", "unit", "source"} <= set(entry) <= known, key
            assert entry.get("location", True) is True, (name, key)  # only ever marked true
            if entry.get("location"):
                assert entry["unit"] == "m", (name, key)
            assert entry["source"].startswith(("thesis", "assumed")), (name, key)
            if "tune" in entry:  # search bounds of hydro tune: they hold the thesis value, with their reason
                tune = entry["tune"]
                assert set(tune) == {"bounds", "scale", "source"}, (name, key)
                low, high = tune["bounds"]
                assert low <= entry["value"] <= high and low < high, (name, key)
                assert tune["scale"] in ("log", "linear"), (name, key)
                assert tune["scale"] == "linear" or low > 0, (name, key)
                assert tune["source"].startswith(("thesis", "assumed")), (name, key)


def test_thesis_gains_are_the_defaults() -> None:
    assert default_parameters("indirect_adaptive")["gamma_1"] == 2.0
    assert default_parameters("indirect_adaptive")["k_e_hat_0"] == 35_000.0
    direct = default_parameters("direct_adaptive")
    assert (direct["omega_p"], direct["lambda_2"], direct["k_v_0"]) == (5e-5, 1.2e-8, 5.5e-5)
    assert default_parameters("integral")["gamma"] == 7e-5
    rv = default_parameters("rate_varying_integral")
    assert {k: rv[k] for k in ("alpha", "gamma")} == {"alpha": 0.08, "gamma": 7e-4}


def test_target_stiffness_comes_from_the_filter_unless_overridden() -> None:
    modifier: Any = make_modifier("offline_identification", target_stiffness=12_345.0)
    assert modifier.target_stiffness == 12_345.0
    modifier = make_modifier(
        "offline_identification", {"target_stiffness": 9_000.0}, target_stiffness=12_345.0
    )
    assert modifier.target_stiffness == 9_000.0


@pytest.mark.parametrize(
    ("name", "overrides", "reason"),
    [
        ("fuzzy_logic", {}, "unknown modifier 'fuzzy_logic'"),
        ("integral", {"Gamma": 1.0}, "unknown parameters \\['Gamma'\\]"),
        ("integral", {"gamma": -1e-5}, "gamma must be >= 0"),
        ("rate_varying_integral", {"alpha": 0.0}, "alpha must be > 0"),
        ("indirect_adaptive", {"k_e_bounds": [90_000.0, 1_000.0]}, "inverted bounds"),
        ("indirect_adaptive", {"x_e_bounds": [0.2, 0.1]}, "inverted bounds"),
        ("indirect_adaptive", {"k_e_bounds": [0.0, 1e5]}, "lower bound must be > 0"),
        ("indirect_adaptive", {"x_e_hat_0": 0.9}, "x_e_hat_0 must lie in x_e_bounds"),
        ("indirect_adaptive", {"gamma_1": -2.0}, "gamma_1 must be > 0"),
        ("direct_adaptive", {"beta_2": -1e-5}, "beta_2 must be >= 0"),
        ("direct_adaptive", {"omega_p": float("nan")}, "omega_p must be finite"),
        ("known_environment", {"k_e": -7000.0}, "k_e must be > 0"),
        ("none", {"pre_amplify": "yes"}, "pre_amplify must be true or false"),
        ("offline_identification", {"average_window": 20.0}, "average_window must be <= phase_duration"),
    ],
)
def test_bad_parameters_are_refused_with_reason(name: str, overrides: dict[str, Any], reason: str) -> None:
    with pytest.raises(ValueError, match=reason):
        make_modifier(name, overrides)


def test_the_locations_move_with_the_arm_and_nothing_else_does() -> None:
    """An arm starting 8.7 cm above the simulator's: the plate estimate and its bounds move with it, the
    gains and a null location do not; a non-finite offset is refused."""
    from hydro.modifiers.registry import location_keys, relocated

    assert location_keys("indirect_adaptive") == ("x_e_hat_0", "x_e_bounds")
    assert location_keys("integral") == ()
    values = default_parameters("indirect_adaptive")
    moved = relocated("indirect_adaptive", values, -0.087)
    assert moved["x_e_hat_0"] == pytest.approx(0.11 - 0.087)
    assert moved["x_e_bounds"] == pytest.approx([-0.5 - 0.087, 0.5 - 0.087])
    assert {k: v for k, v in moved.items() if k not in location_keys("indirect_adaptive")} == {
        k: v for k, v in values.items() if k not in location_keys("indirect_adaptive")
    }
    offline = default_parameters("offline_identification")
    assert relocated("offline_identification", offline, 0.1)["x_ei"] is None
    with pytest.raises(ValueError, match="finite"):
        relocated("indirect_adaptive", values, math.nan)
