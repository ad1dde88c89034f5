"""
Spreading a generation over the EvaluateDesigns workers on the ROS domain.

The generation loop calls `Dispatcher.evaluate_all` outside any callback; it
issues call_async to the workers and spins the node's executor until every
design has an answer. Each worker's share of a generation is fixed by its speed
and its latency, so that all answers are due at once (from its answers: kernel
seconds per design, and the seconds beyond the kernel), in `batches_per_worker`
requests, default 1, as every request costs both sides CPU beyond the kernel; a
lone worker gets a generation in one request. A worker keeps up to
`max_in_flight` requests queued, and a worker that runs dry while another's
chunk is overdue (in flight for several times what it should take) takes a
copy of it (MapReduce's backup tasks): whichever answer comes first counts, so
a worker that died or hangs silently does not hold the generation up.

A chunk whose worker vanished (its service left the graph, or its local
process died), timed out or answered with an error goes back to the queue for
another worker; a late or duplicate reply is ignored. A worker's answers say
its budget (`max_request_robot_steps`): a request over it is refused, and the
worker's requests are cut to fit from then on (a worker whose budget is below
one design takes none in the run). A random share
(`verify_fraction`) of every answer is re-evaluated on a second worker, its
designs appended to that worker's own request of the same round; when the two
differ, the coordinator's own kernel settles which worker is wrong and
that worker is excluded for the run, its answers of the generation redone.
Workers are found by service type, within one `worker_group` (the service
namespace), so they may join or leave at any time. With `evaluate_here` this
process is one more worker (HERE): its share is scored by its own kernel in a
thread of its own, while the requests of the others are out.

The waits (`evaluate_all`, `wait_for_workers`) look at `stopped()` (by default
ros_util.stop_requested: Ctrl-C or SIGTERM, once the process installed its
StopRequest) before every wait of at most 0.1 s, and raise ros_util.Stopped.
"""

from __future__ import annotations

import collections
from collections.abc import Callable, Iterable, Sequence
import concurrent.futures
import dataclasses
import math
import time
from typing import TYPE_CHECKING

import numpy as np
from rclpy.guard_condition import GuardCondition
from servobot_msgs.srv import EvaluateDesigns

from servobot_sim.evaluate_designs.codec import from_array, make_request, scenario_messages
from servobot_sim.evaluate_designs.worker_node import (group_namespace, is_private_group,
                                                       service_namespace)
from servobot_sim.ros_util import ResponseWaitSet, stop_requested, Stopped

if TYPE_CHECKING:
    from servobot_sim.evaluate_designs.codec import Problem, Result
    from servobot_sim.model.design import DesignBatch
    from servobot_sim.model.evaluation import EvaluationResult, Scenario

SERVICE_TYPE = 'servobot_msgs/srv/EvaluateDesigns'
BACKUP_AFTER = 3.0    # an answer this many times later than expected is overdue
BACKUP_SLACK_S = 0.05  # plus this, for the round trip and the scheduler
# A check (verify_fraction) is waited for at least this long once all else is answered, so
# that a loaded machine does not let a liar's answers through unchecked (s).
CHECK_PATIENCE_S = 1.0
# The executor (the node's parameter services) is spun at least this often during a run (s).
OTHERS_PERIOD_S = 0.1
# A wait for workers is logged once it has lasted this long, and again as often (s).
WAIT_NOTE_S = 5.0


def evaluate_designs(designs: DesignBatch, seeds: np.ndarray,
                     scenario: Scenario) -> EvaluationResult:
    """Score a batch with this process's kernel (imported late: it compiles numba)."""
    from servobot_sim.model.evaluation import evaluate_designs as evaluate
    return evaluate(designs, seeds, scenario)


def _evaluate_here(designs, seeds, scenario):
    """Score a batch with this process's kernel: the default referee."""
    result = evaluate_designs(designs, seeds, scenario)
    return result.fitness, result.trial_success, result.robot_steps


class NoWorkersError(RuntimeError):
    """No worker was available for longer than the configured time."""


# The name of the coordinator's own share (evaluate_here): a worker without a service.
HERE = '(the coordinator)'


class _Worker:
    def __init__(self, name, client):
        self.name = name
        self.client = client  # None: this process (HERE), which scores its jobs itself
        self.in_flight = 0
        self.excluded_until = 0.0
        # Kernel seconds a design takes this worker (its answers' compute_time_s, which
        # a machine's other load lengthens too, per design) and the seconds an answer
        # takes beyond its kernel (the request's way there, its parse, the reply):
        # moving averages, None until it answered. Its share of a generation makes all
        # workers' answers due at once: latency_s + designs x design_s.
        self.design_s = None
        self.latency_s = None
        self.last_answer = 0.0
        # Its max_request_robot_steps, from its answers (None: not known yet, or no limit):
        # its requests are cut to fit.
        self.budget: int | None = None


