"""The driver's safety limits, bounded at start (hydro.safety.limits), without ROS."""

from __future__ import annotations

import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.safety.limits import LIMITS, SafetyConfig

T = CONTROL_PERIOD


def test_limits_are_bounded_at_start_and_the_loosened_values_of_the_issue_refused() -> None:
    for name, value in (("watchdog_timeout", 10.0), ("force_limit", 1e5), ("u_max", 5.0)):
        with pytest.raises(ValueError, match=name):
            SafetyConfig(**{name: value})
    with pytest.raises(ValueError, match="two control periods"):
        SafetyConfig(watchdog_timeout=0.004).with_period(T)
    for limit in LIMITS.values():  # every default within its own bounds
        assert limit.low <= limit.default <= limit.high
