"""The verdict of a graph run, read from its bag: the driver at its rate, answered, never stopped.

Metrics computed from the answered samples alone look the same for a good run and a bad one (issue 24: a
latched force-limit stop, 47 watchdog trips or a driver at 1/30 of its rate all ended in normal-looking
metrics and exit 0). A run fails when

- a stop latched (e-stop, heartbeat, force limit: the ``safety_state`` messages say ``latched``);
- the watchdog tripped after commands had flowed (a ``safety_state`` entering ``CAUSE_WATCHDOG``);
- the driver published fewer than :data:`RATE_SHARE` of the samples its declared period gives over the run
  (``driver_samples``: the distinct ``joint_states`` stamps the bag holds from the run's first sample on);
- fewer than :data:`ANSWERED_SHARE` of those samples have a ``valve_command`` stamped the same.

``bag_samples`` counts the samples the bag holds complete (joint states, force and command: the rows the
metrics are computed from).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from hydro import topics
from hydro.bag import header_stamp_ns, read_bag_decoded
from hydro.safety.valves import CAUSES
from hydro.scenario.spec import Scenario

#: The share of the declared rate's samples the driver must publish over the run.
RATE_SHARE = 0.95
#: The share of the driver's samples the chain must answer (a command stamped with the sample).
ANSWERED_SHARE = 0.99
#: ``SafetyState.cause`` of a watchdog trip: its index in :data:`hydro.safety.valves.CAUSES`, as the nodes
#: encode it (hydro_bringup.messages).
CAUSE_WATCHDOG = CAUSES.index("watchdog")


@dataclass(frozen=True)
class RunVerdict:
    """What the bag says of a run, and why it failed (``failures`` empty: it did not)."""

    driver_samples: int  #: distinct joint_states stamps over the run
    expected_samples: int  #: the run's duration at the declared control period
    answered_samples: int  #: driver samples answered by a valve_command stamped the same
    bag_samples: int  #: samples with joint states, force and command in the bag
    stops_latched: list[str] = field(default_factory=list)  #: the reasons of the latched stops
    watchdog_trips: int = 0
    failures: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Whether the run passed every rule."""
        return not self.failures

    def as_dict(self) -> dict[str, Any]:
        """Return the verdict as plain values (for ``hydro run --json``)."""
        return {**asdict(self), "ok": self.ok}


def run_verdict(
    bag: Path, scenario: Scenario, namespace: str = "", first_stamp_ns: int | None = None
) -> RunVerdict:
    """Return the verdict of the run recorded in ``bag`` (the module docstring gives the rules).

    ``first_stamp_ns``: the run's first sample on the driver's clock (an external driver); None: t_0 = 0.
    """
    ns = namespace.rstrip("/")
    wanted = {name: f"{ns}/{name.lstrip('/')}" for name in (
        topics.JOINT_STATES, topics.WRENCH, topics.VALVE_COMMAND, topics.SAFETY_STATE,
    )}  # fmt: skip
    stamps: dict[str, set[int]] = {name: set() for name in wanted}
    states: list[tuple[int, Any]] = []
    by_topic = {topic: name for name, topic in wanted.items()}
    for topic, _received, msg in read_bag_decoded(bag, list(wanted.values())):
        name = by_topic[topic]
        if name == topics.SAFETY_STATE:
            states.append((header_stamp_ns(msg.header), msg))
        else:
            stamps[name].add(header_stamp_ns(msg.header))
    first = 0 if first_stamp_ns is None else first_stamp_ns
    end = first + round(scenario.duration * 1e9)
    run = {s for s in stamps[topics.JOINT_STATES] if first <= s < end}
    answered = run & stamps[topics.VALVE_COMMAND]
    complete = answered & stamps[topics.WRENCH]
    expected = scenario.n_steps
    # the states stamped before the run's end (a state is stamped with the driver's newest sample): what
    # an external driver says once the graph has stopped (its watchdog closing the valves) is not the run's
    during = [(t, msg) for t, msg in states if t < end]
    latched = sorted({str(msg.reason) for _t, msg in during if msg.latched})
    trips, before = 0, None
    for t, msg in during:  # in the order recorded: one writer, in order
        if int(msg.cause) == CAUSE_WATCHDOG and before != CAUSE_WATCHDOG and t >= first:
            trips += 1
        before = int(msg.cause)
    failures = []
    if latched:
        failures.append(f"a stop latched: {'; '.join(latched)}")
    if trips:
        failures.append(f"the watchdog tripped {trips} time(s): commands stopped reaching the driver")
    if len(run) < RATE_SHARE * expected:
        failures.append(
            f"the driver published {len(run)} samples of the {expected} its period gives "
            f"(T = {scenario.control_period * 1e3:g} ms over {scenario.duration:g} s): under "
            f"{RATE_SHARE:.0%} of its rate"
        )
    if run and len(answered) < ANSWERED_SHARE * len(run):
        failures.append(
            f"{len(answered)} of the driver's {len(run)} samples answered "
            f"({len(answered) / len(run):.1%}): under {ANSWERED_SHARE:.0%}"
        )
    return RunVerdict(
        driver_samples=len(run), expected_samples=expected, answered_samples=len(answered),
        bag_samples=len(complete), stops_latched=latched, watchdog_trips=trips, failures=failures,
    )  # fmt: skip
