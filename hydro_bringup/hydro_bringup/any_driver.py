"""What lets the controller nodes run against any driver that keeps docs/driver.md's topic contract.

Not only hydro_sim: the nodes' ``time_base`` (a driver's own clock) and the QoS they read its outputs with.

- ``time_base`` (``hydro.base.clock.TIME_BASES``): ``grid`` reads a stamp as t_k = k·T from 0 (hydro_sim);
  ``first_sample`` counts the scenario's time from the first sample the node receives (a hardware driver
  stamps ROS time). ``hydro run --driver external`` and ``hydro graph params`` set it.
- ``safety_state``: the contract's writer is reliable and transient-local, depth 1 (a controller that starts
  after the last change still hears it), but a driver with ROS's default QoS (volatile) must reach the
  controllers too: a transient-local reader never matches a volatile writer. The nodes read it twice
  (``hydro_bringup.qos.SAFETY_READER_QOS``, ``hydro_bringup.inputs.subscribe_safety``), each state once.
"""

from __future__ import annotations

from hydro.base.clock import TIME_BASES
from hydro_bringup.parameters import Param


def time_base_param() -> Param:
    """Return the read-only ``time_base`` parameter: how sample stamps become the scenario's time."""
    return Param(
        "time_base",
        "grid",
        f"how sample stamps become the scenario's time, one of {', '.join(TIME_BASES)}: grid = t_k = k·T "
        "from 0 (hydro_sim); first_sample = the driver's own clock, time counted from the first sample",
        read_only=True,
    )
