"""GA operators on whole populations, the ask/tell loop, seeds and checkpoints."""

import numpy as np
import pytest
from servobot_sim.model.config import ConfigError
from servobot_sim.model.splitmix import mix64_int

from servobot_ga.evolution import GASettings, GeneticAlgorithm, trial_seeds
from servobot_ga.genome import GenomeLayout
from servobot_ga.operators import bit_flip_mutation, roulette_select, segment_crossover


def test_roulette_is_proportional_to_fitness():
    rng = np.random.default_rng(1)
    picks = roulette_select(np.array([1.0, 3.0, 0.0, 6.0]), 100000, rng)
    share = np.bincount(picks, minlength=4) / 100000
    np.testing.assert_allclose(share, [0.1, 0.3, 0.0, 0.6], atol=0.01)


def test_roulette_with_all_zero_fitness_is_uniform():
    rng = np.random.default_rng(2)
    picks = roulette_select(np.zeros(5), 50000, rng)
    np.testing.assert_allclose(np.bincount(picks, minlength=5) / 50000, 0.2, atol=0.01)


def test_roulette_shifts_negative_fitness():
    # Shifted up by the lowest fitness, [-2, -1] weighs [0, 1]: the worst is never picked.
    picks = roulette_select(np.array([-2.0, -1.0]), 30000, np.random.default_rng(3))
    assert np.all(picks == 1)
    picks = roulette_select(np.array([-3.0, -1.0, 1.0]), 60000, np.random.default_rng(4))
    np.testing.assert_allclose(np.bincount(picks, minlength=3) / 60000, [0, 1 / 3, 2 / 3],
                               atol=0.01)


def test_crossover_cuts_once_inside_every_set():
    rng = np.random.default_rng(5)
    segments = GenomeLayout().segments()
    a = np.zeros((50, 212), dtype=np.uint8)
    b = np.ones((50, 212), dtype=np.uint8)
    child_a, child_b = segment_crossover(a, b, segments, 1.0, rng)
    np.testing.assert_array_equal(child_a + child_b, 1)  # complementary children
    for start, stop in segments:
        part = child_a[:, start:stop]
        # a's bits (0) first, then b's bits (1): one cut, strictly inside the set.
        assert np.all(np.diff(part.astype(int), axis=1) >= 0)
        assert np.all(part[:, 0] == 0) and np.all(part[:, -1] == 1)


def test_crossover_rate_zero_copies_the_parents():
    rng = np.random.default_rng(6)
    a = rng.integers(0, 2, (10, 212), dtype=np.uint8)
    b = rng.integers(0, 2, (10, 212), dtype=np.uint8)
    child_a, child_b = segment_crossover(a, b, GenomeLayout().segments(), 0.0, rng)
    np.testing.assert_array_equal(child_a, a)
    np.testing.assert_array_equal(child_b, b)


def test_mutation_rates_per_bit():
    rng = np.random.default_rng(7)
    layout = GenomeLayout()
    rates = np.where(layout.rule_mask(), 0.01, 0.06)
    genomes = np.zeros((20000, 212), dtype=np.uint8)
    flipped = bit_flip_mutation(genomes, rates, rng)
    assert flipped[:, layout.gait_slice].mean() == pytest.approx(0.01, abs=0.001)
    assert flipped[:, :160].mean() == pytest.approx(0.06, abs=0.002)


def run_generations(ga, generations, fitness_of):
    records = []
    for _ in range(generations):
        fitness, successes = fitness_of(ga.ask())
        records.append(ga.tell(fitness, successes, max_fitness=212.0))
    return records


def ones_fitness(genomes):
    return genomes.sum(axis=1).astype(float), (genomes.sum(axis=1) > 150).astype(int)


def test_elitism_keeps_the_best_unchanged():
    ga = GeneticAlgorithm(GASettings(population_size=20, generations=5), seed=3)
    population = ga.ask().copy()
    fitness, successes = ones_fitness(population)
    ga.tell(fitness, successes)
    np.testing.assert_array_equal(ga.ask()[0], population[np.argmax(fitness)])


