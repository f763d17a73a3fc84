"""Swapping force-reference modifiers in contact does not jump the reference (issue 6, docs/graph.md).

The lockstep benchmark graph (indirect adaptive, 1000 N on 70 000 N/m) runs into contact; then plain PBIC
(``modifier = none``) is started next to it — it only listens while the adaptive modifier publishes — and
the adaptive node is stopped. The new modifier takes over at the sample the stopped one left unanswered,
from the reference in force.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from conftest import Spinner, probe_qos, wait_until

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
T_NS = 2_000_000
SWAP_AFTER = 1000  #: periods (2 s) of the adaptive scheme before the swap: the arm is pressing on the plate
AFTER = 250  #: periods recorded after the swap
#: what the new modifier logs on its first sample: the sample's time and the reference it took over from
FIRST_SAMPLE = re.compile(r"first sample t = ([0-9.]+) s; reference in force: ([-0-9.e]+) m")


def test_swapping_modifiers_in_contact_keeps_reference_and_force_continuous(tmp_path: Path) -> None:
    import rclpy
    from geometry_msgs.msg import WrenchStamped
    from hydro_bringup.messages import force_from, reference_from
    from hydro_msgs.msg import CartesianReference
    from rclpy.node import Node

    from hydro import topics
    from hydro.graph.compose import REALTIME_PRIORITY, graph_for
    from hydro.graph.processes import Graph, NodeSpec
    from hydro.scenario.spec import load_scenario

    scenario = load_scenario(ROOT / "scenarios" / "benchmark.yaml")
    rclpy.init()
    probe = Node("swap_probe")
    x_r: dict[int, float] = {}
    force: dict[int, float] = {}
    latest = [
        -1
    ]  # newest reference stamp heard [periods] (a max() over x_r per message would slow the probe)

    def on_reference(data: bytes) -> None:
        stamped = reference_from(probe, data, topics.POSITION_REFERENCE)
        if stamped is not None:
            k = stamped[0] // T_NS
            x_r.setdefault(k, -float(stamped[1].position[2]))
            latest[0] = max(latest[0], k)

    def on_wrench(data: bytes) -> None:
        stamped = force_from(probe, data)
        if stamped is not None:
            force.setdefault(stamped[0] // T_NS, stamped[1])

    # raw bytes and the EventsExecutor, as the nodes: a probe slower than the graph would fall more than
    # the writers' history (10 000 samples) behind and lose samples
    probe.create_subscription(
        CartesianReference, topics.POSITION_REFERENCE, on_reference, probe_qos(), raw=True
    )
    probe.create_subscription(WrenchStamped, topics.WRENCH, on_wrench, probe_qos(), raw=True)
    # spun by a thread of its own: while stop_node waits for the old modifier to end, the probe must keep
    # taking (a reader left untaken stops acknowledging, and the stopping writer's hand-over times out)
    spinner = Spinner(probe, events=True).start()
    spin = Spinner.wait

    graph = Graph(graph_for(scenario, "lockstep"), tmp_path)
    try:
        graph.start()
        assert wait_until(lambda: len(x_r) >= SWAP_AFTER, 120.0, spin), graph.failed()
        graph.start_node(
            # at the chain's priority, as the runner starts a modifier: the critical path is all SCHED_FIFO
            NodeSpec(
                "hydro_control",
                "modifier",
                "modifier_b",
                {"modifier": "none", "a2": 0.15, "realtime_priority": REALTIME_PRIORITY},
            )
        )
        listening = "hearing another modifier's position_reference"
        assert wait_until(lambda: listening in graph.log_text("modifier_b"), 60.0, spin)
        listened = latest[0]
        assert wait_until(lambda: latest[0] >= listened + 100, 60.0, spin)  # the adaptive one still runs
        assert graph.stop_node("indirect_adaptive") == 0
        # where the new modifier took over, from its own log: the probe did not spin while stop_node waited
        # for the process to end, and the chain (at real-time priority) may have run hundreds of samples on
        assert wait_until(lambda: FIRST_SAMPLE.search(graph.log_text("modifier_b")) is not None, 60.0, spin)
        first = FIRST_SAMPLE.search(graph.log_text("modifier_b"))
        assert first is not None
        k_takeover, in_force = round(float(first.group(1)) * 1e9 / T_NS), float(first.group(2))
        took_over = wait_until(lambda: latest[0] >= k_takeover + AFTER, 60.0, spin)
        assert took_over, (k_takeover, latest[0], {n: graph.log_text(n)[-1500:] for n in graph.processes})
        assert "indirect_adaptive" in graph.failed() and "modifier_b" not in graph.failed()
    finally:
        graph.stop()
        spinner.stop()
        probe.destroy_node()
        rclpy.shutdown()

    ks = np.arange(SWAP_AFTER // 2, max(x_r) + 1)
    # every period answered; only the stopped node's last message (killed mid-publish) may miss the probe
    missing = [int(k) for k in ks if k not in x_r or k not in force]
    assert all(abs(k - k_takeover) <= 3 for k in missing), (missing, k_takeover)
    ks = np.array([k for k in ks if k not in missing])
    reference, f = np.array([x_r[k] for k in ks]), np.array([force[k] for k in ks])
    # plain PBIC holds the reference it took over: the trailing constant run of the reference
    i = len(reference) - 1
    while i > 0 and reference[i - 1] == reference[-1]:
        i -= 1
    assert len(reference) - i >= AFTER, "the reference moved after the swap"
    adaptive_steps = np.abs(np.diff(reference[:i]))
    assert adaptive_steps.max() > 0.0  # the adaptive scheme was moving x_r every period before
    assert abs(reference[i] - reference[i - 1]) <= adaptive_steps.max()  # no jump at the takeover
    # the held reference is the one in force when the new modifier started: the stopped one's last output
    assert ks[i] == k_takeover - 1 and reference[i] == in_force
    k_swap = ks[i]
    assert f[i:].min() > 500.0  # the swap happened in contact, pressing on the plate
    # the force changes across the swap no faster than under the adaptive scheme before it
    rate_before = np.max(np.abs(np.diff(f[:i])))
    rate_across = np.max(np.abs(np.diff(f[np.abs(ks - k_swap) <= 20])))
    assert rate_across <= rate_before
