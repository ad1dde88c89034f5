"""
The console commands of servobot_bridge's nodes (setup.py's entry points).

Each imports its node's module only after Ctrl-C and SIGTERM are set to end
the start quietly (servobot_sim.cli.start_node): the imports take seconds.
"""

from servobot_sim.cli import start_node


def bridge() -> None:
    start_node('servobot_bridge.robot.bridge_node')


def recorder() -> None:
    start_node('servobot_bridge.bags.recorder_node')


def player() -> None:
    start_node('servobot_bridge.bags.player_node')


def gait_trial() -> None:
    start_node('servobot_bridge.robot.gait_trial_node')
