"""
How the dispatcher requeues, expires and backs up chunks, where answers land, and stops.

A stop (Ctrl-C, SIGTERM: ros_util.install_stop_request's flag) ends its waits.

No DDS: the Dispatcher's seams stand in for it. Its workers' clients return real
rclpy futures (rclpy.task.Future needs no context) answered with real
EvaluateDesigns responses; the clock is a counter the test moves; the executor
(evaluate_all only) answers the requests it finds. A worker answers each
design with the design's first seed as fitness, so an answer written to the
wrong design shows.
"""

import logging
import types

import numpy as np
import pytest
from rclpy.task import Future
from servobot_msgs.srv import EvaluateDesigns

from conftest import scenario_for
from servobot_sim.bench_sim import random_designs
from servobot_sim.evaluate_designs import client as client_module
from servobot_sim.evaluate_designs.client import (
    _Generation, _Job, _Worker, BACKUP_AFTER, BACKUP_SLACK_S, Dispatcher, NoWorkersError)
from servobot_sim.evaluate_designs.codec import from_array
from servobot_sim.ros_util import Stopped

TRIALS = 3
TIMEOUT_S = 30.0


class Clock:
    def __init__(self):
        self.now = 100.0

    def monotonic(self):
        return self.now


class Service:
    """A worker's client: records its requests, each with an unanswered future."""

    def __init__(self):
        self.pending = []  # (request, future)
        self.sent = []  # every request, answered or not

    def call_async(self, request):
        future = Future()
        self.pending.append((request, future))
        self.sent.append(request)
        return future

    def service_is_ready(self):
        return True

    def answer(self, index=0):
        """Answer a pending request: fitness = each design's first seed; return the future."""
        request, future = self.pending.pop(index)
        seeds = from_array(request.seeds, np.uint64).reshape(-1, request.trials)
        response = EvaluateDesigns.Response()
        response.success = True
        response.fitness = self.fitness(seeds).tolist()
        response.trial_success = [1] * seeds.size
        response.trial_steps = [7] * seeds.size
        response.robot_steps = 7 * seeds.size
        response.compute_time_s = 0.001 * len(seeds)
        future.set_result(response)
        return future

    def fitness(self, seeds):
        return seeds[:, 0].astype(np.float64)


class LyingService(Service):
    """A worker's client whose worker answers -1 for every design it is sent."""

    def fitness(self, seeds):
        return np.full(len(seeds), -1.0)


class BudgetService(Service):
    """A worker's client whose worker serves at most `budget` robot-steps a request."""

    def __init__(self, budget):
        super().__init__()
        self.budget = budget

    def answer(self, index=0):
        request = self.pending[index][0]
        if len(request.seeds) * request.max_steps > self.budget:  # seeds: designs x trials
            _, future = self.pending.pop(index)
            future.set_result(EvaluateDesigns.Response(
                result=EvaluateDesigns.Response.RESULT_OVER_BUDGET, success=False,
                message='over budget', max_request_robot_steps=self.budget))
            return future
        future = super().answer(index)
        future.result().max_request_robot_steps = self.budget
        return future


class Node:
    """What the Dispatcher asks of its node here: a logger, and the graph's services."""

    def __init__(self, services=()):
        self.services = dict(services)  # service name -> its servers

    def get_logger(self):
        return logging.getLogger('test_dispatch_requeue')

    def get_service_names_and_types(self):
        return [(name, [client_module.SERVICE_TYPE]) for name in self.services]

    def count_services(self, name):
        return self.services.get(name, 0)


@pytest.fixture
def clock(monkeypatch):
    clock = Clock()
    monkeypatch.setattr(client_module, 'time', types.SimpleNamespace(monotonic=clock.monotonic))
    return clock


def problem(n, first_seed=1):
    designs = random_designs(np.random.default_rng(n), n)
    seeds = (first_seed + np.arange(n * TRIALS, dtype=np.uint64)).reshape(n, TRIALS)
    return designs, seeds, scenario_for('open_arena', trials=TRIALS)


def dispatcher(*names, executor=None):
    # direct_responses off: no DDS here, the test's executor answers the requests.
    dispatcher = Dispatcher(Node(), executor, request_timeout_s=TIMEOUT_S,
                            direct_responses=False)
    for name in names:
        dispatcher.workers[name] = _Worker(name, Service())
    return dispatcher


