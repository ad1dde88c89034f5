"""
The worker node: serves EvaluateDesigns, scoring batches of designs with the kernel.

A large request's kernel runs in a thread of its own (it releases the GIL), so
the node stays responsive: SIGINT or SIGTERM stops the worker within a fraction
of a second even in the middle of a batch. A small one (a paper-sized
generation is 230,400 robot-steps, about 15 ms) runs in the node's own thread:
the hand-off to the kernel thread and back cost more CPU than the rest of the
request's handling. A request over `max_request_robot_steps`
(designs x trials x max_steps) is refused with RESULT_OVER_BUDGET before any
work is done; every answer says the budget, so a coordinator cuts this worker's
requests to fit.
"""

from __future__ import annotations

from collections.abc import Callable
import concurrent.futures
import os
import queue
import re
import socket
import sys
import threading
import time
import traceback
from typing import Any

import numpy as np
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from servobot_msgs.srv import EvaluateDesigns

from servobot_sim.evaluate_designs.codec import fill_response, parse_request, ScenarioCache
from servobot_sim.model.config import ConfigError
from servobot_sim.model.evaluation import evaluate_designs
from servobot_sim.ros_util import (declare, reject_unknown_parameters, spin_node,
                                   stop_requested)

SERVICE_NAME = '~/evaluate_designs'
# The paper's generation is 256 x 3 x 300 = 230,400; the default allows 400 such
# generations in one request (10-20 s of one core at 5-10 M robot-steps/s).
MAX_REQUEST_ROBOT_STEPS = 100_000_000
# Requests up to this many robot-steps (about 65 ms of kernel at 65 ns a step) are
# scored in the executor's thread, where a stop signal waits for them to end;
# larger ones in the kernel thread, where it does not.
INLINE_ROBOT_STEPS = 1_000_000
GROUP_PATTERN = r'([A-Za-z_][A-Za-z0-9_]*(/[A-Za-z_][A-Za-z0-9_]*)*)?'


def group_namespace(group: str) -> str:
    """Return the service namespace of a worker_group: '' for the root, else '/group'."""
    group = group.strip('/')
    if not re.fullmatch(GROUP_PATTERN, group):
        raise ValueError(f'parameter worker_group {group!r}: use letters, digits, _ and /, '
                         'each part not starting with a digit')
    return '/' + group if group else ''


def private_group(pid: int) -> str:
    """Return the worker_group of a coordinator's own local workers, which others leave alone."""
    return f'run_{pid}'


def is_private_group(group: str) -> bool:
    """Tell whether a worker_group (no slashes) is a coordinator's own (private_group)."""
    return re.fullmatch(r'run_\d+', group) is not None


def service_namespace(name: str) -> str:
    """Return the namespace of a worker's service: '/lab' for /lab/worker_x/evaluate_designs."""
    return name.rsplit('/', 1)[0].rsplit('/', 1)[0]


def default_worker_name() -> str:
    """Return a node name unique on the domain: worker_<host>_<pid>."""
    host = re.sub(r'[^A-Za-z0-9_]', '_', socket.gethostname())
    return f'worker_{host}_{os.getpid()}'


class KernelThread:
    """
    One long-lived daemon thread that runs the kernel, a call at a time.

    A thread started per request cost about 0.2 ms of CPU each (numba sets up
    every new thread); a daemon one never holds the process's exit up.
    """

    def __init__(self):
        self._calls = queue.SimpleQueue()
        threading.Thread(target=self._serve, name='kernel', daemon=True).start()

    def submit(self, function: Callable[..., Any], *args: Any) -> concurrent.futures.Future:
        """Queue function(*args); return the future of its result."""
        future: concurrent.futures.Future = concurrent.futures.Future()
        self._calls.put((future, function, args))
        return future

    def _serve(self):
        while True:
            future, function, args = self._calls.get()
            try:
                future.set_result(function(*args))
            except Exception as error:
                future.set_exception(error)


