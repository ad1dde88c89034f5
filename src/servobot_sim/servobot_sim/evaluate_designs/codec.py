"""
Conversions between the simulator's core types and servobot_msgs (no rclpy here).

Arrays travel as array.array built straight from numpy buffers: the generated
message classes accept those without checking element by element, which keeps
a 256-design request at a few milliseconds.
"""

from __future__ import annotations

import array
import collections
from collections.abc import Callable, Mapping
import math
import operator
import struct
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, DTypeLike
from servobot_msgs.msg import Arena as ArenaMsg
from servobot_msgs.msg import FitnessSettings as FitnessMsg
from servobot_msgs.msg import GaitTable as GaitTableMsg
from servobot_msgs.msg import SensorBase as SensorBaseMsg
from servobot_msgs.srv import EvaluateDesigns

from servobot_sim.model.arena import Arena
from servobot_sim.model.config import check_number, ConfigError
from servobot_sim.model.design import DesignBatch
from servobot_sim.model.evaluation import COLLISION_RESPONSE, EvaluationResult, Scenario
from servobot_sim.model.fitness import (FitnessSettings, RULE_PRIORITY, TRIAL_COMBINE,
                                        WEIGHT_BOUNDS)
from servobot_sim.model.gaits import GAIT_FIELDS, GaitTable, NUM_GAITS
from servobot_sim.model.sensor_base import NUM_RULES, NUM_SENSORS, SensorBase

_TYPECODES = {np.uint8: 'B', np.int8: 'b', np.uint32: 'I', np.uint64: 'Q', np.float64: 'd'}
_COMBINE_NAMES = {v: k for k, v in TRIAL_COMBINE.items()}
_PRIORITY_NAMES = {v: k for k, v in RULE_PRIORITY.items()}
_COLLISION_NAMES = {v: k for k, v in COLLISION_RESPONSE.items()}
REQUEST = 'EvaluateDesigns request'
MAX_CM = 1e5  # 1 km: no arena, robot or sensor of this project is larger

# The request's scalar fields and their bounds (lo, hi). A field added to a message
# gets a line here; fields that depend on others (positions inside the arena) are
# checked after these.
ARENA_BOUNDS = {'width_cm': (1.0, MAX_CM), 'height_cm': (1.0, MAX_CM),
                'start_jitter_cm': (0.0, MAX_CM), 'success_radius_cm': (0.0, MAX_CM)}
SENSOR_BASE_BOUNDS = {'base_size_cm': (1.0, MAX_CM), 'tactile_reach_cm': (0.0, MAX_CM)}
FITNESS_BOUNDS = WEIGHT_BOUNDS
REQUEST_BOUNDS = {'trials': (1, 1000), 'max_steps': (1, 100000)}

Problem = tuple[DesignBatch, np.ndarray, Scenario]  # designs, seeds (N, trials), scenario
Result = tuple[np.ndarray, np.ndarray, int]  # fitness, trial_success, robot_steps


def to_array(values: ArrayLike, dtype: type[np.generic]) -> array.array:
    """Return values as an array.array of the message type for dtype."""
    data = np.ascontiguousarray(values, dtype=dtype).reshape(-1)
    out = array.array(_TYPECODES[dtype])
    out.frombytes(data.tobytes())
    return out


def from_array(values: array.array, dtype: DTypeLike) -> np.ndarray:
    return np.frombuffer(values, dtype=dtype) if len(values) else np.zeros(0, dtype=dtype)


