"""
The generation loop, shared by the coordinator and the benchmarks.

    totals = evolve(ga, scenarios, run_seed, evaluator, max_fitness, after_generation)

Each generation's problems go to `evaluator.evaluate_all` (a Dispatcher, or
InProcess here); the previous generation's output work (after_generation:
statistics, files, messages), the next breeding's random draws
(`GeneticAlgorithm.prepare_breeding`), the next generation's jittered arena
and trial seeds, and what the evaluator makes of them (`prepare`: a request's
scenario part) run while the workers compute, so they are off the
generational barrier. Nothing here imports rclpy.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import dataclasses
import time
from typing import Protocol, TYPE_CHECKING

from servobot_ga.generation import (FixedParts, generation_problems, GenerationProblem,
                                    Result, tell_generation, upcoming_fixed_parts)

if TYPE_CHECKING:
    import numpy as np
    from servobot_sim.evaluate_designs.codec import Problem
    from servobot_sim.model.design import DesignBatch
    from servobot_sim.model.evaluation import Scenario

    from servobot_ga.evolution import GeneticAlgorithm


@dataclasses.dataclass
class RunTotals:
    """What a run did: generations, robot-steps and the wall time they took."""

    generations: int = 0
    robot_steps: int = 0
    generation_time_s: float = 0.0

    def steps_per_s(self) -> float:
        return self.robot_steps / max(self.generation_time_s, 1e-9)

    def add(self, record: dict) -> None:
        """Count one generation's logbook record."""
        self.generations += 1
        self.robot_steps += record['robot_steps']
        self.generation_time_s += record['wall_time_s']


# What evolve calls after each generation: (logbook record, the first environment's problem).
AfterGeneration = Callable[[dict, GenerationProblem], object]


class Evaluator(Protocol):
    """What evolve scores a generation with: InProcess, or the workers' Dispatcher."""

    notes: list[str]
    compute_time_s: float  # the kernel's seconds, summed over every call

    def evaluate_all(self, problems: Sequence[Problem],
                     background: Callable[[], object] | None = None) -> list[Result]:
        """Score (designs, seeds, scenario) batches; background() runs once meanwhile."""

    def prepare(self, scenarios: Sequence[Scenario]) -> None:
        """Make ahead what the next evaluate_all's scenarios need."""


class InProcess:
    """Score in this process with the kernel: the reference a distributed run must equal."""

    def __init__(self):
        self.compute_time_s = 0.0
        self.notes = []

    def evaluate_all(self, problems: Sequence[Problem],
                     background: Callable[[], object] | None = None) -> list[Result]:
        from servobot_sim.model.evaluation import evaluate_designs
        if background is not None:
            background()
        results = []
        for designs, seeds, scenario in problems:
            result = evaluate_designs(designs, seeds, scenario)
            self.compute_time_s += result.compute_time_s
            results.append((result.fitness, result.trial_success, result.robot_steps))
        return results

    def prepare(self, scenarios: Sequence[Scenario]) -> None:
        """Nothing to make ahead in this process."""


class _Once:
    """Run after_generation for one record at most once (background or cleanup)."""

    def __init__(self, function, args):
        self.function = function
        self.args = args

    def __call__(self):
        if self.function is not None and self.args is not None:
            function, self.function = self.function, None
            function(*self.args)


def evolve(ga: GeneticAlgorithm, scenarios: Scenario | Sequence[Scenario], run_seed: int,
           evaluator: Evaluator, max_fitness: float,
           after_generation: AfterGeneration | None = None) -> RunTotals:
    """
    Run the GA from its current generation to its last; return the run's totals.

    after_generation(record, problem) is called once per generation, with its
    logbook record and the first environment's problem; it runs while the next
    generation is being evaluated, and for the last generation at the end. It
    also runs when the evaluator raises, so finished work is never lost.
    """
    totals = RunTotals()
    previous = None
    upcoming: list[FixedParts] = []
    while not ga.done:
        started = time.monotonic()
        problems = generation_problems(ga, scenarios, run_seed, upcoming)
        task = _Once(after_generation, previous)

        def meanwhile():
            nonlocal upcoming
            task()  # first: it may checkpoint the GA, whose state the next call leaves alone
            ga.prepare_breeding()
            upcoming = upcoming_fixed_parts(ga, scenarios, run_seed)
            evaluator.prepare([parts.scenario for parts in upcoming])

        try:
            results = evaluator.evaluate_all(
                [(p.designs, p.seeds, p.scenario) for p in problems], meanwhile)
        finally:
            task()
        record = tell_generation(ga, results, started, max_fitness,
                                 '; '.join(evaluator.notes))
        totals.add(record)
        previous = (record, problems[0])
    _Once(after_generation, previous)()
    return totals


def kernel_rate(designs: DesignBatch, seeds: np.ndarray, scenario: Scenario,
                repeats: int = 3) -> float:
    """
    Return the kernel's robot-steps per second on one core, in this process.

    It scores the batch (designs, seeds of shape (N, trials), scenario) `repeats`
    times and keeps the best: the single-core figure a stack's efficiency is
    measured against, on the stack's own kind of work.
    """
    from servobot_sim.model.evaluation import evaluate_designs
    best = 0.0
    for _ in range(repeats):
        result = evaluate_designs(designs, seeds, scenario)
        best = max(best, result.robot_steps / max(result.compute_time_s, 1e-9))
    return best
