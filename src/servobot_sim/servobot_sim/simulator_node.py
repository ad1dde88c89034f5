"""
The simulator node: one live ServoBot with a loaded design, driven over topics.

Publishes SensorState (sensor-data QoS), the pose, the path, and markers for
RViz2 and Foxglove; accepts GaitCommand. In lock-step mode each command with
the current step counter advances the robot by exactly one step, so a run is
deterministic and equals the batch evaluator's trial with the same seed.
"""

from __future__ import annotations

import math
import time

from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from servobot_msgs.msg import GaitCommand, SensorState
from visualization_msgs.msg import MarkerArray

from servobot_sim.markers import arena_markers, CM, sensor_cone_markers
from servobot_sim.model.config import check_choice
from servobot_sim.model.design import load_design
from servobot_sim.model.evaluation import COLLISION_RESPONSE, load_scenario
from servobot_sim.model.gaits import GAIT_INDEX, is_gait
from servobot_sim.model.live import LiveRobot
from servobot_sim.model.paths import resolve
from servobot_sim.model.sensor_base import NUM_SENSORS
from servobot_sim.ros_util import (declare, LATCHED, RELIABLE, reject_unknown_parameters,
                                   spin_node)


class Simulator(Node):
    """One simulated robot; lock-step or real-time."""

    def __init__(self):
        super().__init__('simulator')
        p = {}
        p['design_file'] = declare(
            self, 'design_file', 'params/designs/example_design.yaml',
            'Design YAML to load (the coordinator writes best_design.yaml).')
        p['environment_file'] = declare(self, 'environment_file',
                                        'params/environments/central_mountain.yaml',
                                        'Environment YAML (params/environments/).')
        p['gaits_file'] = declare(self, 'gaits_file', 'params/gaits.yaml', 'Gait table YAML.')
        p['sensor_base_file'] = declare(self, 'sensor_base_file', 'params/sensor_base.yaml',
                                        'Sensor base geometry YAML.')
        self.seed = declare(self, 'seed', 0,
                            'Trial seed: start pose and gait noise, as in EvaluateDesigns.',
                            lo=0, hi=2**63 - 1)
        self.max_steps = declare(self, 'max_steps', 300, 'Step limit of the trial (steps).',
                                 lo=1, hi=100000)
        collision_response = declare(
            self, 'collision_response', 'slide',
            'A step that would collide: slide, turn_in_place or reject, as in EvaluateDesigns.')
        check_choice(collision_response, COLLISION_RESPONSE, 'collision_response',
                     'node simulator')
        self.mode = declare(self, 'mode', 'lockstep',
                            "'lockstep': one step per GaitCommand carrying the current step; "
                            "'realtime': one step per step_period_s with the latest command "
                            '(the state is republished each period until the first command).')
        check_choice(self.mode, ('lockstep', 'realtime'), 'mode', 'node simulator')
        self.step_period_s = declare(self, 'step_period_s', 0.5,
                                     'Real-time mode: duration of one step cycle (s).',
                                     lo=0.001, hi=60.0)
        self.resend_period_s = declare(
            self, 'resend_period_s', 0.05,
            'Lock-step mode: resend the unanswered SensorState this often, since '
            'sensor-data QoS may drop it (s).', lo=0.001, hi=10.0)
        self.frame_id = declare(self, 'frame_id', 'arena', 'Frame of poses and markers.')
        start_delay_s = declare(self, 'start_delay_s', 0.0,
                                'Accept no command for this long after start, e.g. to let '
                                'a recorder subscribe first (s).', lo=0.0, hi=3600.0)
        self.start_after = time.monotonic() + start_delay_s
        jitter_seed = declare(self, 'jitter_seed', -1,
                              'Seed for jittering obstacles as in one GA generation; -1 keeps '
                              'them where the environment file puts them.', lo=-1, hi=2**63 - 1)
        reject_unknown_parameters(self)  # and --help, before any file is read
        scenario = load_scenario(p['environment_file'], p['gaits_file'], p['sensor_base_file'],
                                 max_steps=self.max_steps,
                                 collision_response=collision_response)
        if jitter_seed >= 0:
            import dataclasses
            import numpy as np
            scenario = dataclasses.replace(
                scenario, arena=scenario.arena.jittered(np.random.default_rng(jitter_seed)))
        self.scenario = scenario
        self.designs = load_design(resolve(p['design_file']))
        self.robot = LiveRobot(self.designs, scenario, self.seed)
        self.enabled_bits = sum(1 << k for k in range(NUM_SENSORS)
                                if self.designs.enabled[0, k])
        self.latest_gait = None

        self.sensor_pub = self.create_publisher(SensorState, 'sensor_state',
                                                qos_profile_sensor_data)
        self.pose_pub = self.create_publisher(PoseStamped, 'pose', RELIABLE)
        self.path_pub = self.create_publisher(Path, 'path', LATCHED)
        self.arena_pub = self.create_publisher(MarkerArray, 'arena_markers', LATCHED)
        self.cone_pub = self.create_publisher(MarkerArray, 'sensor_cones', RELIABLE)
        self.create_subscription(GaitCommand, 'gait_command', self.on_command, RELIABLE)
        self.path = Path()
        self.path.header.frame_id = self.frame_id
        self.arena_pub.publish(arena_markers(scenario.arena, self.frame_id,
                                             self.get_clock().now().to_msg()))
        self.publish_state()
        if self.mode == 'lockstep':
            self.timer = self.create_timer(self.resend_period_s, self.resend)
        else:
            self.timer = self.create_timer(self.step_period_s, self.realtime_step)
        self.get_logger().info(
            f'{self.mode} simulator in {scenario.arena.name}, seed {self.seed}, start pose '
            f'({self.robot.pose[0]:.1f} cm, {self.robot.pose[1]:.1f} cm, '
            f'{math.degrees(self.robot.pose[2]):.1f} deg)')

    def publish_state(self) -> None:
        stamp = self.get_clock().now().to_msg()
        detected = self.robot.sense()
        state = SensorState()
        state.header.stamp = stamp
        state.header.frame_id = 'base_link'
        state.detected = detected
        state.enabled = self.enabled_bits
        state.step = self.robot.steps
        self.last_state = state
        pose = PoseStamped()
        pose.header.stamp = stamp
        pose.header.frame_id = self.frame_id
        x, y, theta = self.robot.pose
        pose.pose.position.x = x * CM
        pose.pose.position.y = y * CM
        pose.pose.orientation.z = math.sin(theta / 2)
        pose.pose.orientation.w = math.cos(theta / 2)
        self.path.header.stamp = stamp
        self.path.poses.append(pose)
        self.pose_pub.publish(pose)
        self.path_pub.publish(self.path)
        self.cone_pub.publish(sensor_cone_markers(self.robot.pose, self.designs,
                                                  self.scenario.sensor_base, detected,
                                                  self.frame_id, stamp))
        if not self.robot.finished():
            self.sensor_pub.publish(state)
        else:
            self.report_finish()

    def report_finish(self) -> None:
        outcome = 'reached' if self.robot.reached_target() else 'did not reach'
        self.get_logger().info(
            f'trial finished after {self.robot.steps} steps: {outcome} the target, '
            f'{self.robot.distance_to_target():.1f} cm from it')
        self.timer.cancel()

    def on_command(self, command: GaitCommand) -> None:
        if not is_gait(command.gait):
            self.get_logger().warning(
                f'ignored GaitCommand with gait {command.gait} (must be {GAIT_INDEX})')
            return
        if self.robot.finished() or time.monotonic() < self.start_after:
            return
        if self.mode == 'realtime':
            self.latest_gait = command.gait
            return
        if command.step != self.robot.steps:
            return  # a duplicate answer to a resent state, or a late one
        self.step(command.gait)

    def resend(self) -> None:
        if not self.robot.finished():
            self.last_state.header.stamp = self.get_clock().now().to_msg()
            self.sensor_pub.publish(self.last_state)

    def realtime_step(self) -> None:
        if self.robot.finished():
            return
        if self.latest_gait is None:
            # No command yet: repeat the state, so a controller started later gets one.
            self.resend()
            return
        self.step(self.latest_gait)

    def step(self, gait: int) -> None:
        """Take one step with gait and publish the state after it."""
        if self.robot.steps == 0:
            # The start pose went out once at start, before any subscriber could have
            # matched; again now, so that a recorder started before the trial's first step
            # holds every pose of it, the start among them. Stamped now, as the path's
            # first pose too: the trial starts here, not when the node started.
            start = self.path.poses[0]
            start.header.stamp = self.get_clock().now().to_msg()
            self.pose_pub.publish(start)
        self.robot.step(gait)
        self.publish_state()


def main(args: list[str] | None = None) -> None:
    spin_node(Simulator, args)


if __name__ == '__main__':
    main()