def arena_to_msg(arena: Arena) -> ArenaMsg:
    msg = ArenaMsg()
    msg.name = arena.name
    msg.width_cm = float(arena.width_cm)
    msg.height_cm = float(arena.height_cm)
    boxes = np.asarray(arena.obstacles, dtype=np.float64).reshape(-1, 4)
    msg.obstacle_min_x_cm = to_array(boxes[:, 0], np.float64)
    msg.obstacle_min_y_cm = to_array(boxes[:, 1], np.float64)
    msg.obstacle_max_x_cm = to_array(boxes[:, 2], np.float64)
    msg.obstacle_max_y_cm = to_array(boxes[:, 3], np.float64)
    msg.ir_light_x_cm = to_array(arena.ir_lights[:, 0], np.float64)
    msg.ir_light_y_cm = to_array(arena.ir_lights[:, 1], np.float64)
    msg.uv_light_x_cm = to_array(arena.uv_lights[:, 0], np.float64)
    msg.uv_light_y_cm = to_array(arena.uv_lights[:, 1], np.float64)
    msg.occluding_obstacles = bool(arena.occluding_obstacles)
    msg.start_x_cm, msg.start_y_cm = map(float, arena.start_xy)
    msg.start_jitter_cm = float(arena.start_jitter_cm)
    msg.target_x_cm, msg.target_y_cm = map(float, arena.target_xy)
    msg.success_radius_cm = float(arena.success_radius_cm)
    return msg


def _finite(values, field, lo=None, hi=None, above=None):
    """Check an array: every entry finite, within [lo, hi] and > above; errors name it."""
    values = np.asarray(values, dtype=np.float64)
    if not len(values):
        return values
    # One pass over min and max when all is well (every request takes this way); the
    # entry-by-entry search below only runs to name a bad one.
    low, high = values.min(), values.max()
    if math.isfinite(low) and math.isfinite(high) and (lo is None or low >= lo) \
            and (hi is None or high <= hi) and (above is None or low > above):
        return values
    for bad, problem in ((~np.isfinite(values), 'must be finite'),
                         (values < (-np.inf if lo is None else lo), f'must be >= {lo}'),
                         (values > (np.inf if hi is None else hi), f'must be <= {hi}'),
                         (values <= (-np.inf if above is None else above),
                          f'must be > {above}')):
        index = np.flatnonzero(bad)
        if len(index):
            raise ConfigError(REQUEST, f'{field}[{index[0]}]', float(values[index[0]]), problem)
    return values


def _scalars(msg, bounds, prefix):
    """Return {field: value} of msg's scalar fields, each checked against its bounds."""
    return {name: check_number(getattr(msg, name), prefix + name, REQUEST, lo, hi)
            for name, (lo, hi) in bounds.items()}


def arena_from_msg(msg: ArenaMsg) -> Arena:
    """Validate an Arena message and return the core Arena; ConfigError names the field."""
    f = 'arena.'
    scalars = _scalars(msg, ARENA_BOUNDS, f)
    extent = {'x': scalars['width_cm'], 'y': scalars['height_cm']}
    for name in ('start_x_cm', 'start_y_cm', 'target_x_cm', 'target_y_cm'):
        scalars[name] = check_number(getattr(msg, name), f + name, REQUEST, 0.0,
                                     extent[name.split('_')[1]])
    columns = [_finite(from_array(getattr(msg, name), np.float64), f + name, 0.0,
                       extent[name.split('_')[2]])
               for name in ('obstacle_min_x_cm', 'obstacle_min_y_cm',
                            'obstacle_max_x_cm', 'obstacle_max_y_cm')]
    if len({len(c) for c in columns}) != 1:
        raise ConfigError(REQUEST, f + 'obstacle_*_cm', [len(c) for c in columns],
                          'the four obstacle arrays must have one entry per obstacle')
    boxes = np.column_stack(columns) if len(columns[0]) else np.zeros((0, 4))
    if (boxes[:, 2] < boxes[:, 0]).any() or (boxes[:, 3] < boxes[:, 1]).any():
        raise ConfigError(REQUEST, f + 'obstacle_max_*_cm', boxes.tolist(),
                          'an obstacle has max < min')
    lights = {}
    for kind in ('ir', 'uv'):
        xs = _finite(from_array(getattr(msg, f'{kind}_light_x_cm'), np.float64),
                     f'{f}{kind}_light_x_cm', 0.0, extent['x'])
        ys = _finite(from_array(getattr(msg, f'{kind}_light_y_cm'), np.float64),
                     f'{f}{kind}_light_y_cm', 0.0, extent['y'])
        if len(xs) != len(ys):
            raise ConfigError(REQUEST, f'{f}{kind}_light_y_cm', len(ys),
                              f'must have as many entries as {kind}_light_x_cm ({len(xs)})')
        lights[kind] = np.column_stack([xs, ys]).reshape(-1, 2)
    return Arena(
        name=msg.name, width_cm=scalars['width_cm'], height_cm=scalars['height_cm'],
        obstacles=np.ascontiguousarray(boxes), ir_lights=lights['ir'],
        uv_lights=lights['uv'], occluding_obstacles=bool(msg.occluding_obstacles),
        start_xy=(scalars['start_x_cm'], scalars['start_y_cm']),
        start_jitter_cm=scalars['start_jitter_cm'],
        target_xy=(scalars['target_x_cm'], scalars['target_y_cm']),
        success_radius_cm=scalars['success_radius_cm'])


