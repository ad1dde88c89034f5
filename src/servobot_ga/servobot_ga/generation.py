"""One generation's evaluation problem: jittered arena, decoded designs, trial seeds."""

import dataclasses
import time

import numpy as np

from servobot_ga.evolution import generation_rng, trial_seeds
from servobot_ga.genome import decode


@dataclasses.dataclass
class GenerationProblem:
    """What every worker needs to score generation `generation` of a run."""

    generation: int
    designs: object
    seeds: np.ndarray
    scenario: object


def environment_seed(run_seed, environment_index):
    """Return the seed of an environment's trials: the run seed itself for the first."""
    if environment_index == 0:
        return run_seed
    return (run_seed ^ (0x9E3779B97F4A7C15 * environment_index)) & ((1 << 63) - 1)


def generation_problem(ga, scenario, run_seed):
    """Build the current generation's problem; depends only on the run seed and the GA state."""
    arena = scenario.arena.jittered(generation_rng(run_seed, ga.generation))
    genomes = ga.ask()
    return GenerationProblem(
        generation=ga.generation,
        designs=decode(genomes, ga.layout),
        seeds=trial_seeds(run_seed, ga.generation, np.arange(len(genomes)), scenario.trials),
        scenario=dataclasses.replace(scenario, arena=arena))


def evaluate_in_process(designs, seeds, scenario):
    """Score a batch in this process: (fitness, trial_success, robot_steps)."""
    from servobot_sim.evaluation import evaluate_designs
    result = evaluate_designs(designs, seeds, scenario)
    return result.fitness, result.trial_success, result.robot_steps


def run_generation(ga, scenarios, run_seed, evaluate, max_fitness):
    """
    Evaluate the GA's current generation with `evaluate` and tell the GA.

    scenarios: one Scenario, or a list of them for one evolution over several
    environments (fitness = the mean over environments, successes summed).
    evaluate(designs, seeds, scenario) returns (fitness, trial_success,
    robot_steps): evaluate_in_process, or a Dispatcher's evaluate. Returns the
    generation's logbook record and the problem of the first environment.
    """
    started = time.monotonic()
    if not isinstance(scenarios, (list, tuple)):
        scenarios = [scenarios]
    fitness = successes = 0
    robot_steps = 0
    problems = []
    for index, scenario in enumerate(scenarios):
        problem = generation_problem(ga, scenario, environment_seed(run_seed, index))
        f, trial_success, steps = evaluate(problem.designs, problem.seeds, problem.scenario)
        fitness = fitness + f / len(scenarios)
        successes = successes + trial_success.sum(axis=1)
        robot_steps += steps
        problems.append(problem)
    record = ga.tell(fitness, successes, robot_steps, time.monotonic() - started, max_fitness)
    return record, problems[0]
