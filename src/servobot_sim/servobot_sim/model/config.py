"""
Strict loading of the project's YAML parameter files.

Every error names the file, the field and the offending value, so a user who
mistypes a key or a number learns exactly where, before anything runs.
"""

import math
import pathlib
from typing import Any, Collection, Mapping

import yaml

_MISSING = object()


class ConfigError(ValueError):
    """A parameter file or parameter is malformed; the message names where."""

    def __init__(self, source, field, value, problem):
        self.source = str(source)
        self.field = field
        self.value = value
        self.problem = problem
        if field == FILE:  # the file as a whole: its path is the source already
            held = '' if value == self.source else f' (it holds a {value})'
            super().__init__(f'{source}: {problem}{held}')
        else:
            super().__init__(f'{source}: field {field!r} = {short_repr(value)}: {problem}')


FILE = '<file>'  # ConfigError's field when the problem is the file as a whole


def short_repr(value: object, limit: int = 80) -> str:
    """repr(value), cut to `limit` characters: an error message stays one line."""
    text = repr(value).replace('\n', ' ')
    return text if len(text) <= limit else text[:limit - 5] + ' ...' + text[-1]


def load_yaml(path: str | pathlib.Path) -> dict[str, Any]:
    """Read a YAML mapping from path, raising ConfigError on any problem."""
    path = pathlib.Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise ConfigError(path, FILE, str(path), f'cannot be read ({error.strerror})')
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as error:
        mark = getattr(error, 'problem_mark', None)
        where = f' at line {mark.line + 1}, column {mark.column + 1}' if mark else ''
        problem = getattr(error, 'problem', None) or str(error).splitlines()[0]
        raise ConfigError(path, FILE, str(path),
                          f'is not valid YAML{where}: {problem}') from None
    if not isinstance(data, dict):
        raise ConfigError(path, FILE, type(data).__name__, 'must be a YAML mapping')
    return data


def check_keys(mapping: Mapping[str, Any], allowed: Collection[str], source: object,
               prefix: str = '') -> None:
    """Reject keys of mapping that are not in allowed."""
    for key in mapping:
        if key not in allowed:
            raise ConfigError(source, prefix + str(key), mapping[key],
                              f'unknown key (allowed: {", ".join(sorted(allowed))})')


def number(mapping: Mapping[str, Any], key: str, source: object, lo: float | None = None,
           hi: float | None = None, default: Any = _MISSING, prefix: str = '') -> Any:
    """Return mapping[key] as a finite float within [lo, hi]."""
    field = prefix + key
    if key not in mapping:
        if default is _MISSING:
            raise ConfigError(source, field, None, 'is required')
        return default
    return check_number(mapping[key], field, source, lo, hi)


def check_choice(value: str, choices: Collection[str], field: str, source: object) -> str:
    """Return value if it is one of `choices` (names, or a dict's keys), else raise ConfigError."""
    if value not in choices:
        raise ConfigError(source, field, value, f'must be one of {", ".join(choices)}')
    return value


def check_number(value: object, field: str, source: object, lo: float | None = None,
                 hi: float | None = None) -> float:
    """Return value as a finite float within [lo, hi], else raise ConfigError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(source, field, value, 'must be a number')
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(source, field, value, 'must be finite')
    if lo is not None and value < lo:
        raise ConfigError(source, field, value, f'must be >= {lo}')
    if hi is not None and value > hi:
        raise ConfigError(source, field, value, f'must be <= {hi}')
    return value


def number_list(mapping: Mapping[str, Any], key: str, source: object, length: int | None = None,
                lo: float | None = None, hi: float | None = None,
                prefix: str = '') -> list[float]:
    """Return mapping[key] as a list of checked floats, of the given length."""
    field = prefix + key
    if key not in mapping:
        raise ConfigError(source, field, None, 'is required')
    values = mapping[key]
    if not isinstance(values, list):
        raise ConfigError(source, field, values, 'must be a list')
    if length is not None and len(values) != length:
        raise ConfigError(source, field, values, f'must have {length} entries, has {len(values)}')
    return [check_number(v, f'{field}[{i}]', source, lo, hi) for i, v in enumerate(values)]


def point_list(mapping: Mapping[str, Any], key: str, source: object, width: float,
               height: float, prefix: str = '') -> list[tuple[float, float]]:
    """Return mapping[key] as a list of [x, y] points inside a width x height box."""
    field = prefix + key
    values = mapping.get(key, [])
    if not isinstance(values, list):
        raise ConfigError(source, field, values, 'must be a list of [x_cm, y_cm] pairs')
    points = []
    for i, point in enumerate(values):
        if not isinstance(point, list) or len(point) != 2:
            raise ConfigError(source, f'{field}[{i}]', point, 'must be a pair [x_cm, y_cm]')
        points.append((check_number(point[0], f'{field}[{i}][0]', source, 0.0, width),
                       check_number(point[1], f'{field}[{i}][1]', source, 0.0, height)))
    return points
