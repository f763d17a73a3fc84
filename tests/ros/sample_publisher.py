"""A separate process that publishes ``samples.make_sample`` of every custom type at 20 Hz until stopped."""

from __future__ import annotations

import sys
from pathlib import Path

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

sys.path.insert(0, str(Path(__file__).parent))
from samples import CUSTOM_TYPES, make_sample, topic_of


class SamplePublisher(Node):
    def __init__(self) -> None:
        super().__init__("sample_publisher")
        self._pairs = []
        for name in CUSTOM_TYPES:
            sample = make_sample(name)
            self._pairs.append((self.create_publisher(type(sample), topic_of(name), 10), sample))
        self.create_timer(0.05, self._publish)

    def _publish(self) -> None:
        for publisher, sample in self._pairs:
            publisher.publish(sample)


def main() -> None:
    rclpy.init()
    node = SamplePublisher()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()
