"""Guards of every test: none leaves rclpy to the garbage collector (``rclpy_guard``), none hangs the run
(``hang_guard``, beside pytest-timeout's per-test limit in pyproject.toml)."""

import hang_guard
import pytest
import rclpy_guard


def pytest_configure(config: pytest.Config) -> None:
    config.pluginmanager.register(rclpy_guard, "hydro-rclpy-guard")
    config.pluginmanager.register(hang_guard, "hydro-hang-guard")
