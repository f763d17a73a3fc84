"""Swapping force-reference modifiers in contact does not jump the reference (docs/graph.md).

The lockstep benchmark graph (indirect adaptive, 1000 N on 70 000 N/m) runs into contact; then plain PBIC
(``modifier = none``) is started next to it — it only listens while the adaptive modifier publishes — and
the adaptive node is stopped (or killed). The new modifier takes over at the sample the old one left
unanswered, from the reference in force.
"""

from __future__ import annotations

import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from conftest import Spinner, probe_qos, shutdown_rclpy, wait_until

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
T_NS = 2_000_000
SWAP_AFTER = 1000  #: periods (2 s) of the adaptive scheme before the swap: the arm is pressing on the plate
AFTER = 250  #: periods recorded after the swap
#: what the new modifier logs on its first sample: the sample's time and the reference it took over from
FIRST_SAMPLE = re.compile(r"first sample t = ([0-9.]+) s; reference in force: ([-0-9.e]+) m")


#: Wall time within which the new modifier takes over from a killed one: a dead process leaves the graph 2 s
#: after its last announcement (hydro_bringup/config/fastdds.xml; Fast DDS's default: 20 s), then the new one
#: waits stale_timeout (0.5 s) more. A deadline with room for a loaded machine, well under the default's 20 s.
KILLED_TAKEOVER_S = 10.0


@dataclass
class Swap:
    x_r: dict[int, float]  #: force-axis reference per sample [m]
    force: dict[int, float]  #: contact force per sample [N]
    k_takeover: int  #: the new modifier's first sample
    in_force: float  #: the reference it took over from, by its own log [m]
    takeover_wall_s: float  #: wall time from stopping/killing the old modifier to the new one's first sample


def _swap(tmp_path: Path, kill: bool) -> Swap:
    """Run the benchmark into contact, start plain PBIC beside the adaptive modifier, stop it (SIGINT) or
    kill it (SIGKILL), and record the reference and force of every sample until the new one has run AFTER."""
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
        stopped = time.monotonic()
        if kill:
            old = graph.processes["indirect_adaptive"]
            old.kill()
            old.wait()
        else:
            assert graph.stop_node("indirect_adaptive") == 0
        # where the new modifier took over, from its own log: the chain (at real-time priority) may have run
        # hundreds of samples on while stop_node waited for the process to end
        assert wait_until(lambda: FIRST_SAMPLE.search(graph.log_text("modifier_b")) is not None, 60.0, spin)
        took_over_wall = time.monotonic() - stopped
        first = FIRST_SAMPLE.search(graph.log_text("modifier_b"))
        assert first is not None
        k_takeover, in_force = round(float(first.group(1)) * 1e9 / T_NS), float(first.group(2))
        took_over = wait_until(lambda: latest[0] >= k_takeover + AFTER, 60.0, spin)
        assert took_over, (k_takeover, latest[0], {n: graph.log_text(n)[-1500:] for n in graph.processes})
        assert "indirect_adaptive" in graph.failed() and "modifier_b" not in graph.failed()
    finally:
        try:  # the probe before the graph (docs/conventions.md, "Probes go before the graph they watch")
            spinner.stop()
            probe.destroy_node()
            shutdown_rclpy()
        finally:
            graph.stop()
    return Swap(x_r, force, k_takeover, in_force, took_over_wall)


def test_swapping_modifiers_in_contact_keeps_reference_and_force_continuous(tmp_path: Path) -> None:
    swap = _swap(tmp_path, kill=False)
    x_r, force, k_takeover, in_force = swap.x_r, swap.force, swap.k_takeover, swap.in_force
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


def test_a_killed_modifier_is_taken_over_within_seconds_without_a_jump(tmp_path: Path) -> None:
    """A SIGKILLed modifier says no goodbye: its publisher stays in the graph until the middleware drops
    it (2 s after its last announcement). The new one takes over then, from the last reference it heard."""
    swap = _swap(tmp_path, kill=True)
    assert swap.takeover_wall_s <= KILLED_TAKEOVER_S, swap.takeover_wall_s
    ks = np.array(sorted(k for k in swap.x_r if k >= SWAP_AFTER // 2))
    reference = np.array([swap.x_r[k] for k in ks])
    before = ks < swap.k_takeover
    # the first new reference is the one in force: the last the killed node published, as the new one
    # heard it (the probe may have lost the killed node's last few in flight: they die with their writer)
    assert reference[~before][0] == swap.in_force
    assert np.all(reference[~before] == swap.in_force)  # plain PBIC holds it
    # no jump: from the probe's last reference of the killed node, no further than the adaptive law moves
    # in the samples between
    adaptive_steps = np.abs(np.diff(reference[before]))
    unseen = swap.k_takeover - ks[before][-1]
    assert abs(swap.in_force - reference[before][-1]) <= unseen * adaptive_steps.max()
    assert min(swap.force[k] for k in ks[~before] if k in swap.force) > 500.0  # still pressing on the plate
