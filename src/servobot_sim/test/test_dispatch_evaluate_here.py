"""
The Dispatcher's evaluate_here: the coordinator's process scores a share of each generation.

As in test_dispatch_requeue: no DDS, the workers' clients are the Services there,
answered by a test executor, and the clock is a counter. This process's share is
the real kernel, in the Dispatcher's own thread, so its designs get the kernel's
fitness and the fake workers' designs their first seed.
"""

import collections

import numpy as np
import pytest
import rclpy
from rclpy.context import Context

from servobot_sim.evaluate_designs.client import _Worker, Dispatcher, HERE
from servobot_sim.model.evaluation import evaluate_designs
import test_dispatch_requeue as requeue
from test_dispatch_requeue import Executor, first_seeds, problem, Service


class Node(requeue.Node):
    """What the Dispatcher asks of its node here: a logger, and a context for its wake-up."""

    def __init__(self, context):
        self.context = context


# test_dispatch_requeue's clock (a fixture imported under its own name would be shadowed
# by each test's argument of that name).
clock = pytest.fixture(requeue.clock.__wrapped__, name='clock')


@pytest.fixture
def context():
    context = Context()
    rclpy.init(context=context)
    yield context
    rclpy.shutdown(context=context)


def dispatcher(context, clock, *names, **options):
    # direct_responses off: no DDS here, the test's executor answers the requests.
    d = Dispatcher(Node(context), None, direct_responses=False, evaluate_here=True, **options)
    d.executor = Executor(clock, d)
    d.discover = lambda force=False: None  # the workers below are the graph
    for name in names:
        d.workers[name] = _Worker(name, Service())
    return d


def kernel_fitness(problem_, indices):
    designs, seeds, scenario = problem_
    return evaluate_designs(designs[indices], seeds[indices], scenario).fitness


def test_the_coordinator_scores_a_share_beside_a_worker_with_its_own_kernel(context, clock):
    d = dispatcher(context, clock, 'a')
    problem_ = problem(64)
    try:
        # Equal shares in the first generation; later ones follow the answers' timing
        # (here the test's clock against the kernel's real seconds: any split).
        for generation in range(3):
            fitness, success, steps = d.evaluate_all([problem_])[0]
            share = collections.Counter(d.shares[-1])
            assert share[HERE] + share['a'] == 64
            if generation == 0:
                assert share[HERE] == share['a'] == 32
            # The workers on the graph come before HERE in a round: theirs are the first.
            theirs = np.arange(share['a'])
            ours = np.arange(share['a'], 64)
            assert np.array_equal(fitness[theirs], first_seeds(problem_)[theirs])
            assert np.array_equal(fitness[ours], kernel_fitness(problem_, ours))
        assert d.helpers == {HERE, 'a'}
        assert d.present() == {HERE, 'a'}
    finally:
        d.close()


def test_with_no_worker_the_coordinator_scores_the_whole_generation(context, clock):
    d = dispatcher(context, clock, no_worker_timeout_s=0.1)
    problem_ = problem(24)
    try:
        fitness, success, steps = d.evaluate_all([problem_])[0]
        designs, seeds, scenario = problem_
        alone = evaluate_designs(designs, seeds, scenario)
        assert np.array_equal(fitness, alone.fitness)
        assert np.array_equal(success, alone.trial_success)
        assert steps == alone.robot_steps
        assert d.shares[-1] == {HERE: 24}
        assert d.remote_workers() == [] and d.wait_for_workers(1, 0.0) == 0
    finally:
        d.close()


def test_a_worker_is_checked_against_the_coordinators_share(context, clock):
    # verify_fraction 1: every design of each answer is scored on the other side too; the
    # fake worker's fitness (its first seed) is not the kernel's, so it is caught.
    d = dispatcher(context, clock, 'a', verify_fraction=1.0)
    problem_ = problem(32)
    try:
        fitness, _, _ = d.evaluate_all([problem_])[0]
        assert 'a' in d.banned and HERE not in d.banned
        assert np.array_equal(fitness, kernel_fitness(problem_, np.arange(32)))
    finally:
        d.close()