def gait_table_to_msg(gaits: GaitTable) -> GaitTableMsg:
    msg = GaitTableMsg()
    for i, field in enumerate(GAIT_FIELDS):
        setattr(msg, field, to_array(gaits.table[:, i], np.float64))
    return msg


def gait_table_from_msg(msg: GaitTableMsg) -> GaitTable:
    columns = []
    for field in GAIT_FIELDS:
        values = _finite(from_array(getattr(msg, field), np.float64), 'gait_table.' + field)
        if len(values) != NUM_GAITS:
            raise ConfigError(REQUEST, 'gait_table.' + field, f'{len(values)} entries',
                              f'must have {NUM_GAITS} entries, one per gait')
        if '_noise_' in field and (values < 0).any():
            raise ConfigError(REQUEST, 'gait_table.' + field, values.tolist(), 'must be >= 0')
        columns.append(values)
    return GaitTable(np.column_stack(columns))


def sensor_base_to_msg(base: SensorBase) -> SensorBaseMsg:
    msg = SensorBaseMsg()
    msg.base_size_cm = float(base.base_size_cm)
    msg.mount_x_cm = to_array(base.mount_xy[:, 0], np.float64)
    msg.mount_y_cm = to_array(base.mount_xy[:, 1], np.float64)
    msg.spread_deg = to_array(base.spread_deg, np.float64)
    msg.tactile_reach_cm = float(base.tactile_reach_cm)
    return msg


def sensor_base_from_msg(msg: SensorBaseMsg) -> SensorBase:
    scalars = _scalars(msg, SENSOR_BASE_BOUNDS, 'sensor_base.')
    reach = scalars['base_size_cm']  # a sensor is mounted on the base
    arrays = {}
    for field, bounds in (('mount_x_cm', dict(lo=-reach, hi=reach)),
                          ('mount_y_cm', dict(lo=-reach, hi=reach)),
                          ('spread_deg', dict(hi=360.0, above=0.0))):
        values = _finite(from_array(getattr(msg, field), np.float64), 'sensor_base.' + field,
                         **bounds)
        if len(values) != NUM_SENSORS:
            raise ConfigError(REQUEST, 'sensor_base.' + field, f'{len(values)} entries',
                              f'must have {NUM_SENSORS} entries, one per sensor')
        arrays[field] = values
    return SensorBase(base_size_cm=scalars['base_size_cm'],
                      mount_xy=np.column_stack([arrays['mount_x_cm'], arrays['mount_y_cm']]),
                      spread_deg=arrays['spread_deg'],
                      tactile_reach_cm=scalars['tactile_reach_cm'],
                      max_light_range_cm=0.0, light_range_choices=0)


