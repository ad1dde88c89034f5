"""
Robot designs: which sensors are on, their headings and ranges, and the 13 rule gaits.

A design is what the GA decodes a genome into and what the simulator, the
controller and the bridge consume; none of them knows the genome's bit layout.
"""

import dataclasses
import pathlib
from typing import Any, Mapping

import numpy as np
import yaml

from servobot_sim.model.config import check_keys, check_number, ConfigError, load_yaml
from servobot_sim.model.gaits import GAIT_INDEX, is_gait, NUM_GAITS
from servobot_sim.model.sensor_base import (KIND_TACTILE, NUM_RULES, NUM_SENSORS, SENSOR_KINDS,
                                            SENSOR_NAMES)

KIND_NAMES = {0: 'tactile', 1: 'infrared', 2: 'ultraviolet'}


@dataclasses.dataclass
class DesignBatch:
    """
    N designs as arrays.

    enabled (N, 12) bool, heading_deg (N, 12), range_cm (N, 12), rule_gait (N, 13).
    """

    enabled: np.ndarray
    heading_deg: np.ndarray
    range_cm: np.ndarray
    rule_gait: np.ndarray
    # (N, P, 3): sensor a, sensor b, gait; a = -1 unused; None (no pair rules) until
    # __post_init__ makes it an empty array
    pair_rules: np.ndarray = None  # type: ignore[assignment]

    def __post_init__(self):
        if self.pair_rules is None:
            self.pair_rules = np.zeros((len(self.enabled), 0, 3), dtype=np.int64)

    def __len__(self):
        return len(self.enabled)

    def __getitem__(self, index):
        """Return a sub-batch; an integer index keeps a batch of one."""
        if isinstance(index, (int, np.integer)):
            index = slice(index, index + 1)
        return DesignBatch(self.enabled[index], self.heading_deg[index],
                           self.range_cm[index], self.rule_gait[index],
                           self.pair_rules[index])

    def validate(self, source: object = 'design batch') -> None:
        """Raise ConfigError naming the first malformed field."""
        n = len(self.enabled)
        for name, width in (('enabled', NUM_SENSORS), ('heading_deg', NUM_SENSORS),
                            ('range_cm', NUM_SENSORS), ('rule_gait', NUM_RULES)):
            value = getattr(self, name)
            if value.shape != (n, width):
                raise ConfigError(source, name, f'shape {value.shape}',
                                  f'must have shape ({n}, {width})')
        for name in ('heading_deg', 'range_cm'):
            bad = ~np.isfinite(getattr(self, name))
            if bad.any():
                design, sensor = np.argwhere(bad)[0]
                raise ConfigError(source, f'{name}[{design}][{sensor}]',
                                  float(getattr(self, name)[design, sensor]), 'must be finite')
        if (self.range_cm < 0).any():
            design, sensor = np.argwhere(self.range_cm < 0)[0]
            raise ConfigError(source, f'range_cm[{design}][{sensor}]',
                              float(self.range_cm[design, sensor]), 'must be >= 0')
        bad = ~is_gait(self.rule_gait)
        if bad.any():
            design, rule = np.argwhere(bad)[0]
            raise ConfigError(source, f'rule_gait[{design}][{rule}]',
                              int(self.rule_gait[design, rule]), f'must be {GAIT_INDEX}')
        self.validate_pair_rules(source)

    def validate_pair_rules(self, source: object = 'design batch') -> None:
        """Raise ConfigError naming the first malformed pair rule (validate checks all)."""
        n = len(self.enabled)
        pairs = self.pair_rules
        if pairs.ndim != 3 or pairs.shape[0] != n or pairs.shape[2] != 3:
            raise ConfigError(source, 'pair_rules', f'shape {pairs.shape}',
                              f'must have shape ({n}, P, 3)')
        if not pairs.size:  # the paper's designs have none
            return
        active = pairs[:, :, 0] >= 0
        bad = (pairs[:, :, 0] < -1) | (pairs[:, :, 0] >= NUM_SENSORS) | (active & (
            (pairs[:, :, 1] < 0) | (pairs[:, :, 1] >= NUM_SENSORS)
            | ~is_gait(pairs[:, :, 2])))
        if bad.any():
            design, rule = np.argwhere(bad)[0]
            raise ConfigError(source, f'pair_rules[{design}][{rule}]',
                              pairs[design, rule].tolist(),
                              f'must be (sensor 0-11 or -1, sensor 0-11, gait 0-{NUM_GAITS - 1})')


def design_to_dict(batch: DesignBatch, index: int = 0) -> dict[str, Any]:
    """Return design `index` of a batch as the mapping written to a design YAML."""
    sensors = []
    for s in range(NUM_SENSORS):
        sensors.append({
            'name': SENSOR_NAMES[s],
            'kind': KIND_NAMES[int(SENSOR_KINDS[s])],
            'enabled': bool(batch.enabled[index, s]),
            'heading_deg': round(float(batch.heading_deg[index, s]), 6),
            'range_cm': round(float(batch.range_cm[index, s]), 6),
            'rule_gait': int(batch.rule_gait[index, s]),
        })
    out = {'sensors': sensors, 'default_gait': int(batch.rule_gait[index, NUM_SENSORS])}
    pairs = [{'sensors': [SENSOR_NAMES[int(a)], SENSOR_NAMES[int(b)]], 'gait': int(g)}
             for a, b, g in batch.pair_rules[index] if a >= 0]
    if batch.pair_rules.shape[1]:
        out['pair_rules'] = pairs
    return out


