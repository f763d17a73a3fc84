"""The QoS of hydro's topics (docs/graph.md): the chain's writers and readers, the driver's safety state."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

#: QoS of every chain topic (docs/graph.md): reliable, volatile. The depth is the writer's history: what a
#: reliable reader that falls behind (the recorder, a test probe on a busy machine) can still be re-sent;
#: with depth 10 such a reader lost samples, and with 1000 the recorder lost up to 25 % of a 10 s lockstep run
#: once the chain ran at real-time priority (seconds behind at the end). 10 000 periods = 20 s at T = 2 ms.
#: (KEEP_ALL is no way out: the middleware refuses the publish once ~10 000 samples wait — an exception in
#: the node — and a reader that refused samples for a full history was not re-sent them, measured.)
#: Transient-local: a reader that matches late (the recorder, whose discovery of each publisher can finish
#: after the first samples: bags lacked the first ~140 samples of task_reference, 1 run in 3) is handed
#: what was published before; the chain nodes' own readers are volatile and get nothing old.
CHAIN_DEPTH = 10_000
CHAIN_QOS = QoSProfile(
    depth=CHAIN_DEPTH, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
#: QoS of the chain nodes' own subscriptions: the reader keeps the newest 8 samples. A node never needs an
#: older one (it computes the newest complete stamp; lockstep has one or two in flight), and when it falls
#: behind in realtime a deep reader queue would make it work through a backlog of stale samples, the chain
#: latency growing without bound (p99 0.3 s at T = 2 ms with depth 1000) instead of skipping to the present.
CHAIN_READER_QOS = QoSProfile(
    depth=8, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
)


#: QoS of the driver's ``safety_state``: reliable, transient-local, the newest only — a latched state: a node
#: that starts (or matches) late is handed the state in force.
SAFETY_QOS = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
#: The two ``safety_state`` readers of every controller: transient-local (:data:`SAFETY_QOS`'s writer hands
#: its last state to a late reader) and volatile (matches a default-QoS driver, which a transient-local
#: reader does not: docs/driver.md, the topic contract).
SAFETY_READER_QOS = (
    SAFETY_QOS,
    QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE),
)
