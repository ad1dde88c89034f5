"""DesignBatch: every field's valid range, at its edges, and the batch operations."""

import numpy as np
import pytest

from servobot_sim.model.config import ConfigError
from servobot_sim.model.design import DesignBatch


def batch(pairs=((-1, 0, 0),)):
    """Two valid designs with the given pair rules (sensor a, sensor b, gait) each."""
    return DesignBatch(np.ones((2, 12), bool), np.zeros((2, 12)), np.full((2, 12), 100.0),
                       np.zeros((2, 13), np.int64),
                       np.array([pairs, pairs], dtype=np.int64).reshape(2, -1, 3))


def edited(field, index, value, **kwargs):
    designs = batch(**kwargs)
    getattr(designs, field)[index] = value
    return designs


@pytest.mark.parametrize('field, index, value', [
    ('range_cm', (1, 5), 0.0), ('rule_gait', (1, 12), 15), ('rule_gait', (1, 0), 0),
    ('heading_deg', (1, 3), -720.0), ('pair_rules', (1, 0), (11, 11, 15)),
    ('pair_rules', (1, 0), (0, 0, 0)), ('pair_rules', (1, 0), (-1, 99, 99)),
])
def test_values_at_the_edges_are_valid(field, index, value):
    edited(field, index, value).validate()


@pytest.mark.parametrize('field, index, value, named, shown', [
    ('range_cm', (1, 5), -0.001, 'range_cm[1][5]', -0.001),
    ('range_cm', (1, 7), np.inf, 'range_cm[1][7]', np.inf),
    ('heading_deg', (1, 3), np.nan, 'heading_deg[1][3]', None),
    ('rule_gait', (1, 12), 16, 'rule_gait[1][12]', 16),
    ('rule_gait', (1, 2), -1, 'rule_gait[1][2]', -1),
    ('pair_rules', (1, 0), (-2, 0, 0), 'pair_rules[1][0]', [-2, 0, 0]),
    ('pair_rules', (1, 0), (12, 0, 0), 'pair_rules[1][0]', [12, 0, 0]),
    ('pair_rules', (1, 0), (0, 12, 0), 'pair_rules[1][0]', [0, 12, 0]),
    ('pair_rules', (1, 0), (0, -1, 0), 'pair_rules[1][0]', [0, -1, 0]),
    ('pair_rules', (1, 0), (0, 0, 16), 'pair_rules[1][0]', [0, 0, 16]),
    ('pair_rules', (1, 0), (0, 0, -1), 'pair_rules[1][0]', [0, 0, -1]),
])
def test_a_value_outside_its_range_is_named(field, index, value, named, shown):
    with pytest.raises(ConfigError) as error:
        edited(field, index, value).validate('designs.yaml')
    assert error.value.field == named and error.value.source == 'designs.yaml'
    if shown is not None:
        assert error.value.value == shown
    else:
        assert np.isnan(error.value.value)


@pytest.mark.parametrize('field, shape', [
    ('enabled', (2, 11)), ('heading_deg', (2, 13)), ('range_cm', (1, 12)),
    ('rule_gait', (2, 12)), ('pair_rules', (2, 1, 2)), ('pair_rules', (3, 1, 3)),
    ('pair_rules', (2, 3)),
])
def test_a_field_of_the_wrong_shape_is_named(field, shape):
    designs = batch()
    setattr(designs, field, np.zeros(shape, dtype=getattr(designs, field).dtype))
    with pytest.raises(ConfigError) as error:
        designs.validate()
    assert error.value.field == field and error.value.value == f'shape {shape}'


def test_index_keeps_every_field():
    second = batch(((1, 2, 3),))
    second.range_cm[1, 4] = 7.0
    second.enabled[1, 0] = False
    one = second[1]
    assert len(one) == 1
    np.testing.assert_array_equal(one.range_cm[:, 4], [7.0])
    np.testing.assert_array_equal(one.enabled[:, 0], [False])
    np.testing.assert_array_equal(one.pair_rules[:, 0], [[1, 2, 3]])
    assert DesignBatch(np.ones((3, 12), bool), np.zeros((3, 12)), np.zeros((3, 12)),
                       np.zeros((3, 13), np.int64)).pair_rules.shape == (3, 0, 3)


def design_mapping():
    from servobot_sim.model.design import design_to_dict
    return design_to_dict(batch(((3, 4, 5),)), 1)


def read_back(mapping):
    from servobot_sim.model.design import design_from_dict
    return design_from_dict(mapping, 'd.yaml')


