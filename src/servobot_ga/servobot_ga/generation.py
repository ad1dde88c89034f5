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


def run_generation(ga, scenario, run_seed, evaluate, max_fitness):
    """
    Evaluate the GA's current generation with `evaluate` and tell the GA.

    evaluate(designs, seeds, scenario) returns (fitness, trial_success,
    robot_steps): evaluate_in_process, or a Dispatcher's evaluate. Returns the
    generation's logbook record and its problem.
    """
    started = time.monotonic()
    problem = generation_problem(ga, scenario, run_seed)
    fitness, success, robot_steps = evaluate(problem.designs, problem.seeds, problem.scenario)
    record = ga.tell(fitness, success.sum(axis=1), robot_steps, time.monotonic() - started,
                     max_fitness)
    return record, problem
