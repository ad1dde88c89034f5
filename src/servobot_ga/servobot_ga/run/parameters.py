"""
The coordinator's parameters: each one's name, default, description and range, and their checks.

No rclpy here: coordinator_node.py declares every entry of PARAMETERS, in this
order, with servobot_sim.ros_util.declare (which enforces the ranges) and hands
the values to `checked`.
"""

from __future__ import annotations

import dataclasses
import re
from typing import Any

from servobot_sim.cli import parameters_help
from servobot_sim.model.config import check_choice, ConfigError
from servobot_sim.model.evaluation import COLLISION_RESPONSE
from servobot_sim.model.fitness import RULE_PRIORITY, TRIAL_COMBINE

# What errors about these parameters name as their source.
SOURCE = 'coordinator parameters'


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One declared parameter; lo and hi bound a numeric one (None: unbounded)."""

    name: str
    default: Any
    description: str
    lo: float | None = None
    hi: float | None = None


PARAMETERS = (
    Parameter('environment_file', 'params/environments/central_mountain.yaml',
              'Environment YAML (params/environments/).'),
    Parameter('extra_environment_files', [''], 'Further environments: every individual is '
              'scored in each (fitness = the mean), for one evolution over several. '
              "The default [''] is none (a ROS list parameter cannot be declared empty)."),
    Parameter('gaits_file', 'params/gaits.yaml', 'Gait table YAML.'),
    Parameter('sensor_base_file', 'params/sensor_base.yaml', 'Sensor base geometry YAML.'),
    Parameter('output_dir', 'results', 'Folder that holds one sub-folder per run.'),
    Parameter('run_name', '', "Name of this run's folder; empty: <environment>_seed<seed>."),
    Parameter('resume', False, 'Continue the run in the run folder from its checkpoint.'),
    Parameter('seed', 1, 'Run seed: initial population, GA choices, jitter and trial seeds.',
              0, 2**63 - 1),
    Parameter('population_size', 256, 'Individuals per generation (paper: 256).', 2, 1000000),
    Parameter('generations', 512, 'Generations to run (paper: 512).', 1, 10000000),
    Parameter('elitism', 1, 'Best individuals copied unchanged (paper: 1).', 0, 1000000),
    Parameter('crossover_rate', 1.0, 'Probability that a pair of parents is crossed '
              '(paper: unstated, always).', 0.0, 1.0),
    Parameter('rule_mutation_rate', 0.01, 'Bit-flip rate of rule (gait) bits (paper: 1%).',
              0.0, 1.0),
    Parameter('mutation_rate_after_success', 0.01, 'Bit-flip rate of other bits when any '
              'individual of the generation reached the goal (paper: 1%).', 0.0, 1.0),
    Parameter('mutation_rate_before_success', 0.06, 'Bit-flip rate of other bits when none '
              'reached the goal (paper: 6%).', 0.0, 1.0),
    Parameter('trials', 3, 'Trials per individual from random starts (paper: 3).', 1, 1000),
    Parameter('pair_rules', 0, 'Beyond the paper: rules on pairs of sensors added to the '
              'controller (0: the paper\'s 13-rule reactive controller).', 0, 64),
    Parameter('max_steps', 300, 'Steps per trial (paper: 300).', 1, 100000),
    Parameter('collision_response', 'slide', 'A step that would collide: slide (pushed out '
              'of the contact, keeping the motion along it and the turn), turn_in_place (only '
              'the turn) or reject (nothing). Paper: the robot works its way free; see README.'),
    Parameter('sensor_off_weight', 50.0, 'Fitness per sensor off on success (paper: 50).',
              0.0, 1e9),
    Parameter('time_weight', 50.0, 'Fitness per unused step on success (paper: 50).',
              0.0, 1e9),
    Parameter('goal_bonus', 0.0, 'Fitness added on success (paper: unstated; 0 gives its '
              'maxima).', -1e9, 1e9),
    Parameter('distance_weight', 20.0, 'Fitness per cm closer on failure (paper: 20).',
              0.0, 1e9),
    Parameter('failure_reference_cm', 424.0, 'Distance scoring 0 on failure (paper: 424).',
              0.0, 1e6),
    Parameter('trial_combine', 'mean', 'How the trials of an individual combine: mean, min '
              'or max (paper: unstated).'),
    Parameter('rule_priority', 'lowest_index', 'Rule that wins when several fire: '
              'lowest_index (tactile first) or highest_index (paper: unstated).'),
    Parameter('local_workers', 2, 'Worker processes this coordinator starts and stops '
              'itself; 0 uses only workers already on the domain.', 0, 256),
    Parameter('evaluate_here', False, 'The coordinator scores a share of every generation '
              'itself too, as one more worker: it then neither waits for workers nor stops '
              'for lack of them (no_worker_timeout_s). Where all of its machine\'s cores '
              'compute, set local_workers to one less than the cores. Results do not depend '
              'on it.'),
    Parameter('min_workers', 0, 'Wait for this many workers before the first generation (at '
              'most no_worker_timeout_s); results do not depend on it.', 0, 100000),
    Parameter('request_timeout_s', 10.0, 'A request unanswered this long goes to another '
              'worker (s).', 0.1, 3600.0),
    Parameter('no_worker_timeout_s', 60.0, 'With no worker for this long, checkpoint and '
              'exit (s); never with evaluate_here.', 0.1, 86400.0),
    Parameter('batches_per_worker', 1, 'Requests per worker and generation: a worker\'s '
              'share (by its speed and latency, so that all answers are due at once) is cut '
              'into this many; every request costs both sides CPU beyond the kernel, so 1 '
              'unless a lab\'s workers need finer balancing; a lone worker gets a generation '
              'in one.', 1, 1000),
    Parameter('min_chunk_designs', 8, 'Fewest designs in a request (many workers, small '
              'generations).', 1, 1000000),
    Parameter('verify_fraction', 0.02, 'Share of each generation\'s designs re-evaluated on '
              'a second worker; a worker whose answer differs is excluded for the run (0: no '
              'checks).', 0.0, 1.0),
    Parameter('worker_group', '', 'Service namespace of the workers to use: only workers '
              'started with this worker_group (empty: the root namespace) get work; this '
              "coordinator's local workers are always its own."),
    Parameter('progress_period_s', 1.0, 'Seconds between progress log lines and rewrites of '
              'best_design.yaml (also at every checkpoint and the last generation; 0: every '
              'generation).', 0.0, 3600.0),
    Parameter('checkpoint_every', 10, 'Generations between checkpoints.', 1, 1000000),
    Parameter('plot_every', 50, 'Generations between updates of fitness.png.', 1, 1000000),
    Parameter('validation_top', 10, 'At the end, assess this many of the best final designs '
              'from fresh starts and write the most reliable as validated_design.yaml; 0: '
              'skip.', 0, 100000),
    Parameter('validation_starts', 100, 'Fresh random starts (and obstacle jitters) per '
              'assessed design.', 1, 100000),
)

# The string parameters that take one of a fixed set of words.
CHOICES = (('trial_combine', TRIAL_COMBINE), ('rule_priority', RULE_PRIORITY),
           ('collision_response', COLLISION_RESPONSE))

RUN_NAME = re.compile(r'[A-Za-z0-9_.-]+')


def checked(values: dict[str, Any]) -> dict[str, Any]:
    """
    Check what the declared ranges cannot; return the values, tidied.

    Raises ConfigError naming the parameter and its value when a choice is not
    one of its words. The tidied values leave out the empty entries of
    extra_environment_files (its default [''] stands for none).
    """
    for name, choices in CHOICES:
        check_choice(values[name], choices, name, SOURCE)
    return dict(values, extra_environment_files=[
        f for f in values['extra_environment_files'] if f])


def run_folder_name(values: dict[str, Any], environment: str) -> str:
    """Return the run's folder name: run_name, or <environment>_seed<seed> when it is empty."""
    run_name = values['run_name'] or f'{environment}_seed{values["seed"]}'
    if not RUN_NAME.fullmatch(run_name):
        raise ConfigError(SOURCE, 'run_name', run_name, 'may hold only letters, digits, _ . -')
    return run_name


def help_text() -> str:
    """Return the coordinator's --help: how its settings are given, then every parameter."""
    words = dict(CHOICES)
    entries = []
    for parameter in PARAMETERS:
        head = f'{parameter.name} (default {parameter.default!r})'
        if parameter.lo is not None or parameter.hi is not None:
            kind = int if isinstance(parameter.default, int) else float
            head += (f' in [{_bound(parameter.lo, kind, "-inf")}, '
                     f'{_bound(parameter.hi, kind, "inf")}]')
        if parameter.name in words:
            head += ': one of ' + ', '.join(words[parameter.name])
        entries.append((head, parameter.description))
    return parameters_help('coordinator', [
        'Evolves ServoBot designs (the paper\'s GA), scoring each generation on '
        'EvaluateDesigns workers.',
        'Every setting is a ROS parameter; params/evolve.yaml holds the paper run\'s. '
        'Parameters:'], entries)


def _bound(value: float | None, kind: type, missing: str) -> str:
    return missing if value is None else repr(kind(value))