def test_a_design_file_mapping_as_written_and_its_defaults():
    mapping = design_mapping()
    assert mapping['sensors'][4] == {'name': 'ir_front', 'kind': 'infrared', 'enabled': True,
                                     'heading_deg': 0.0, 'range_cm': 100.0, 'rule_gait': 0}
    assert mapping['default_gait'] == 0
    assert mapping['pair_rules'] == [{'sensors': ['tactile_rear_left', 'ir_front'], 'gait': 5}]
    mapping['default_gait'] = 15
    mapping['sensors'][0].update(range_cm=50.0, rule_gait=15)  # a tactile sensor has no range
    for sensor in mapping['sensors'][4:]:
        sensor.update(enabled=False, heading_deg=-0.25)
        del sensor['range_cm'], sensor['name'], sensor['kind']  # optional when off
    designs = read_back(mapping)
    assert designs.rule_gait[0, 12] == 15 and designs.rule_gait[0, 0] == 15
    assert designs.range_cm[0, 0] == 0.0 and np.all(designs.range_cm[0, 4:] == 0.0)
    assert np.all(designs.heading_deg[0, 4:] == -0.25) and not designs.enabled[0, 4:].any()
    np.testing.assert_array_equal(designs.pair_rules, [[[3, 4, 5]]])
    del mapping['pair_rules']
    assert read_back(mapping).pair_rules.shape == (1, 0, 3)


def test_unused_pair_rules_are_not_written():
    from servobot_sim.model.design import design_to_dict
    assert design_to_dict(batch(((-1, 0, 0), (2, 3, 4))), 0)['pair_rules'] == \
        [{'sensors': ['tactile_rear_right', 'tactile_rear_left'], 'gait': 4}]
    assert 'pair_rules' not in design_to_dict(batch(()), 0)


@pytest.mark.parametrize('edit, field', [
    (lambda m: m.update(default_gait=16), 'design.default_gait'),
    (lambda m: m.update(default_gait=-1), 'design.default_gait'),
    (lambda m: m.update(default_gait=True), 'design.default_gait'),
    (lambda m: m.update(default_gait=2.0), 'design.default_gait'),
    (lambda m: m.update(colour=1), 'design.colour'),
    (lambda m: m.update(sensors=m['sensors'][:11]), 'design.sensors'),
    (lambda m: m.update(sensors='all'), 'design.sensors'),
    (lambda m: m['sensors'].__setitem__(3, 'on'), 'design.sensors[3]'),
    (lambda m: m['sensors'][3].update(name='ir_front'), 'design.sensors[3].name'),
    (lambda m: m['sensors'][4].update(kind='tactile'), 'design.sensors[4].kind'),
    (lambda m: m['sensors'][5].update(enabled=1), 'design.sensors[5].enabled'),
    (lambda m: m['sensors'][5].pop('enabled'), 'design.sensors[5].enabled'),
    (lambda m: m['sensors'][6].update(heading_deg='north'), 'design.sensors[6].heading_deg'),
    (lambda m: m['sensors'][7].update(range_cm=-0.5), 'design.sensors[7].range_cm'),
    (lambda m: m['sensors'][8].pop('range_cm'), 'design.sensors[8].range_cm'),
    (lambda m: m['sensors'][9].update(rule_gait=16), 'design.sensors[9].rule_gait'),
    (lambda m: m['sensors'][9].update(size=1), 'design.sensors[9].size'),
    (lambda m: m.update(pair_rules={'a': 1}), 'design.pair_rules'),
    (lambda m: m['pair_rules'].append(3), 'design.pair_rules[1]'),
    (lambda m: m['pair_rules'][0].update(sensors=['uv_front']), 'design.pair_rules[0].sensors'),
    (lambda m: m['pair_rules'][0].update(sensors=['uv_front', 'eye']),
     'design.pair_rules[0].sensors'),
    (lambda m: m['pair_rules'][0].update(sensors='uv_front'), 'design.pair_rules[0].sensors'),
    (lambda m: m['pair_rules'][0].update(gait=16), 'design.pair_rules[0].gait'),
    (lambda m: m['pair_rules'][0].update(why=1), 'design.pair_rules[0].why'),
])
def test_a_design_file_off_its_limits_is_named(edit, field):
    mapping = design_mapping()
    edit(mapping)
    with pytest.raises(ConfigError) as error:
        read_back(mapping)
    assert (error.value.source, error.value.field) == ('d.yaml', field)


