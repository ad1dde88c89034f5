"""
Gait trials on the robot: walk each gait for n step cycles, stop, and record the end pose.

    ros2 run servobot_bridge gait_trial --ros-args -p bag_path:=bags/gait_trials
    ros2 run servobot_bridge gait_trial --ros-args -p bag_path:=bags/gait_trials \
        -p poses_csv:=measured.csv          # non-interactive: end poses from a file

It answers the bridge's `sensor_state` with `gait_command` as the controller
does, one command per sensor frame, `cycles` times, then stops answering, so
the bridge sends the stop gait once `watchdog_s` has passed (that stops the
robot after exactly `cycles` step cycles when a step cycle takes longer than
the watchdog: the firmware's takes ~0.6 s, the watchdog 0.5 s; frames that come
sooner are counted as `late_frames`). Between trials it asks you to put the
robot back at the marked start, facing the marked heading, and to type the
end pose of its centre in the start's frame: x forward and y to the left (cm),
heading counter-clockwise (degrees). With `poses_csv` it reads them from a
CSV in fit_gaits' format instead; `walk_only` records no pose (the poses come
from elsewhere, e.g. a tracker or the emulator's event log).

Everything goes into a rosbag2 bag: every command sent, every sensor state
received and one servobot_msgs/GaitTrial per trial (topic /gait_trial/trial);
the trials are also written to `<bag_path>.csv` for fit_gaits. A trial that
has finished is never lost: the bag and the CSV are complete after Ctrl-C.
A bag that ends without a trial (no bridge answered, Ctrl-C before the first
one ended) is removed, so that the same command can be run again.

Ctrl-C and SIGTERM only set a flag (ros_util.install_stop_request), read
between the trial loop's spins (each 0.02 s): rclpy's own handlers shut the
context down under whatever rcl call was running (a publish in on_state, a log
line), which then failed with RCLError. Waiting for your typing, where no rcl
call runs, a signal ends the prompt at once.
"""

from __future__ import annotations

from collections.abc import Callable
import math
import shutil
import sys
import time
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rclpy.serialization import serialize_message
from servobot_msgs.msg import GaitCommand, GaitTrial, SensorState
from servobot_sim.cli import cli_error
from servobot_sim.model.config import ConfigError
from servobot_sim.model.gaits import NUM_GAITS
from servobot_sim.ros_util import (check_stop, declare, RELIABLE, reject_unknown_parameters,
                                   shut_down_ros, start_ros, stop_raising, Stopped)

from servobot_bridge.bags.bag_files import BagError, BagExistsError, BagWriter
from servobot_bridge.robot.gait_fit import read_trials_csv, TRIAL_COLUMNS, write_trials_csv

TRIAL_TOPIC = '/gait_trial/trial'


class TrialError(RuntimeError):
    """The trials cannot go on (no robot, poses that do not match); the message says why."""


