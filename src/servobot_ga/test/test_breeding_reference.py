"""
A paper-sized GA run's every generation, pinned by hashes.

The breeding, decode and seed code was made faster on the promise that every
number stays the same; these digests were recorded from that code BEFORE the
change (commit d4f3d78), so any change to a population, a logbook record, a
decoded design, a trial seed or a checkpoint shows here.
"""

import dataclasses
import hashlib
import json

import numpy as np

from servobot_ga.evolution import (GASettings, generation_rng, GeneticAlgorithm,
                                   logbook_text, trial_seeds)
from servobot_ga.genome import decode, GenomeLayout

# Recorded from commit d4f3d78 (before the breeding was made faster).
EXPECTED_PLAIN = '3f69e586893b53249d6f4142265d139d65e3f1c8bfe4e96a180a0a381af46946'
EXPECTED_PAIR_RULES = '3284ed507fa6c85dd822dd2266c1c1064480e20fe6f41684cfc3fb5bf6a49c8f'


def _fitness(genomes, generation):
    """Return a pseudo-fitness of each genome: integers only, the same on every machine."""
    weights = (np.arange(genomes.shape[1], dtype=np.int64) * 7919 + generation) % 101
    fitness = ((genomes.astype(np.int64) * weights).sum(axis=1) % 1009) / 10.0
    if generation % 17 == 5:
        fitness[:] = 0.0  # roulette falls back to uniform selection
    if generation % 23 == 7:
        fitness -= 50.0  # negative fitness is shifted up
    return fitness


def _successes(genomes, generation):
    if generation < 30:
        return np.zeros(len(genomes), dtype=np.int64)
    return (genomes[:, 0].astype(np.int64) + genomes[:, 5]) * (genomes[:, 7] == 1)


def _digest(layout, generations, resume_at=None):
    """Run the GA as run/loop.py does; hash everything it makes, generation by generation."""
    ga = GeneticAlgorithm(GASettings(population_size=256, generations=generations), 1, layout)
    digest = hashlib.sha256()
    while not ga.done:
        if ga.generation == resume_at:
            state = {key: np.array(value) for key, value in ga.state_dict().items()}
            ga = GeneticAlgorithm(GASettings(population_size=256, generations=generations),
                                  1, layout)
            ga.load_state_dict(state)
        genomes = ga.ask()
        designs = decode(genomes, layout)
        for field in dataclasses.fields(designs):
            digest.update(np.ascontiguousarray(getattr(designs, field.name)).tobytes())
        digest.update(trial_seeds(1, ga.generation, np.arange(len(genomes)), 3).tobytes())
        digest.update(generation_rng(1, ga.generation).random(4).tobytes())
        if ga.generation % 3:
            ga.prepare_breeding()  # drawn ahead, as while the workers compute
        record = ga.tell(_fitness(genomes, ga.generation), _successes(genomes, ga.generation),
                         robot_steps=ga.generation, max_fitness=100.0)
        digest.update(json.dumps(record, sort_keys=True).encode())
        digest.update(ga.population.tobytes())
    state = ga.state_dict()
    # The logbook is kept as UTF-8 bytes since 2026-12-24; hashed as the numpy string it
    # was when the digests were recorded, so that its text must not have changed.
    state['logbook'] = np.array(logbook_text(state['logbook']))
    for key in sorted(state):
        digest.update(key.encode() + np.ascontiguousarray(state[key]).tobytes())
    return digest.hexdigest()


def test_a_paper_sized_run_makes_the_recorded_generations():
    assert _digest(GenomeLayout(), 60) == EXPECTED_PLAIN


def test_a_resumed_run_makes_the_recorded_generations():
    assert _digest(GenomeLayout(), 60, resume_at=30) == EXPECTED_PLAIN


def test_a_run_with_pair_rules_makes_the_recorded_generations():
    assert _digest(GenomeLayout(pair_rules=3), 20) == EXPECTED_PAIR_RULES
