"""The controllers' gain bounds and run-time retuning (hydro.control.gains), without ROS."""

from __future__ import annotations

import math

import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.control.gains import RETUNE_FACTOR, check_retune, gain_bounds

T = CONTROL_PERIOD


def test_gains_are_bounded_by_the_encoder_and_retuned_only_within_a_factor() -> None:
    count = math.radians(0.028)  # joint 2's encoder count
    bounds = gain_bounds(count, T)
    assert bounds["k_p"][1] == pytest.approx(3.0 / count)  # 6139 V/rad
    assert 950.0 <= bounds["k_p"][1] < 1e12  # the thesis's value inside, the 1e12 out
    assert 38_000.0 <= bounds["k_i"][1] < 1e12
    check_retune("k_p", 950.0, 950.0 * RETUNE_FACTOR)
    with pytest.raises(ValueError, match="within 4x of its start value 950"):
        check_retune("k_p", 950.0, 950.0 * RETUNE_FACTOR * 1.01)
    with pytest.raises(ValueError, match="stays 0"):
        check_retune("k_a", 0.0, 1.0)
