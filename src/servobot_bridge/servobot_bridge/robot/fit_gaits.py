"""
Fit a gait table (params/gaits.yaml's format) to measured gait trials.

    ros2 run servobot_bridge fit_gaits --trials trials.csv --out my_gaits.yaml
    ros2 run servobot_bridge fit_gaits --bag bags/gait_trials --out my_gaits.yaml

The trials come from a CSV (columns gait, cycles, x_cm, y_cm, heading_deg:
the end pose of the robot's centre in the marked start's frame, x forward, y
to the left, heading counter-clockwise in degrees) or from the bag that
`gait_trial` records (its /gait_trial/trial messages). Writes the table with
each gait's standard errors in a comment, the same as a side file
<out>_uncertainty.yaml, and a figure <out>.png of the measured end poses
against the fitted model. The last line printed is
`fitted=<measured gaits>/16 trials=<n> out=<file>`.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import pathlib
from typing import Any, TYPE_CHECKING

import numpy as np
from servobot_sim.cli import cli_error, integer, parse_arguments
from servobot_sim.model.config import ConfigError
from servobot_sim.model.gaits import GAIT_FIELDS, load_gait_table, NUM_GAITS
from servobot_sim.model.paths import resolve
import yaml

from servobot_bridge.robot.gait_fit import (DEFAULT_MIN_TRIALS, fit_gait_table, FitError,
                                            gait_table_yaml, read_trials_csv, simulate_end_poses,
                                            Trials, uncertainty_record)

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

TRIAL_TOPIC = '/gait_trial/trial'


def trials_from_bag(path: str | pathlib.Path, typestore: Typestore | None = None) -> Trials:
    """Return the measured trials of a gait_trial bag (its GaitTrial messages, measured set)."""
    from servobot_bridge.bags.bag_files import BagError, open_bag, project_typestore, read_messages
    store = typestore or project_typestore()
    reader = open_bag(path)
    rows = []
    try:
        for connection, _, data in read_messages(reader, {TRIAL_TOPIC}):
            message: Any = store.deserialize_cdr(data, connection.msgtype)
            if message.measured:
                rows.append((message.gait, message.cycles, message.x_cm, message.y_cm,
                             message.heading_deg))
    finally:
        reader.close()
    if not rows:
        raise BagError(f'bag {path} has no measured trial on {TRIAL_TOPIC}')
    return Trials.from_rows(rows)


def plot_fit(trials: Trials, fits: list, path: str | pathlib.Path,
             rng: np.random.Generator) -> None:
    """Draw per gait the measured end poses, the fitted mean path and simulated end poses."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt
    figure, grid = plt.subplots(4, 4, figsize=(13, 13), dpi=80)
    for fit, axes in zip(fits, grid.flat):
        mine = trials.gait == fit.gait
        if mine.any():
            cycles = int(np.bincount(trials.cycles[mine]).argmax())
            sx, sy, _ = simulate_end_poses(fit.values, cycles, 400, rng)
            axes.scatter(sx, sy, s=4, color='tab:blue', alpha=0.25, label='fitted model')
            mean = fit.values.copy()
            mean[3:] = 0.0
            path_x, path_y = [0.0], [0.0]
            for n in range(1, cycles + 1):
                x, y, _ = simulate_end_poses(mean, n, 1, rng)
                path_x.append(x[0])
                path_y.append(y[0])
            axes.plot(path_x, path_y, color='tab:blue', lw=1)
            x, y, h = trials.x_cm[mine], trials.y_cm[mine], np.radians(trials.heading_deg[mine])
            axes.quiver(x, y, np.cos(h), np.sin(h), color='black', scale=12, width=0.006)
            axes.scatter(x, y, s=14, color='black', label='measured', zorder=3)
            axes.plot([0], [0], 'g^', ms=8)
        else:
            axes.text(0.5, 0.5, 'not measured:\nrow kept', ha='center', va='center',
                      transform=axes.transAxes, fontsize=9, color='grey')
            axes.set_xticks([])
            axes.set_yticks([])
        kept = '' if fit.measured else ' (kept)'
        axes.set_title(f'gait {fit.gait}{kept}: {fit.values[0]:.1f} cm, '
                       f'{fit.values[2]:+.1f}°/cycle', fontsize=9)
        axes.set_aspect('equal', adjustable='datalim')
        axes.tick_params(labelsize=7)
    grid.flat[0].legend(fontsize=7, loc='lower right')
    figure.suptitle('measured end poses (black, arrow = heading) against the fitted gait '
                    'table (blue: mean path, simulated end poses); start at the green mark, '
                    'x forward, cm')
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument('--trials', help='trials CSV: gait,cycles,x_cm,y_cm,heading_deg')
    source.add_argument('--bag', help='a bag recorded by gait_trial')
    parser.add_argument('--out', required=True, help='gait table YAML to write')
    parser.add_argument('--figure', help='report figure (default: <out> with .png)')
    parser.add_argument('--min-trials', type=integer(1), default=DEFAULT_MIN_TRIALS,
                        help='fewest trials a measured gait needs (>= 2; default %(default)s)')
    parser.add_argument('--unmeasured-from', metavar='GAITS_YAML',
                        help='keep the rows of gaits without any trial from this table '
                             '(default: every gait must be measured)')
    parser.add_argument('--position-error-cm', type=float, default=0.0,
                        help='standard deviation of your end-position measurement per axis, '
                             'removed from the noise estimate (default 0)')
    parser.add_argument('--heading-error-deg', type=float, default=0.0,
                        help='standard deviation of your heading measurement (default 0)')
    parser.add_argument('--seed', type=integer(0), default=0,
                        help='seed of the simulations inside the fit and the figure')
    args = parse_arguments(parser, argv)
    from servobot_bridge.bags.bag_files import BagError
    out = pathlib.Path(args.out)
    try:
        if args.position_error_cm < 0 or args.heading_error_deg < 0:
            raise FitError('--position-error-cm and --heading-error-deg must be >= 0')
        trials = read_trials_csv(args.trials) if args.trials else trials_from_bag(args.bag)
        unmeasured = load_gait_table(resolve(args.unmeasured_from)) \
            if args.unmeasured_from else None
        rng = np.random.default_rng(args.seed)
        fits = fit_gait_table(trials, rng, args.min_trials, unmeasured,
                              args.position_error_cm, args.heading_error_deg)
    except (ConfigError, BagError) as error:
        cli_error(error)
    except FitError as error:
        cli_error(f'{args.trials or args.bag}: {error}')
    description = (f'Fitted by fit_gaits to {len(trials.gait)} measured trials from '
                   f'{args.trials or args.bag}: per gait the mean forward and leftward '
                   'displacement (cm) and heading change (degrees, counter-clockwise) of one '
                   'step cycle, and the half-width of the uniform noise on each. Standard '
                   f'errors in the comments and in {out.stem}_uncertainty.yaml.')
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(gait_table_yaml(fits, description))
    load_gait_table(out)  # what the simulator will load: it must accept it
    side = out.with_name(out.stem + '_uncertainty.yaml')
    side.write_text(yaml.safe_dump(uncertainty_record(fits), sort_keys=False))
    figure = pathlib.Path(args.figure) if args.figure else out.with_suffix('.png')
    plot_fit(trials, fits, figure, rng)
    width = max(len(f) for f in GAIT_FIELDS)
    for fit in fits:
        if not fit.measured:
            print(f'gait {fit.gait:2d}: not measured, kept')
            continue
        parts = [f'{name:>{width}} {v:7.3f} ± {se:.3f}'
                 for name, v, se in zip(GAIT_FIELDS, fit.values, fit.standard_errors)]
        print(f'gait {fit.gait:2d} ({fit.trials} trials): ' + ' '.join(parts[:3]))
        print(' ' * 21 + ' '.join(parts[3:]))
    print(f'wrote {side} and {figure}')
    measured = sum(fit.measured for fit in fits)
    print(f'fitted={measured}/{NUM_GAITS} trials={len(trials.gait)} out={out}')


if __name__ == '__main__':
    main()