def test_the_ga_climbs_onemax():
    ga = GeneticAlgorithm(GASettings(population_size=40, generations=60), seed=8)
    records = run_generations(ga, 60, ones_fitness)
    assert records[-1]['best'] > records[0]['best'] + 20
    assert all(b['best'] >= a['best'] for a, b in zip(records, records[1:]))  # elitism
    assert ga.done


def flip_rates_of_children(successes, **rates):
    """
    Breed one generation without crossover or elitism; return each bit's flip rate.

    Every child is compared with its own parent: the old genome nearest to it (random
    212-bit genomes differ in ~106 bits, a child from its parent in a few).
    """
    settings = GASettings(population_size=400, generations=2, crossover_rate=0.0,
                          elitism=0, **rates)
    ga = GeneticAlgorithm(settings, seed=1)
    parents = ga.ask().copy()
    ga.tell(np.ones(400), successes)
    children = ga.ask()
    distance = (children[:, None, :] != parents[None, :, :]).sum(axis=2)
    nearest = np.sort(distance, axis=1)
    assert np.all(nearest[:, 0] < 40) and np.all(nearest[:, 1] > 60)  # one parent each
    return (children != parents[np.argmin(distance, axis=1)]).mean(axis=0)


def test_mutation_rate_before_anyone_reaches_the_goal():
    # The paper's rates: 6% before success on the non-rule bits, 1% on the rule bits.
    rates = flip_rates_of_children(np.zeros(400), rule_mutation_rate=0.01,
                                   mutation_rate_after_success=0.01,
                                   mutation_rate_before_success=0.06)
    layout = GenomeLayout()
    assert rates[~layout.rule_mask()].mean() == pytest.approx(0.06, abs=0.005)
    assert rates[layout.rule_mask()].mean() == pytest.approx(0.01, abs=0.004)


@pytest.mark.parametrize('successes', [np.ones(400), np.eye(1, 400, 137)[0] * 2])
def test_mutation_rate_switches_when_anyone_reaches_the_goal(successes):
    # One individual with a success (here number 137, two trials) switches the rate.
    rates = flip_rates_of_children(successes, rule_mutation_rate=0.01,
                                   mutation_rate_after_success=0.01,
                                   mutation_rate_before_success=0.06)
    layout = GenomeLayout()
    assert rates[~layout.rule_mask()].mean() == pytest.approx(0.01, abs=0.003)
    assert rates[layout.rule_mask()].mean() == pytest.approx(0.01, abs=0.004)


def test_no_mutation_after_success_copies_the_parents():
    rates = flip_rates_of_children(np.ones(400), rule_mutation_rate=0.0,
                                   mutation_rate_after_success=0.0,
                                   mutation_rate_before_success=0.5)
    assert np.all(rates == 0)


def test_checkpoint_resume_is_identical():
    settings = GASettings(population_size=30, generations=20)
    whole = GeneticAlgorithm(settings, seed=11)
    expected = run_generations(whole, 20, ones_fitness)
    first = GeneticAlgorithm(settings, seed=11)
    run_generations(first, 8, ones_fitness)
    state = {k: np.array(v) for k, v in first.state_dict().items()}
    resumed = GeneticAlgorithm(settings, seed=11)
    resumed.load_state_dict(state)
    run_generations(resumed, 12, ones_fitness)
    assert [r['best'] for r in resumed.logbook] == [r['best'] for r in expected]
    np.testing.assert_array_equal(resumed.population, whole.population)
    with pytest.raises(ValueError, match='seed'):
        GeneticAlgorithm(settings, seed=12).load_state_dict(state)


