"""Validation picks among the best designs of the final generation, by their fitness."""

import pathlib

import numpy as np
from servobot_sim.model.evaluation import load_scenario

from servobot_ga.evolution import GASettings, GeneticAlgorithm
from servobot_ga.genome import GenomeLayout
from servobot_ga.run.validation import validate_population

PARAMS = pathlib.Path(__file__).resolve().parents[3] / 'params'


def test_validation_assesses_the_best_by_fitness_and_skips_duplicates():
    scenario = load_scenario(PARAMS / 'environments' / 'open_arena.yaml', PARAMS / 'gaits.yaml',
                             PARAMS / 'sensor_base.yaml')
    layout = GenomeLayout()
    genomes = np.random.default_rng(3).integers(0, 2, (6, layout.length), dtype=np.uint8)
    genomes[5] = genomes[4]  # a duplicate of the best one
    fitness = np.array([1.0, 2.0, 3.0, 0.5, 9.0, 9.0])
    index, _ = validate_population(genomes, layout, scenario, 2, 2, seed=1, fitness=fitness)
    assert index in (4, 2)  # the two best distinct: 4 (= 5) and 2; not 0 or 1
    index, _ = validate_population(genomes, layout, scenario, 1, 2, seed=1, fitness=fitness)
    assert index == 4


def test_the_ga_keeps_the_evaluated_generation_through_a_checkpoint():
    ga = GeneticAlgorithm(GASettings(population_size=8, generations=2), seed=5)
    told = ga.ask().copy()
    fitness = np.arange(8.0)
    ga.tell(fitness, np.zeros(8))
    np.testing.assert_array_equal(ga.evaluated_population, told)
    np.testing.assert_array_equal(ga.evaluated_fitness, fitness)
    resumed = GeneticAlgorithm(GASettings(population_size=8, generations=2), seed=5)
    resumed.load_state_dict(ga.state_dict())
    np.testing.assert_array_equal(resumed.evaluated_population, told)
    np.testing.assert_array_equal(resumed.evaluated_fitness, fitness)
