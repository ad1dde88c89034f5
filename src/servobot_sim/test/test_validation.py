"""Every parameter file and request is validated; errors name file, field and value."""

import dataclasses
import math

import numpy as np
import pytest
import yaml

from conftest import PARAMS, scenario_for

from servobot_sim.bench_sim import random_designs
from servobot_sim.evaluate_designs.codec import make_request, parse_request, ScenarioCache
from servobot_sim.model.arena import load_arena
from servobot_sim.model.config import ConfigError
from servobot_sim.model.design import load_design
from servobot_sim.model.gaits import load_gait_table
from servobot_sim.model.sensor_base import load_sensor_base


def edited(tmp_path, source, name, edit):
    data = yaml.safe_load(source.read_text())
    edit(data)
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_obstacle_outside_the_arena(tmp_path):
    path = edited(tmp_path, PARAMS / 'environments' / 'central_mountain.yaml', 'env.yaml',
                  lambda d: d['obstacles'].__setitem__(3, [295, 150]))
    with pytest.raises(ConfigError) as error:
        load_arena(path)
    assert 'env.yaml' in str(error.value)
    assert error.value.field == 'obstacles[3]' and error.value.value == [295.0, 150.0]


def test_gait_table_without_16_gaits(tmp_path):
    path = edited(tmp_path, PARAMS / 'gaits.yaml', 'gaits.yaml', lambda d: d['gaits'].pop())
    with pytest.raises(ConfigError, match='exactly 16 gaits') as error:
        load_gait_table(path)
    assert error.value.field == 'gaits' and str(path) in str(error.value)


def test_negative_noise_and_unknown_gait_key(tmp_path):
    path = edited(tmp_path, PARAMS / 'gaits.yaml', 'gaits.yaml',
                  lambda d: d['gaits'][4].__setitem__('turn_noise_deg', -1))
    with pytest.raises(ConfigError) as error:
        load_gait_table(path)
    assert error.value.field == 'gaits[4].turn_noise_deg' and error.value.value == -1
    path = edited(tmp_path, PARAMS / 'gaits.yaml', 'gaits2.yaml',
                  lambda d: d['gaits'][0].__setitem__('speed', 3))
    with pytest.raises(ConfigError, match='unknown key') as error:
        load_gait_table(path)
    assert error.value.field == 'gaits[0].speed'


def test_negative_range_in_a_design(tmp_path):
    path = edited(tmp_path, PARAMS / 'designs' / 'example_design.yaml', 'design.yaml',
                  lambda d: d['design']['sensors'][8].__setitem__('range_cm', -5.0))
    with pytest.raises(ConfigError) as error:
        load_design(path)
    assert error.value.field == 'design.sensors[8].range_cm' and error.value.value == -5.0


def test_unknown_key_in_sensor_base_and_environment(tmp_path):
    path = edited(tmp_path, PARAMS / 'sensor_base.yaml', 'base.yaml',
                  lambda d: d.__setitem__('tactile_length_cm', 4))
    with pytest.raises(ConfigError, match='unknown key') as error:
        load_sensor_base(path)
    assert error.value.field == 'tactile_length_cm'
    path = edited(tmp_path, PARAMS / 'environments' / 'open_arena.yaml', 'env.yaml',
                  lambda d: d['start'].__setitem__('heading_deg', 0))
    with pytest.raises(ConfigError) as error:
        load_arena(path)
    assert error.value.field == 'start.heading_deg'


