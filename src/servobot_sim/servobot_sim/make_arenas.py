"""
Write a seeded family of random arenas as environment files.

    ros2 run servobot_sim make_arenas --seed 1 --count 20 --out params/environments/family

draws `count` valid layouts (servobot_sim/model/arena_family.py says what valid means) from
numpy.random.default_rng(seed) and writes them as OUT/family_s<seed>_<i>.yaml. Every
file is loaded back with the environment loader and checked again before any is
moved into place; existing files are kept unless --force is given. Exit status 2 on
bad arguments or files, 1 when no valid layout is found in --max-attempts draws.
"""

from __future__ import annotations

import argparse
import collections
from collections.abc import Callable, Iterable, Mapping, Sequence
import os
import pathlib
import sys
import textwrap
from typing import Any, NoReturn

import numpy as np

from servobot_sim.cli import parse_arguments
from servobot_sim.model.arena import Arena, load_arena
from servobot_sim.model.arena_family import draw_family, FamilyError, FamilySpec, layout_problem
from servobot_sim.model.config import ConfigError
from servobot_sim.model.paths import resolve
from servobot_sim.model.sensor_base import load_sensor_base


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, exit status 2."""

    def error(self, message: str) -> NoReturn:
        print(f'{self.prog}: error: {message}', file=sys.stderr)
        sys.exit(2)


def bounded(kind: Callable[[str], Any], lo: float,
            hi: float | None = None) -> Callable[[str], Any]:
    """Return an argparse type: kind(text), which must lie within [lo, hi]."""
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'{text!r} is not {kind.__name__}')
        if value < lo or (hi is not None and value > hi):
            span = f'>= {lo}' if hi is None else f'in [{lo}, {hi}]'
            raise argparse.ArgumentTypeError(f'{text} must be {span}')
        return value
    return parse


def point(values: Iterable[float]) -> str:
    return '[' + ', '.join(repr(float(v)) for v in values) + ']'


def points(rows: np.ndarray, indent: str = '  ') -> str:
    return ''.join(f'\n{indent}- {point(row)}' for row in rows) if len(rows) else ' []'


def environment_text(arena: Arena, centres: np.ndarray, name: str, title: str, seed: int,
                     index: int, spec: FamilySpec, template_path: str | pathlib.Path) -> str:
    """Return the environment file of one layout, laid out like the hand-drawn ones."""
    description = textwrap.fill(
        f'Layout {index} of the seeded random family (seed {seed}): {spec.blocks} blocks of '
        f'{spec.block_size_cm:g} x {spec.block_size_cm:g} cm drawn uniformly over the arena '
        'until no block, moved by the obstacle jitter, reaches into the start or target zone '
        'and the robot can reach the target at any heading (README, "A family of random '
        f'arenas"). Walls, lights, start and target are those of {template_path}.',
        width=86, initial_indent='  ', subsequent_indent='  ')
    return f'''\
# Written by make_arenas --seed {seed} (layout {index}); redraw it rather than edit it.
name: {name}
title: {title}
description: >-
{description}
width_cm: {arena.width_cm!r}
height_cm: {arena.height_cm!r}
obstacle_size_cm: {spec.block_size_cm!r}
obstacles:{points(centres)}
# each generation every obstacle moves by up to +/- this in x and y (cm)
obstacle_jitter_cm: {arena.obstacle_jitter_cm!r}
ir_lights:{points(arena.ir_lights)}
uv_lights:{points(arena.uv_lights)}
occluding_obstacles: {str(arena.occluding_obstacles).lower()}
start: {{x_cm: {arena.start_xy[0]!r}, y_cm: {arena.start_xy[1]!r}, \
jitter_cm: {arena.start_jitter_cm!r}}}
target: {{x_cm: {arena.target_xy[0]!r}, y_cm: {arena.target_xy[1]!r}}}
# a trial succeeds when the robot's centre comes this close to the target (cm)
success_radius_cm: {arena.success_radius_cm!r}
'''


def write_checked(files: Mapping[pathlib.Path, tuple[str, np.ndarray]], spec: FamilySpec) -> None:
    """
    Write {path: (text, centres)} so that no invalid file lands at a path.

    Each text goes to a hidden file beside its path, is loaded with load_arena and
    checked with layout_problem; only when every one passes are they renamed.
    """
    staged = {path: path.with_name(f'.{path.name}.tmp') for path in files}
    try:
        for path, (text, centres) in files.items():
            staged[path].write_text(text)
            loaded = load_arena(staged[path])
            loaded_centres = (loaded.obstacles[:, :2] + loaded.obstacles[:, 2:]) / 2
            problem = layout_problem(loaded, loaded_centres, spec)
            if problem is not None or not np.allclose(loaded_centres, centres):
                raise RuntimeError(f'{path}: the written layout does not load back as drawn '
                                   f'({problem})')
        for path, stage in staged.items():
            os.replace(stage, path)
    finally:
        for stage in staged.values():
            stage.unlink(missing_ok=True)


def main(argv: Sequence[str] | None = None) -> None:
    parser = OneLineParser(prog='make_arenas', description=__doc__.splitlines()[1])
    parser.add_argument('--seed', type=bounded(int, 0), default=1,
                        help='seed of numpy.random.default_rng, >= 0 (default 1)')
    parser.add_argument('--count', type=bounded(int, 1), default=20,
                        help='number of layouts, >= 1 (default 20)')
    parser.add_argument('--out', required=True, help='folder for the environment files')
    parser.add_argument('--prefix', default='family',
                        help='file and arena names are PREFIX_s<seed>_<i> (default family)')
    parser.add_argument('--template', default='params/environments/open_arena.yaml',
                        help='environment file giving walls, lights, start, target, success '
                             'radius and obstacle jitter (default: the open arena)')
    parser.add_argument('--sensor-base', default='params/sensor_base.yaml',
                        help='its base_size_cm is the robot footprint')
    parser.add_argument('--blocks', type=bounded(int, 1), default=8,
                        help='blocks per layout, >= 1 (default 8: 8 %% of 300 x 300 cm)')
    parser.add_argument('--block-size-cm', type=bounded(float, 1.0), default=30.0,
                        help='side of a block, >= 1 (default 30)')
    parser.add_argument('--margin-cm', type=bounded(float, 0.0), default=5.0,
                        help='extra clearance of start and target zones and lights, >= 0 '
                             '(default 5)')
    parser.add_argument('--resolution-cm', type=bounded(float, 0.1, 5.0), default=1.0,
                        help='grid spacing of the reachability check, in [0.1, 5] (default 1)')
    parser.add_argument('--max-attempts', type=bounded(int, 1), default=10000,
                        help='candidates per layout before giving up, >= 1 (default 10000)')
    parser.add_argument('--force', action='store_true', help='overwrite existing files')
    args = parse_arguments(parser, argv)
    try:
        template = load_arena(resolve(args.template))
        robot = load_sensor_base(resolve(args.sensor_base))
    except ConfigError as error:
        parser.error(str(error))
    spec = FamilySpec(blocks=args.blocks, block_size_cm=args.block_size_cm,
                      robot_size_cm=robot.base_size_cm, margin_cm=args.margin_cm,
                      resolution_cm=args.resolution_cm, max_attempts=args.max_attempts)
    out = pathlib.Path(args.out)
    names = [f'{args.prefix}_s{args.seed}_{i:02d}' for i in range(args.count)]
    paths = [out / f'{name}.yaml' for name in names]
    existing = [path for path in paths if path.exists()]
    if existing and not args.force:
        parser.error(f'--out {out}: {existing[0]} exists ({len(existing)} of the {len(paths)} '
                     'files do); pass --force to overwrite')
    rejected: collections.Counter[str] = collections.Counter()
    try:
        layouts = draw_family(template, np.random.default_rng(args.seed), args.count, spec,
                              rejected)
    except FamilyError as error:
        print(f'make_arenas: error: {error}', file=sys.stderr)
        sys.exit(1)
    files = {path: (environment_text(template, centres, name, f'Random s{args.seed}-{i:02d}',
                                     args.seed, i, spec, args.template), centres)
             for i, (path, name, centres) in enumerate(zip(paths, names, layouts))}
    try:
        out.mkdir(parents=True, exist_ok=True)
        write_checked(files, spec)
    except OSError as error:
        parser.error(f'--out {out}: cannot write ({error.strerror or error})')
    for path in paths:
        print(path)
    tally = ' '.join(f'{kind}={count}' for kind, count in sorted(rejected.items()))
    print(f'layouts={args.count} candidates={args.count + sum(rejected.values())} '
          f'rejected: {tally or "none"}')


if __name__ == '__main__':
    main()