@dataclasses.dataclass(eq=False)
class _Job:
    problem: int
    indices: np.ndarray     # design indices within the problem
    verify: bool = False    # a re-evaluation of another worker's answers
    avoid: str = ''         # a worker that must not take it (verify: the one checked)
    backed_up: bool = False
    given_up: bool = False  # a check overdue once all else was answered: not waited for
    # Checks of other workers' chunks sent in the same request, after this job's designs.
    riders: list[_Job] = dataclasses.field(default_factory=list)

    def size(self) -> int:
        """Return how many designs the request carries: the job's and its riders'."""
        return len(self.indices) + sum(len(rider.indices) for rider in self.riders)

    def designs(self) -> np.ndarray:
        """Return the design indices of the request: the job's, then its riders'."""
        if not self.riders:
            return self.indices
        return np.concatenate([self.indices] + [rider.indices for rider in self.riders])


class _Generation:
    """The answers of one evaluate_all call, design by design."""

    def __init__(self, problems, prepared=None):
        self.problems = problems
        # Each scenario's part of a request: made ahead by Dispatcher.prepare, else here.
        self.messages = []
        for _, _, scenario in problems:
            made, messages = (prepared or {}).get(id(scenario), (None, None))
            self.messages.append(messages if made is scenario
                                 else scenario_messages(scenario))
        self.fitness = [np.empty(len(d)) for d, _, _ in problems]
        self.success = [np.zeros(s.shape, dtype=bool) for _, s, _ in problems]
        self.owner = [np.full(len(d), None, dtype=object) for d, _, _ in problems]
        self.accepted = collections.defaultdict(list)  # worker -> [(job, robot_steps)]
        self.cursor = [0, 0]  # problem, next design not yet handed out
        self.retry = collections.deque()
        self.verify = collections.deque()
        # Checks answered before the answer they check: (job, worker, fitness, success).
        self.early_checks: list[tuple] = []
        self.notes = []
        self.answer_times: list[float] = []  # when each accepted answer came

    def left_to_cut(self) -> int:
        p, i = self.cursor
        return sum(len(d) for d, _, _ in self.problems[p:]) - i

    def answered(self, job: _Job) -> bool:
        return self.owner[job.problem][job.indices[0]] is not None

    def all_answered(self) -> bool:
        return all((o != None).all() for o in self.owner)  # noqa: E711

    def complete(self, pending: Iterable[tuple]) -> bool:
        """pending: the (future, worker, job, sent, generation) of every job not answered."""
        return (not self.left_to_cut() and not self.retry and not self.verify
                and not any(e[4] is self and e[2].verify and not e[2].given_up
                            for e in pending)
                and self.all_answered())


