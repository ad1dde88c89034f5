"""
The recorder: chosen topics into a rosbag2 bag (MCAP by default), CDR bytes as received.

    ros2 run servobot_bridge recorder --ros-args -p bag_path:=bags/session1

Topics may appear after it starts; each is subscribed when its publisher shows
up, with a QoS compatible with the publisher's (best effort for sensor data,
transient local for latched topics), as `ros2 bag record` does. Ctrl-C or
SIGTERM close the bag so that it is complete; buffered messages are flushed
every flush_period_s, which bounds what a SIGKILL can lose.
"""

from __future__ import annotations

import time

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from servobot_sim.ros_util import declare, reject_unknown_parameters, spin_node

from servobot_bridge.bags.bag_files import BagError, BagExistsError, BagWriter
from servobot_bridge.bags.ros_types import message_class, parse_assignments

DEFAULT_TOPICS = ['/sensor_state', '/gait_command', '/pose', '/generation_stats']


class Recorder(Node):
    """Subscribe (raw) to each wanted topic and write every message to the bag."""

    def __init__(self):
        super().__init__('recorder')
        self.bag_path = declare(self, 'bag_path', '', 'Bag to create (must not exist).',
                                read_only=True)
        self.wanted = [t if t.startswith('/') else '/' + t for t in declare(
            self, 'topics', DEFAULT_TOPICS, 'Topics to record.')]
        topic_types = declare(self, 'topic_types', [''],
                              'topic=type pairs to subscribe before any publisher appears, '
                              'e.g. /sensor_state=servobot_msgs/msg/SensorState (reliable).')
        storage = declare(self, 'storage', 'mcap', 'Bag storage: mcap or sqlite3.',
                          read_only=True)
        max_mb = declare(self, 'max_bag_size_mb', 0.0,
                         'Split into a new bag after this many MB of messages; 0: never.',
                         lo=0.0, hi=1e7)
        max_s = declare(self, 'max_bag_duration_s', 0.0,
                        'Split into a new bag after this many seconds; 0: never.',
                        lo=0.0, hi=1e7)
        self.flush_period_s = declare(self, 'flush_period_s', 0.5,
                                      'Flush buffered messages to disk this often (s).',
                                      lo=0.01, hi=3600.0)
        discovery_s = declare(self, 'discovery_period_s', 0.2,
                              'How often to look for the wanted topics (s).', lo=0.01, hi=60.0)
        reject_unknown_parameters(self)  # before the bag is created
        if not self.bag_path:  # after: --help needs none
            raise ValueError("node recorder: parameter 'bag_path' is required")
        try:
            self.bag = BagWriter(self.bag_path, storage, int(max_mb * 1e6), int(max_s * 1e9))
        except BagExistsError as error:
            raise ValueError(f'node recorder: {error}; choose another bag_path') from None
        except BagError as error:
            raise ValueError(f'node recorder: {error}') from None
        self.subscriptions_by_topic = {}
        for topic, type_name in parse_assignments(topic_types, 'recorder', 'topic_types',
                                                  'topic=type'):
            self._subscribe(topic, type_name, reliable=True, transient_local=False, strict=True)
        self.create_timer(discovery_s, self.discover)
        self.create_timer(self.flush_period_s, self.bag.flush)
        self.get_logger().info(f'waiting for {", ".join(self.wanted)} to record them into '
                               f'{self.bag_path}')

    def discover(self) -> None:
        types = dict(self.get_topic_names_and_types())
        for topic in self.wanted:
            if topic in self.subscriptions_by_topic or topic not in types:
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                           for p in publishers)
            latched = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                          for p in publishers)
            self._subscribe(topic, types[topic][0], reliable, latched, strict=False)

    def _subscribe(self, topic, type_name, reliable, transient_local, strict):
        try:
            msg_class = message_class(type_name)
            self.bag.add_topic(topic, type_name, reliable, transient_local)
        except (ValueError, BagError) as error:
            if strict:
                raise ValueError(f'node recorder: topic {topic}: {error}') from None
            self.get_logger().error(f'not recording {topic}: {error}')
            self.subscriptions_by_topic[topic] = None
            return
        qos = QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=1000,
            reliability=ReliabilityPolicy.RELIABLE if reliable
            else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local
            else DurabilityPolicy.VOLATILE)
        self.subscriptions_by_topic[topic] = self.create_subscription(
            msg_class, topic, lambda data, t=topic: self.on_message(t, data), qos, raw=True)
        self.get_logger().info(f'recording {topic} ({type_name})')

    def on_message(self, topic: str, data: bytes) -> None:
        self.bag.write(topic, time.time_ns(), data)

    def destroy_node(self) -> None:
        if getattr(self, 'bag', None) is not None:
            self.bag.close()
            self.get_logger().info(f'closed {self.bag_path}: {self.bag.count} messages in '
                                   f'{len(self.bag.parts)} bag(s)')
            self.bag = None
        return super().destroy_node()


def main(args: list[str] | None = None) -> None:
    spin_node(Recorder, args)


if __name__ == '__main__':
    main()
