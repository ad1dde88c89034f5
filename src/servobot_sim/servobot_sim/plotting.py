"""
Pictures of arenas, paths and sensor cones with matplotlib (the paper's Figs. 1 and 5).

    ros2 run servobot_sim plot_environments [--out docs/environments]

writes one PNG per environment file under params/environments/;

    ros2 run servobot_sim plot_environments --environments params/environments/family \
        --sheet docs/environments/family.png

draws the files of one folder side by side in one PNG.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Sequence
import math
import pathlib
from typing import Any, TYPE_CHECKING

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
from matplotlib.patches import Circle, Polygon, Rectangle, Wedge  # noqa: E402
import numpy as np  # noqa: E402

from servobot_sim.cli import cli_error, parse_arguments  # noqa: E402
from servobot_sim.model.arena import load_arena  # noqa: E402
from servobot_sim.model.config import ConfigError  # noqa: E402
from servobot_sim.model.paths import output_dir, resolve  # noqa: E402
from servobot_sim.model.sensor_base import KIND_TACTILE, NUM_SENSORS, SENSOR_KINDS  # noqa: E402

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from servobot_sim.model.arena import Arena
    from servobot_sim.model.design import DesignBatch
    from servobot_sim.model.sensor_base import SensorBase

KIND_COLOURS = {0: 'tab:blue', 1: 'tab:red', 2: 'tab:purple'}


def draw_arena(axes: Axes, arena: Arena, title: str | None = None) -> None:
    """Draw walls, obstacles, lights, start region and target on axes (cm)."""
    axes.add_patch(Rectangle((0, 0), arena.width_cm, arena.height_cm, fill=False, lw=2))
    for x0, y0, x1, y1 in arena.obstacles:
        axes.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color='sienna', alpha=0.8))
    j = arena.start_jitter_cm
    sx, sy = arena.start_xy
    axes.add_patch(Rectangle((sx - j, sy - j), 2 * j, 2 * j, fill=False, ls='--',
                             color='green', label='start region'))
    axes.add_patch(Circle(arena.target_xy, arena.success_radius_cm, color='green', alpha=0.25,
                          label='target'))
    if len(arena.ir_lights):
        axes.scatter(arena.ir_lights[:, 0], arena.ir_lights[:, 1], marker='*', s=180,
                     color='red', label='IR light', zorder=5)
    if len(arena.uv_lights):
        axes.scatter(arena.uv_lights[:, 0], arena.uv_lights[:, 1], marker='*', s=180,
                     color='darkviolet', label='UV light', zorder=5)
    axes.set_xlim(-5, arena.width_cm + 5)
    axes.set_ylim(-5, arena.height_cm + 5)
    axes.set_aspect('equal')
    axes.set_xlabel('x (cm)')
    axes.set_ylabel('y (cm)')
    axes.set_title(title or arena.title or arena.name)


def draw_robot(axes: Axes, pose: Sequence[float], designs: DesignBatch, sensor_base: SensorBase,
               index: int = 0, cone_scale: float = 1.0) -> None:
    """Draw the robot's footprint at pose and the cones of its enabled sensors."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    h = sensor_base.base_size_cm / 2
    corners = [(x + c * u - s * v, y + s * u + c * v)
               for u, v in ((h, h), (h, -h), (-h, -h), (-h, h))]
    axes.add_patch(Polygon(corners, closed=True, fill=False, color='black', lw=1))
    for k in range(NUM_SENSORS):
        if not designs.enabled[index, k]:
            continue
        mx, my = sensor_base.mount_xy[k]
        px, py = x + c * mx - s * my, y + s * mx + c * my
        kind = int(SENSOR_KINDS[k])
        reach = sensor_base.tactile_reach_cm if kind == KIND_TACTILE \
            else designs.range_cm[index, k] * cone_scale
        direction = math.degrees(theta) + designs.heading_deg[index, k]
        half = sensor_base.spread_deg[k] / 2
        axes.add_patch(Wedge((px, py), reach, direction - half, direction + half,
                             color=KIND_COLOURS[kind], alpha=0.3))


def draw_path(axes: Axes, path: np.ndarray, **style: Any) -> None:
    axes.plot(path[:, 0], path[:, 1], **({'lw': 1.2} | style))


def draw_legend(axes: Axes, cones: bool = True) -> None:
    """Legend of what is labelled on axes, plus (cones) the colour of each sensor kind."""
    from matplotlib.patches import Patch

    from servobot_sim.model.design import KIND_NAMES
    handles, _ = axes.get_legend_handles_labels()
    if cones:
        handles += [Patch(color=KIND_COLOURS[kind], alpha=0.3, label=f'{name} sensor cone')
                    for kind, name in KIND_NAMES.items()]
    # A path may run anywhere: let matplotlib find the emptiest corner for it.
    axes.legend(handles=handles, loc='best' if cones else 'upper left', fontsize=6,
                framealpha=0.8)


def plot_environment(path: str | pathlib.Path, out_dir: str | pathlib.Path) -> pathlib.Path:
    arena = load_arena(path)
    figure, axes = plt.subplots(figsize=(4.2, 4.2), dpi=90)
    draw_arena(axes, arena)
    draw_legend(axes, cones=False)
    figure.tight_layout()
    target = pathlib.Path(out_dir) / f'{arena.name}.png'
    figure.savefig(target)
    plt.close(figure)
    return target


def plot_sheet(paths: Iterable[str | pathlib.Path], target: str | pathlib.Path,
               columns: int = 5) -> pathlib.Path:
    """Draw the environment files side by side in one PNG (a family of arenas)."""
    arenas = [load_arena(path) for path in paths]
    rows = math.ceil(len(arenas) / columns)
    figure, grid = plt.subplots(rows, columns, figsize=(2.2 * columns, 2.2 * rows), dpi=90,
                                squeeze=False)
    for axes, arena in zip(grid.flat, arenas):
        draw_arena(axes, arena)
        axes.set_xticks([])
        axes.set_yticks([])
        axes.set_xlabel('')
        axes.set_ylabel('')
        axes.title.set_fontsize(8)
    for axes in grid.flat[len(arenas):]:
        axes.set_axis_off()
    figure.tight_layout()
    target = pathlib.Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(target)
    plt.close(figure)
    return target


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description='Draw each environment file (walls, obstacles, lights, start region, '
        'target) as <name>.png.', formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--environments', default='params/environments',
                        help='folder of environment YAML files')
    parser.add_argument('--out', default='docs/environments', help='folder for the PNGs')
    parser.add_argument('--sheet', help='draw them all in this one PNG instead (a family)')
    args = parse_arguments(parser, argv)
    try:
        paths = sorted(resolve(args.environments).glob('*.yaml'))
        if args.sheet:
            print(plot_sheet(paths, args.sheet))
            return
        out = output_dir(args.out)
        for path in paths:
            print(plot_environment(path, out))
    except ConfigError as error:
        cli_error(error)


if __name__ == '__main__':
    main()