def fitness_to_msg(settings: FitnessSettings) -> FitnessMsg:
    msg = FitnessMsg()
    msg.sensor_off_weight = float(settings.sensor_off_weight)
    msg.time_weight = float(settings.time_weight)
    msg.goal_bonus = float(settings.goal_bonus)
    msg.distance_weight = float(settings.distance_weight)
    msg.failure_reference_cm = float(settings.failure_reference_cm)
    msg.trial_combine = TRIAL_COMBINE[settings.trial_combine]
    msg.rule_priority = RULE_PRIORITY[settings.rule_priority]
    return msg


def fitness_from_msg(msg: FitnessMsg) -> FitnessSettings:
    weights = _scalars(msg, FITNESS_BOUNDS, 'fitness.')
    if msg.trial_combine not in _COMBINE_NAMES:
        raise ConfigError(REQUEST, 'fitness.trial_combine', msg.trial_combine,
                          f'must be one of {sorted(_COMBINE_NAMES)}')
    if msg.rule_priority not in _PRIORITY_NAMES:
        raise ConfigError(REQUEST, 'fitness.rule_priority', msg.rule_priority,
                          f'must be one of {sorted(_PRIORITY_NAMES)}')
    return FitnessSettings(**weights, trial_combine=_COMBINE_NAMES[msg.trial_combine],
                           rule_priority=_PRIORITY_NAMES[msg.rule_priority])


def scenario_messages(scenario: Scenario) -> dict[str, Any]:
    """Return the scenario's part of a request, to be shared by every chunk of a generation."""
    return {'arena': arena_to_msg(scenario.arena),
            'gait_table': gait_table_to_msg(scenario.gaits),
            'sensor_base': sensor_base_to_msg(scenario.sensor_base),
            'fitness': fitness_to_msg(scenario.fitness)}


def make_request(designs: DesignBatch, seeds: np.ndarray, scenario: Scenario,
                 messages: Mapping[str, Any] | None = None) -> EvaluateDesigns.Request:
    """
    Build an EvaluateDesigns request for designs with seeds of shape (N, trials).

    messages: scenario_messages(scenario), when several requests share a scenario.
    """
    request = EvaluateDesigns.Request()
    request.sensor_enabled = to_array(designs.enabled, np.uint8)
    request.sensor_heading_deg = to_array(designs.heading_deg, np.float64)
    request.sensor_range_cm = to_array(designs.range_cm, np.float64)
    request.rule_gait = to_array(designs.rule_gait, np.uint8)
    request.pair_rules_per_design = int(designs.pair_rules.shape[1])
    request.pair_rules = to_array(designs.pair_rules, np.int8)
    for field, message in (messages or scenario_messages(scenario)).items():
        setattr(request, field, message)
    request.trials = int(scenario.trials)
    request.max_steps = int(scenario.max_steps)
    request.collision_response = COLLISION_RESPONSE[scenario.collision_response]
    request.seeds = to_array(seeds, np.uint64)
    return request