def first_seeds(problem_):
    return problem_[1][:, 0].astype(np.float64)


def test_a_chunk_of_a_vanished_worker_is_sent_again(clock):
    d = dispatcher('a', 'b', 'c')
    gen = _Generation([problem(16)])
    a, b, c = d.workers['a'], d.workers['b'], d.workers['c']
    d._send(gen, a, _Job(0, np.arange(0, 10)))
    d._send(gen, b, _Job(0, np.arange(10, 16)))
    del d.workers['a']  # its service left the graph (what discover does)
    d._expire(gen)
    assert [job.indices.tolist() for job in gen.retry] == [list(range(10))]
    assert len(d._in_flight) == 1  # b's request still counts
    job = d._next_job(gen, c, [b, c])
    assert job.indices.tolist() == list(range(10)) and not gen.retry
    d._send(gen, c, job)
    d._collect(gen, c.client.answer())
    d._collect(gen, b.client.answer())
    assert gen.all_answered()
    assert (gen.owner[0][:10] == 'c').all() and (gen.owner[0][10:] == 'b').all()
    assert np.array_equal(gen.fitness[0], first_seeds(gen.problems[0]))


def test_an_overdue_request_expires_after_request_timeout_s_and_goes_elsewhere(clock, caplog):
    d = dispatcher('a', 'b')
    gen = _Generation([problem(12)])
    a, b = d.workers['a'], d.workers['b']
    d._send(gen, a, _Job(0, np.arange(12)))
    late = a.client.pending[0][1]
    clock.now += TIMEOUT_S - 0.01
    d._expire(gen)
    assert len(d._in_flight) == 1 and not gen.retry  # not overdue yet
    clock.now += 0.02
    with caplog.at_level(logging.WARNING, logger='test_dispatch_requeue'):
        d._expire(gen)
    assert caplog.messages == ['worker a did not answer in 30 s; its designs go back to the queue']
    assert not d._in_flight and a.in_flight == 0
    assert a.excluded_until == clock.now + TIMEOUT_S  # a rests for a timeout
    assert d.ready_workers() == [b]
    job = d._next_job(gen, b, [b])
    assert job.indices.tolist() == list(range(12))
    d._send(gen, b, job)
    d._collect(gen, b.client.answer())
    a.client.answer()  # a's late reply is ignored: its request was given up on
    d._collect(gen, late)
    assert (gen.owner[0] == 'b').all() and gen.accepted.keys() == {'b'}
    assert np.array_equal(gen.fitness[0], first_seeds(gen.problems[0]))


def test_an_overdue_chunk_gets_one_backup_copy_and_the_first_answer_counts(clock):
    d = dispatcher('a', 'b')
    gen = _Generation([problem(20)])
    a, b = d.workers['a'], d.workers['b']
    d._send(gen, a, d._cut(gen, a, [a]))  # a lone worker's share: the whole generation
    assert not gen.left_to_cut()
    due = BACKUP_AFTER * 20 * d._design_s + BACKUP_SLACK_S
    clock.now += due - 0.001
    assert d._next_job(gen, b, [a, b]) is None  # not overdue: b waits
    clock.now += 0.002
    assert d._next_job(gen, a, [a, b]) is None  # never a copy of one's own chunk
    backup = d._next_job(gen, b, [a, b])
    assert backup.indices.tolist() == list(range(20)) and backup.avoid == 'a'
    assert d._next_job(gen, b, [a, b]) is None  # one copy only
    d._send(gen, b, backup)
    d._collect(gen, b.client.answer())
    assert (gen.owner[0] == 'b').all()
    d._collect(gen, a.client.answer())  # the same answer, later: checked, nobody banned
    assert (gen.owner[0] == 'b').all() and not d.banned
    assert np.array_equal(gen.fitness[0], first_seeds(gen.problems[0]))


def test_a_failed_answer_is_requeued_and_its_worker_rests(clock):
    d = dispatcher('a', 'b')
    gen = _Generation([problem(8)])
    a = d.workers['a']
    d._send(gen, a, _Job(0, np.arange(8)))
    request, future = a.client.pending.pop()
    future.set_result(EvaluateDesigns.Response(success=False, message='out of memory'))
    d._collect(gen, future)
    assert [job.indices.tolist() for job in gen.retry] == [list(range(8))]
    assert a.excluded_until == clock.now + TIMEOUT_S and d.ready_workers() == [d.workers['b']]


