"""The sensitivity protocol's variations, and the plans of the sensitivity and family protocols."""

import argparse
import pathlib

import pytest
import yaml
from servobot_sim.model.arena import load_arena
from servobot_sim.model.gaits import GAIT_FIELDS, load_gait_table

from servobot_ga.lab import experiment, protocols, variations

PARAMS = pathlib.Path(__file__).resolve().parents[3] / 'params'
# The issue's list (issue 13): every value it names that is not a default has a variation.
ISSUE_VALUES = {('trial combine', 'min'), ('success radius', '10 cm'),
                ('success radius', '30 cm'), ('gait speed', '×0.7'), ('gait speed', '×1.3'),
                ('gait noise', '×0 (none)'), ('gait noise', '×2'),
                ('collision response', 'turn_in_place'), ('collision response', 'reject'),
                ('rule priority', 'highest index (UV first)'), ('goal bonus', '1000')}


def args(tmp_path, protocol, **extra):
    values = dict(protocol=protocol, out=str(tmp_path), params=str(PARAMS), environments=None,
                  experiments=None, runs=None, variations=None, family_layouts=None,
                  parallel=1, worker_group='', pool_workers=1)
    values.update(extra)
    return argparse.Namespace(**values)


def test_the_variations_are_the_issues_list_each_changing_one_thing():
    assert {(v.choice, v.value) for v in variations.VARIATIONS[1:]} >= ISSUE_VALUES
    assert any(v.ir_lights for v in variations.VARIATIONS)  # the alternative lamp
    assert variations.VARIATIONS[0] is variations.DEFAULTS
    for v in variations.VARIATIONS[1:]:
        changes = [bool(v.parameters), v.success_radius_cm is not None, v.gait_speed != 1.0,
                   v.gait_noise != 1.0, v.ir_lights is not None]
        assert sum(changes) == 1 and len(v.parameters) <= 1, v.name
    assert len({v.name for v in variations.VARIATIONS}) == len(variations.VARIATIONS)


def test_select_keeps_the_defaults_and_refuses_unknown_names():
    chosen = variations.select('goal_bonus_1000')
    assert [v.name for v in chosen] == ['defaults', 'goal_bonus_1000']
    assert variations.select(None) == variations.VARIATIONS
    with pytest.raises(ValueError, match='gait_speed_x9'):
        variations.select('gait_speed_x9')


def test_derived_gaits_scale_only_what_they_name():
    source = yaml.safe_load((PARAMS / 'gaits.yaml').read_text())
    slow = variations.gait_data(variations.BY_NAME['gait_speed_x0.7'], source)
    still = variations.gait_data(variations.BY_NAME['gait_noise_x0'], source)
    for original, fast, calm in zip(source['gaits'], slow['gaits'], still['gaits']):
        assert fast['forward_cm'] == pytest.approx(0.7 * original['forward_cm'])
        assert fast['lateral_cm'] == pytest.approx(0.7 * original['lateral_cm'])
        assert fast['turn_deg'] == original['turn_deg']
        assert fast['forward_noise_cm'] == original['forward_noise_cm']
        assert calm['forward_noise_cm'] == calm['turn_noise_deg'] == 0.0
        assert calm['forward_cm'] == original['forward_cm']
    assert source['gaits'][0]['forward_noise_cm'] == 1.0  # the source is not changed


def test_plan_of_the_sensitivity_protocol(tmp_path):
    planned = experiment.Experiment(args(tmp_path, 'sensitivity'))
    runs = planned.plan()
    p = protocols.PROTOCOLS['sensitivity']
    assert len(runs) == len(variations.VARIATIONS) * 3 * p.runs == 117
    assert {r.label for r in runs} == {'central_mountain', 'double_ridge', 'random_two'}
    by_name = {(r.variation, r.label, r.seed): r for r in runs}
    commands = {key: ' '.join(planned.command(r)) for key, r in by_name.items()}
    assert 'trial_combine:=min' in commands[('trial_combine_min', 'random_two', 1002)]
    assert 'collision_response:=reject' in commands[('collision_reject', 'double_ridge', 1000)]
    assert 'rule_priority:=highest_index' in commands[('rule_priority_highest',
                                                      'random_two', 1001)]
    assert 'goal_bonus:=1000.0' in commands[('goal_bonus_1000', 'central_mountain', 1000)]
    assert f'population_size:={p.population_size}' in commands[('defaults', 'random_two', 1000)]
    # The derived files load, and differ from the defaults only where the variation says.
    radius = by_name[('success_radius_30', 'double_ridge', 1000)]
    assert load_arena(radius.environment_files[0]).success_radius_cm == 30.0
    lamp = load_arena(by_name[('ir_lamp_corner', 'random_two', 1000)].environment_files[0])
    assert lamp.ir_lights.tolist() == [list(variations.CORNER_IR_LAMP)]
    default = load_arena(by_name[('defaults', 'random_two', 1000)].environment_files[0])
    assert (lamp.obstacles == default.obstacles).all() and default.success_radius_cm == 20.0
    fast = load_gait_table(by_name[('gait_speed_x1.3', 'random_two', 1000)].gaits_file)
    measured = load_gait_table(PARAMS / 'gaits.yaml')
    forward = GAIT_FIELDS.index('forward_cm')
    assert fast.table[:, forward] == pytest.approx(1.3 * measured.table[:, forward])
    assert f'gaits_file:={by_name[("gait_speed_x1.3", "random_two", 1000)].gaits_file}' in \
        commands[('gait_speed_x1.3', 'random_two', 1000)]
    # Seed-major: a protocol stopped early has every variation at the same seeds.
    first = runs[:len(variations.VARIATIONS) * 3]
    assert {r.seed for r in first} == {1000}


def test_plan_of_the_family_protocol(tmp_path):
    runs = experiment.Experiment(args(tmp_path, 'family')).plan()
    kinds = [r.experiment for r in runs]
    assert kinds.count('family') == 20 and kinds.count('base') == 7
    assert kinds.count('combined') == 1
    family = [r for r in runs if r.experiment == 'family']
    assert all('/family/' in r.environment_files[0] for r in family)
    assert not any('family_held_out' in f for r in runs for f in r.environment_files)
    cut = experiment.Experiment(args(tmp_path, 'family', family_layouts=3)).plan()
    assert [r.label for r in cut if r.experiment == 'family'] == [r.label for r in family[:3]]


def test_unknown_variation_is_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        experiment.Experiment(args(tmp_path, 'sensitivity', variations='colour_blue'))
    assert stop.value.code == 2  # bad input, as every command's
    error = capsys.readouterr().err
    assert error.startswith('error: --variations: unknown variation') and \
        error.count('\n') == 1, error