def test_a_checkpoints_logbook_is_the_whole_logbook_each_time():
    # Each record is encoded once over the checkpoints, but the last, which the caller
    # may still fill in (tell_generation adds its 'message' after tell).
    import json
    from servobot_ga.evolution import logbook_text
    ga = GeneticAlgorithm(GASettings(population_size=10, generations=9), seed=3)
    for _ in range(3):
        run_generations(ga, 2, ones_fitness)
        ga.logbook[-1]['message'] = f'after generation {ga.generation}'
        assert logbook_text(ga.state_dict()['logbook']) == json.dumps(ga.logbook)
        ga.logbook[-1]['message'] += ', checkpointed'  # the last record, after a checkpoint
        assert logbook_text(ga.state_dict()['logbook']) == json.dumps(ga.logbook)
    # A checkpoint of before 2026-12-24 holds the logbook as a numpy string: it resumes.
    state = dict(ga.state_dict(), logbook=np.array(json.dumps(ga.logbook)))
    resumed = GeneticAlgorithm(GASettings(population_size=10, generations=9), seed=3)
    resumed.load_state_dict(state)
    assert resumed.logbook == ga.logbook
    assert logbook_text(resumed.state_dict()['logbook']) == json.dumps(ga.logbook)


def test_trial_seeds_are_a_function_of_run_generation_individual_trial():
    seeds = trial_seeds(1, 0, np.arange(256), 3)
    assert seeds.shape == (256, 3) and len(np.unique(seeds)) == 768
    np.testing.assert_array_equal(trial_seeds(1, 0, np.array([5, 2]), 3), seeds[[5, 2]])
    assert not np.array_equal(trial_seeds(1, 1, np.arange(256), 3), seeds)
    assert not np.array_equal(trial_seeds(2, 0, np.arange(256), 3), seeds)


@pytest.mark.parametrize('field, value', [('population_size', 1), ('crossover_rate', 1.5),
                                          ('rule_mutation_rate', -0.1), ('elitism', 10)])
def test_bad_settings_name_the_field(field, value):
    settings = dict(population_size=10)
    settings[field] = value
    with pytest.raises(ConfigError) as error:
        GASettings(**settings).validate()
    assert error.value.field == field and error.value.value == value


def test_trial_seeds_are_splitmix64_hashes_of_their_inputs():
    # splitmix64 on Python integers (mix64_int, itself checked against the published
    # algorithm written out in servobot_sim's test_splitmix.py): seeds stay the same
    # across versions.
    mix = mix64_int
    for run_seed, generation, individual, trial in ((1, 0, 0, 0), (7, 3, 255, 2),
                                                    (2**63 - 1, 511, 17, 1)):
        expected = mix(mix(mix(mix(run_seed) ^ generation) ^ individual) ^ trial)
        got = trial_seeds(run_seed, generation, np.array([individual]), trial + 1)[0, trial]
        assert int(got) == expected
    assert int(trial_seeds(-1, 0, np.array([0]), 1)[0, 0]) == mix(mix(mix(mix(2**64 - 1))))


def test_generation_rng_depends_on_run_seed_and_generation_only():
    from servobot_ga.evolution import generation_rng
    draws = {(s, g): generation_rng(s, g).random(4).tolist() for s in (1, 2) for g in (0, 1)}
    assert draws[1, 0] == generation_rng(1, 0).random(4).tolist()
    assert len({tuple(d) for d in draws.values()}) == 4
    assert generation_rng(-1, 0).random() == generation_rng(2**64 - 1, 0).random()


