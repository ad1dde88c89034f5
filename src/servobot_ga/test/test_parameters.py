"""The coordinator's parameter schema and its checks, without ROS."""

import pathlib

import pytest
from servobot_sim.model.config import ConfigError
import yaml

from servobot_ga.run.parameters import checked, help_text, PARAMETERS, run_folder_name

EVOLVE_YAML = pathlib.Path(__file__).resolve().parents[3] / 'params' / 'evolve.yaml'
DEFAULTS = {entry.name: entry.default for entry in PARAMETERS}


def test_every_parameter_is_named_once_described_and_its_default_in_range():
    names = [entry.name for entry in PARAMETERS]
    assert len(names) == len(set(names))
    for entry in PARAMETERS:
        assert entry.description.strip(), entry.name
        if entry.lo is not None:
            assert entry.lo <= entry.default <= entry.hi, entry.name


def test_the_params_file_sets_only_declared_parameters():
    given = yaml.safe_load(EVOLVE_YAML.read_text())['coordinator']['ros__parameters']
    assert set(given) <= set(DEFAULTS)


@pytest.mark.parametrize('name, value', [('trial_combine', 'median'),
                                         ('rule_priority', 'random'),
                                         ('collision_response', 'bounce')])
def test_a_choice_outside_its_words_is_refused_naming_it(name, value):
    with pytest.raises(ConfigError) as error:
        checked(dict(DEFAULTS, **{name: value}))
    assert error.value.source == 'coordinator parameters'
    assert (error.value.field, error.value.value) == (name, value)
    assert 'must be one of' in str(error.value)


def test_checked_leaves_out_the_empty_extra_environments():
    values = checked(dict(DEFAULTS, extra_environment_files=['', 'a.yaml', '']))
    assert values['extra_environment_files'] == ['a.yaml']
    assert checked(DEFAULTS)['extra_environment_files'] == []
    assert DEFAULTS['extra_environment_files'] == ['']  # the schema's default is left as it is


def test_the_run_folder_is_named_after_the_environment_and_seed_unless_run_name_is_set():
    assert run_folder_name(dict(DEFAULTS, seed=7), 'double_ridge') == 'double_ridge_seed7'
    assert run_folder_name(dict(DEFAULTS, run_name='tour.1'), 'double_ridge') == 'tour.1'
    with pytest.raises(ConfigError) as error:
        run_folder_name(dict(DEFAULTS, run_name='../elsewhere'), 'double_ridge')
    assert (error.value.field, error.value.value) == ('run_name', '../elsewhere')
    assert 'may hold only letters, digits, _ . -' in str(error.value)


def test_help_names_every_parameter_with_its_default_range_and_words():
    text = help_text()
    lines = text.splitlines()
    for entry in PARAMETERS:
        heads = [line for line in lines if line.startswith(f'  {entry.name} (default ')]
        assert len(heads) == 1, entry.name
        assert f'(default {entry.default!r})' in heads[0]
        if entry.lo is not None:
            kind = int if isinstance(entry.default, int) else float
            assert f' in [{kind(entry.lo)!r}, {kind(entry.hi)!r}]' in heads[0]
        else:
            assert ' in [' not in heads[0]
    head = next(line for line in lines if line.startswith('  collision_response '))
    assert head.endswith('one of slide, turn_in_place, reject')
    assert ' '.join(text.split()).count(' '.join(PARAMETERS[0].description.split())) == 1
