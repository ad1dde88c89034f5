"""
The controller node: the evolved reactive controller between SensorState and GaitCommand.

The same node drives the simulator node and, through the bridge, the real robot.
"""

from __future__ import annotations

from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from servobot_msgs.msg import GaitCommand, SensorState

from servobot_sim.model.config import check_choice
from servobot_sim.model.controller import ReactiveController
from servobot_sim.model.design import load_design
from servobot_sim.model.fitness import RULE_PRIORITY
from servobot_sim.model.paths import resolve
from servobot_sim.ros_util import declare, RELIABLE, reject_unknown_parameters, spin_node


class Controller(Node):
    """Answer every SensorState with the gait of the rule that fires."""

    def __init__(self):
        super().__init__('controller')
        design_file = declare(self, 'design_file', 'params/designs/example_design.yaml',
                              'Design YAML to load (the coordinator writes best_design.yaml).')
        priority = declare(self, 'rule_priority', 'lowest_index',
                           'Which rule wins when several fire: lowest_index (tactile first) '
                           'or highest_index; must match the evolution\'s setting.')
        reject_unknown_parameters(self)  # and --help, before the design is read
        check_choice(priority, RULE_PRIORITY, 'rule_priority', 'node controller')
        self.controller = ReactiveController(load_design(resolve(design_file)), priority)
        self.publisher = self.create_publisher(GaitCommand, 'gait_command', RELIABLE)
        self.create_subscription(SensorState, 'sensor_state', self.on_state,
                                 qos_profile_sensor_data)
        self.get_logger().info(f'controller for {design_file} ready')

    def on_state(self, state: SensorState) -> None:
        command = GaitCommand()
        command.header.stamp = self.get_clock().now().to_msg()
        command.gait = self.controller.gait_for(state.detected)
        command.step = state.step
        self.publisher.publish(command)


def main(args: list[str] | None = None) -> None:
    spin_node(Controller, args)


if __name__ == '__main__':
    main()
