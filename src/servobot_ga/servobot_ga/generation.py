"""One generation's evaluation problem: jittered arena, decoded designs, trial seeds."""

import dataclasses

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
