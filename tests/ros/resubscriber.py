"""Drop a subscription in its own callback, again and again, as the graph's nodes do once at start.

The impedance filter destroys its ``joint_states`` subscription, and the modifier its reference in force,
inside the callback of their first sample, on the EventsExecutor, while the driver keeps publishing: the
Fast DDS reader's teardown (``rcl_subscription_fini`` → ``DataReaderImpl`` → ``ResourceEvent``) runs in
the middle of traffic. This process repeats that ``CYCLES`` times on ``TOPIC`` — subscribe, take one
sample, destroy the subscription in the callback, subscribe again — and prints one line per 50 cycles and
``done CYCLES`` at the end; a hang in that path shows as a process that stops printing.

Usage: ``resubscriber.py TOPIC CYCLES``.
"""

from __future__ import annotations

import sys
import time

import rclpy
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)


class Resubscriber(Node):
    def __init__(self, topic: str, cycles: int) -> None:
        super().__init__("resubscriber")
        self.topic, self.cycles, self.done = topic, cycles, 0
        self.start = time.monotonic()
        self.subscription = self.create_subscription(Float64MultiArray, topic, self.on_sample, QOS)

    def on_sample(self, _msg: Float64MultiArray) -> None:
        if self.subscription is None:
            return  # a sample in flight when its subscription went
        self.destroy_subscription(self.subscription)  # as ImpedanceFilterNode does on its first sample
        self.subscription = None
        self.done += 1
        if self.done % 50 == 0:
            print(f"{self.done} cycles in {time.monotonic() - self.start:.1f} s", flush=True)
        if self.done < self.cycles:
            self.subscription = self.create_subscription(Float64MultiArray, self.topic, self.on_sample, QOS)


def main() -> None:
    topic, cycles = sys.argv[1], int(sys.argv[2])
    rclpy.init()
    node = Resubscriber(topic, cycles)
    executor = EventsExecutor()
    executor.add_node(node)
    try:
        while node.done < cycles:
            executor.spin_once(timeout_sec=0.1)
        print(f"done {cycles}", flush=True)
    finally:
        executor.remove_node(node)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