class GaitTrialNode(Node):
    """Answers sensor frames while a trial walks; the trial loop runs outside callbacks."""

    def __init__(self):
        super().__init__('gait_trial')
        self.gaits = list(declare(self, 'gaits', list(range(NUM_GAITS)),
                                  'Gaits to measure, in this order (0-15).'))
        if not self.gaits or any(not 0 <= g < NUM_GAITS for g in self.gaits):
            raise ValueError(f'node gait_trial: parameter \'gaits\' = {self.gaits}: every '
                             f'gait must be 0-{NUM_GAITS - 1}')
        self.trials = declare(self, 'trials', 5, 'Trials per gait.', lo=1, hi=1000)
        self.cycles = declare(self, 'cycles', 4, 'Step cycles per trial: 4 keeps the '
                              'sharpest shipped turn (40 degrees a cycle) under half a turn, '
                              'so the end heading is unambiguous.', lo=1, hi=1000)
        self.bag_path = declare(self, 'bag_path', '', 'Bag to create (must not exist).',
                                read_only=True)
        poses_csv = declare(self, 'poses_csv', '', 'End poses from this CSV (fit_gaits '
                            'format, one row per trial in order) instead of asking.')
        self.walk_only = declare(self, 'walk_only', False, 'Walk the trials without asking '
                                 'for end poses (they come from elsewhere).')
        self.watchdog_s = declare(self, 'bridge_watchdog_s', 0.5, "The bridge's watchdog_s: "
                                  'frames sooner than this after the last command are late.',
                                  lo=0.0, hi=60.0)
        self.settle_s = declare(self, 'settle_s', 1.5, 'Wait this long after the last '
                                'command for the robot to stand still (s).', lo=0.0, hi=60.0)
        self.drain_s = declare(self, 'drain_s', 0.3, 'Before a trial, ignore sensor states '
                               'for this long (those queued while waiting for you) (s).',
                               lo=0.0, hi=10.0)
        self.frame_timeout_s = declare(self, 'frame_timeout_s', 5.0, 'No sensor state for '
                                       'this long during a trial is an error (s).',
                                       lo=0.1, hi=600.0)
        reject_unknown_parameters(self)  # and --help, before bag_path is asked for
        if not self.bag_path:
            raise ValueError("node gait_trial: parameter 'bag_path' is required")
        self.poses = None
        if poses_csv:
            try:
                self.poses = read_trials_csv(poses_csv)
            except ConfigError as error:
                raise ValueError(f'node gait_trial: {error}') from None
            plan = [gait for gait in self.gaits for _ in range(self.trials)]
            if len(self.poses.gait) != len(plan):
                raise ValueError(f'node gait_trial: {poses_csv} has {len(self.poses.gait)} '
                                 f'trials, the plan {len(plan)} ({len(self.gaits)} gaits x '
                                 f'{self.trials})')
            for row, gait in enumerate(plan):
                if (self.poses.gait[row], self.poses.cycles[row]) != (gait, self.cycles):
                    raise ValueError(
                        f'node gait_trial: poses_csv row {row + 1} is gait '
                        f'{self.poses.gait[row]} of {self.poses.cycles[row]} cycles; the plan\'s '
                        f'trial {row + 1} is gait {gait} of {self.cycles}')
        try:
            self.bag = BagWriter(self.bag_path)
            self.bag.add_topic('/gait_command', 'servobot_msgs/msg/GaitCommand')
            self.bag.add_topic('/sensor_state', 'servobot_msgs/msg/SensorState', reliable=False)
            self.bag.add_topic(TRIAL_TOPIC, 'servobot_msgs/msg/GaitTrial')
        except BagExistsError as error:
            raise ValueError(f'node gait_trial: {error}; choose another bag_path') from None
        except BagError as error:
            raise ValueError(f'node gait_trial: {error}') from None
        self.rows = []
        self.trials_saved = 0
        self.command_pub = self.create_publisher(GaitCommand, 'gait_command', RELIABLE)
        self.trial_pub = self.create_publisher(GaitTrial, '~/trial', RELIABLE)
        self.create_subscription(SensorState, 'sensor_state', self.on_state,
                                 qos_profile_sensor_data)
        self.gait = None        # the gait of the trial walking now, None between trials
        self.sent = 0
        self.late = 0
        self.after_step = -1    # only states newer than this one are answered
        self.last_step = -1
        self.last_state_s = None
        self.last_command_s = None

    def record(self, topic: str, message: Any) -> None:
        self.bag.write(topic, time.time_ns(), serialize_message(message))

    def on_state(self, state: SensorState) -> None:
        self.record('/sensor_state', state)
        self.last_step = state.step
        self.last_state_s = time.monotonic()
        if self.gait is None or state.step <= self.after_step:
            return
        if self.sent < self.cycles:
            command = GaitCommand(gait=self.gait, step=state.step)
            command.header.stamp = self.get_clock().now().to_msg()
            self.command_pub.publish(command)
            self.record('/gait_command', command)
            self.sent += 1
            self.last_command_s = self.last_state_s
        elif self.last_state_s - self.last_command_s < self.watchdog_s:
            self.late += 1

    def spin_for(self, seconds: float, done: Callable[[], bool] = lambda: False) -> None:
        deadline = time.monotonic() + seconds
        while not done() and time.monotonic() < deadline:
            check_stop()
            rclpy.spin_once(self, timeout_sec=0.02)

    def walk(self, gait: int) -> int:
        """Walk one trial of gait: `cycles` answered frames, then stand still; return late."""
        self.spin_for(self.drain_s)
        self.after_step = self.last_step
        self.gait, self.sent, self.late = gait, 0, 0
        started = time.monotonic()
        while self.sent < self.cycles:
            self.spin_for(0.1)
            last = max(self.last_state_s or started, started)
            if time.monotonic() - last > self.frame_timeout_s:
                self.gait = None
                raise TrialError(f'no sensor_state for {self.frame_timeout_s:g} s during gait '
                                 f'{gait}: is the bridge running and the robot connected?')
        self.spin_for(self.settle_s)
        self.gait = None
        if self.late:
            self.get_logger().warning(
                f'gait {gait}: {self.late} sensor frame(s) came within {self.watchdog_s:g} s '
                'of the last command: the robot may have walked that many cycles more (its '
                "step cycle is shorter than the bridge's watchdog_s)")
        return self.late

    def end_pose(self, gait: int, index: int) -> tuple[float, ...] | None:
        """Return the measured end pose (x_cm, y_cm, heading_deg), or None when walk_only."""
        if self.walk_only:
            return None
        if self.poses is not None:
            row = len(self.rows)
            return (float(self.poses.x_cm[row]), float(self.poses.y_cm[row]),
                    float(self.poses.heading_deg[row]))
        while True:
            text = self.ask(f'gait {gait} trial {index}: end pose "x_cm y_cm heading_deg" of '
                            'the robot\'s centre in the start\'s frame: ')
            try:
                values = [float(v) for v in text.replace(',', ' ').split()]
                if len(values) == 3 and all(math.isfinite(v) for v in values):
                    return tuple(values)
            except ValueError:
                pass
            print(f'error: {text!r} is not three numbers (x_cm y_cm heading_deg)',
                  file=sys.stderr)

    def ask(self, prompt: str) -> str:
        """Return a line typed after prompt; Ctrl-C or SIGTERM meanwhile raises Stopped."""
        with stop_raising():  # no rcl call runs while input() waits
            return input(prompt)

    def save(self, gait: int, index: int, late: int,
             pose: tuple[float, ...] | None) -> None:
        trial = GaitTrial(gait=gait, trial=index, cycles=self.cycles, late_frames=late,
                          measured=pose is not None)
        trial.header.stamp = self.get_clock().now().to_msg()
        if pose is not None:
            trial.x_cm, trial.y_cm, trial.heading_deg = pose
            self.rows.append((gait, self.cycles, *pose))
            write_trials_csv(self.bag_path.rstrip('/') + '.csv', self.rows)
        self.trial_pub.publish(trial)
        self.record(TRIAL_TOPIC, trial)
        self.bag.flush()
        self.trials_saved += 1

    def run(self) -> None:
        """Walk the trials one after the other; every finished trial is in the bag at once."""
        interactive = self.poses is None and not self.walk_only
        for gait in self.gaits:
            for index in range(self.trials):
                if interactive:
                    self.ask(f'gait {gait} trial {index}: put the robot at the marked start, '
                             'facing the marked heading, and press Enter ')
                self.get_logger().info(f'gait {gait} trial {index}: walking {self.cycles} '
                                       'cycles')
                late = self.walk(gait)
                self.save(gait, index, late, self.end_pose(gait, index))
        self.get_logger().info(f'{len(self.gaits) * self.trials} trials recorded in '
                               f'{self.bag_path}' + ('' if self.walk_only else
                                                     f' and {self.bag_path}.csv ('
                                                     f'{",".join(TRIAL_COLUMNS)})'))

    def created_an_empty_bag(self) -> bool:
        """Whether this node created its bag and has saved no trial in it."""
        return getattr(self, 'bag', None) is not None and not self.trials_saved

    def destroy_node(self) -> None:
        if getattr(self, 'bag', None) is not None:
            empty = self.created_an_empty_bag()
            self.bag.close()
            self.bag = None
            if empty:  # the node's own new folder, nothing a user made
                shutil.rmtree(self.bag_path, ignore_errors=True)
        return super().destroy_node()


def main(args: list[str] | None = None) -> None:
    # Before anything else, so that no signal is ever rclpy's or Python's KeyboardInterrupt.
    start_ros(args)
    node = None
    try:
        node = GaitTrialNode()
        node.run()
    except (Stopped, EOFError):
        if node is not None and node.created_an_empty_bag():
            print(f'gait_trial: stopped before the first trial ended; the empty bag '
                  f'{node.bag_path} is removed', file=sys.stderr)
    except (ValueError, TrialError) as error:
        removed = ''
        if node is not None and node.created_an_empty_bag():
            removed = f' (no trial was recorded: the empty bag {node.bag_path} is removed)'
        cli_error(f'{error}{removed}')
    finally:
        shut_down_ros(node)


if __name__ == '__main__':
    main()