class Executor:
    """Each spin answers one pending request per answering worker, in turn; time passes."""

    def __init__(self, clock, dispatcher, silent=()):
        self.clock, self.dispatcher, self.silent = clock, dispatcher, set(silent)

    def spin_once(self, timeout_sec):
        self.clock.now += timeout_sec
        for name, worker in sorted(self.dispatcher.workers.items()):
            if name not in self.silent and worker.client.pending:
                worker.client.answer(len(worker.client.pending) - 1)  # newest first


def test_every_design_of_every_problem_gets_its_own_answer_with_a_silent_worker(clock):
    d = dispatcher('a', 'b', 'c')
    d.discover = lambda force=False: None  # the workers above are the graph
    d.executor = Executor(clock, d, silent={'b'})  # b takes requests and never answers
    problems = [problem(40, first_seed=1), problem(25, first_seed=10_000)]
    results = d.evaluate_all(problems)
    for (fitness, success, steps), p in zip(results, problems):
        assert np.array_equal(fitness, first_seeds(p))  # right answer, right design
        assert success.shape == (len(p[0]), TRIALS) and success.all()
        assert steps == 7 * TRIALS * len(p[0])  # each design's answer counted once
    assert d.helpers == {'a', 'c'}


class StopAfter:
    """A stop flag that turns on at the given spin of the executor (counted by spun())."""

    def __init__(self, spins):
        self.spins, self.spun_after_stop, self.on = spins, 0, False

    def spun(self):
        self.spun_after_stop += self.on
        self.spins -= 1
        self.on = self.on or self.spins <= 0

    def __call__(self):
        return self.on


class CountingExecutor(Executor):
    def __init__(self, clock, dispatcher, stop, silent=()):
        super().__init__(clock, dispatcher, silent)
        self.stop = stop

    def spin_once(self, timeout_sec):
        assert timeout_sec <= 0.1  # each wait short enough for a stop to be seen soon
        self.stop.spun()
        assert self.stop.spun_after_stop < 10, 'still waiting after the stop'  # not forever
        super().spin_once(timeout_sec)


def test_a_stop_mid_generation_ends_evaluate_all_before_its_next_wait(clock):
    d = dispatcher('a', 'b')
    d.discover = lambda force=False: None  # the workers above are the graph
    d.stopped = stop = StopAfter(spins=3)
    d.executor = CountingExecutor(clock, d, stop, silent={'a', 'b'})  # no answer ever comes
    with pytest.raises(Stopped):
        d.evaluate_all([problem(40)])
    assert stop.spun_after_stop == 0 and d.requests == 2  # one request each, nothing after


def test_a_stop_before_a_generation_sends_nothing_and_runs_no_background_work(clock):
    d = dispatcher('a')
    d.discover = lambda force=False: None  # the worker above is the graph
    d.stopped = lambda: True
    ran = []
    with pytest.raises(Stopped):
        d.evaluate_all([problem(8)], background=lambda: ran.append(1))
    assert d.requests == 0 and not ran  # evolve runs the previous generation's work itself


def test_a_stop_ends_the_wait_for_workers(clock):
    d = dispatcher()
    d.discover = lambda force=False: None  # no worker ever comes
    d.stopped = stop = StopAfter(spins=5)
    d.executor = CountingExecutor(clock, d, stop)
    with pytest.raises(Stopped):
        d.wait_for_workers(1, timeout_s=3600.0)
    assert stop.spun_after_stop == 0


def honest_referee(designs, seeds, scenario):
    """Score as the Service above answers (fitness = first seed): the honest kernel."""
    return seeds[:, 0].astype(np.float64), np.ones(seeds.shape, dtype=bool), 0


def checking_dispatcher(*names):
    d = Dispatcher(Node(), None, request_timeout_s=TIMEOUT_S, verify_fraction=1.0,
                   direct_responses=False, referee=honest_referee)
    for name in names:
        d.workers[name] = _Worker(name, Service())
    return d


