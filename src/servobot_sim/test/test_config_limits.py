"""The YAML loaders' limits, to the boundary: what is accepted, and what the error names."""

import math

import numpy as np
import pytest
import yaml

from conftest import PARAMS
from servobot_sim.model.config import (check_keys, check_number, ConfigError, load_yaml,
                                       number, number_list, point_list, short_repr)
from servobot_sim.model.sensor_base import load_sensor_base


def error_of(call, *args, **kwargs):
    with pytest.raises(ConfigError) as caught:
        call(*args, **kwargs)
    return caught.value


def test_short_repr_keeps_an_error_on_one_line():
    assert short_repr('ab') == "'ab'"
    assert short_repr(np.eye(2)) == 'array([[1., 0.],        [0., 1.]])'  # no newline
    assert short_repr('x' * 78) == "'" + 'x' * 78 + "'"  # 80 characters: as it is
    assert short_repr('x' * 79) == "'" + 'x' * 74 + " ...'"  # 81: cut to 80
    assert short_repr(list(range(5)), limit=10) == '[0, 1 ...]'


@pytest.mark.parametrize('value, lo, hi', [(1.0, 1.0, 2.0), (2.0, 1.0, 2.0), (-3, None, None),
                                           (0, 0.0, None), (5, None, 5.0)])
def test_a_number_on_its_bounds_is_accepted_as_a_float(value, lo, hi):
    result = check_number(value, 'f', 'file.yaml', lo, hi)
    assert result == value and type(result) is float


@pytest.mark.parametrize('value, lo, hi, problem', [
    (0.999, 1.0, 2.0, 'must be >= 1.0'), (2.001, 1.0, 2.0, 'must be <= 2.0'),
    (-1e-9, 0.0, None, 'must be >= 0.0'), (True, None, None, 'must be a number'),
    ('1', None, None, 'must be a number'), (None, None, None, 'must be a number'),
    (math.inf, None, None, 'must be finite'), (math.nan, 0.0, 1.0, 'must be finite'),
])
def test_a_number_off_its_bounds_is_refused_with_its_field(value, lo, hi, problem):
    error = error_of(check_number, value, 'gaits[2].dx', 'file.yaml', lo, hi)
    assert (error.source, error.field, error.problem) == ('file.yaml', 'gaits[2].dx', problem)


def test_number_reads_a_key_or_its_default_and_names_the_prefixed_field():
    assert number({'a': 2}, 'a', 'f.yaml', lo=1.0, hi=3.0) == 2.0
    assert number({}, 'a', 'f.yaml', default=7) == 7
    assert number({}, 'a', 'f.yaml', default=None) is None
    error = error_of(number, {}, 'a', 'f.yaml', prefix='p.')
    assert (error.field, error.value, error.problem) == ('p.a', None, 'is required')
    assert error_of(number, {'a': 9}, 'a', 'f.yaml', hi=3.0, prefix='p.').field == 'p.a'
    assert error_of(number, {'a': 0}, 'a', 'f.yaml', lo=1.0).problem == 'must be >= 1.0'


def test_number_list_checks_its_length_and_each_entry():
    assert number_list({'k': [1, 2.5]}, 'k', 'f.yaml', 2, 0.0, 3.0) == [1.0, 2.5]
    assert number_list({'k': [1, 2, 3]}, 'k', 'f.yaml') == [1.0, 2.0, 3.0]  # any length
    error = error_of(number_list, {'k': [1, 2, 3]}, 'k', 'f.yaml', 2, prefix='p.')
    assert (error.field, error.problem) == ('p.k', 'must have 2 entries, has 3')
    assert error_of(number_list, {}, 'k', 'f.yaml', prefix='p.').field == 'p.k'
    assert error_of(number_list, {'k': 3}, 'k', 'f.yaml').problem == 'must be a list'
    error = error_of(number_list, {'k': [0.5, 4.0]}, 'k', 'f.yaml', 2, 0.0, 3.0, prefix='p.')
    assert (error.field, error.value, error.problem) == ('p.k[1]', 4.0, 'must be <= 3.0')
    assert error_of(number_list, {'k': [-1, 1]}, 'k', 'f.yaml', None, 0.0, 3.0).field == 'k[0]'


def test_point_list_keeps_points_inside_the_box():
    assert point_list({}, 'lights', 'f.yaml', 300, 200) == []
    assert point_list({'lights': [[0, 0], [300, 200]]}, 'lights', 'f.yaml', 300, 200) == \
        [(0.0, 0.0), (300.0, 200.0)]
    assert error_of(point_list, {'l': 5}, 'l', 'f.yaml', 300, 200, prefix='p.').field == 'p.l'
    error = error_of(point_list, {'l': [[1, 2], [1, 2, 3]]}, 'l', 'f.yaml', 300, 200)
    assert (error.field, error.value) == ('l[1]', [1, 2, 3])
    assert error_of(point_list, {'l': [5]}, 'l', 'f.yaml', 300, 200).field == 'l[0]'
    error = error_of(point_list, {'l': [[301, 2]]}, 'l', 'f.yaml', 300, 200, prefix='p.')
    assert (error.field, error.problem) == ('p.l[0][0]', 'must be <= 300')
    error = error_of(point_list, {'l': [[3, 201]]}, 'l', 'f.yaml', 300, 200)
    assert (error.field, error.problem) == ('l[0][1]', 'must be <= 200')
    assert error_of(point_list, {'l': [[3, -1]]}, 'l', 'f.yaml', 300, 200).field == 'l[0][1]'
    for point, field in (([-1, 2], 'l[0][0]'), ([301, 2], 'l[0][0]'), ([3, -1], 'l[0][1]'),
                         ([3, 201], 'l[0][1]')):
        error = error_of(point_list, {'l': [point]}, 'l', 'f.yaml', 300, 200)
        assert (error.source, error.field) == ('f.yaml', field)
    assert error_of(point_list, {'l': [[-1, 2]]}, 'l', 'f.yaml', 300, 200).problem == \
        'must be >= 0.0'