def parse_request(request: EvaluateDesigns.Request,
                  scenarios: ScenarioCache | None = None) -> Problem:
    """
    Validate a request; return (designs, seeds, scenario) or raise ConfigError.

    scenarios: a ScenarioCache, so that a worker parses and checks a scenario once
    for all the requests that carry it.
    """
    enabled = from_array(request.sensor_enabled, np.uint8)
    if len(enabled) % NUM_SENSORS:
        raise ConfigError(REQUEST, 'sensor_enabled', f'{len(enabled)} entries',
                          f'must hold {NUM_SENSORS} entries per design')
    n = len(enabled) // NUM_SENSORS
    if n == 0:
        raise ConfigError(REQUEST, 'sensor_enabled', 0, 'holds no design')
    if enabled.max() > 1:
        raise ConfigError(REQUEST, 'sensor_enabled', int(enabled.max()), 'entries must be 0 or 1')
    sizes = {'sensor_heading_deg': (np.float64, n * NUM_SENSORS),
             'sensor_range_cm': (np.float64, n * NUM_SENSORS),
             'rule_gait': (np.uint8, n * NUM_RULES)}
    arrays = {}
    for field, (dtype, size) in sizes.items():
        arrays[field] = from_array(getattr(request, field), dtype)
        if len(arrays[field]) != size:
            raise ConfigError(REQUEST, field, f'{len(arrays[field])} entries',
                              f'must have {size} for {n} designs')
    _finite(arrays['sensor_heading_deg'], 'sensor_heading_deg')
    _finite(arrays['sensor_range_cm'], 'sensor_range_cm', lo=0.0)
    if arrays['rule_gait'].max() >= NUM_GAITS:
        bad_gait = np.flatnonzero(arrays['rule_gait'] >= NUM_GAITS)
        raise ConfigError(REQUEST, f'rule_gait[{bad_gait[0]}]',
                          int(arrays['rule_gait'][bad_gait[0]]),
                          f'must be a gait index 0-{NUM_GAITS - 1}')
    _scalars(request, REQUEST_BOUNDS, '')
    if request.collision_response not in _COLLISION_NAMES:
        raise ConfigError(REQUEST, 'collision_response', request.collision_response,
                          f'must be one of {sorted(_COLLISION_NAMES)}')
    seeds = from_array(request.seeds, np.uint64)
    if len(seeds) != n * request.trials:
        raise ConfigError(REQUEST, 'seeds', f'{len(seeds)} entries',
                          f'must have {n * request.trials} (designs x trials)')
    pairs = from_array(request.pair_rules, np.int8)
    per_design = int(request.pair_rules_per_design)
    if len(pairs) != n * per_design * 3:
        raise ConfigError(REQUEST, 'pair_rules', f'{len(pairs)} entries',
                          f'must have {n * per_design * 3} ({n} designs x '
                          f'{per_design} pair rules x 3)')
    designs = DesignBatch(
        enabled.reshape(n, NUM_SENSORS).astype(bool),
        arrays['sensor_heading_deg'].reshape(n, NUM_SENSORS),
        arrays['sensor_range_cm'].reshape(n, NUM_SENSORS),
        arrays['rule_gait'].reshape(n, NUM_RULES).astype(np.int64),
        pairs.reshape(n, per_design, 3).astype(np.int64))
    # The other fields were checked above, entry by entry: what DesignBatch.validate
    # would check again, at a tenth of a millisecond per request.
    designs.validate_pair_rules(REQUEST)
    scenario = scenarios.scenario(request) if scenarios is not None \
        else scenario_from_request(request)
    return designs, seeds.reshape(n, request.trials), scenario


def scenario_from_request(request: EvaluateDesigns.Request) -> Scenario:
    """Validate the scenario fields of a request (checked by parse_request first)."""
    return Scenario(arena=arena_from_msg(request.arena),
                    gaits=gait_table_from_msg(request.gait_table),
                    sensor_base=sensor_base_from_msg(request.sensor_base),
                    fitness=fitness_from_msg(request.fitness),
                    trials=int(request.trials), max_steps=int(request.max_steps),
                    collision_response=_COLLISION_NAMES[request.collision_response])


SCENARIO_MESSAGES = ('arena', 'gait_table', 'sensor_base', 'fitness')
_FLOAT_TYPES = ('double', 'float')


def _values(names: tuple[str, ...]) -> Callable[[Any], tuple]:
    """Return a function giving the named attributes of an object as a tuple."""
    get = operator.attrgetter(*names) if names else (lambda msg: ())
    return (lambda msg: (get(msg),)) if len(names) == 1 else get


_MESSAGE_KEYS: dict[type, Callable[[Any], tuple]] = {}