def test_a_check_is_planned_when_its_chunk_is_cut_and_goes_out_in_the_same_round(clock):
    d = checking_dispatcher('a', 'b')
    gen = _Generation([problem(16)])
    a, b = d.workers['a'], d.workers['b']
    share_a = d._next_job(gen, a, [a, b])
    assert [(j.indices.tolist(), j.avoid) for j in gen.verify] == [(share_a.indices.tolist(), 'a')]
    share_b = d._next_job(gen, b, [a, b])  # b's own share comes before a's check
    assert not share_b.verify and share_b.indices.tolist() == list(range(8, 16))
    check_of_a = d._next_job(gen, b, [a, b])  # ...and then, before any answer, the check
    assert check_of_a.verify and check_of_a.indices.tolist() == share_a.indices.tolist()
    check_of_b = d._next_job(gen, a, [a, b])
    assert check_of_b.verify and check_of_b.avoid == 'b' and not gen.verify


def test_a_check_answered_before_the_answer_it_checks_still_catches_a_liar(clock):
    d = checking_dispatcher('a', 'b')
    gen = _Generation([problem(16)])
    a, b = d.workers['a'], d.workers['b']
    d._send(gen, a, d._next_job(gen, a, [a, b]))  # a's share, all of it checked by b
    d._send(gen, b, d._next_job(gen, b, [a, b]))
    d._send(gen, b, d._next_job(gen, b, [a, b]))  # the check of a's share
    d._collect(gen, b.client.answer(1))  # b answers the check first: nothing to compare yet
    assert len(gen.early_checks) == 1 and not d.banned
    request, future = a.client.pending.pop(0)
    lie = EvaluateDesigns.Response(success=True, fitness=[-1.0] * 8, trial_success=[1] * 24,
                                   robot_steps=1, compute_time_s=0.001)
    future.set_result(lie)
    d._collect(gen, future)  # a's answer lands: the early check settles it, a is caught
    assert d.banned == {'a'} and not gen.early_checks
    assert [job.indices.tolist() for job in gen.retry] == [list(range(8))]  # a's redone


def test_a_generation_uses_the_scenario_part_made_ahead_for_that_very_scenario():
    p = problem(4)
    made_ahead = {'arena': 'made ahead'}
    prepared = {id(p[2]): (p[2], made_ahead)}
    assert _Generation([p], prepared).messages == [made_ahead]
    other = problem(4)  # an equal scenario, but not the one prepared for
    assert _Generation([other], {id(p[2]): (p[2], made_ahead)}).messages[0] is not made_ahead
    assert _Generation([p]).messages[0]['arena'].name == p[2].arena.name


