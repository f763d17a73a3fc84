"""The controller graph against a driver that is not ours: ``hydro run SCENARIO --graph --driver external``.

The nodes are the scenario's (:func:`hydro.graph.compose.graph_for`) without ``hydro_sim``, changed only where
the simulator's knowledge would be wrong on a real arm:

- no start pose of the simulator: the task's ``hold`` origin is NaN, i.e. the tool position of the first
  ``joint_states`` the task receives; the impedance filter and the modifier start from their first sample
  anyway (bumpless: the first command holds the arm where it is);
- no position of the simulator's frame: every position the scenario gives there — a modifier's locations
  (``x_e_hat_0``, ``x_e``, ``x_ei``, bounds: ``hydro.modifiers.registry.location_keys``), a ``fixed`` or
  ``circle`` reference — moves with the arm, by its first sample less the scenario's start
  (``frame_origin``, the simulator's start tool position);
- realtime: the nodes count the scenario's time from the first sample (``time_base = first_sample``): a
  hardware driver stamps its own clock (ROS time), neither from 0 nor on a k·T grid;
- the NPI controller is given the driver's encoder resolution (``encoder_resolution``; default the
  scenario's plant file's);
- the recorder reads the driver's contract topics (:data:`hydro.topics.DRIVER_OUTPUTS`) from its start,
  volatile, so it matches a volatile driver as early as the controllers do;
- ``hydro_bringup/driver_watch`` waits for the driver (saying so), and ends the run ``duration`` after the
  first sample on the driver's clock; its report (first stamp, first joints, the driver's node) is read
  here.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from hydro import topics
from hydro.graph.compose import (
    ESTIMATION_NODES,
    REALTIME_PRIORITY,
    graph_chain_priority,
    graph_for,
    off_chain_middleware_priority,
    subscribed,
)
from hydro.graph.processes import NodeSpec
from hydro.impedance.force_axis import AXIS, SIGN
from hydro.scenario.spec import Scenario
from hydro.scenario.wiring import resolve

DRIVERS: tuple[str, ...] = ("sim", "external")
#: The executables that run a force-reference modifier (their locations move with the arm).
MODIFIER_EXECUTABLES = frozenset({"modifier", *ESTIMATION_NODES.values()})
SIM_DRIVER = "hydro_sim"
WATCH_NAME = "driver_watch"
#: Wall time ``hydro run --driver external`` waits for a driver's first sample by default [s].
DRIVER_TIMEOUT_S = 120.0
#: Wall time between the runner's "waiting for a driver" lines [s].
NOTICE_PERIOD_S = 10.0


def check_namespace(namespace: str) -> str:
    """``namespace`` as an absolute ROS namespace ('' stays ''); ValueError naming the rule."""
    if not namespace:
        return ""
    ns = "/" + namespace.strip("/")
    parts = ns[1:].split("/")
    if not all(
        p and (p[0].isalpha() or p[0] == "_") and all(c.isalnum() or c == "_" for c in p) for p in parts
    ):
        raise ValueError(
            f"--namespace must be ROS name tokens (letters, digits, _; not starting with a digit) separated "
            f"by /, got {namespace!r}"
        )
    return ns


def check_encoder_resolution(values: Sequence[float] | None) -> None:
    """Refuse an ``--encoder-resolution`` that is not three finite values > 0 [rad rad m] (None: none)."""
    if values is not None and not all(math.isfinite(v) and v > 0.0 for v in values):
        raise ValueError(f"--encoder-resolution must be 3 finite values > 0 [rad rad m], got {list(values)}")


def controller_nodes(
    scenario: Scenario,
    mode: str = "realtime",
    realtime_priority: int = REALTIME_PRIORITY,
    encoder_resolution: Sequence[float] | None = None,
) -> list[NodeSpec]:
    """The scenario's controller nodes for an external driver (the module's docstring says what changes)."""
    start = resolve(scenario).origin  # the simulator's start tool position, base frame [m]
    nodes = []
    for node in graph_for(scenario, mode, realtime_priority):
        if node.name == SIM_DRIVER:
            continue
        parameters = dict(node.parameters)
        if node.executable == "task":
            parameters["position.origin"] = [math.nan] * 3  # the arm's first sample, not the sim's start
        if node.executable in ("task", "npi_controller"):
            parameters["time_base"] = "first_sample" if mode == "realtime" else "grid"
        if node.executable == "task":
            parameters["frame_origin"] = [float(v) for v in start]
        if node.executable in MODIFIER_EXECUTABLES:
            parameters["frame_origin"] = SIGN * float(start[AXIS])
        if node.executable == "npi_controller" and encoder_resolution is not None:
            parameters["encoder_resolution"] = [float(v) for v in encoder_resolution]
        nodes.append(replace(node, parameters=parameters))
    return nodes


def watch_node(duration: float, timeout: float, report: Path, nodes: Sequence[NodeSpec]) -> NodeSpec:
    """Return the watch of a graph of ``nodes`` (and a recorder).

    It asks for the driver once every node that reads ``joint_states`` is up.
    """
    readers = sum(topics.JOINT_STATES in subscribed(n.executable) for n in nodes) + 2  # + recorder, itself
    middleware = off_chain_middleware_priority(graph_chain_priority(nodes))  # below the chain
    period = next(float(n.parameters["control_period"]) for n in nodes if "control_period" in n.parameters)
    return NodeSpec("hydro_bringup", "driver_watch", WATCH_NAME, {
        "duration": float(duration), "timeout": float(timeout), "report_file": str(report),
        "expected_subscribers": readers, "middleware_priority": middleware, "control_period": period,
    })  # fmt: skip


def recorder_expects() -> list[str]:
    """The recorder's ``expect`` parameter: the driver's contract topics with their types."""
    return [f"{topic}={msgtype}" for topic, msgtype in topics.DRIVER_OUTPUTS.items()]


#: The recorder's parameters beside an external driver: it reads the driver's topics from its start, and
#: only its bag-writing thread is niced — its middleware threads acknowledge at SCHED_FIFO above every normal
#: thread and below the chain (``hydro.graph.compose.off_chain_middleware_priority``: above the chain, as
#: until issue 23, a busy recorder thread starved the chain), as a default-QoS driver keeps only 10 samples
#: (50 ms at T = 5 ms) for a reader that is slow to. Measured on the reference driver:
#: a fully niced recorder lost 3-9 of ~2600 samples per topic beside a loaded machine's test run; with
#: normal-priority receive threads, 71 of 3020 in bursts of ~50 ms at load 22 (the chain at FIFO and other
#: jobs took both CPUs); at SCHED_FIFO 5, below the chain, 54 of 3929 once in CI (98.63 %). Its bag-writing
#: thread is not niced either: it takes each message from the middleware's reader under the reader's lock,
#: and a niced thread preempted there held the FIFO receive thread out — 44 samples (220 ms) of all three
#: driver topics lost at once in 1 of 3 runs under the stress script, none in 4 runs at nice 0.
RECORDER_PARAMETERS: dict[str, object] = {"expect": recorder_expects(), "nice_middleware": False, "nice": 0}


@dataclass(frozen=True)
class DriverReport:
    """What the watch saw: its state, the first sample, the driver.

    ``state`` is starting (the controllers) | waiting (for the driver) | running | done | timeout.
    """

    state: str
    first_stamp_ns: int | None = None
    first_position: tuple[float, ...] = ()
    driver: tuple[str, ...] = ()
    last_stamp_ns: int | None = None
    samples: int = 0
    error: str = ""
    status: str = ""  #: the watch's last status line (one a second while running)


def read_report(path: Path) -> DriverReport:
    """The watch's report (state ``waiting`` while it has written none)."""
    try:
        data: dict[str, Any] = json.loads(path.read_text())
    except (OSError, ValueError):
        return DriverReport("starting")
    return DriverReport(
        state=str(data.get("state", "starting")),
        first_stamp_ns=data.get("first_stamp_ns"),
        first_position=tuple(data.get("first_position", ())),
        driver=tuple(data.get("driver", ())),
        last_stamp_ns=data.get("last_stamp_ns"),
        samples=int(data.get("samples", 0)),
        error=str(data.get("error", "")),
        status=str(data.get("status", "")),
    )