def _message_key(msg_type: Any) -> Callable[[Any], tuple]:
    """
    Return a function giving a message's exact contents as a hashable tuple.

    Built once per message type: its float fields are packed together by their
    bits, its arrays taken by their bytes, its other fields (strings, integers,
    booleans) as they are.
    """
    if msg_type in _MESSAGE_KEYS:
        return _MESSAGE_KEYS[msg_type]
    fields = msg_type.get_fields_and_field_types()
    floats = tuple(name for name, kind in fields.items() if kind in _FLOAT_TYPES)
    arrays = tuple(name for name, kind in fields.items() if kind.startswith('sequence<'))
    others = tuple(name for name in fields if name not in floats and name not in arrays)
    pack = struct.Struct(f'<{len(floats)}d').pack
    get_floats, get_arrays, get_others = _values(floats), _values(arrays), _values(others)
    tobytes = array.array.tobytes

    def key(msg):
        return (pack(*get_floats(msg)), *map(tobytes, get_arrays(msg)), *get_others(msg))
    _MESSAGE_KEYS[msg_type] = key
    return key


class _Recent:
    """A small LRU map: the latest `size` entries by key."""

    def __init__(self, size: int):
        self.size = size
        self._entries: collections.OrderedDict = collections.OrderedDict()

    def get(self, key: tuple) -> Any:
        value = self._entries.get(key)
        if value is not None:
            self._entries.move_to_end(key)
        return value

    def put(self, key: tuple, value: Any) -> None:
        self._entries[key] = value
        if len(self._entries) > self.size:
            self._entries.popitem(last=False)


_PART_PARSERS: dict[str, Callable[[Any], Any]] = {
    'arena': arena_from_msg, 'gait_table': gait_table_from_msg,
    'sensor_base': sensor_base_from_msg, 'fitness': fitness_from_msg}


class ScenarioCache:
    """
    The scenarios of the latest requests, parsed and checked, by their exact contents.

    All the chunks of a generation carry the same scenario (one per environment);
    a worker parses it for the first and finds it here for the others. Each part
    (arena, gait table, sensor base, fitness) is kept on its own as well: from one
    generation to the next only the jittered arena changes, so a new generation's
    scenario costs the worker the arena's parse alone.
    """

    def __init__(self, size: int = 8):
        self.size = size
        self._scenarios = _Recent(size)
        self._parts = {name: _Recent(size) for name in SCENARIO_MESSAGES}

    def scenario(self, request: EvaluateDesigns.Request) -> Scenario:
        """Return the request's scenario; ConfigError, as parse_request, when malformed."""
        messages = [getattr(request, name) for name in SCENARIO_MESSAGES]
        part_keys = [_message_key(type(msg))(msg) for msg in messages]
        key = (request.trials, request.max_steps, request.collision_response, *part_keys)
        scenario = self._scenarios.get(key)
        if scenario is not None:
            return scenario
        parts = {}
        for name, msg, part_key in zip(SCENARIO_MESSAGES, messages, part_keys):
            part = self._parts[name].get(part_key)
            if part is None:
                part = _PART_PARSERS[name](msg)  # only a valid one is kept
                self._parts[name].put(part_key, part)
            parts[name] = part
        scenario = Scenario(arena=parts['arena'], gaits=parts['gait_table'],
                            sensor_base=parts['sensor_base'], fitness=parts['fitness'],
                            trials=int(request.trials), max_steps=int(request.max_steps),
                            collision_response=_COLLISION_NAMES[request.collision_response])
        self._scenarios.put(key, scenario)
        return scenario


def fill_response(response: EvaluateDesigns.Response,
                  result: EvaluationResult) -> EvaluateDesigns.Response:
    """Copy an EvaluationResult into an EvaluateDesigns response."""
    response.result = EvaluateDesigns.Response.RESULT_OK
    response.success = True
    response.message = ''
    response.fitness = to_array(result.fitness, np.float64)
    response.trial_success = to_array(result.trial_success, np.uint8)
    response.trial_steps = to_array(result.trial_steps, np.uint32)
    response.trial_final_distance_cm = to_array(result.trial_distance_cm, np.float64)
    response.robot_steps = int(result.robot_steps)
    response.compute_time_s = float(result.compute_time_s)
    return response