# libyaml's emitter when PyYAML has it: the same text as yaml.safe_dump for a design
# file (test_design.py), in a quarter of the time (a run writes its best design at every
# progress line and checkpoint, while the workers compute).
DESIGN_DUMPER = getattr(yaml, 'CSafeDumper', yaml.SafeDumper)


def save_design(path: str | pathlib.Path, batch: DesignBatch, index: int = 0,
                metadata: Mapping[str, Any] | None = None) -> None:
    """Write one design as YAML (atomically), with optional metadata beside it."""
    path = pathlib.Path(path)
    document = {'design': design_to_dict(batch, index)}
    if metadata:
        document['metadata'] = dict(metadata)
    tmp = path.with_suffix(path.suffix + '.tmp')
    tmp.write_text(yaml.dump(document, Dumper=DESIGN_DUMPER, sort_keys=False))
    tmp.replace(path)


def design_from_dict(data: Any, source: object) -> DesignBatch:
    """Validate a design mapping and return it as a batch of one."""
    if not isinstance(data, dict):
        raise ConfigError(source, 'design', data, 'must be a mapping')
    check_keys(data, {'sensors', 'default_gait', 'pair_rules'}, source, 'design.')
    sensors = data.get('sensors')
    if not isinstance(sensors, list) or len(sensors) != NUM_SENSORS:
        held = f'{len(sensors)} sensors' if isinstance(sensors, list) else sensors
        raise ConfigError(source, 'design.sensors', held,
                          f'must be a list of {NUM_SENSORS} sensors')
    enabled = np.zeros((1, NUM_SENSORS), dtype=bool)
    heading = np.zeros((1, NUM_SENSORS))
    ranges = np.zeros((1, NUM_SENSORS))
    gaits = np.zeros((1, NUM_RULES), dtype=np.int64)
    for s, sensor in enumerate(sensors):
        prefix = f'design.sensors[{s}].'
        if not isinstance(sensor, dict):
            raise ConfigError(source, prefix[:-1], sensor, 'must be a mapping')
        check_keys(sensor, {'name', 'kind', 'enabled', 'heading_deg', 'range_cm', 'rule_gait'},
                   source, prefix)
        if sensor.get('name', SENSOR_NAMES[s]) != SENSOR_NAMES[s]:
            raise ConfigError(source, prefix + 'name', sensor['name'],
                              f'sensor {s} must be {SENSOR_NAMES[s]} (fixed sensor order)')
        kind = KIND_NAMES[int(SENSOR_KINDS[s])]
        if sensor.get('kind', kind) != kind:
            raise ConfigError(source, prefix + 'kind', sensor['kind'],
                              f'sensor {s} ({SENSOR_NAMES[s]}) is {kind}')
        if not isinstance(sensor.get('enabled'), bool):
            raise ConfigError(source, prefix + 'enabled', sensor.get('enabled'),
                              'must be true or false')
        enabled[0, s] = sensor['enabled']
        heading[0, s] = check_number(sensor.get('heading_deg'), prefix + 'heading_deg', source)
        if SENSOR_KINDS[s] != KIND_TACTILE and sensor['enabled'] and 'range_cm' not in sensor:
            raise ConfigError(source, prefix + 'range_cm', None,
                              'is required for an enabled light sensor')
        ranges[0, s] = check_number(sensor.get('range_cm', 0.0), prefix + 'range_cm', source,
                                    lo=0.0)
        if SENSOR_KINDS[s] == KIND_TACTILE:
            ranges[0, s] = 0.0
        gaits[0, s] = _gait(sensor.get('rule_gait'), prefix + 'rule_gait', source)
    gaits[0, NUM_SENSORS] = _gait(data.get('default_gait'), 'design.default_gait', source)
    return DesignBatch(enabled, heading, ranges, gaits,
                       _pair_rules(data.get('pair_rules', []), source))


def _pair_rules(rules, source):
    """Parse `pair_rules: [{sensors: [name, name], gait: g}, ...]` into a (1, P, 3) array."""
    if not isinstance(rules, list):
        raise ConfigError(source, 'design.pair_rules', rules, 'must be a list')
    out = np.zeros((1, len(rules), 3), dtype=np.int64)
    for i, rule in enumerate(rules):
        field = f'design.pair_rules[{i}]'
        if not isinstance(rule, dict):
            raise ConfigError(source, field, rule, 'must be {sensors: [a, b], gait: g}')
        check_keys(rule, {'sensors', 'gait'}, source, field + '.')
        names = rule.get('sensors')
        if not isinstance(names, list) or len(names) != 2 or \
                any(name not in SENSOR_NAMES for name in names):
            raise ConfigError(source, field + '.sensors', names,
                              'must be two sensor names, e.g. [uv_front, tactile_front_left]')
        out[0, i] = (SENSOR_NAMES.index(names[0]), SENSOR_NAMES.index(names[1]),
                     _gait(rule.get('gait'), field + '.gait', source))
    return out


def _gait(value, field, source):
    if isinstance(value, bool) or not isinstance(value, int) or not is_gait(value):
        raise ConfigError(source, field, value, f'must be {GAIT_INDEX}')
    return value


def load_design(path: str | pathlib.Path) -> DesignBatch:
    """Load a design YAML as written by save_design (the coordinator's best design)."""
    path = pathlib.Path(path)
    data = load_yaml(path)
    check_keys(data, {'design', 'metadata'}, path)
    return design_from_dict(data.get('design'), path)
