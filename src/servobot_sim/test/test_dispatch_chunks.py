"""How the dispatcher cuts a generation: each worker's share, by its speed and latency."""

import types

import numpy as np

from conftest import scenario_for
from servobot_sim.bench_sim import random_designs
from servobot_sim.evaluate_designs.client import _Generation, _Worker, Dispatcher


def generation(n=256):
    scenario = scenario_for('open_arena')
    designs = random_designs(np.random.default_rng(1), n)
    return _Generation([(designs, np.zeros((n, 3), dtype=np.uint64), scenario)])


def cutter(batches_per_worker=1):
    # _cut reads only these two settings; no node or executor is needed to cut.
    dispatcher = Dispatcher.__new__(Dispatcher)
    dispatcher.batches_per_worker, dispatcher.min_chunk_designs = batches_per_worker, 8
    return dispatcher


def test_a_lone_worker_gets_the_generation_whole():
    worker = _Worker('a', None)
    job = cutter()._cut(generation(), worker, [worker])
    assert len(job.indices) == 256


def test_equal_workers_get_one_request_each_by_default():
    a, b = _Worker('a', None), _Worker('b', None)
    gen, dispatcher = generation(), cutter()
    assert [len(dispatcher._cut(gen, w, [a, b]).indices) for w in (a, b)] == [128, 128]
    assert not gen.left_to_cut()


def test_shares_follow_the_workers_speed():
    fast, slow = _Worker('fast', None), _Worker('slow', None)
    fast.design_s, slow.design_s = 1e-4, 2e-4  # slow at half speed
    fast.latency_s = slow.latency_s = 1e-3
    gen, dispatcher = generation(), cutter()
    first = dispatcher._cut(gen, fast, [fast, slow]).indices
    second = dispatcher._cut(gen, slow, [fast, slow]).indices
    assert len(first) == 171 and len(second) == 85  # 128 x 4/3 rounded up, then the rest
    assert first[0] == 0 and second[0] == 171 and second[-1] == 255 and not gen.left_to_cut()


def test_batches_per_worker_cuts_each_share_into_that_many_requests():
    fast, slow = _Worker('fast', None), _Worker('slow', None)
    fast.design_s, slow.design_s = 1e-4, 2e-4
    fast.latency_s = slow.latency_s = 0.0
    gen, dispatcher = generation(), cutter(batches_per_worker=2)
    sizes = [len(dispatcher._cut(gen, w, [fast, slow]).indices) for w in (fast, slow, fast)]
    assert sizes == [86, 43, 86]  # 64 x 4/3 and 64 x 2/3, rounded up
    assert len(dispatcher._cut(gen, slow, [fast, slow]).indices) == 256 - sum(sizes)


def test_a_chunk_is_never_below_min_chunk_designs():
    workers = [_Worker(str(k), None) for k in range(64)]
    gen, dispatcher = generation(), cutter()
    sizes = []
    while gen.left_to_cut():
        sizes.append(len(dispatcher._cut(gen, workers[len(sizes)], workers).indices))
    assert sizes == [8] * 32  # 256 / 64 = 4 is below the minimum of 8


def test_shares_make_the_answers_due_at_once_when_latencies_differ():
    near, far = _Worker('near', None), _Worker('far', None)
    near.design_s = far.design_s = 1e-4
    near.latency_s, far.latency_s = 0.5e-3, 3.7e-3  # far: 3.2 ms longer = 32 designs' time
    gen, dispatcher = generation(), cutter()
    sizes = [len(dispatcher._cut(gen, w, [near, far]).indices) for w in (near, far)]
    assert sizes == [144, 112]  # 128 + 16 and 128 - 16: both due 14.9 ms after sending


def test_a_worker_is_timed_by_its_kernel_seconds_and_the_rest_of_its_answer(monkeypatch):
    from servobot_sim.evaluate_designs import client
    worker = _Worker('w', None)
    for now, sent, compute_s in ((10.030, 10.000, 0.020), (20.016, 20.000, 0.012)):
        monkeypatch.setattr(client, 'time', types.SimpleNamespace(monotonic=lambda: now))
        Dispatcher._time_worker(worker, sent, 100, compute_s)
    # First answer: 20 ms of kernel for 100 designs, 10 ms beyond; the second (12 ms of
    # kernel, 4 ms beyond) moves each moving average by 0.3 of the difference.
    assert np.isclose(worker.design_s, 2e-4 + 0.3 * (1.2e-4 - 2e-4))
    assert np.isclose(worker.latency_s, 10e-3 + 0.3 * (4e-3 - 10e-3))
