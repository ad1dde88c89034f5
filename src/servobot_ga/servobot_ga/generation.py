"""One generation's evaluation problem: jittered arena, decoded designs, trial seeds."""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Callable, cast, Sequence, TYPE_CHECKING

import numpy as np
from servobot_sim.model.design import DesignBatch
from servobot_sim.model.splitmix import GAMMA

from servobot_ga.evolution import generation_rng, GeneticAlgorithm, trial_seeds
from servobot_ga.genome import decode

if TYPE_CHECKING:  # the kernel (numba) is loaded only where a batch is evaluated
    from servobot_sim.model.evaluation import Scenario

# What an evaluator returns for one problem: fitness, trial_success, robot_steps.
Result = tuple[np.ndarray, np.ndarray, int]


@dataclasses.dataclass
class GenerationProblem:
    """What every worker needs to score generation `generation` of a run."""

    generation: int
    designs: DesignBatch
    seeds: np.ndarray
    scenario: Scenario


def environment_seed(run_seed: int, environment_index: int) -> int:
    """Return the seed of an environment's trials: the run seed itself for the first."""
    if environment_index == 0:
        return run_seed
    return (run_seed ^ (GAMMA * environment_index)) & ((1 << 63) - 1)


@dataclasses.dataclass(frozen=True)
class FixedParts:
    """What a generation's problem holds that no fitness decides: its arena and seeds."""

    generation: int
    scenario: Scenario  # with the generation's jittered arena
    seeds: np.ndarray


def fixed_parts(scenario: Scenario, run_seed: int, generation: int,
                population_size: int) -> FixedParts:
    """Return a generation's jittered arena and trial seeds: a function of the run seed alone."""
    arena = scenario.arena.jittered(generation_rng(run_seed, generation))
    return FixedParts(generation, dataclasses.replace(scenario, arena=arena),
                      trial_seeds(run_seed, generation, np.arange(population_size),
                                  scenario.trials))


def generation_problem(ga: GeneticAlgorithm, scenario: Scenario, run_seed: int,
                       fixed: FixedParts | None = None) -> GenerationProblem:
    """
    Build the current generation's problem; depends only on the run seed and the GA state.

    fixed: fixed_parts of this generation, made ahead (while the workers computed the
    last one); made here when None or of another generation.
    """
    genomes = ga.ask()
    if fixed is None or fixed.generation != ga.generation or len(fixed.seeds) != len(genomes):
        fixed = fixed_parts(scenario, run_seed, ga.generation, len(genomes))
    return GenerationProblem(generation=ga.generation, designs=decode(genomes, ga.layout),
                             seeds=fixed.seeds, scenario=fixed.scenario)


def evaluate_in_process(designs: DesignBatch, seeds: np.ndarray,
                        scenario: Scenario) -> Result:
    """Score a batch in this process: (fitness, trial_success, robot_steps)."""
    from servobot_sim.model.evaluation import evaluate_designs
    result = evaluate_designs(designs, seeds, scenario)
    return result.fitness, result.trial_success, result.robot_steps


def generation_problems(ga: GeneticAlgorithm, scenarios: Scenario | Sequence[Scenario],
                        run_seed: int,
                        fixed: Sequence[FixedParts] | None = None) -> list[GenerationProblem]:
    """
    Return the current generation's problem in each environment (a Scenario or a list).

    fixed: upcoming_fixed_parts made ahead for this generation, or None.
    """
    listed = _listed(scenarios)
    return [generation_problem(ga, scenario, environment_seed(run_seed, index),
                               fixed[index] if fixed else None)
            for index, scenario in enumerate(listed)]


def upcoming_fixed_parts(ga: GeneticAlgorithm, scenarios: Scenario | Sequence[Scenario],
                         run_seed: int) -> list[FixedParts]:
    """Return the fixed parts of the generation after the current one, in each environment."""
    return [fixed_parts(scenario, environment_seed(run_seed, index), ga.generation + 1,
                        ga.settings.population_size)
            for index, scenario in enumerate(_listed(scenarios))]


def _listed(scenarios: Scenario | Sequence[Scenario]) -> list[Scenario]:
    return cast('list[Scenario]', list(scenarios) if isinstance(scenarios, (list, tuple))
                else [scenarios])


def tell_generation(ga: GeneticAlgorithm, results: Sequence[Result], started: float,
                    max_fitness: float, message: str = '') -> dict[str, Any]:
    """
    Tell the GA one result (fitness, trial_success, robot_steps) per environment.

    Fitness is the mean over environments, successes are summed. Returns the
    generation's logbook record.
    """
    fitness: Any = 0
    successes: Any = 0
    robot_steps = 0
    for f, trial_success, steps in results:
        fitness = fitness + f / len(results)
        successes = successes + trial_success.sum(axis=1)
        robot_steps += steps
    record = ga.tell(fitness, successes, robot_steps, time.monotonic() - started, max_fitness)
    record['message'] = message
    return record


def run_generation(ga: GeneticAlgorithm, scenarios: Scenario | Sequence[Scenario],
                   run_seed: int, evaluate: Callable[..., Result],
                   max_fitness: float) -> tuple[dict[str, Any], GenerationProblem]:
    """
    Evaluate the GA's current generation with `evaluate` and tell the GA.

    scenarios: one Scenario, or a list of them for one evolution over several
    environments. evaluate(designs, seeds, scenario) returns (fitness,
    trial_success, robot_steps): evaluate_in_process, or a Dispatcher's
    evaluate. Returns the generation's logbook record and the problem of the
    first environment.
    """
    started = time.monotonic()
    problems = generation_problems(ga, scenarios, run_seed)
    results = [evaluate(p.designs, p.seeds, p.scenario) for p in problems]
    return tell_generation(ga, results, started, max_fitness), problems[0]