def test_malformed_and_missing_files(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('gaits: [1, 2\n')
    with pytest.raises(ConfigError, match='not valid YAML'):
        load_gait_table(bad)
    with pytest.raises(ConfigError, match='cannot be read'):
        load_arena(tmp_path / 'missing.yaml')


def test_negative_light_range_choices(tmp_path):
    path = edited(tmp_path, PARAMS / 'sensor_base.yaml', 'base.yaml',
                  lambda d: d.__setitem__('max_light_range_cm', -434))
    with pytest.raises(ConfigError) as error:
        load_sensor_base(path)
    assert error.value.field == 'max_light_range_cm' and error.value.value == -434.0


@pytest.fixture
def request_parts():
    rng = np.random.default_rng(3)
    scenario = scenario_for('central_mountain')
    designs = random_designs(rng, 4)
    seeds = rng.integers(0, 2**63, (4, 3), dtype=np.uint64)
    return designs, seeds, scenario


def test_request_round_trip(request_parts):
    designs, seeds, scenario = request_parts
    designs.pair_rules = np.array([[[1, 9, 4], [-1, 0, 0]]] * 4)
    parsed, parsed_seeds, parsed_scenario = parse_request(make_request(designs, seeds, scenario))
    np.testing.assert_array_equal(parsed.enabled, designs.enabled)
    np.testing.assert_array_equal(parsed.heading_deg, designs.heading_deg)
    np.testing.assert_array_equal(parsed.rule_gait, designs.rule_gait)
    np.testing.assert_array_equal(parsed.pair_rules, designs.pair_rules)
    np.testing.assert_array_equal(parsed_seeds, seeds)
    np.testing.assert_array_equal(parsed_scenario.arena.obstacles, scenario.arena.obstacles)
    np.testing.assert_array_equal(parsed_scenario.gaits.table, scenario.gaits.table)
    assert parsed_scenario.fitness == scenario.fitness
    for response in ('slide', 'turn_in_place', 'reject'):
        chosen = dataclasses.replace(scenario, collision_response=response)
        assert parse_request(make_request(designs, seeds, chosen))[2].collision_response == \
            response


def test_a_cached_scenario_is_the_one_the_request_carries(request_parts):
    designs, seeds, scenario = request_parts
    cache = ScenarioCache(size=2)
    first = parse_request(make_request(designs, seeds, scenario), cache)[2]
    assert parse_request(make_request(designs[:2], seeds[:2], scenario), cache)[2] is first
    # Any change of a scenario field, to the last bit, is another scenario.
    moved = dataclasses.replace(scenario, arena=dataclasses.replace(
        scenario.arena, start_xy=(scenario.arena.start_xy[0] + 1e-12,
                                  scenario.arena.start_xy[1])))
    for other in (moved, dataclasses.replace(scenario, max_steps=299),
                  dataclasses.replace(scenario, collision_response='reject')):
        got = parse_request(make_request(designs, seeds, other), cache)[2]
        assert got is not first
        assert (got.arena.start_xy, got.max_steps, got.collision_response) == \
            (other.arena.start_xy, other.max_steps, other.collision_response)
    # A malformed scenario is refused even right after a valid one was cached.
    request = make_request(designs, seeds, scenario)
    request.gait_table.turn_deg.pop()
    with pytest.raises(ConfigError) as error:
        parse_request(request, cache)
    assert error.value.field == 'gait_table.turn_deg'


@pytest.mark.parametrize('field, corrupt', [
    ('sensor_heading_deg', lambda r: r.sensor_heading_deg.pop()),
    ('rule_gait', lambda r: r.rule_gait.__setitem__(5, 16)),
    ('sensor_heading_deg', lambda r: r.sensor_heading_deg.__setitem__(2, math.nan)),
    ('seeds', lambda r: r.seeds.pop()),
    ('gait_table.turn_deg', lambda r: r.gait_table.turn_deg.pop()),
    ('arena.obstacle_*_cm', lambda r: r.arena.obstacle_max_x_cm.pop()),
    ('arena.width_cm', lambda r: setattr(r.arena, 'width_cm', -3.0)),
    ('fitness.trial_combine', lambda r: setattr(r.fitness, 'trial_combine', 9)),
    ('sensor_enabled', lambda r: r.sensor_enabled.pop()),
    ('pair_rules', lambda r: r.pair_rules.append(3)),
    ('collision_response', lambda r: setattr(r, 'collision_response', 3)),
])
def test_malformed_requests_name_the_field(request_parts, field, corrupt):
    request = make_request(*request_parts)
    corrupt(request)
    with pytest.raises(ConfigError) as error:
        parse_request(request)
    assert error.value.field.startswith(field.split('[')[0]), error.value


@pytest.mark.parametrize('rule, field', [
    ([12, 3, 4], 'pair_rules[2][1]'), ([-2, 3, 4], 'pair_rules[2][1]'),
    ([1, 12, 4], 'pair_rules[2][1]'), ([1, 3, 16], 'pair_rules[2][1]'),
    ([-1, 99, 99], None),  # an unused rule's sensor and gait are not read
])
def test_a_request_s_pair_rules_are_checked_entry_by_entry(request_parts, rule, field):
    designs, seeds, scenario = request_parts
    designs.pair_rules = np.array([[[1, 9, 4], [-1, 0, 0]]] * 4)
    designs.pair_rules[2, 1] = rule
    request = make_request(designs, seeds, scenario)
    if field is None:
        np.testing.assert_array_equal(parse_request(request)[0].pair_rules, designs.pair_rules)
        return
    with pytest.raises(ConfigError) as error:
        parse_request(request)
    assert (error.value.field, error.value.value) == (field, rule)


def test_enabled_light_sensor_needs_a_range_and_kind_matches_the_index(tmp_path):
    def drop_range(d):
        d['design']['sensors'][8].update(enabled=True)
        d['design']['sensors'][8].pop('range_cm')
    with pytest.raises(ConfigError, match='required for an enabled light sensor') as error:
        load_design(edited(tmp_path, PARAMS / 'designs' / 'example_design.yaml', 'a.yaml',
                           drop_range))
    assert error.value.field == 'design.sensors[8].range_cm'

    def wrong_kind(d):
        d['design']['sensors'][2]['kind'] = 'infrared'
    with pytest.raises(ConfigError, match='is tactile') as error:
        load_design(edited(tmp_path, PARAMS / 'designs' / 'example_design.yaml', 'b.yaml',
                           wrong_kind))
    assert error.value.field == 'design.sensors[2].kind'


def test_an_eleven_sensor_design_has_a_one_line_error(tmp_path):
    path = edited(tmp_path, PARAMS / 'designs' / 'example_design.yaml', 'design.yaml',
                  lambda d: d['design']['sensors'].pop())
    with pytest.raises(ConfigError, match='must be a list of 12 sensors') as error:
        load_design(path)
    assert error.value.value == '11 sensors'
    assert '\n' not in str(error.value) and len(str(error.value)) < 200


@pytest.mark.parametrize('field, corrupt', [
    # Scalars are named without an index.
    ('arena.width_cm', lambda r: setattr(r.arena, 'width_cm', math.nan)),
    ('arena.width_cm', lambda r: setattr(r.arena, 'width_cm', 1e-300)),
    ('arena.start_x_cm', lambda r: setattr(r.arena, 'start_x_cm', r.arena.width_cm + 1)),
    ('arena.target_y_cm', lambda r: setattr(r.arena, 'target_y_cm', -1.0)),
    ('arena.obstacle_max_x_cm[0]',
     lambda r: r.arena.obstacle_max_x_cm.__setitem__(0, r.arena.width_cm + 50)),
    ('arena.start_jitter_cm', lambda r: setattr(r.arena, 'start_jitter_cm', -2.0)),
    ('sensor_base.spread_deg[4]', lambda r: r.sensor_base.spread_deg.__setitem__(4, -10.0)),
    ('sensor_base.spread_deg[4]', lambda r: r.sensor_base.spread_deg.__setitem__(4, 0.0)),
    ('sensor_base.base_size_cm', lambda r: setattr(r.sensor_base, 'base_size_cm', 0.0)),
    ('fitness.failure_reference_cm',
     lambda r: setattr(r.fitness, 'failure_reference_cm', 1e308)),
    ('fitness.time_weight', lambda r: setattr(r.fitness, 'time_weight', math.inf)),
    ('max_steps', lambda r: setattr(r, 'max_steps', 10**6)),
])
def test_requests_out_of_their_documented_bounds(request_parts, field, corrupt):
    request = make_request(*request_parts)
    corrupt(request)
    with pytest.raises(ConfigError) as error:
        parse_request(request)
    assert error.value.field == field, error.value


def test_jittered_obstacles_stay_inside_the_arena_to_the_last_bit(request_parts):
    import dataclasses
    _, _, scenario = request_parts
    # (2.1 - 0.01308281) + 0.01308281 rounds to 2.1000000000000005: pushed to the wall,
    # this obstacle would end outside the arena.
    assert (2.1 - 0.01308281) + 0.01308281 > 2.1
    arena = dataclasses.replace(scenario.arena, width_cm=2.1, obstacle_jitter_cm=5.0,
                                obstacles=np.array([[0.0, 0.0, 0.01308281, 1.0]] * 64))
    rng = np.random.default_rng(1)
    for _ in range(50):
        boxes = arena.jittered(rng).obstacles
        assert (boxes[:, 2] <= arena.width_cm).all() and (boxes[:, 0] >= 0).all()
