"""
The console commands of servobot_sim's nodes (setup.py's entry points).

Each imports its node's module only after Ctrl-C and SIGTERM are set to end
the start quietly (servobot_sim.cli.start_node): the imports take seconds.
"""

from servobot_sim.cli import node_command

worker = node_command('servobot_sim.evaluate_designs.worker_node')
simulator = node_command('servobot_sim.simulator_node')
controller = node_command('servobot_sim.controller_node')
