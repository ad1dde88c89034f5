"""
Pictures from a bag: the robot's path and the fitness per generation.

    ros2 run servobot_ga bag_plots BAG --out DIR [--environment E] [--design D]

bag_plots draws the robot's path over the arena with its obstacles, lights
and the design's sensor cones (the paper's Fig. 5) from the `/pose` topic, and
the elite and mean fitness per generation (Fig. 4) from `/generation_stats`.
It lives with the other analysis (lab/), so the bridge's bag room imports
nothing of the GA.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
import pathlib
from typing import Any

import numpy as np
from servobot_bridge.bags.bag_files import BagError, open_bag, project_typestore, read_messages
from servobot_sim.cli import cli_error, parse_arguments


def bag_series(bag_path: str | pathlib.Path) -> dict[str, Any]:
    """
    Return {'pose': (N, 3) x_cm, y_cm, theta; 'stats': [records]} decoded from a bag.

    BagError when the bag holds neither topic.
    """
    store = project_typestore()
    reader = open_bag(bag_path)
    poses, stats = [], []
    for connection, _, data in read_messages(reader, {'/pose', '/generation_stats'}):
        message: Any = store.deserialize_cdr(data, connection.msgtype)
        if connection.topic == '/pose':
            q = message.pose.orientation
            poses.append((message.pose.position.x * 100.0, message.pose.position.y * 100.0,
                          2.0 * np.arctan2(q.z, q.w)))
        else:
            stats.append({'generation': message.generation,
                          'best_pct': 100.0 * message.best_fitness
                          / message.max_possible_fitness,
                          'mean_pct': 100.0 * message.mean_fitness
                          / message.max_possible_fitness})
    if not poses and not stats:
        raise BagError(f'bag {bag_path} has neither /pose nor /generation_stats messages: '
                       'nothing to draw')
    return {'pose': np.array(poses).reshape(-1, 3), 'stats': stats}


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description='Fig. 4 and Fig. 5 pictures from a bag: path.png (the robot\'s /pose '
        'over the arena) and fitness.png (/generation_stats).',
        formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('bag', help='bag folder (or one part of a split recording)')
    parser.add_argument('--out', required=True, default=argparse.SUPPRESS,
                        help='folder for the PNGs')
    parser.add_argument('--environment', default='params/environments/central_mountain.yaml',
                        help='environment YAML the path was driven in')
    parser.add_argument('--design', help='design YAML whose sensor cones to draw at the '
                        'start; none: no cones')
    parser.add_argument('--sensor-base', default='params/sensor_base.yaml',
                        help='sensor base geometry YAML (for the cones)')
    args = parse_arguments(parser, argv)
    from servobot_sim.model.config import ConfigError
    try:
        series = bag_series(args.bag)
        written = write_plots(series, pathlib.Path(args.out), args.environment, args.design,
                              args.sensor_base)
    except (BagError, ConfigError) as error:
        cli_error(error)
    for path in written:
        print(path)


def write_plots(series: Mapping[str, Any], out: str | pathlib.Path, environment: str,
                design_file: str, sensor_base_file: str) -> list[pathlib.Path]:
    import matplotlib.pyplot as plt
    from servobot_sim.model.arena import load_arena
    from servobot_sim.model.design import load_design
    from servobot_sim.model.paths import output_dir, resolve
    from servobot_sim.model.sensor_base import load_sensor_base
    from servobot_sim.plotting import draw_arena, draw_legend, draw_path, draw_robot

    from servobot_ga.run.fitness_plot import plot_fitness
    out = output_dir(out)
    written = []
    if len(series['pose']):
        figure, axes = plt.subplots(figsize=(5, 5), dpi=100)
        draw_arena(axes, load_arena(resolve(environment)), 'path from the bag')
        draw_path(axes, series['pose'], color='black', label='path (/pose)')
        if design_file:
            draw_robot(axes, series['pose'][0], load_design(resolve(design_file)),
                       load_sensor_base(resolve(sensor_base_file)), cone_scale=0.25)
        draw_legend(axes, cones=bool(design_file))
        figure.tight_layout()
        figure.savefig(out / 'path.png')
        plt.close(figure)
        written.append(out / 'path.png')
    if series['stats']:
        plot_fitness(series['stats'], out / 'fitness.png', 'fitness from the bag')
        written.append(out / 'fitness.png')
    return written
