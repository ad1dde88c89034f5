"""
Designs scored from fresh random starts, obstacles jittered anew for each.

A run ends by validating its last generation (validate_population): of its
best designs, the one that reaches the target most often. The `assess`
command (lab/assess.py) and the experiment's report (lab/report/analysis.py)
use the same fresh starts.
"""

from __future__ import annotations

from collections.abc import Iterator
import dataclasses
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from servobot_sim.model.design import DesignBatch
from servobot_sim.model.evaluation import evaluate_designs, Scenario

if TYPE_CHECKING:
    from servobot_ga.genome import GenomeLayout


@dataclasses.dataclass
class Assessment:
    """Outcome of one design over many fresh starts."""

    reached: int
    starts: int
    mean_steps: float
    fitness_pct: float
    frozen: int = 0

    @property
    def failed(self) -> int:
        return self.starts - self.reached


def fresh_starts(scenario: Scenario, starts: int, seed: int) -> Iterator[tuple[Scenario, int]]:
    """Yield (a one-trial scenario in a freshly jittered arena, its trial seed) per start."""
    rng = np.random.default_rng(seed)
    one_trial = dataclasses.replace(scenario, trials=1)
    for _ in range(starts):
        arena = scenario.arena.jittered(rng)
        trial_seed = int(rng.integers(0, 2**63, dtype=np.uint64))
        yield dataclasses.replace(one_trial, arena=arena), trial_seed


def assess(designs: DesignBatch, scenario: Scenario, starts: int, seed: int) -> Assessment:
    """Evaluate designs[0] from `starts` random starts, each in a freshly jittered arena."""
    reached, steps, fitness, frozen = [], [], [], 0
    for start_scenario, trial_seed in fresh_starts(scenario, starts, seed):
        result = evaluate_designs(designs, np.array([[trial_seed]], dtype=np.uint64),
                                  start_scenario)
        reached.append(bool(result.trial_success[0, 0]))
        steps.append(int(result.trial_steps[0, 0]))
        fitness.append(float(result.fitness[0]))
        frozen += int(result.trial_frozen()[0, 0])
    hits = np.array(reached)
    best = scenario.fitness.max_fitness(scenario.max_steps)
    return Assessment(int(hits.sum()), starts,
                      float(np.mean(np.array(steps)[hits])) if hits.any() else float('nan'),
                      100.0 * float(np.mean(fitness)) / best, frozen)


def validate_population(genomes: np.ndarray, layout: GenomeLayout, scenario: Scenario, top: int,
                        starts: int, seed: int,
                        fitness: ArrayLike | None = None) -> tuple[int, Assessment]:
    """
    Assess the `top` best distinct genomes over `starts` fresh starts each.

    Best means by `fitness` (the generation's fitness, highest first, ties in
    population order) when given, else the first in population order. An
    elite is picked on 3 noisy trials and may have been lucky; this picks,
    among the best of the final population, the design that reaches the target
    most often (then by mean fitness). Returns (index into genomes, Assessment).
    """
    from servobot_ga.genome import decode
    order = (np.argsort(-np.asarray(fitness), kind='stable') if fitness is not None
             else np.arange(len(genomes)))
    seen, best = set(), None
    for index in order:
        genome = genomes[index]
        key = genome.tobytes()
        if key in seen:
            continue
        seen.add(key)
        result = assess(decode(genome[None, :], layout), scenario, starts, seed)
        if best is None or (result.reached, result.fitness_pct) > (best[1].reached,
                                                                   best[1].fitness_pct):
            best = (int(index), result)
        if len(seen) >= top:
            break
    if best is None:
        raise ValueError('validate_population: no genomes')
    return best
