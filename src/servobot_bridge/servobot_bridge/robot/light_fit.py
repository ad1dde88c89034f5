"""
Fitting the light calibration table from raw RCTIME readings at known distances (pure).

The bridge and the emulator read params/light_calibration.yaml as, per light
kind, increasing distances and the increasing readings measured there
(calibration.py interpolates linearly between them). A fit takes every
reading at each distance, keeps the mean with its standard error (sd /
sqrt(count)), and checks that the means grow with distance, saying where they
do not: a table that is not monotonic would make a cutoff ambiguous.
"""

from __future__ import annotations

import dataclasses
import math
import pathlib

import numpy as np
from servobot_sim.model.config import check_choice

from servobot_bridge.robot.calibration import KINDS
from servobot_bridge.robot.csv_input import csv_number, csv_rows

READING_COLUMNS = ('kind', 'distance_cm', 'reading')
DARK = 'dark'
DEFAULT_MIN_READINGS = 3
MAX_READING = 65535


class CalibrationFitError(ValueError):
    """The readings cannot give a calibration table; the message says where."""


@dataclasses.dataclass(frozen=True)
class KindFit:
    """One light kind: distances (cm), mean readings, their standard errors and counts."""

    distance_cm: np.ndarray
    reading: np.ndarray
    standard_error: np.ndarray
    count: np.ndarray


def read_readings_csv(path: str | pathlib.Path) -> list:
    """
    Read a readings CSV: columns kind (infrared, ultraviolet or dark), distance_cm, reading.

    A `dark` row (distance_cm empty) is a reading with no lamp in view. Returns
    (kind, distance_cm or None, reading) tuples; a bad value raises ConfigError
    naming file, line and column.
    """
    rows = []
    for line, row in csv_rows(path, READING_COLUMNS):
        kind = (row['kind'] or '').strip()
        check_choice(kind, (*KINDS, DARK), f'line {line}: kind', path)
        reading = csv_number(path, line, 'reading', row['reading'], 0, MAX_READING)
        text = (row['distance_cm'] or '').strip()
        distance = None if kind == DARK and not text else \
            csv_number(path, line, 'distance_cm', text, 0.0)
        rows.append((kind, distance, reading))
    return rows


def fit_kind(distances: np.ndarray, readings: np.ndarray) -> KindFit:
    """Mean reading, standard error and count at each distinct distance, nearest first."""
    distinct = np.unique(distances)
    means, errors, counts = [], [], []
    for distance in distinct:
        values = readings[distances == distance]
        means.append(values.mean())
        errors.append(values.std(ddof=1) / math.sqrt(len(values)) if len(values) > 1
                      else math.nan)
        counts.append(len(values))
    return KindFit(distinct, np.array(means), np.array(errors), np.array(counts))


def monotonic_problems(name: str, fit: KindFit) -> list:
    """One sentence per distance where the mean reading does not grow with distance."""
    problems = []
    for i in range(1, len(fit.distance_cm)):
        if fit.reading[i] <= fit.reading[i - 1]:
            problems.append(f'{name}: mean reading {fit.reading[i]:.1f} at '
                            f'{fit.distance_cm[i]:g} cm is not above {fit.reading[i - 1]:.1f} '
                            f'at {fit.distance_cm[i - 1]:g} cm')
    return problems


def fit_calibration(rows: list, min_readings: int = DEFAULT_MIN_READINGS,
                    dark_reading: float | None = None) -> tuple[dict[str, KindFit], float, float]:
    """
    Fit both kinds; return ({kind name: KindFit}, dark reading, dark standard error).

    Raises CalibrationFitError naming every problem: a kind with fewer than 2
    distances, a distance with fewer than min_readings readings, no dark reading
    (neither `dark` rows nor dark_reading), or readings that do not grow with
    distance (listed where they do not).
    """
    problems, fits = [], {}
    for name in KINDS:
        mine = [(d, r) for kind, d, r in rows if kind == name]
        if not mine:
            problems.append(f'{name}: no readings (the table holds both kinds, '
                            'infrared and ultraviolet: measure both lamps)')
            continue
        distances, readings = np.array(mine, dtype=np.float64).T
        fit = fit_kind(distances, readings)
        if len(fit.distance_cm) < 2:
            problems.append(f'{name}: readings at {len(fit.distance_cm)} distance(s), at least '
                            '2 are needed')
        few = [f'{d:g} cm ({c})' for d, c in zip(fit.distance_cm, fit.count)
               if c < min_readings]
        if few:
            problems.append(f'{name}: fewer than min_readings = {min_readings} readings at '
                            + ', '.join(few))
        problems += monotonic_problems(name, fit)
        fits[name] = fit
    dark = np.array([r for kind, _, r in rows if kind == DARK])
    dark_se = math.nan
    if len(dark):
        dark_reading = float(dark.mean())
        dark_se = float(dark.std(ddof=1) / math.sqrt(len(dark))) if len(dark) > 1 else math.nan
    elif dark_reading is None:
        problems.append('no dark reading: add `dark` rows or give the dark reading')
    if problems:
        raise CalibrationFitError('; '.join(problems))
    assert dark_reading is not None  # else a problem above
    return fits, float(dark_reading), dark_se


def _values(values, digits=1):
    return '[' + ', '.join(f'{v:.{digits}f}'.rstrip('0').rstrip('.') for v in values) + ']'


def calibration_yaml(fits: dict, dark_reading: float, description: str) -> str:
    """Return params/light_calibration.yaml text, standard errors and counts in comments."""
    lines = ['description: >-']
    lines += ['  ' + line for line in description.splitlines()]
    for name, fit in fits.items():
        lines.append(f'# {name}: standard errors {_values(fit.standard_error, 2)}, '
                     f'readings per distance {_values(fit.count, 0)}')
        lines.append(f'{name}:')
        lines.append(f'  distance_cm: {_values(fit.distance_cm, 2)}')
        lines.append(f'  reading:     {_values(fit.reading)}')
    lines.append('# reading of a sensor that sees no lamp at all (out of its cone)')
    lines.append(f'dark_reading: {dark_reading:.1f}'.rstrip('0').rstrip('.'))
    return '\n'.join(lines) + '\n'


def uncertainty_record(fits: dict, dark_reading: float, dark_se: float) -> dict:
    """Per kind and distance: mean reading, standard error and count, for a side file."""
    def number(value):
        return None if math.isnan(value) else round(float(value), 3)
    record: dict = {
        name: [{'distance_cm': float(d), 'reading': number(r),
                'standard_error': number(se), 'count': int(c)}
               for d, r, se, c in zip(fit.distance_cm, fit.reading, fit.standard_error,
                                      fit.count)]
        for name, fit in fits.items()}
    record['dark_reading'] = {'reading': number(dark_reading), 'standard_error': number(dark_se)}
    return record


def readings_from_segments(messages: list, segments: list) -> list:
    """
    Return readings rows from timed raw_light messages and the segments a user wrote down.

    messages: (seconds since the bag's start, 8 readings); segments: (start_s,
    end_s, sensor index 0-7, distance_cm or None for dark). Readings 0-3 are
    the infrared sensors, 4-7 the ultraviolet ones (the sensor frame's order).
    """
    names = list(KINDS)
    rows = []
    for start_s, end_s, sensor, distance in segments:
        kind = DARK if distance is None else names[0 if sensor < 4 else 1]
        for stamp, readings in messages:
            if start_s <= stamp <= end_s:
                rows.append((kind, distance, float(readings[sensor])))
    return rows
