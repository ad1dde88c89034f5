"""
The console commands of servobot_sim's nodes (setup.py's entry points).

Each imports its node's module only after Ctrl-C and SIGTERM are set to end
the start quietly (servobot_sim.cli.start_node): the imports take seconds.
"""

from servobot_sim.cli import start_node


def worker() -> None:
    start_node('servobot_sim.evaluate_designs.worker_node')


def simulator() -> None:
    start_node('servobot_sim.simulator_node')


def controller() -> None:
    start_node('servobot_sim.controller_node')
