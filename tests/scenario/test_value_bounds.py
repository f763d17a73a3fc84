"""Set-points and gains accepted at start are bounded physically (issue 23: a 1e300 N set-point, γ = 1e300
and an encoder resolution of 1e-300 were accepted). Each is refused by ``hydro run`` with one line naming
the key and the rule, never a traceback; the thesis's values and the tuner's ranges stay accepted."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from hydro.base.clock import CONTROL_PERIOD
from hydro.cli import main
from hydro.modifiers.registry import default_parameters, make_modifier
from hydro.plant.params import DEFAULT_PATH, ENCODER_RESOLUTION_RANGE, load_params
from hydro.safety.limits import EXTENSION_STROKE_M, SENSOR_RANGE_N, check_encoder_resolution

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def _refused(tmp_path: Path, capsys: pytest.CaptureFixture[str], edit: Any) -> str:
    scenario = yaml.safe_load((SCENARIOS / "benchmark.yaml").read_text())
    edit(scenario)
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(scenario))
    assert main(["run", str(path), "--core"]) != 0
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    return err


def test_a_force_set_point_beyond_the_sensor_range_is_refused_naming_the_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    err = _refused(tmp_path, capsys, lambda s: s["task"]["force"].update(value=1e300))
    assert "task.force.value" in err and f"{SENSOR_RANGE_N:g} N" in err and "sensor" in err, err
    step = {"profile": "step", "value": 1000.0, "amplitude": SENSOR_RANGE_N}  # 6000 N after the step
    err = _refused(tmp_path, capsys, lambda s: s["task"].update(force=step))
    assert "task.force.value + task.force.amplitude" in err, err


def test_an_absurd_adaptation_gain_is_refused_naming_the_key_and_the_rule(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    err = _refused(tmp_path, capsys, lambda s: s["modifier"]["parameters"].update(gamma_1=1e300))
    assert "gamma_1" in err and "Euler step" in err, err
    integral = {"name": "integral", "parameters": {"gamma": 1e300}}
    err = _refused(tmp_path, capsys, lambda s: s.update(modifier=integral))
    assert "gamma" in err and "stroke" in err, err


def test_the_gain_bounds_keep_the_thesis_values_and_the_tuning_ranges() -> None:
    """Every modifier's default and the upper end of its ``tune`` range (modifiers.yaml) are accepted at
    T = 2 ms and at the realtime graph's 5 ms."""
    defaults = yaml.safe_load((SCENARIOS.parent / "src/hydro/modifiers/modifiers.yaml").read_text())
    for period in (0.002, 0.005):
        for name in ("integral", "rate_varying_integral", "indirect_adaptive"):
            params = default_parameters(name)
            make_modifier(name, params, period=period)
            for key, entry in defaults[name].items():
                if isinstance(entry, dict) and "tune" in entry and key.startswith("gamma"):
                    make_modifier(name, {**params, key: entry["tune"]["bounds"][1]}, period=period)
    # the rule's figure: a full-range error over one 2 ms period moves the reference one stroke
    with pytest.raises(ValueError, match="stroke"):
        gamma = 1.01 * EXTENSION_STROKE_M / (SENSOR_RANGE_N * CONTROL_PERIOD)
        make_modifier("integral", {"gamma": gamma}, period=CONTROL_PERIOD)


def test_an_encoder_resolution_outside_any_encoder_is_refused(tmp_path: Path) -> None:
    plant = load_params(None).encoder_resolution
    assert np.array_equal(check_encoder_resolution("encoder_resolution", plant), plant)
    for bad in (1e-300, 0.02):
        with pytest.raises(ValueError, match=r"encoder_resolution must be 3 values in \[1e-09, 0.01\]"):
            check_encoder_resolution("encoder_resolution", [bad, plant[1], plant[2]])
    tree = yaml.safe_load(DEFAULT_PATH.read_text())
    tree["joints"]["joint_2"]["encoder_resolution"]["value"] = 1e-300
    path = tmp_path / "plant.yaml"
    path.write_text(yaml.safe_dump(tree, allow_unicode=True))
    low, high = ENCODER_RESOLUTION_RANGE
    rule = rf"joints.joint_2.encoder_resolution must be in \[{low:g}, {high:g}\]"
    with pytest.raises(ValueError, match=rule):
        load_params(path)