def test_checkpoint_keeps_the_last_evaluated_generation_and_refuses_other_settings():
    settings = GASettings(population_size=10, generations=5)
    fresh = GeneticAlgorithm(settings, seed=2)
    resumed = GeneticAlgorithm(settings, seed=2)
    resumed.load_state_dict(fresh.state_dict())  # before any generation: none evaluated yet
    assert resumed.evaluated_population is None and resumed.evaluated_fitness is None
    run_generations(fresh, 2, ones_fitness)
    resumed.load_state_dict({k: np.array(v) for k, v in fresh.state_dict().items()})
    np.testing.assert_array_equal(resumed.evaluated_population, fresh.evaluated_population)
    np.testing.assert_array_equal(resumed.evaluated_fitness, fresh.evaluated_fitness)
    assert resumed.evaluated_population.dtype == np.uint8 and resumed.population.dtype == np.uint8
    np.testing.assert_array_equal(resumed.population, fresh.population)
    assert resumed.generation == 2
    longer = GeneticAlgorithm(GASettings(population_size=10, generations=50), seed=2)
    longer.load_state_dict(fresh.state_dict())  # more generations: allowed
    for field, value in (('elitism', 2), ('crossover_rate', 0.5), ('rule_mutation_rate', 0.2)):
        other = GeneticAlgorithm(GASettings(population_size=10, **{field: value}), seed=2)
        with pytest.raises(ValueError, match=field):
            other.load_state_dict(fresh.state_dict())


def test_crossover_never_cuts_a_one_bit_set_and_cuts_a_two_bit_set_in_its_middle():
    a = np.zeros((200, 7), dtype=np.uint8)
    b = np.ones((200, 7), dtype=np.uint8)
    child_a, _ = segment_crossover(a, b, [(0, 1), (1, 3), (3, 7)], 1.0,
                                   np.random.default_rng(9))
    assert np.all(child_a[:, 0] == 0)                             # one bit: a's
    assert np.all(child_a[:, 1] == 0) and np.all(child_a[:, 2] == 1)  # the only cut


def test_breeding_drawn_ahead_gives_the_same_generations_and_checkpoints():
    # prepare_breeding draws before the fitness is known (while workers compute); the
    # generations must be those of drawing in tell, also when selection falls back to
    # uniform (all fitness equal) and when a checkpoint is taken between the two.
    settings = GASettings(population_size=30, generations=100, elitism=2)
    plain, ahead = GeneticAlgorithm(settings, seed=5), GeneticAlgorithm(settings, seed=5)
    rng = np.random.default_rng(8)
    for generation in range(12):
        fitness = np.zeros(30) if generation in (3, 4) else rng.random(30) * 10 - 2
        successes = rng.integers(0, 2, 30) * (generation > 6)
        ahead.prepare_breeding()
        if generation == 8:  # resume from a checkpoint taken after the draw ahead
            resumed = GeneticAlgorithm(settings, seed=5)
            resumed.load_state_dict(ahead.state_dict())
            ahead = resumed
        plain.tell(fitness, successes)
        ahead.tell(fitness, successes)
        np.testing.assert_array_equal(ahead.population, plain.population)
    assert plain.rng.bit_generator.state == ahead.rng.bit_generator.state


def test_roulette_pick_is_numpys_weighted_choice_given_the_same_uniforms():
    from servobot_ga.operators import roulette_pick
    fitness = np.random.default_rng(3).random(40) * 5 - 1
    weights = fitness - fitness.min()
    expected = np.random.default_rng(4).choice(40, size=500, p=weights / weights.sum())
    picked = roulette_pick(fitness, np.random.default_rng(4).random(500))
    np.testing.assert_array_equal(picked, expected)


