"""
The player: publishes a bag's messages on their topics with their recorded timing.

    ros2 run servobot_bridge player --ros-args -p bag_paths:="['bags/session1']" -p rate:=2.0

rate scales time (2.0 = twice as fast, 0 = as fast as possible); loop replays
forever; topics selects, remap renames (`/pose=/replay/pose`). Several bags
(the parts of a split recording) play one after another. Messages go out as
the recorded CDR bytes, each topic with the QoS it was recorded with. Every
MCAP chunk's CRC is checked first: a damaged chunk is reported (topic, time
range, messages lost) and stops the player with exit code 2 unless
skip_damaged is true, which plays the rest.

Ctrl-C and SIGTERM only set a flag (ros_util.install_stop_request), which the
playing loop reads between messages: with rclpy's own handlers the context was shut
down under a publish, and the second exception that the signal raised in
Python could land inside the handling of the first (a traceback at exit).
"""

from __future__ import annotations

from collections.abc import Callable
import sys
import time

from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosbags.interfaces import QosDurability, QosReliability
from servobot_sim.ros_util import (declare, reject_unknown_parameters,
                                   shut_down_ros, start_ros, stop_requested)

from servobot_bridge.bags.bag_files import BagError, check_bag, open_bag, read_messages
from servobot_bridge.bags.ros_types import message_class, parse_assignments


def _qos_of(connection):
    offered = getattr(connection.ext, 'offered_qos_profiles', None) or []
    reliable = not offered or all(q.reliability != QosReliability.BEST_EFFORT for q in offered)
    latched = bool(offered) and all(q.durability == QosDurability.TRANSIENT_LOCAL
                                    for q in offered)
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


class Player(Node):
    """Open every bag first (so a bad one fails before anything is sent), then play."""

    def __init__(self, args=None):
        super().__init__('player')
        paths = declare(self, 'bag_paths', [''], 'Bags to play, in order.', read_only=True)
        self.rate = declare(self, 'rate', 1.0, 'Time scale: 2.0 plays twice as fast; 0 as '
                            'fast as possible.', lo=0.0, hi=1e6)
        self.loop = declare(self, 'loop', False, 'Replay from the start when done.')
        # [''], not []: a ROS list parameter cannot be declared empty.
        topics = declare(self, 'topics', [''], "Topics to play; empty (the default ['']): all.")
        remaps = declare(self, 'remap', [''], 'Renames, from=to, e.g. /pose=/replay/pose; '
                         "the default [''] renames none.")
        self.start_delay_s = declare(self, 'start_delay_s', 0.5,
                                     'Wait this long for subscribers before playing (s).',
                                     lo=0.0, hi=3600.0)
        self.min_subscribers = declare(
            self, 'min_subscribers', 0, 'Start as soon as every topic has this many matched '
            'subscribers (at most start_delay_s); 0: always wait start_delay_s.', lo=0, hi=1000)
        self.exit_when_done = declare(self, 'exit_when_done', True,
                                      'Stop the node after the last message (unless loop).')
        self.linger_s = declare(self, 'linger_s', 1.0, 'After the last message, wait this '
                                'long for subscribers to receive it (s).', lo=0.0, hi=3600.0)
        skip_damaged = declare(self, 'skip_damaged', False,
                               'Play a bag with damaged (CRC mismatch) MCAP chunks without '
                               'them, instead of refusing it; each is reported either way.')
        reject_unknown_parameters(self, args)
        paths = [p for p in paths if p]
        if not paths:
            raise ValueError("node player: parameter 'bag_paths' is required")
        self.topics = {t for t in topics if t} or None
        self.remap = dict(parse_assignments(remaps, 'player', 'remap', 'from=to'))
        try:
            self.readers = [open_bag(p) for p in paths]
            self.damaged = [check_bag(reader) for reader in self.readers]
        except BagError as error:
            raise ValueError(f'node player: {error}') from None
        for reader, damaged in zip(self.readers, self.damaged):
            if not damaged:
                continue
            report = '; '.join(d.describe(reader.start_time) for d in damaged)
            if not skip_damaged:
                raise ValueError(f'node player: bag {reader.path}: {report}; set '
                                 'skip_damaged:=true to play the rest')
            self.get_logger().warning(f'bag {reader.path}: skipping {report}')
        # A topic asked for that no bag holds (a typo) would play nothing, or, alone and
        # looping, spin without end.
        recorded = {c.topic for reader in self.readers for c in reader.connections}
        missing = sorted((self.topics or set()) - recorded)
        if missing:
            raise ValueError(f"node player: parameter 'topics': {', '.join(missing)} in none of "
                             f"the bags (they hold {', '.join(sorted(recorded)) or 'nothing'})")
        self.publishers_by_topic = {}
        for reader in self.readers:
            for connection in reader.connections:
                if self.topics and connection.topic not in self.topics:
                    continue
                if connection.topic in self.publishers_by_topic:
                    continue
                try:
                    msg_class = message_class(connection.msgtype)
                except ValueError as error:
                    raise ValueError(f'node player: topic {connection.topic}: {error}') from None
                self.publishers_by_topic[connection.topic] = self.create_publisher(
                    msg_class, self.remap.get(connection.topic, connection.topic),
                    _qos_of(connection))
        self.published = 0

    def play(self, stopped: Callable[[], bool] = lambda: False) -> None:
        """Publish every message at its time (scaled by rate); return when done or stopped()."""
        deadline = time.monotonic() + self.start_delay_s
        while time.monotonic() < deadline and not stopped():
            if self.min_subscribers and all(
                    p.get_subscription_count() >= self.min_subscribers
                    for p in self.publishers_by_topic.values()):
                break
            time.sleep(0.02)
        self.get_logger().info(f'playing {len(self.readers)} bag(s) at rate {self.rate}'
                               f'{" in a loop" if self.loop else ""}')
        while True:
            for reader, damaged in zip(self.readers, self.damaged):
                started = time.monotonic()
                first = None
                for connection, timestamp, data in read_messages(reader, self.topics,
                                                                 damaged):
                    if first is None:
                        first = timestamp
                    if self.rate > 0:
                        due = started + (timestamp - first) / 1e9 / self.rate
                        _sleep_until(due, stopped)
                    if stopped():
                        return
                    self.publishers_by_topic[connection.topic].publish(bytes(data))
                    self.published += 1
            if not self.loop or stopped():
                break
        lost = sum(n or 0 for chunks in self.damaged for chunk in chunks
                   for n in chunk.lost.values())
        self.get_logger().info(f'played {self.published} messages'
                               + (f' ({lost} in damaged chunks skipped)' if lost else ''))


def _sleep_until(due: float, stopped: Callable[[], bool]) -> None:
    """Sleep until time.monotonic() reaches due, in short steps that look at stopped()."""
    while not stopped():
        left = due - time.monotonic()
        if left <= 0:
            return
        time.sleep(min(left, 0.05))


def main(args: list[str] | None = None) -> None:
    player = None
    code = 0
    try:
        start_ros(args)
        player = Player(args)
        player.play(stop_requested)
        # Give reliable subscribers time to receive the last messages before leaving.
        _sleep_until(time.monotonic() + player.linger_s, stop_requested)
        if not player.exit_when_done:
            executor = SingleThreadedExecutor()
            executor.add_node(player)
            while not stop_requested():
                executor.spin_once(timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except (ValueError, BagError) as error:
        print(f'error: {error}', file=sys.stderr)
        code = 2
    finally:
        shut_down_ros(player)
    sys.exit(code)


if __name__ == '__main__':
    main()