class DriverWait:
    """The runner's side of the wait for an external driver.

    One line while waiting (every :data:`NOTICE_PERIOD_S`), one when the driver is found; :meth:`poll` is
    the report, a TimeoutError (one line) when the watch gave up.
    """

    def __init__(self, report: Path, where: str, timeout: float, say: Callable[[str], None]) -> None:
        self.report, self.where, self.timeout, self.say = report, where, timeout, say
        self._started = time.monotonic()
        self._noticed = -math.inf
        self._found = False
        self._asked = False
        self._status = ""

    def poll(self) -> DriverReport:
        """Return the watch's report, saying what changed; raise TimeoutError when the watch gave up."""
        report = read_report(self.report)
        now = time.monotonic()
        if report.state == "starting" and now - self._noticed >= NOTICE_PERIOD_S:
            self._noticed = now
            self.say(f"starting the controllers ({now - self._started:.0f} s)")
        elif report.state == "waiting" and not self._asked:
            self._asked, self._noticed = True, now
            self.say(f"waiting for a driver on {self.where} (up to {self.timeout:g} s): start it now")
        elif report.state == "waiting" and now - self._noticed >= NOTICE_PERIOD_S:
            self._noticed = now
            self.say(
                f"waiting for a driver on {self.where} ({now - self._started:.0f} s of {self.timeout:g} s): "
                "start it now"
            )
        if report.first_stamp_ns is not None and not self._found:
            self._found = True
            named = f" ({', '.join(report.driver)})" if report.driver else ""
            self.say(f"driver found{named}: first joints {list(report.first_position)}; running")
        if report.status and report.status != self._status:
            self._status = report.status
            self.say(report.status)
        if report.state == "timeout":
            raise TimeoutError(report.error or f"no driver on {self.where} within {self.timeout:g} s")
        return report


def contract_topics(namespace: str) -> str:
    """The driver topics waited on, as resolved in ``namespace``."""
    return ", ".join(f"{namespace}/{t}" for t in (topics.JOINT_STATES, topics.WRENCH))