def test_checks_ride_in_the_other_workers_share_request(clock):
    d = checking_dispatcher('a', 'b')
    d.discover = lambda force=False: None
    d.executor = Executor(clock, d)
    p = problem(16)
    fitness, success, steps = d.evaluate_all([p])[0]
    assert d.requests == 2  # one request per worker: its share and a check of the other's
    sizes = sorted(len(d.workers[n].client.sent[0].seeds) // TRIALS for n in 'ab')
    assert sizes == [16, 16]  # 8 of its own, then the 8 of the other worker, all checked
    assert np.array_equal(fitness, first_seeds(p)) and not d.banned
    assert steps == 7 * TRIALS * 16  # the checks' re-evaluations are not counted


def test_a_check_riding_in_a_share_request_catches_a_liar(clock):
    d = checking_dispatcher('a', 'b')
    d.workers['a'].client = LyingService()
    d.discover = lambda force=False: None
    d.executor = Executor(clock, d)
    p = problem(16)
    fitness, _, _ = d.evaluate_all([p])[0]
    assert d.banned == {'a'}
    assert np.array_equal(fitness, first_seeds(p))  # a's share redone by b
    assert d.requests >= 3  # the redo is a request of its own


def test_the_checks_riding_in_a_failed_request_go_back_to_the_queue(clock):
    d = checking_dispatcher('a', 'b')
    gen = _Generation([problem(16)])
    a, b = d.workers['a'], d.workers['b']
    d._send_round(gen, [a, b], [a, b])
    assert not gen.verify and [len(j.riders) for j in gen.retry] == []
    request, future = b.client.pending.pop()  # b carries the check of a's share
    future.set_result(EvaluateDesigns.Response(success=False, message='out of memory'))
    d._collect(gen, future)
    assert [job.indices.tolist() for job in gen.retry] == [list(range(8, 16))]
    assert [(job.indices.tolist(), job.avoid) for job in gen.verify] == [(list(range(8)), 'a')]


def test_a_timeout_of_a_chunk_scored_by_its_backup_says_nothing_is_resent(clock, caplog):
    # The timeout of a request whose designs a backup copy has scored sends nothing
    # again; it said 'resending its designs' (found by a new-user pass, after a SIGKILL).
    d = dispatcher('a', 'b')
    gen = _Generation([problem(20)])
    a, b = d.workers['a'], d.workers['b']
    d._send(gen, a, d._cut(gen, a, [a]))
    clock.now += BACKUP_AFTER * 20 * d._design_s + BACKUP_SLACK_S + 0.001
    d._send(gen, b, d._next_job(gen, b, [a, b]))
    d._collect(gen, b.client.answer())
    assert gen.all_answered()
    clock.now += TIMEOUT_S
    with caplog.at_level(logging.WARNING, logger='test_dispatch_requeue'):
        d._expire(gen)
    assert caplog.messages == [
        'worker a did not answer in 30 s; its designs were scored by another worker']
    assert not gen.retry and not d._in_flight


def budget_dispatcher(clock, budgets):
    """Return a Dispatcher over workers with these budgets (robot-steps; None: the default)."""
    d = dispatcher()
    for name, budget in budgets.items():
        d.workers[name] = _Worker(name, Service() if budget is None else BudgetService(budget))
    d.discover = lambda force=False: None  # the workers above are the graph
    d.executor = Executor(clock, d)
    return d


def test_a_lone_worker_over_its_budget_gets_requests_cut_to_fit(clock, caplog):
    # A design is 3 trials x 300 steps = 900 robot-steps: 9000 are 10 designs. A lone
    # worker was sent the same refused request every request_timeout_s, and the run
    # never went on (found by a new-user pass).
    d = budget_dispatcher(clock, {'a': 9000})
    started = clock.now
    with caplog.at_level(logging.WARNING, logger='test_dispatch_requeue'):
        (fitness, _, _), = d.evaluate_all([problem(40)])
    assert np.array_equal(fitness, first_seeds(problem(40)))
    sizes = [len(request.seeds) // TRIALS for request in d.workers['a'].client.sent]
    assert sizes[0] == 40 and max(sizes[1:]) == 10 and sum(sizes[1:]) == 40, sizes
    assert caplog.messages == ['worker a serves at most 9000 robot-steps a request (its '
                               'max_request_robot_steps): its requests are cut to 10 designs']
    assert clock.now - started < 1.0  # it did not rest for request_timeout_s
    d.evaluate_all([problem(40)])  # its budget known from its answers: nothing refused
    assert all(len(request.seeds) // TRIALS <= 10 for request in
               d.workers['a'].client.sent[len(sizes):])


def test_a_worker_whose_budget_is_below_one_design_gets_no_more_requests(clock, caplog):
    d = budget_dispatcher(clock, {'a': 500, 'b': None})
    with caplog.at_level(logging.ERROR, logger='test_dispatch_requeue'):
        (fitness, _, _), = d.evaluate_all([problem(30)])
        d.evaluate_all([problem(30)])
    assert np.array_equal(fitness, first_seeds(problem(30)))
    assert len(d.workers['a'].client.sent) == 1  # its first share, refused; then none
    assert caplog.messages == [
        'worker a cannot score a design of this run (its max_request_robot_steps 500 is '
        'below one design: 3 trials x 300 max_steps = 900 robot-steps; raise it there); it '
        'gets no more requests']


def test_the_no_worker_error_names_the_workers_it_saw_and_could_not_use(clock):
    d = budget_dispatcher(clock, {'a': 500})
    # Another coordinator's own local workers (run_<pid>) are not offered: they are its.
    d.node = Node({'/a/evaluate_designs': 1, '/lab_b/w/evaluate_designs': 2,
                   '/lab_b/gone/evaluate_designs': 0, '/run_4242/w/evaluate_designs': 1})
    d.no_worker_timeout_s = 5.0
    with pytest.raises(NoWorkersError) as error:
        d.evaluate_all([problem(8)])
    assert str(error.value).startswith(
        "no EvaluateDesigns worker for 5 s in worker_group ''; present but unable: a (its "
        'max_request_robot_steps 500 is below one design: 3 trials x 300 max_steps = 900 '
        "robot-steps; raise it there); workers of other groups are on this domain: "
        "'lab_b' (1) (set worker_group to use them); start workers"), str(error.value)
