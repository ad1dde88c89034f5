"""
The console commands of servobot_bridge's nodes (setup.py's entry points).

Each imports its node's module only after Ctrl-C and SIGTERM are set to end
the start quietly (servobot_sim.cli.start_node): the imports take seconds.
"""

from servobot_sim.cli import node_command

bridge = node_command('servobot_bridge.robot.bridge_node')
recorder = node_command('servobot_bridge.bags.recorder_node')
player = node_command('servobot_bridge.bags.player_node')
gait_trial = node_command('servobot_bridge.robot.gait_trial_node')