def test_a_generations_arena_and_seeds_made_ahead_equal_those_made_in_time():
    import pathlib
    from servobot_sim.model.evaluation import load_scenario
    from servobot_ga.generation import generation_problems, upcoming_fixed_parts
    params = pathlib.Path(__file__).resolve().parents[3] / 'params'
    scenarios = [load_scenario(params / 'environments' / name, params / 'gaits.yaml',
                               params / 'sensor_base.yaml')
                 for name in ('central_mountain.yaml', 'random_three.yaml')]
    ga = GeneticAlgorithm(GASettings(population_size=12, generations=5), seed=4)
    ga.tell(np.arange(12.0), np.zeros(12))
    ahead = upcoming_fixed_parts(ga, scenarios, 9)  # made during generation 1, for 2
    stale = generation_problems(ga, scenarios, 9, ahead)  # of another generation: not used
    assert [p.seeds.tolist() for p in stale] == \
        [p.seeds.tolist() for p in generation_problems(ga, scenarios, 9)]
    ga.tell(np.arange(12.0), np.zeros(12))
    made_ahead = generation_problems(ga, scenarios, 9, ahead)
    in_time = generation_problems(ga, scenarios, 9)
    for a, b in zip(made_ahead, in_time):
        np.testing.assert_array_equal(a.seeds, b.seeds)
        np.testing.assert_array_equal(a.scenario.arena.obstacles, b.scenario.arena.obstacles)
        assert a.scenario.arena.name == b.scenario.arena.name
    assert not np.array_equal(made_ahead[0].seeds, made_ahead[1].seeds)  # per environment


def _cuts_drawn_segment_by_segment(pairs, segments, rng):
    """Draw crossover's numbers the plain way: one rng.integers per segment."""
    crossing = rng.random(pairs)
    cuts = np.empty((pairs, len(segments)), dtype=np.int64)
    for index, (start, stop) in enumerate(segments):
        cuts[:, index] = rng.integers(start + 1, stop, size=pairs) if stop - start > 1 \
            else stop
    return crossing, cuts


@pytest.mark.parametrize('pending', [None, 12345, 0])
@pytest.mark.parametrize('pairs', [128, 7, 1, 0])
def test_crossover_draws_are_those_of_one_draw_per_segment(pending, pairs):
    # crossover_draws makes all cuts in one draw; the numbers and the generator's state
    # after them must be those of the plain per-segment draws, also with a 32-bit half
    # pending in the generator and when that half is one Lemire's method rejects
    # (0 for the 11 cut points of the first set): then it draws segment by segment.
    from servobot_ga.operators import crossover_draws
    segments = GenomeLayout(pair_rules=2).segments() + [(300, 301), (301, 303)]
    plain, fast = np.random.default_rng(11), np.random.default_rng(11)
    if pending is not None:
        state = plain.bit_generator.state
        state['has_uint32'], state['uinteger'] = 1, pending
        plain.bit_generator.state = fast.bit_generator.state = state
    for _ in range(3):
        expected = _cuts_drawn_segment_by_segment(pairs, segments, plain)
        drawn = crossover_draws(pairs, segments, fast)
        for got, want in zip(drawn, expected):
            assert got.dtype == want.dtype and got.flags.c_contiguous
            np.testing.assert_array_equal(got, want)
        assert fast.bit_generator.state == plain.bit_generator.state


def test_crossover_of_any_byte_values_takes_each_parents_bytes_whole():
    # The uint8 children are made by swapping the bits that differ; for bytes beyond 0/1
    # and for other dtypes they must still be np.where's choice between the parents.
    from servobot_ga.operators import crossover_apply, crossover_draws
    rng = np.random.default_rng(12)
    segments = [(0, 12), (12, 13), (13, 15), (15, 40), (45, 60)]
    crossing, cuts = crossover_draws(40, segments, rng)
    crossing = crossing < 0.6
    for dtype, top in ((np.uint8, 256), (np.int64, 7)):
        a, b = (rng.integers(0, top, (40, 62)).astype(dtype) for _ in range(2))
        take_b = np.zeros((40, 62), dtype=bool)
        for index, (start, stop) in enumerate(segments):
            take_b[:, start:stop] = (np.arange(start, stop) >= cuts[:, index:index + 1]) \
                & crossing[:, None]
        child_a, child_b = crossover_apply(a, b, segments, crossing, cuts)
        assert child_a.dtype == dtype
        np.testing.assert_array_equal(child_a, np.where(take_b, b, a))
        np.testing.assert_array_equal(child_b, np.where(take_b, a, b))