def test_check_keys_names_the_unknown_key_and_the_allowed_ones():
    check_keys({'a': 1, 'b': 2}, {'a', 'b', 'c'}, 'f.yaml')
    error = error_of(check_keys, {'a': 1, 'zz': 2}, {'b', 'a'}, 'f.yaml', prefix='p.')
    assert (error.field, error.value, error.problem) == ('p.zz', 2, 'unknown key (allowed: a, b)')


def test_load_yaml_names_the_file_for_each_problem(tmp_path):
    good = tmp_path / 'good.yaml'
    good.write_text('a: 1\n')
    assert load_yaml(str(good)) == {'a': 1}
    missing = error_of(load_yaml, tmp_path / 'none.yaml')
    assert (missing.field, missing.value) == ('<file>', str(tmp_path / 'none.yaml'))
    assert missing.problem == 'cannot be read (No such file or directory)'
    bad = tmp_path / 'bad.yaml'
    bad.write_text('a: [1\n')
    assert error_of(load_yaml, bad).problem.startswith('is not valid YAML at line 2, column 1: ')
    listed = tmp_path / 'list.yaml'
    listed.write_text('- 1\n')
    error = error_of(load_yaml, listed)
    assert (error.source, error.value, error.problem) == (str(listed), 'list',
                                                          'must be a YAML mapping')


def sensor_base_with(tmp_path, **changes):
    data = yaml.safe_load((PARAMS / 'sensor_base.yaml').read_text())
    data.update(changes)
    path = tmp_path / 'base.yaml'
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_sensor_base_loads_as_written():
    base = load_sensor_base(PARAMS / 'sensor_base.yaml')
    assert base.base_size_cm == 30.0 and base.tactile_reach_cm == 10.0
    assert base.max_light_range_cm == 434.0
    assert base.light_range_choices == 32 and type(base.light_range_choices) is int
    np.testing.assert_array_equal(base.mount_xy[:2], [[15.0, 15.0], [15.0, -15.0]])
    np.testing.assert_array_equal(base.mount_xy[5], [0.0, -15.0])  # ir_right: x, then y
    assert base.spread_deg.shape == (12,) and np.all(base.spread_deg == 30.0)


def test_the_sensor_base_accepts_its_limits(tmp_path):
    half = 0.5  # a 1 cm base, mounts on its edges; spreads and counts at their limits
    base = load_sensor_base(sensor_base_with(
        tmp_path, base_size_cm=1.0, mount_x_cm=[half, -half] * 6, mount_y_cm=[-half, half] * 6,
        spread_deg=[0.0, 360.0] * 6, tactile_reach_cm=0.0, max_light_range_cm=0.0,
        light_range_choices=1024))
    assert base.base_size_cm == 1.0 and base.light_range_choices == 1024
    assert base.mount_xy[0].tolist() == [half, -half]
    assert base.tactile_reach_cm == 0.0 and base.max_light_range_cm == 0.0
    assert load_sensor_base(sensor_base_with(tmp_path, light_range_choices=1)) \
        .light_range_choices == 1


@pytest.mark.parametrize('changes, field', [
    ({'base_size_cm': 0.99, 'mount_x_cm': [0.0] * 12, 'mount_y_cm': [0.0] * 12},
     'base_size_cm'),
    ({'mount_x_cm': [15.0] * 11 + [15.01]}, 'mount_x_cm[11]'),
    ({'mount_x_cm': [-15.01] + [15.0] * 11}, 'mount_x_cm[0]'),
    ({'mount_y_cm': [0.0] * 5 + [15.01] + [0.0] * 6}, 'mount_y_cm[5]'),
    ({'mount_y_cm': [-15.01] + [0.0] * 11}, 'mount_y_cm[0]'),
    ({'mount_y_cm': [0.0] * 11}, 'mount_y_cm'), ({'mount_x_cm': [0.0] * 13}, 'mount_x_cm'),
    ({'spread_deg': [30.0] * 11}, 'spread_deg'),
    ({'spread_deg': [30.0] * 11 + [360.01]}, 'spread_deg[11]'),
    ({'spread_deg': [-0.01] + [30.0] * 11}, 'spread_deg[0]'),
    ({'light_range_choices': 0}, 'light_range_choices'),
    ({'light_range_choices': 1025}, 'light_range_choices'),
    ({'light_range_choices': 2.5}, 'light_range_choices'),
    ({'tactile_reach_cm': -0.01}, 'tactile_reach_cm'),
    ({'max_light_range_cm': -0.01}, 'max_light_range_cm'),
    ({'colour': 'red'}, 'colour'),
])
def test_the_sensor_base_refuses_what_is_off_its_limits(tmp_path, changes, field):
    path = sensor_base_with(tmp_path, **changes)
    error = error_of(load_sensor_base, str(path))
    assert (error.source, error.field) == (str(path), field)


@pytest.mark.parametrize('key', ['base_size_cm', 'tactile_reach_cm', 'max_light_range_cm',
                                 'light_range_choices', 'spread_deg'])
def test_every_sensor_base_field_is_required(tmp_path, key):
    data = yaml.safe_load((PARAMS / 'sensor_base.yaml').read_text())
    del data[key]
    path = tmp_path / 'base.yaml'
    path.write_text(yaml.safe_dump(data))
    error = error_of(load_sensor_base, path)
    assert (error.field, error.problem) == (key, 'is required')
