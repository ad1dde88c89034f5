"""The commands' argparse options: a misspelt option is named, ROS arguments are left out."""

import argparse

import pytest

from servobot_sim.cli import integer, parse_arguments, without_ros_arguments


def parser():
    parser = argparse.ArgumentParser(prog='assess')
    parser.add_argument('--design', required=True)
    parser.add_argument('--environment', required=True)
    parser.add_argument('--seed', type=int, default=1)
    return parser


def test_a_misspelt_option_is_named_before_the_required_ones(capsys):
    with pytest.raises(SystemExit) as stop:
        parse_arguments(parser(), ['--desgn', 'x.yaml'])
    assert stop.value.code == 2
    error = capsys.readouterr().err.splitlines()[-1]
    # argparse alone: "the following arguments are required: --design, --environment".
    assert error == "assess: error: unrecognized argument '--desgn'; did you mean --design?"


def test_a_misspelt_option_among_good_ones_stops_the_command(capsys):
    # parse_known_args, which the benchmarks took to let --ros-args through, ran on.
    with pytest.raises(SystemExit):
        parse_arguments(parser(), ['--design', 'd', '--environment', 'e', '--sed=3'])
    assert capsys.readouterr().err.splitlines()[-1].endswith(
        "unrecognized argument '--sed=3'; did you mean --seed?")


def test_good_options_parse_and_required_ones_stay_required(capsys):
    options = parser()
    args = parse_arguments(options, ['--design', 'd', '--environment', 'e', '--seed', '-5'])
    assert (args.design, args.environment, args.seed) == ('d', 'e', -5)
    with pytest.raises(SystemExit):  # the same parser: its options are required again
        parse_arguments(options, ['--design', 'd'])
    assert 'required: --environment' in capsys.readouterr().err


def test_ros_arguments_are_left_out():
    argv = ['--design', 'd', '--ros-args', '-p', 'x:=1', '-r', '__node:=n', '--',
            '--environment', 'e']
    assert without_ros_arguments(argv) == ['--design', 'd', '--environment', 'e']
    args = parse_arguments(parser(), argv)
    assert (args.design, args.environment) == ('d', 'e')


@pytest.mark.parametrize('given, error', [
    ('0', 'argument --runs: 0: must be at least 1'),
    ('-3', 'argument --runs: -3: must be at least 1'),
    ('abc', "argument --runs: 'abc': must be an integer"),
])
def test_an_integer_option_out_of_its_bounds_is_named(capsys, given, error):
    # A bare int let experiment --runs 0 run the protocol's default, and -3 reach a
    # traceback; assess --seed -1 went on to numpy's ValueError.
    options = argparse.ArgumentParser(prog='experiment')
    options.add_argument('--runs', type=integer(1))
    with pytest.raises(SystemExit) as stop:
        parse_arguments(options, ['--runs', given])
    assert stop.value.code == 2
    assert capsys.readouterr().err.splitlines()[-1] == f'experiment: error: {error}'


def test_an_integer_within_its_bounds_parses():
    options = argparse.ArgumentParser()
    options.add_argument('--domain-id', type=integer(0, 232))
    assert parse_arguments(options, ['--domain-id', '232']).domain_id == 232
    with pytest.raises(SystemExit):
        parse_arguments(options, ['--domain-id', '233'])


def test_a_bad_value_shows_the_usage_with_the_required_options(capsys):
    # The first pass, which sets the required options aside, reported it: its usage line
    # showed [--design DESIGN] as optional (found by a new-user pass).
    options = parser()
    with pytest.raises(SystemExit):
        parse_arguments(options, ['--design', 'd', '--environment', 'e', '--seed', 'abc'])
    lines = capsys.readouterr().err.splitlines()
    assert lines[0].startswith('usage: assess') and '[--design' not in lines[0]
    assert lines[-1] == "assess: error: argument --seed: invalid int value: 'abc'"


def test_help_shows_the_required_options_as_required(capsys):
    with pytest.raises(SystemExit) as stop:
        parse_arguments(parser(), ['--help'])
    assert stop.value.code == 0
    usage = capsys.readouterr().out.splitlines()[0]
    assert usage == 'usage: assess [-h] --design DESIGN --environment ENVIRONMENT [--seed SEED]'


def test_a_misspelt_option_is_named_before_a_required_group(capsys):
    # fit_gaits and calibrate_lights: one of --trials --bag is required, and --out; the
    # group's error came first (found by a new-user pass).
    options = argparse.ArgumentParser(prog='fit_gaits')
    source = options.add_mutually_exclusive_group(required=True)
    source.add_argument('--trials')
    options.add_argument('--out', required=True)
    for argv, error in ((['--out', 'x', '--hlep'],
                         "unrecognized argument '--hlep'; did you mean --help?"),
                        (['--outt', 'x'], "unrecognized argument '--outt'; did you mean --out?"),
                        (['--out', 'x'], 'one of the arguments --trials is required')):
        with pytest.raises(SystemExit):
            parse_arguments(options, argv)
        assert capsys.readouterr().err.splitlines()[-1] == f'fit_gaits: error: {error}'