class Worker(Node):
    """Serve ~/evaluate_designs; any number of workers can share a ROS domain."""

    def __init__(self):
        super().__init__(default_worker_name())
        self.log_period_s = declare(
            self, 'log_period_s', 10.0,
            'Seconds between log lines reporting robot-steps per second.', lo=0.1, hi=3600.0)
        self.max_request_robot_steps = declare(
            self, 'max_request_robot_steps', MAX_REQUEST_ROBOT_STEPS,
            'Largest request served, in designs x trials x max_steps; a larger one is '
            'refused with RESULT_OVER_BUDGET (a coordinator then sends it fewer designs).',
            lo=1, hi=2**62)
        group = declare(self, 'worker_group', '',
                        'Service namespace: the worker serves /<worker_group>/<node>/'
                        'evaluate_designs, and only coordinators of that group use it; '
                        'empty: /<node>/evaluate_designs.')
        self.slowdown = declare(
            self, 'slowdown', 1.0, 'Benchmarks only: after each request, idle (slowdown - 1) '
            'times its compute time, and report slowdown times it, as a machine this many '
            'times slower would (1: full speed).', lo=1.0, hi=100.0)
        namespace = group_namespace(group)
        name = f'{namespace}/{self.get_name()}/evaluate_designs' if namespace else SERVICE_NAME
        reject_unknown_parameters(self)  # before the seconds of warm-up
        self.scenarios = ScenarioCache()
        self.kernel = KernelThread()
        self._warm_up()
        self.service = self.create_service(EvaluateDesigns, name, self.evaluate)
        self.window_steps = 0
        self.window_compute_s = 0.0
        self.window_requests = 0
        self.timer = self.create_timer(self.log_period_s, self.log_throughput)
        # The full name, as coordinators find it (~/evaluate_designs names no node).
        self.get_logger().info(f'serving {self.resolve_service_name(self.service.srv_name)}')

    def _warm_up(self):
        # Compile (or load from numba's cache) before the first request arrives, in
        # both threads that run the kernel.
        from servobot_sim.bench_sim import tiny_scenario_and_designs
        tiny = tiny_scenario_and_designs()
        self.kernel.submit(evaluate_designs, *tiny).result()
        evaluate_designs(*tiny)

    def _refuse(self, response, message,
                result=EvaluateDesigns.Response.RESULT_INVALID_REQUEST, detail=''):
        """Fill an error response: a request refused (warned) or an internal error (logged)."""
        internal = result == EvaluateDesigns.Response.RESULT_INTERNAL_ERROR
        response.result = result
        response.success = False
        response.message = message
        log = self.get_logger()
        (log.error if internal else log.warning)(message + detail)
        return response

    def evaluate(self, request: EvaluateDesigns.Request,
                 response: EvaluateDesigns.Response) -> EvaluateDesigns.Response:
        # In every answer, so that a coordinator cuts this worker's requests to fit.
        response.max_request_robot_steps = self.max_request_robot_steps
        try:
            designs, seeds, scenario = parse_request(request, self.scenarios)
        except ConfigError as error:
            return self._refuse(response, f'invalid request: field {error.field!r} = '
                                f'{error.value!r}: {error.problem}')
        work = len(designs) * scenario.trials * scenario.max_steps
        if work > self.max_request_robot_steps:
            return self._refuse(
                response,
                f'over budget: {len(designs)} designs x {scenario.trials} trials x '
                f'{scenario.max_steps} max_steps = {work} robot-steps is over this worker\'s '
                f'max_request_robot_steps ({self.max_request_robot_steps}); send fewer designs',
                EvaluateDesigns.Response.RESULT_OVER_BUDGET)
        try:
            if work <= INLINE_ROBOT_STEPS:
                result = evaluate_designs(designs, seeds, scenario)
            else:
                result = self._evaluate_interruptibly(designs, seeds, scenario)
        except ExternalShutdownException:
            raise
        except Exception as error:  # never let one request take the worker down
            return self._refuse(response, f'worker error: {error!r}',
                                EvaluateDesigns.Response.RESULT_INTERNAL_ERROR,
                                detail='\n' + traceback.format_exc())
        bad = np.flatnonzero(~np.isfinite(result.fitness))
        if len(bad):  # the request's bounds exclude this; never answer it as a result
            return self._refuse(response, f'worker error: design {bad[0]} scored a non-finite '
                                f'fitness {result.fitness[bad[0]]!r}',
                                EvaluateDesigns.Response.RESULT_INTERNAL_ERROR)
        if self.slowdown > 1.0:
            time.sleep((self.slowdown - 1.0) * result.compute_time_s)
            result.compute_time_s *= self.slowdown  # what the slower machine would report
        self.window_steps += result.robot_steps
        self.window_compute_s += result.compute_time_s
        self.window_requests += 1
        return fill_response(response, result)

    def _evaluate_interruptibly(self, designs, seeds, scenario):
        # The kernel releases the GIL; waiting in short steps lets this thread run the
        # SIGINT and SIGTERM handlers (spin_node's, which only set a flag) and notice
        # them, or the context shutting down.
        future = self.kernel.submit(evaluate_designs, designs, seeds, scenario)
        while True:
            try:
                return future.result(timeout=0.05)
            except TimeoutError:
                if stop_requested() or not self.context.ok():
                    raise ExternalShutdownException()

    def log_throughput(self) -> None:
        if not self.window_requests:
            return
        rate = self.window_steps / max(self.window_compute_s, 1e-9)
        self.get_logger().info(
            f'{self.window_requests} requests, {self.window_steps} robot-steps, '
            f'{rate:,.0f} robot-steps/s while simulating')
        self.window_steps = 0
        self.window_compute_s = 0.0
        self.window_requests = 0


def main(args: list[str] | None = None) -> None:
    code: str | int | None = 0
    try:
        spin_node(Worker, args, direct=lambda worker: worker.service)
    except SystemExit as exit_request:
        code = exit_request.code
    sys.stdout.flush()
    sys.stderr.flush()
    # The interpreter's teardown (numba's and LLVM's finalisers) takes a second or
    # more, and a kernel thread may still be running; nothing is left to save, so
    # leave at once: a worker stops within 1 s of SIGINT or SIGTERM.
    os._exit(code if isinstance(code, int) else 1)


if __name__ == '__main__':
    main()
