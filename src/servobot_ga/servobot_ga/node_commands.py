"""
The console commands of servobot_ga's nodes (setup.py's entry points).

Each imports its node's module only after Ctrl-C and SIGTERM are set to end
the start quietly (servobot_sim.cli.start_node): the imports take seconds.
"""

from servobot_sim.cli import node_command

coordinator = node_command('servobot_ga.coordinator_node')
