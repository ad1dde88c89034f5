"""bench_lockstep's parts of a generation, and its forked processes' answers."""

import numpy as np
import pytest

from conftest import scenario_for

from servobot_sim.bench_lockstep import Lockstep, part_of, score
from servobot_sim.bench_sim import random_batch


@pytest.mark.parametrize('designs, parts', [(256, 2), (7, 3), (2, 2), (5, 1)])
def test_the_parts_are_numpys_array_split_in_order(designs, parts):
    batch = random_batch(np.random.default_rng(3), scenario_for('open_arena'), designs)
    cuts = [part_of(batch, part, parts) for part in range(parts)]
    expected = np.array_split(np.arange(designs), parts)
    assert [len(cut[0]) for cut in cuts] == [len(indices) for indices in expected]
    assert np.array_equal(np.concatenate([cut[0].heading_deg for cut in cuts]),
                          batch[0].heading_deg)
    assert np.array_equal(np.concatenate([cut[1] for cut in cuts]), batch[1])


def test_the_lockstep_scores_what_one_process_scores():
    rng = np.random.default_rng(4)
    scenario = scenario_for('central_mountain', max_steps=40)
    batches = [random_batch(rng, scenario, 9) for _ in range(3)]
    with Lockstep(batches, 2) as lockstep:
        for generation, batch in enumerate(batches):
            fitness, steps, _ = score(batch)
            parts_fitness, parts_steps, _ = lockstep.score(generation)
            assert np.array_equal(parts_fitness, fitness)
            assert parts_steps == steps