def test_a_design_file_round_trip_and_its_errors(tmp_path):
    from servobot_sim.model.design import load_design, save_design
    path = tmp_path / 'design.yaml'
    save_design(path, batch(((3, 4, 5),)), 1, {'generation': 7})
    import yaml
    assert yaml.safe_load(path.read_text())['metadata'] == {'generation': 7}
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left
    designs = load_design(str(path))
    np.testing.assert_array_equal(designs.pair_rules, [[[3, 4, 5]]])
    save_design(path, batch(), 0)
    assert 'metadata' not in yaml.safe_load(path.read_text())
    path.write_text('design: {}\nextra: 1\n')
    with pytest.raises(ConfigError) as error:
        load_design(path)
    assert (error.value.source, error.value.field) == (str(path), 'extra')
    path.write_text('metadata: {}\n')
    with pytest.raises(ConfigError) as error:
        load_design(path)
    assert error.value.field == 'design'


def test_the_types_and_the_error_source_of_a_batch():
    designs = batch(((3, 4, 5),))
    assert designs.pair_rules.dtype == np.int64
    assert DesignBatch(np.ones((1, 12), bool), np.zeros((1, 12)), np.zeros((1, 12)),
                       np.zeros((1, 13), np.int64)).pair_rules.dtype == np.int64
    designs.rule_gait[0, 0] = 16
    with pytest.raises(ConfigError) as error:
        designs.validate()
    assert error.value.source == 'design batch'


def test_the_first_negative_range_is_named_after_zero_ranges():
    designs = batch()
    designs.range_cm[0, :4] = 0.0  # tactile sensors: no range
    designs.range_cm[0, 6] = 0.5
    designs.range_cm[1, 5] = -0.001
    with pytest.raises(ConfigError) as error:
        designs.validate()
    assert error.value.field == 'range_cm[1][5]'


def test_a_design_file_keeps_six_decimals_and_its_types(tmp_path):
    from servobot_sim.model.design import design_to_dict, load_design, save_design
    designs = batch(((3, 4, 5),))
    designs.heading_deg[0, 2] = 12.34567891
    designs.range_cm[0, 9] = 98.76543219
    assert design_to_dict(designs, 0)['sensors'][2]['heading_deg'] == 12.345679
    assert design_to_dict(designs, 0)['sensors'][9]['range_cm'] == 98.765432
    designs.rule_gait[1, 0] = 9
    path = tmp_path / 'design.yaml'
    save_design(path, designs)  # the first design unless told
    loaded = load_design(path)
    assert loaded.rule_gait[0, 0] == 0 and loaded.heading_deg[0, 2] == 12.345679
    assert loaded.enabled.dtype == bool and loaded.pair_rules.dtype == np.int64
    assert loaded.rule_gait.dtype == np.int64
    mapping = design_to_dict(designs, 0)
    mapping['default_gait'] = 16
    import yaml
    path.write_text(yaml.safe_dump({'design': mapping}))
    with pytest.raises(ConfigError) as error:
        load_design(path)
    assert (error.value.source, error.value.field) == (str(path), 'design.default_gait')
    mapping['default_gait'] = 0
    mapping['sensors'] = 'all'
    with pytest.raises(ConfigError) as error:
        read_back(mapping)
    assert error.value.value == 'all'
    mapping['sensors'] = [{}] * 11
    with pytest.raises(ConfigError) as error:
        read_back(mapping)
    assert error.value.value == '11 sensors'


def test_a_design_file_has_the_text_of_yaml_safe_dump(tmp_path):
    import yaml

    from servobot_sim.bench_sim import random_designs
    from servobot_sim.model.design import DESIGN_DUMPER, design_to_dict, save_design
    assert yaml.__with_libyaml__ and DESIGN_DUMPER is yaml.CSafeDumper  # the wheels have it
    metadata = {'run': 'central_mountain_seed1', 'generation': 12, 'fitness': 1234.5678901,
                'fitness_pct': 80.125, 'trials_reached_target': 3, 'environment':
                'params/environments/central_mountain.yaml', 'rule_priority': 'lowest',
                'collision_response': 'slide', 'note': 'ünïcode, "quotes": and a: colon'}
    designs = random_designs(np.random.default_rng(5), 20)
    for index in range(20):
        path = tmp_path / f'd{index}.yaml'
        save_design(path, designs, index, metadata)
        expected = yaml.safe_dump({'design': design_to_dict(designs, index),
                                   'metadata': metadata}, sort_keys=False)
        assert path.read_text() == expected