class Dispatcher:
    """Keep every worker busy with chunks of a generation; collect and check their answers."""

    def __init__(self, node, executor, request_timeout_s=30.0, no_worker_timeout_s=60.0,
                 batches_per_worker=1, max_in_flight=2, discovery_period_s=0.5,
                 min_chunk_designs=8, verify_fraction=0.0, worker_group='',
                 private_group=None, dead_services=None, seed=0, referee=None,
                 direct_responses=True, stopped=stop_requested, evaluate_here=False):
        self.node = node
        self.executor = executor
        self.request_timeout_s = request_timeout_s
        self.no_worker_timeout_s = no_worker_timeout_s
        self.batches_per_worker = batches_per_worker
        self.max_in_flight = max_in_flight
        self.discovery_period_s = discovery_period_s
        self.min_chunk_designs = min_chunk_designs
        self.verify_fraction = verify_fraction
        self.worker_group = worker_group
        self.namespaces = {group_namespace(worker_group)}
        if private_group is not None:
            self.namespaces.add(group_namespace(private_group))
        self.dead_services = dead_services or (lambda: set())
        self.rng = np.random.default_rng(seed)
        self.referee = referee or _evaluate_here
        self.stopped = stopped  # () -> bool: whether to stop waiting, raising Stopped
        self.workers = {}
        # evaluate_here: this process takes a share of every generation too, scored with its
        # own kernel while the workers compute theirs (a worker with no request to send).
        # Its jobs run in a thread of their own (the kernel releases the GIL), so that the
        # workers' answers are still taken, and timed, when they come.
        self.here = _Worker(HERE, None) if evaluate_here else None
        self._here_running: tuple | None = None  # (future, HERE, job, when cut, generation)
        self._here_pool = concurrent.futures.ThreadPoolExecutor(
            1, thread_name_prefix='evaluate_here') if evaluate_here else None
        self._here_done = GuardCondition(None, None, node.context) if evaluate_here else None
        self.banned = set()  # lying or dead workers, never taken back during the run
        self.unable: dict[str, str] = {}  # worker -> why it can score no design of this run
        self.helpers = set()  # every worker that answered, for the efficiency figure
        self.compute_time_s = 0.0
        self.requests = 0
        self.send_time_s = 0.0  # building and sending requests, in this process (s)
        # Per generation, for the benchmarks: the time from its first accepted answer to
        # its last (s), and the designs each worker answered.
        self.spreads_s: collections.deque[float] = collections.deque(maxlen=10_000)
        self.shares: collections.deque[dict[str, int]] = collections.deque(maxlen=10_000)
        self._design_s = 0.01  # seconds a design takes a worker (moving average)
        self.notes = []
        self._last_discovery = -1e9
        # id(future) -> (future, worker name, job, sent at, generation); requests of a past
        # generation stay until they end, as they keep their worker busy.
        self._in_flight = {}
        self._warned_single = False
        self._shared: set[str] = set()  # service names served by several workers, warned of
        self._said_late: dict[str, float] = {}  # worker -> when its expiry was last logged
        # Answers are waited for on the workers' clients alone (ResponseWaitSet), the
        # executor spun every OTHERS_PERIOD_S; None: the executor only.
        self._responses = ResponseWaitSet(node.context) if direct_responses else None
        self._others_served = -1e9
        self._prepared: dict[int, tuple] = {}  # id(scenario) -> (scenario, its messages)

    def discover(self, force: bool = False) -> None:
        now = time.monotonic()
        if not force and now - self._last_discovery < self.discovery_period_s:
            return
        self._last_discovery = now
        for name in self.dead_services() - self.banned:
            self.banned.add(name)
            self.node.get_logger().warning(f'worker process died: {name}')
        # A service's name stays in the graph while any client of it does, this node's
        # own among them: a worker that stopped cleanly is gone when no server is left.
        servers = {name: self.node.count_services(name)
                   for name, types in self.node.get_service_names_and_types()
                   if SERVICE_TYPE in types and service_namespace(name) in self.namespaces
                   and name not in self.banned}
        names = {name for name, count in servers.items() if count}
        for name in {name for name, count in servers.items() if count > 1} - self._shared:
            self._shared.add(name)
            self.node.get_logger().warning(
                f'{servers[name]} workers serve {name}: they count as one, and each of them '
                'computes every request sent to that name, all but one in vain; give each '
                'worker its own node name (-r __node:=NAME)')
        for name in names - self.workers.keys():
            self.workers[name] = _Worker(name, self.node.create_client(EvaluateDesigns, name))
            self.node.get_logger().info(f'worker joined: {name}')
        for name in list(self.workers.keys() - names):
            worker = self.workers.pop(name)
            self.node.destroy_client(worker.client)
            if name not in self.banned:
                self.node.get_logger().warning(f'worker left: {name}')

    def wait_for_workers(self, count: int, timeout_s: float) -> int:
        """Spin until `count` workers are ready (or timeout_s passes); return how many are."""
        started = time.monotonic()
        said = -math.inf
        while len(self.remote_workers()) < count and time.monotonic() < started + timeout_s:
            self._check_stop()
            self.discover(force=True)
            self.executor.spin_once(timeout_sec=0.1)
            said = self._say_waiting(count, started, said, timeout_s)
        return len(self.remote_workers())

    def _say_waiting(self, count: int, since: float, said: float, timeout_s: float) -> float:
        """Log a wait for workers once it has lasted WAIT_NOTE_S, then every WAIT_NOTE_S."""
        now = time.monotonic()
        if now - since < WAIT_NOTE_S or now - said < WAIT_NOTE_S:
            return said
        group = f'worker_group {self.worker_group!r}'
        # A warning: runs of `experiment` log warnings only, and this is why a run stands.
        self.node.get_logger().warning(
            f'waiting for workers in {group}: {len(self.remote_workers())} of {count} '
            f'ready after {now - since:.0f} s (gives up after {timeout_s:g} s)')
        return now

    def no_workers_error(self) -> NoWorkersError:
        """Return the error of no worker for no_worker_timeout_s, with how to start one."""
        group = (f' --ros-args -p worker_group:={self.worker_group}'
                 if self.worker_group else '')
        present = [f'{name} {why}' for name, why in self.unable.items()
                   if name in self.workers]
        # Other coordinators' own local workers (private_group) are theirs: not offered.
        others = collections.Counter(
            service_namespace(name).strip('/') or '(none: the root namespace)'
            for name, types in self.node.get_service_names_and_types()
            if SERVICE_TYPE in types and service_namespace(name) not in self.namespaces
            and not is_private_group(service_namespace(name).strip('/'))
            and self.node.count_services(name))
        seen = ''.join(
            [f'; present but unable: {", ".join(present)}' if present else '',
             '; workers of other groups are on this domain: ' + ', '.join(
                 f'{other!r} ({count})' for other, count in sorted(others.items()))
             + ' (set worker_group to use them)' if others else ''])
        return NoWorkersError(
            f'no EvaluateDesigns worker for {self.no_worker_timeout_s:.0f} s in '
            f'worker_group {self.worker_group!r}{seen}; start workers '
            f'(ros2 run servobot_sim worker{group}, or install/servobot_sim/lib/'
            f'servobot_sim/worker{group}) on the same ROS_DOMAIN_ID, or set '
            'local_workers > 0')

    def ready_workers(self) -> list[_Worker]:
        """Return the workers that can take a request now (the coordinator's share last)."""
        now = time.monotonic()
        return [w for w in self.workers.values()
                if w.excluded_until <= now and w.client.service_is_ready()] + self._here()

    def present(self) -> set[str]:
        """Return the names of the workers in the run now: those on the graph, and HERE."""
        return set(self.workers) | {w.name for w in self._here()}

    def _here(self) -> list[_Worker]:
        """Return [this process's worker] when it takes a share (evaluate_here), else []."""
        return [self.here] if self.here is not None and HERE not in self.banned else []

    def close(self) -> None:
        """Let this process's share end (milliseconds of kernel work): its thread stops."""
        if self._here_pool is not None:
            self._here_pool.shutdown(wait=True)
            self._here_done.destroy()

    def remote_workers(self) -> list[_Worker]:
        """Return the ready workers on the ROS domain (not the coordinator's own share)."""
        return [w for w in self.ready_workers() if w.client is not None]

    def prepare(self, scenarios: Sequence[Scenario]) -> None:
        """Make the requests' scenario part for a coming evaluate_all's scenarios."""
        self._prepared = {id(s): (s, scenario_messages(s)) for s in scenarios}

    def evaluate(self, designs: DesignBatch, seeds: np.ndarray, scenario: Scenario) -> Result:
        """Return (fitness, trial_success, robot_steps) for one batch."""
        return self.evaluate_all([(designs, seeds, scenario)])[0]

    def evaluate_all(self, problems: Sequence[Problem],
                     background: Callable[[], object] | None = None) -> list[Result]:
        """
        Score several (designs, seeds, scenario) batches at once; one result per batch.

        background(), when given, runs once after the first requests are out:
        work of the coordinator that need not hold the workers up.
        """
        gen = _Generation(problems, self._prepared)
        self.discover(force=not self.remote_workers())
        idle_since = time.monotonic()
        said = -math.inf
        while not gen.complete(self._pending()):
            # Before anything is sent, too: a stop between generations starts none.
            self._check_stop()
            self.discover()
            ready = self.ready_workers()
            if ready or self._in_flight:
                idle_since = time.monotonic()
            elif time.monotonic() - idle_since > self.no_worker_timeout_s:
                raise self.no_workers_error()
            else:
                said = self._say_waiting(1, idle_since, said, self.no_worker_timeout_s)
            # Round robin, one request per worker and pass, so that the first (largest)
            # chunks of a generation go to different workers.
            hungry = sorted(ready, key=lambda w: w.in_flight)
            while hungry:
                self._send_round(gen, hungry, ready)
            if background is not None:
                background()
                background = None
            if gen.verify and gen.all_answered():
                # Checks that no other worker can take now are dropped, not waited for.
                gen.verify = collections.deque(
                    job for job in gen.verify if any(
                        w.name != job.avoid and w.in_flight < self.max_in_flight
                        for w in ready))
            if gen.all_answered() and not gen.left_to_cut() and not gen.retry:
                self._give_up_overdue_checks(gen)
            if gen.complete(self._pending()):
                # Its last checks were just dropped or given up. Waiting now would wait
                # out the timeout on an earlier generation's requests to a worker that
                # died (or on nothing): 50-100 ms a generation for the rest of the run.
                break
            self._wait()
            # Answers are found by polling: a done-callback would cost a wake-up per answer.
            for future in [e[0] for e in self._in_flight.values() if e[0].done()]:
                self._collect(gen, future)
            self._collect_here(gen)
            self._expire(gen)
        self.notes = gen.notes
        if len(gen.answer_times) > 1:
            self.spreads_s.append(max(gen.answer_times) - min(gen.answer_times))
        self.shares.append({name: sum(len(job.indices) for job, _ in jobs)
                            for name, jobs in gen.accepted.items()})
        results = []
        for p, (_, seeds, _) in enumerate(problems):
            steps = sum(s for jobs in gen.accepted.values() for job, s in jobs
                        if job.problem == p)
            results.append((gen.fitness[p], gen.success[p], steps))
        return results

    def _check_stop(self):
        if self.stopped():
            raise Stopped()

    def _wait(self):
        """Wait for answers, and serve the node's other entities (parameters) now and then."""
        clients = {entry[1]: self.workers[entry[1]].client for entry in self._in_flight.values()
                   if entry[1] in self.workers}
        here = self._here_running is not None
        now = time.monotonic()
        if self._responses is None or not (clients or here) \
                or now - self._others_served >= OTHERS_PERIOD_S:
            self._others_served = now
            # The executor does not see this process's share end: it only looks then.
            self.executor.spin_once(
                timeout_sec=0.001 if here else 0.05 if self._in_flight else 0.1)
            if not here or self._responses is None:
                return
        self._responses.wait(list(clients.values()), 0.05, self._here_done if here else None)

    def _send_round(self, gen, hungry, ready):
        """Send each hungry worker its next job, or drop it from hungry when it has none."""
        jobs = []
        for worker in list(hungry):
            job = None
            # This process scores one job at a time, started once the round's requests are out.
            if worker.in_flight < (self.max_in_flight if worker.client else 1):
                job = self._next_job(gen, worker, ready)
            if job is None:
                hungry.remove(worker)
            else:
                jobs.append((worker, job))
        self._attach_checks(gen, jobs)
        here = [(worker, job) for worker, job in jobs if worker.client is None]
        for worker, job in jobs:
            if worker.client is not None:
                self._send(gen, worker, job)
        for worker, job in here:  # at most one: this process takes one job at a time
            designs, seeds, scenario = gen.problems[job.problem]
            i = job.designs()
            future = self._here_pool.submit(self._score_here, designs[i], seeds[i], scenario)
            self._here_running = (future, HERE, job, time.monotonic(), gen)
            worker.in_flight += 1

    def _score_here(self, designs, seeds, scenario):
        """Score a job of this process's share (in its thread); wake the generation's wait."""
        try:
            return evaluate_designs(designs, seeds, scenario)
        finally:
            self._here_done.trigger()

    def _collect_here(self, gen):
        """File this process's answer, once its thread has it."""
        if self._here_running is None or not self._here_running[0].done():
            return
        future, _, job, cut, of = self._here_running
        self._here_running = None
        self.here.in_flight = 0
        result = future.result()  # the kernel's error, if any, is the coordinator's own
        if of is gen and HERE not in self.banned:
            self._answered(gen, job, HERE, self.here, cut, result.fitness,
                           result.trial_success, result.trial_steps, result.robot_steps,
                           result.compute_time_s)

    def _pending(self):
        """Return the (future, worker, job, sent, generation) of every job not yet answered."""
        pending = list(self._in_flight.values())
        if self._here_running is not None:
            pending.append(self._here_running)
        return pending

    def _attach_checks(self, gen, jobs):
        # A check rides in another worker's request of the same round, after that
        # worker's own designs: a request of its own would cost both sides the fixed cost
        # of a request and the generation a second answer to wait for. A check that no
        # job of the round can carry stays queued and goes out alone.
        carriers = [(worker, job) for worker, job in jobs if not job.verify]
        left = collections.deque()
        for check in gen.verify:
            fits = [(sum(len(r.indices) for r in job.riders), k)
                    for k, (worker, job) in enumerate(carriers)
                    if worker.name != check.avoid and job.problem == check.problem
                    and job.size() + len(check.indices) <= self._cap(gen, worker, job.problem)]
            if fits:
                carriers[min(fits)[1]][1].riders.append(check)
            else:
                left.append(check)
        gen.verify = left

    def _next_job(self, gen, worker, ready):
        # A worker's own share goes before checks of others', so that the first round
        # gives every worker its share and then, queued behind it, a check.
        job = self._take(gen, gen.retry, worker)
        if job is None and gen.left_to_cut():
            job = self._cut(gen, worker, ready)
        if job is not None:
            self._plan_check(gen, job, worker.name)
            return job
        job = self._take(gen, gen.verify, worker)
        if job is not None:
            return job
        if worker.in_flight:
            return None
        # A backup copy of an overdue chunk of another worker: one in flight for over
        # BACKUP_AFTER times what its designs (and those queued before it) should take.
        # A slow worker is left alone (its smaller share balances it); a dead or hung one
        # has its chunks computed elsewhere within a few chunk times.
        for name, job, _ in self._overdue(gen):
            if name != worker.name and not job.verify and not job.backed_up \
                    and not gen.answered(job) \
                    and len(job.indices) <= self._cap(gen, worker, job.problem):
                job.backed_up = True
                return _Job(job.problem, job.indices, avoid=name)
        return None

    def _take(self, gen, queue, worker):
        """
        Remove and return the first job of queue that worker may take (None: none).

        A job over the worker's budget is cut: its first part is returned, the rest stays.
        """
        for k, job in enumerate(queue):
            cap = self._cap(gen, worker, job.problem)
            if job.avoid != worker.name and cap >= 1:
                if len(job.indices) > cap:
                    queue[k] = dataclasses.replace(job, indices=job.indices[cap:], riders=[])
                    return dataclasses.replace(job, indices=job.indices[:cap], riders=[])
                del queue[k]
                return job
        return None

    @staticmethod
    def _cap(gen, worker, problem):
        """Return the most designs of a problem worker takes in one request (its budget)."""
        if worker.budget is None:
            return math.inf
        scenario = gen.problems[problem][2]
        return worker.budget // (scenario.trials * scenario.max_steps)

    def _plan_check(self, gen, job, name):
        """Queue a check of a random share (verify_fraction) of a chunk just cut for name."""
        if self.verify_fraction <= 0:
            return
        sample = job.indices[self.rng.random(len(job.indices)) < self.verify_fraction]
        if not len(sample):
            return
        if len(self.present() - self.banned) < 2:
            if not self._warned_single:
                self.node.get_logger().warning('verify_fraction: one worker only, nothing '
                                               'to check its answers against')
                self._warned_single = True
            return
        # Drawn when the chunk is cut, not when it is answered: the check goes out in the
        # same round as the chunk, so it adds no round trip to the generation.
        gen.verify.append(_Job(job.problem, sample, verify=True, avoid=name))

    def _overdue(self, gen):
        """
        Yield (worker name, job, when sent) of this generation's overdue requests.

        Overdue: in flight for over BACKUP_AFTER times what its designs, and those
        queued before it on the same worker, should take.
        """
        now = time.monotonic()
        queued: collections.Counter = collections.Counter()
        for _, name, job, sent, of in sorted(self._in_flight.values(), key=lambda e: e[3]):
            queued[name] += job.size()
            due = BACKUP_AFTER * queued[name] * self._design_s + BACKUP_SLACK_S
            if of is gen and now - sent > due:
                yield name, job, sent

    def _give_up_overdue_checks(self, gen):
        # A check sent to a worker that then died (its service still in the graph until
        # DDS notices) would hold the generation for request_timeout_s; a check is only
        # a sample, so once every design is answered an overdue one is not waited for.
        now = time.monotonic()
        for name, job, sent in self._overdue(gen):
            if job.verify and not job.given_up and now - sent > CHECK_PATIENCE_S:
                job.given_up = True
                self.node.get_logger().warning(
                    f'worker {name} is overdue with a check of {len(job.indices)} designs; '
                    'the generation goes on without it')

    def _cut(self, gen, worker, ready):
        p, start = gen.cursor
        if self._cap(gen, worker, p) < 1:
            return None  # a worker unable to take one design (it is left out: _over_budget)
        n = len(gen.problems[p][0])
        # Each worker's share of a problem is fixed by its speed and latency, in
        # batches_per_worker requests. Every request costs both sides CPU beyond the
        # kernel (about a millisecond), so the default is one request per worker and
        # generation; a lone worker gets the problem whole.
        parts = self.batches_per_worker if len(ready) > 1 else 1
        share = math.ceil(self._share(worker, ready, n) / parts)
        stop = min(n, start + max(self.min_chunk_designs, share),
                   start + self._cap(gen, worker, p))
        gen.cursor = [p + 1, 0] if stop == n else [p, stop]
        return _Job(p, np.arange(start, stop))

    @staticmethod
    def _share(worker, ready, n):
        """
        Return how many of a problem's n designs the worker should get (a real number).

        The shares make every ready worker's answer due at the same time T:
        latency_s + share x design_s = T for each, and the shares sum to n. A
        share by speed alone would give a worker with a larger fixed part (a
        longer way, a slower reply) an answer that comes last. Equal shares
        until every ready worker has answered; each within 1/4 to 4 times n / workers.
        """
        equal = n / len(ready)
        if len(ready) < 2 or any(w.design_s is None for w in ready):
            return equal
        due = (n + sum(w.latency_s / w.design_s for w in ready)) / \
            sum(1.0 / w.design_s for w in ready)
        share = (due - worker.latency_s) / worker.design_s
        return min(4.0 * equal, max(equal / 4.0, share))

    def _send(self, gen, worker, job):
        designs, seeds, scenario = gen.problems[job.problem]
        i = job.designs()
        whole = slice(int(i[0]), int(i[-1]) + 1) if i[-1] - i[0] + 1 == len(i) else i
        started = time.monotonic()
        future = worker.client.call_async(make_request(
            designs[whole], seeds[whole], scenario, gen.messages[job.problem]))
        # Requests go out one after another: with W workers the last one starts W sends
        # after the first (the Scaling section's per-worker term).
        self.send_time_s += time.monotonic() - started
        self._in_flight[id(future)] = (future, worker.name, job, time.monotonic(), gen)
        worker.in_flight += 1
        self.requests += 1

    def _current(self, gen):
        return [e for e in self._in_flight.values() if e[4] is gen]

    def _release(self, name):
        worker = self.workers.get(name)
        if worker is not None:
            worker.in_flight = max(0, worker.in_flight - 1)
        return worker

    def _collect(self, gen, future):
        entry = self._in_flight.pop(id(future), None)
        if entry is None:
            return  # a late reply to a request already given up on
        _, name, job, sent, of = entry
        worker = self._release(name)
        if name in self.banned or of is not gen:
            return  # a liar's, or a backup's reply that came after its generation ended
        response = future.result() if not future.cancelled() else None
        if response is not None and response.max_request_robot_steps and worker is not None:
            worker.budget = int(response.max_request_robot_steps)
        if response is not None and worker is not None \
                and response.result == EvaluateDesigns.Response.RESULT_OVER_BUDGET:
            self._over_budget(gen, job, worker)
            return
        n = job.size()
        trials = gen.problems[job.problem][1].shape[1]
        if response is not None and response.success and len(response.fitness) == n \
                and len(response.trial_success) == n * trials \
                and (not job.riders or len(response.trial_steps) == n * trials):
            self._answered(
                gen, job, name, worker, sent, from_array(response.fitness, np.float64),
                from_array(response.trial_success, np.uint8).reshape(n, trials) > 0,
                from_array(response.trial_steps, np.uint32).reshape(-1, trials) if job.riders
                else None, response.robot_steps, response.compute_time_s)
            return
        message = response.message if response is not None else 'no response'
        a, b = int(job.indices[0]), int(job.indices[-1])
        self.node.get_logger().warning(f'worker {name} failed designs {a}-{b}: {message}; '
                                       'sending them to another worker')
        if worker is not None:
            worker.excluded_until = time.monotonic() + self.request_timeout_s
        self._requeue(gen, job)

    def _over_budget(self, gen, job, worker):
        """Cut a refused job to the worker's budget; a worker unable to take one design, none."""
        scenario = gen.problems[job.problem][2]
        cap = self._cap(gen, worker, job.problem)
        log = self.node.get_logger()
        if cap < 1:
            why = (f'(its max_request_robot_steps {worker.budget} is below one design: '
                   f'{scenario.trials} trials x {scenario.max_steps} max_steps = '
                   f'{scenario.trials * scenario.max_steps} robot-steps; raise it there)')
            if worker.name not in self.unable:
                log.error(f'worker {worker.name} cannot score a design of this run {why}; '
                          'it gets no more requests')
            self.unable[worker.name] = why
            worker.excluded_until = math.inf
        else:
            log.warning(f'worker {worker.name} serves at most {worker.budget} robot-steps a '
                        f'request (its max_request_robot_steps): its requests are cut to '
                        f'{cap} design{"" if cap == 1 else "s"}')
        self._requeue(gen, job)

    def _answered(self, gen, job, name, worker, sent, fitness, success, trial_steps,
                  robot_steps, compute_s):
        """File a worker's answer to job: fitness (n,), success and trial_steps (n, trials)."""
        n = job.size()
        self.compute_time_s += compute_s
        self._design_s += 0.2 * (compute_s / n - self._design_s)
        if worker is not None:
            self._time_worker(worker, sent, n, compute_s)
        self.helpers.add(name)
        # The job's own designs come first. robot_steps counts the riders' too, which
        # re-evaluate designs (a check's steps are never counted): the job's own are
        # the sum of its trials' steps.
        own = len(job.indices)
        steps = robot_steps if not job.riders else int(
            trial_steps[:own].sum(dtype=np.int64))
        self._land(gen, job, name, fitness[:own], success[:own], steps)
        start = own
        for rider in job.riders:
            stop = start + len(rider.indices)
            self._land(gen, rider, name, fitness[start:stop], success[start:stop], 0)
            start = stop

    def _land(self, gen, job, name, fitness, success, robot_steps):
        """File one job's part of an answer: accepted, a check, or a second answer."""
        if job.verify and not gen.answered(job):
            gen.early_checks.append((job, name, fitness, success))  # settled at _accept
        elif gen.answered(job):  # a check, or a second answer (a backup copy's)
            self._check(gen, job, name, fitness, success)
        else:
            self._accept(gen, job, name, fitness, success, robot_steps)

    @staticmethod
    def _time_worker(worker, sent, designs, compute_s):
        # A request queued behind another starts when that one is answered.
        now = time.monotonic()
        latency_s = max(0.0, now - max(sent, worker.last_answer) - compute_s)
        design_s = max(compute_s, 1e-9) / designs
        worker.last_answer = now
        if worker.design_s is None:
            worker.design_s, worker.latency_s = design_s, latency_s
        else:
            worker.design_s += 0.3 * (design_s - worker.design_s)
            worker.latency_s += 0.3 * (latency_s - worker.latency_s)

    def _accept(self, gen, job, name, fitness, success, robot_steps):
        p, i = job.problem, job.indices
        gen.fitness[p][i] = fitness
        gen.success[p][i] = success
        gen.owner[p][i] = name
        gen.accepted[name].append((job, int(robot_steps)))
        gen.answer_times.append(time.monotonic())
        early, gen.early_checks = gen.early_checks, []
        for check in early:
            if gen.answered(check[0]):
                self._check(gen, *check)
            else:
                gen.early_checks.append(check)

    def _check(self, gen, job, name, fitness, success):
        """Compare a second answer with the accepted one; settle a difference."""
        p, i = job.problem, job.indices
        owners = gen.owner[p][i]
        keep = owners != None  # noqa: E711  (an answer redone since is unowned)
        if not keep.any():
            return
        same = (gen.fitness[p][i] == fitness) & (gen.success[p][i] == success).all(axis=1)
        bad = keep & ~same
        if not bad.any():
            return
        first = owners[np.flatnonzero(bad)[0]]
        designs, seeds, scenario = gen.problems[p]
        disputed = i[bad]
        true_fitness, true_success, _ = self.referee(designs[disputed], seeds[disputed],
                                                     scenario)
        liars = set()
        if not np.array_equal(fitness[bad], true_fitness) or \
                not np.array_equal(success[bad], true_success):
            liars.add(name)
        if not np.array_equal(gen.fitness[p][disputed], true_fitness) or \
                not np.array_equal(gen.success[p][disputed], true_success):
            liars.add(first)
        for liar in liars:
            self._ban(gen, liar, f'worker {liar} answered designs {disputed.tolist()} unlike '
                                 f'{(({first, name} - {liar}) or {"itself"}).pop()} and the '
                                 "coordinator's own kernel")

    def _ban(self, gen, name, why):
        self.banned.add(name)
        self.helpers.discard(name)
        worker = self.workers.get(name)
        if worker is not None:
            worker.excluded_until = math.inf
        redo = gen.accepted.pop(name, [])
        for job, _ in redo:
            gen.owner[job.problem][job.indices] = None
            gen.retry.append(_Job(job.problem, job.indices))
        for key, (_, owner, job, _, of) in list(self._in_flight.items()):
            if owner == name and of is gen:
                del self._in_flight[key]
                self._requeue(gen, job)
        gen.verify = collections.deque(j for j in gen.verify if j.avoid != name)
        gen.early_checks = [c for c in gen.early_checks if c[1] != name]
        note = f'{why}: excluded for the run, its {len(redo)} answers of this generation redone'
        gen.notes.append(note)
        self.node.get_logger().error(note)

    def _requeue(self, gen, job):
        if job.verify:
            gen.verify.append(job)
        elif not gen.answered(job):
            gen.retry.appendleft(_Job(job.problem, job.indices))
        gen.verify.extend(job.riders)

    def _expire(self, gen):
        now = time.monotonic()
        for key, (future, name, job, sent, of) in list(self._in_flight.items()):
            gone = name not in self.workers
            if gone or now - sent > self.request_timeout_s:
                del self._in_flight[key]
                worker = self._release(name)
                # Its designs may have been scored since by a backup copy, or belong to a
                # generation already complete: then nothing is sent again.
                resent = of is gen and (job.verify or not gen.answered(job))
                then = 'its designs go back to the queue' if resent else \
                    'its designs were scored by another worker'
                # One line per worker and timeout: its requests expire one after another.
                said = self._said_late.get(name, -math.inf) > now - self.request_timeout_s
                if worker is not None:
                    worker.excluded_until = now + self.request_timeout_s
                    if not said:
                        self.node.get_logger().warning(
                            f'worker {name} did not answer in {self.request_timeout_s:.0f} s; '
                            + then)
                elif not said:
                    self.node.get_logger().warning(f'worker {name} is gone; {then}')
                self._said_late[name] = now
                if of is gen:
                    self._requeue(gen, job)
