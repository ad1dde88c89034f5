"""
Fit params/light_calibration.yaml to raw RCTIME readings of the light sensors at known distances.

    ros2 run servobot_bridge calibrate_lights --readings readings.csv --out my_lights.yaml
    ros2 run servobot_bridge calibrate_lights --bag bags/lights --segments segments.csv \
        --out my_lights.yaml

Readings come from a CSV (columns kind, distance_cm, reading; kind infrared,
ultraviolet or dark, a dark row's distance empty), or from a bag of the
bridge's `raw_light` topic (servobot_msgs/LightReadings) with a segments CSV
that says what each stretch of the recording measured (columns start_s,
end_s, sensor, distance_cm: seconds from the bag's start, the reading index
0-7 facing the lamp -- 0-3 infrared front/right/rear/left, 4-7 ultraviolet --
and the lamp's distance, empty for a dark stretch). Writes the table, a side
file <out>_uncertainty.yaml with each mean's standard error, and checks that
readings grow with distance, naming every place where they do not. The last
line printed is `kinds=2 distances=<ir>+<uv> out=<file>`.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import pathlib
from typing import Any, TYPE_CHECKING

from servobot_sim.cli import cli_error, integer, parse_arguments
from servobot_sim.model.config import ConfigError
import yaml

from servobot_bridge.robot.calibration import load_calibration
from servobot_bridge.robot.csv_input import csv_number, csv_rows
from servobot_bridge.robot.light_fit import (CalibrationFitError, calibration_yaml,
                                             DEFAULT_MIN_READINGS, fit_calibration,
                                             read_readings_csv, readings_from_segments,
                                             uncertainty_record)

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

RAW_LIGHT_TOPIC = '/bridge/raw_light'
RAW_LIGHT_TYPE = 'servobot_msgs/msg/LightReadings'
SEGMENT_COLUMNS = ('start_s', 'end_s', 'sensor', 'distance_cm')


def read_segments_csv(path: str | pathlib.Path) -> list:
    """Return (start_s, end_s, sensor, distance_cm or None) per row; errors name the line."""
    segments = []
    for line, row in csv_rows(path, SEGMENT_COLUMNS):
        start_s = csv_number(path, line, 'start_s', row['start_s'], 0.0)
        end_s = csv_number(path, line, 'end_s', row['end_s'], start_s)
        sensor = csv_number(path, line, 'sensor', row['sensor'], 0, 7)
        if sensor != int(sensor):
            raise ConfigError(path, f'line {line}: sensor', row['sensor'],
                              'must be a reading index 0-7')
        text = (row['distance_cm'] or '').strip()
        distance = csv_number(path, line, 'distance_cm', text, 0.0) if text else None
        segments.append((start_s, end_s, int(sensor), distance))
    return segments


def raw_light_messages(bag_path: str | pathlib.Path, topic: str = RAW_LIGHT_TOPIC,
                       typestore: Typestore | None = None) -> list:
    """(seconds since the bag's start, readings) of every LightReadings message on topic."""
    from servobot_bridge.bags.bag_files import BagError, open_bag, project_typestore, read_messages
    store: Any = typestore or project_typestore()  # messages are built at run time: untyped
    if RAW_LIGHT_TYPE not in store.fielddefs:
        raise BagError(f'message type {RAW_LIGHT_TYPE} is not installed here: this build\'s '
                       'bridge has no raw_light output, so its bags cannot be read (use '
                       '--readings with a CSV)')
    reader = open_bag(bag_path)
    try:
        topics = {c.topic: c.msgtype for c in reader.connections}
        if topics.get(topic) != RAW_LIGHT_TYPE:
            raise BagError(f'bag {bag_path} has no {RAW_LIGHT_TYPE} topic {topic} (it has '
                           f'{", ".join(f"{t} ({m})" for t, m in sorted(topics.items()))})')
        start = reader.start_time
        messages = [((stamp - start) / 1e9,
                     list(store.deserialize_cdr(data, RAW_LIGHT_TYPE).readings))
                    for _, stamp, data in read_messages(reader, {topic})]
    finally:
        reader.close()
    return messages


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument('--readings', help='readings CSV: kind,distance_cm,reading')
    source.add_argument('--bag', help='a bag of the bridge\'s raw_light topic')
    parser.add_argument('--segments', help='with --bag: start_s,end_s,sensor,distance_cm')
    parser.add_argument('--topic', default=RAW_LIGHT_TOPIC,
                        help='with --bag: the LightReadings topic (default %(default)s)')
    parser.add_argument('--out', required=True, help='calibration YAML to write')
    parser.add_argument('--min-readings', type=integer(1), default=DEFAULT_MIN_READINGS,
                        help='fewest readings at each distance (default %(default)s)')
    parser.add_argument('--dark-reading', type=float,
                        help='the dark reading when the readings have no dark rows')
    args = parse_arguments(parser, argv)
    from servobot_bridge.bags.bag_files import BagError
    source_name = args.readings or args.bag
    try:
        if args.bag:
            if not args.segments:
                raise CalibrationFitError('--bag needs --segments (start_s,end_s,sensor,'
                                          'distance_cm)')
            segments = read_segments_csv(args.segments)
            messages = raw_light_messages(args.bag, args.topic)
            rows = readings_from_segments(messages, segments)
            empty = [f'{s[0]:g}-{s[1]:g} s' for s in segments
                     if not readings_from_segments(messages, [s])]
            if empty:
                raise CalibrationFitError(f'no {args.topic} message in segment(s) '
                                          + ', '.join(empty))
        else:
            rows = read_readings_csv(args.readings)
        fits, dark, dark_se = fit_calibration(rows, args.min_readings, args.dark_reading)
    except (ConfigError, BagError) as error:
        cli_error(error)
    except CalibrationFitError as error:
        cli_error(f'{source_name}: {error}')
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(calibration_yaml(
        fits, dark, f'RCTIME readings (2 us units) fitted by calibrate_lights from '
        f'{source_name}: per light kind the mean reading at each measured distance. Standard '
        f'errors in the comments and in {out.stem}_uncertainty.yaml.'))
    load_calibration(out)  # what the bridge will load: it must accept it
    side = out.with_name(out.stem + '_uncertainty.yaml')
    side.write_text(yaml.safe_dump(uncertainty_record(fits, dark, dark_se), sort_keys=False))
    for name, fit in fits.items():
        points = ', '.join(f'{d:g} cm: {r:.0f}±{se:.0f}' for d, r, se in
                           zip(fit.distance_cm, fit.reading, fit.standard_error))
        print(f'{name}: {points}')
    print(f'dark: {dark:.0f}; wrote {side}')
    counts = '+'.join(str(len(fit.distance_cm)) for fit in fits.values())
    print(f'kinds={len(fits)} distances={counts} out={out}')


if __name__ == '__main__':
    main()
