"""
Score a design YAML from fresh random starts, obstacles jittered anew for each.

    ros2 run servobot_ga assess --design results/RUN/best_design.yaml \
        --environment params/environments/double_ridge.yaml [--starts 100] [--seed 7]

Prints how many starts reached the target, the steps they took, and the mean
fitness as a percentage of the maximum, and how many of the failed starts ended
frozen (no pose change over their last 50 steps: stuck at a wall or obstacle);
the last line is
`reached=<n>/<starts> mean_steps=<n> fitness_pct=<n> frozen_failed=<k>/<failed>`.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from servobot_sim.cli import cli_error, integer, parse_arguments
from servobot_sim.model.config import ConfigError
from servobot_sim.model.design import load_design
from servobot_sim.model.evaluation import load_scenario
from servobot_sim.model.paths import resolve

from servobot_ga.run.validation import assess


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    # SUPPRESS: a required option has no default to show in --help.
    parser.add_argument('--design', required=True, default=argparse.SUPPRESS,
                        help='design YAML to assess')
    parser.add_argument('--environment', required=True, default=argparse.SUPPRESS,
                        help='environment YAML')
    parser.add_argument('--gaits', default='params/gaits.yaml', help='gait table YAML')
    parser.add_argument('--sensor-base', default='params/sensor_base.yaml',
                        help='sensor base geometry YAML')
    parser.add_argument('--starts', type=integer(1), default=100,
                        help='fresh random starts (and obstacle jitters) to try')
    parser.add_argument('--seed', type=integer(0), default=7, help='seed of the starts')
    parser.add_argument('--collision-response', default='slide',
                        help='slide, turn_in_place or reject; see the README')
    args = parse_arguments(parser, argv)
    try:
        designs = load_design(resolve(args.design))
        scenario = load_scenario(args.environment, args.gaits, args.sensor_base,
                                 collision_response=args.collision_response)
    except ConfigError as error:
        cli_error(error)
    result = assess(designs, scenario, args.starts, args.seed)
    print('reached=%d/%d mean_steps=%.1f fitness_pct=%.1f frozen_failed=%d/%d'
          % (result.reached, result.starts, result.mean_steps, result.fitness_pct,
             result.frozen, result.failed))


if __name__ == '__main__':
    main()
