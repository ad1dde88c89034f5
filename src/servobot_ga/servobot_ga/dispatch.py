"""
Spreading a generation over the EvaluateDesigns workers on the ROS domain.

The generation loop calls `Dispatcher.evaluate` outside any callback; it
issues call_async to the workers and spins the node's executor until every
chunk has an answer. A chunk whose worker vanished, timed out or answered
with an error goes back to the queue for another worker; a late or duplicate
reply is ignored. Workers are found by service type, so they may join or
leave at any time.
"""

import collections
import time

import numpy as np
from servobot_msgs.srv import EvaluateDesigns
from servobot_sim.conversions import from_array, make_request, scenario_messages

SERVICE_TYPE = 'servobot_msgs/srv/EvaluateDesigns'


class NoWorkersError(RuntimeError):
    """No worker was available for longer than the configured time."""


class _Worker:
    def __init__(self, name, client):
        self.name = name
        self.client = client
        self.in_flight = 0
        self.excluded_until = 0.0
        self.answered = 0


class Dispatcher:
    """Keep every worker busy with chunks of a generation; collect their answers."""

    def __init__(self, node, executor, request_timeout_s=30.0, no_worker_timeout_s=60.0,
                 batches_per_worker=2, max_in_flight=2, discovery_period_s=0.5):
        self.node = node
        self.executor = executor
        self.request_timeout_s = request_timeout_s
        self.no_worker_timeout_s = no_worker_timeout_s
        self.batches_per_worker = batches_per_worker
        self.max_in_flight = max_in_flight
        self.discovery_period_s = discovery_period_s
        self.workers = {}
        self._last_discovery = -1e9
        self._completed = collections.deque()

    def discover(self, force=False):
        now = time.monotonic()
        if not force and now - self._last_discovery < self.discovery_period_s:
            return
        self._last_discovery = now
        names = {name for name, types in self.node.get_service_names_and_types()
                 if SERVICE_TYPE in types}
        for name in names - self.workers.keys():
            self.workers[name] = _Worker(name, self.node.create_client(EvaluateDesigns, name))
            self.node.get_logger().info(f'worker joined: {name}')
        for name in list(self.workers.keys() - names):
            worker = self.workers.pop(name)
            self.node.destroy_client(worker.client)
            self.node.get_logger().warning(f'worker left: {name}')

    def wait_for_workers(self, count, timeout_s):
        """Spin until `count` workers are ready (or timeout_s passes); return how many are."""
        deadline = time.monotonic() + timeout_s
        while len(self.ready_workers()) < count and time.monotonic() < deadline:
            self.discover(force=True)
            self.executor.spin_once(timeout_sec=0.1)
        return len(self.ready_workers())

    def ready_workers(self):
        now = time.monotonic()
        return [w for w in self.workers.values()
                if w.excluded_until <= now and w.client.service_is_ready()]

    def evaluate(self, designs, seeds, scenario):
        """Return (fitness, trial_success, robot_steps) for the whole batch."""
        n = len(designs)
        self.discover(force=True)
        parts = max(1, len(self.workers)) * self.batches_per_worker
        bounds = np.linspace(0, n, min(n, parts) + 1).astype(int)
        chunks = [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:]) if b > a]
        messages = scenario_messages(scenario)
        pending = collections.deque(range(len(chunks)))
        answers = {}
        in_flight = {}  # id(future) -> (future, worker name, chunk index, sent at)
        idle_since = time.monotonic()
        while len(answers) < len(chunks):
            self.discover()
            ready = self.ready_workers()
            if ready or in_flight:
                idle_since = time.monotonic()
            elif time.monotonic() - idle_since > self.no_worker_timeout_s:
                raise NoWorkersError(
                    f'no EvaluateDesigns worker for {self.no_worker_timeout_s:.0f} s; start '
                    'workers (ros2 run servobot_sim worker) or set local_workers > 0')
            for worker in sorted(ready, key=lambda w: w.in_flight):
                while pending and worker.in_flight < self.max_in_flight:
                    index = pending.popleft()
                    if index in answers:
                        continue
                    a, b = chunks[index]
                    future = worker.client.call_async(
                        make_request(designs[a:b], seeds[a:b], scenario, messages))
                    future.add_done_callback(self._completed.append)
                    in_flight[id(future)] = (future, worker.name, index, time.monotonic())
                    worker.in_flight += 1
            self.executor.spin_once(timeout_sec=0.05 if in_flight else 0.1)
            while self._completed:
                self._collect(self._completed.popleft(), in_flight, answers, pending, chunks)
            self._expire(in_flight, pending, answers)
        return self._assemble(chunks, answers, n, seeds.shape[1])

    def _release(self, name):
        worker = self.workers.get(name)
        if worker is not None:
            worker.in_flight = max(0, worker.in_flight - 1)
        return worker

    def _collect(self, future, in_flight, answers, pending, chunks):
        entry = in_flight.pop(id(future), None)
        if entry is None:
            return  # a late reply to a request already given up on
        _, name, index, _ = entry
        worker = self._release(name)
        response = future.result() if not future.cancelled() else None
        a, b = chunks[index]
        if response is not None and response.success and len(response.fitness) == b - a:
            if index in answers:
                return  # a duplicate: the chunk was answered by another worker
            answers[index] = response
            if worker is not None:
                worker.answered += 1
            return
        message = response.message if response is not None else 'no response'
        self.node.get_logger().warning(f'worker {name} failed designs {a}-{b - 1}: {message}; '
                                       'sending them to another worker')
        if worker is not None:
            worker.excluded_until = time.monotonic() + self.request_timeout_s
        self._requeue(index, pending, answers)

    def _requeue(self, index, pending, answers):
        if index not in answers and index not in pending:
            pending.appendleft(index)

    def _expire(self, in_flight, pending, answers):
        now = time.monotonic()
        for key, (future, name, index, sent) in list(in_flight.items()):
            gone = name not in self.workers
            if gone or now - sent > self.request_timeout_s:
                del in_flight[key]
                worker = self._release(name)
                if worker is not None:
                    worker.excluded_until = now + self.request_timeout_s
                    self.node.get_logger().warning(
                        f'worker {name} did not answer in {self.request_timeout_s:.0f} s; '
                        'resending its designs')
                self._requeue(index, pending, answers)

    @staticmethod
    def _assemble(chunks, answers, n, trials):
        fitness = np.empty(n)
        success = np.empty((n, trials), dtype=bool)
        robot_steps = 0
        for index, (a, b) in enumerate(chunks):
            response = answers[index]
            fitness[a:b] = from_array(response.fitness, np.float64)
            success[a:b] = from_array(response.trial_success, np.uint8).reshape(b - a, trials)
            robot_steps += response.robot_steps
        return fitness, success, robot_steps
