"""
Recover a recording cut short.

    ros2 run servobot_bridge bag_recover BAG [OUTPUT]

Pictures from a bag (bag_plots) are drawn by servobot_ga's lab/bag_plots.py.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import sys

from servobot_sim.cli import cli_error, parse_arguments

from servobot_bridge.bags.bag_files import BagError, BagExistsError, open_bag, recover_bag


def recover_main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description='Rebuild a bag cut short by SIGKILL from its MCAP file(s). Chunks whose '
        'CRC is wrong are left out and reported (topic, time range, messages lost); the '
        'exit code is then 1.', formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('bag', help='bag folder (or .mcap file) to recover')
    parser.add_argument('output', nargs='?', help='bag to write; default: BAG_recovered')
    args = parse_arguments(parser, argv)
    output = args.output or args.bag.rstrip('/') + '_recovered'
    try:
        count, damaged = recover_bag(args.bag, output)
    except BagExistsError as error:
        cli_error(f'{error}; name another OUTPUT (bag_recover BAG OUTPUT)')
    except BagError as error:
        cli_error(error)
    origin = min([m.start_ns for m in damaged] + ([open_bag(output).start_time] if count else []),
                 default=0)
    for chunk in damaged:
        print(f'warning: {chunk.describe(origin)}', file=sys.stderr)
    print(f'recovered {count} messages into {output}'
          + (f'; {len(damaged)} damaged chunk(s) left out' if damaged else ''))
    if damaged:
        sys.exit(1)
