"""Reading the measurement CSVs users type: errors name the file, the line and the column."""

from __future__ import annotations

import csv
import math
import pathlib

from servobot_sim.model.config import ConfigError, FILE


def csv_rows(path: str | pathlib.Path, required: tuple, optional: tuple = ()) -> list:
    """
    Return (line number, row dict) of a CSV whose header has the required columns.

    Blank lines and lines starting with '#' are skipped; an unknown or missing
    column raises ConfigError.
    """
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ConfigError(path, FILE, str(path), f'cannot be read ({error.strerror})')
    numbered = [(number, line) for number, line in enumerate(text.splitlines(), start=1)
                if line.strip() and not line.lstrip().startswith('#')]
    if not numbered:
        raise ConfigError(path, 'header', '', f'is missing (needs {",".join(required)})')
    reader = csv.DictReader(line for _, line in numbered)
    columns = reader.fieldnames or []
    missing = [c for c in required if c not in columns]
    unknown = [c for c in columns if c not in required + optional]
    if missing or unknown:
        problem = (f'misses column(s) {", ".join(missing)}' if missing
                   else f'has unknown column(s) {", ".join(unknown)}')
        raise ConfigError(path, 'header', ','.join(columns),
                          f'{problem} (columns: {",".join(required + optional)})')
    return [(numbered[index + 1][0], row) for index, row in enumerate(reader)]


def csv_number(path: str | pathlib.Path, line: int, column: str, text: str,
               lo: float | None = None, hi: float | None = None) -> float:
    """Parse one cell as a finite number within [lo, hi], or raise ConfigError naming it."""
    text = (text or '').strip()
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(path, f'line {line}: {column}', text, 'must be a number') from None
    if not math.isfinite(value) or (lo is not None and value < lo) or \
            (hi is not None and value > hi):
        limits = ' and '.join(part for part in (lo is not None and f'>= {lo}',
                                                hi is not None and f'<= {hi}') if part)
        raise ConfigError(path, f'line {line}: {column}', text,
                          f'must be a finite number{" " + limits if limits else ""}')
    return value
