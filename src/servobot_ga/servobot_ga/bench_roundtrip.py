"""
Benchmark: one EvaluateDesigns round trip with nothing computed, the floor of dispatch's cost.

    ros2 run servobot_ga bench_roundtrip [--count 500] [--pause-ms 15]

A server process (this module with `--serve`) answers every request at once
with a canned answer of a paper-sized generation (256 designs x 3 trials),
from a wait set of its own as a worker does (ros_util.DirectService); this
process builds each paper-sized request as the Dispatcher does (codec's
make_request, the scenario part made once as the Dispatcher's prepare does),
sends it with call_async and takes the answer from a ResponseWaitSet, as the
Dispatcher does. So the time is the messaging alone: serialisation, DDS both
ways, the wake-ups and rclpy's handling, without the worker's parse, its
kernel or the GA. Timed back to back, and after pauses of `--pause-ms` (as
long as a paper-sized generation's kernel, while which both sides wait), the
last line is `back_to_back_ms=<median> after_pause_ms=<median>`.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from servobot_msgs.srv import EvaluateDesigns
from servobot_sim.bench_sim import random_designs
from servobot_sim.cli import die_with_parent, integer, parse_arguments
from servobot_sim.evaluate_designs.codec import fill_response, make_request, scenario_messages
from servobot_sim.model.evaluation import EvaluationResult, load_scenario
from servobot_sim.ros_util import DirectService, ResponseWaitSet

DESIGNS, TRIALS = 256, 3


def canned_answer(response: EvaluateDesigns.Response) -> EvaluateDesigns.Response:
    """Fill response as a worker's answer to a paper-sized request (all zeros)."""
    trials = np.zeros((DESIGNS, TRIALS))
    return fill_response(response, EvaluationResult(
        fitness=np.zeros(DESIGNS), trial_success=trials.astype(bool),
        trial_steps=trials.astype(np.uint32), trial_distance_cm=trials, robot_steps=0,
        compute_time_s=0.0))


def serve(service_name: str) -> None:
    """Answer service_name's requests at once until this process is stopped."""
    rclpy.init()
    node = rclpy.create_node(f'bench_roundtrip_server_{os.getpid()}')
    service = node.create_service(EvaluateDesigns, service_name,
                                  lambda request, response: canned_answer(response))
    direct = DirectService(service, node.context)
    try:
        while rclpy.ok():
            direct.serve(0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--count', type=integer(10), default=500,
                        help='round trips timed each way (the first tenth more, not counted)')
    parser.add_argument('--pause-ms', type=float, default=15.0,
                        help='pause before each round trip of the second series (ms)')
    parser.add_argument('--environment', default='params/environments/central_mountain.yaml',
                        help='environment YAML of the requests\' scenario')
    parser.add_argument('--serve', metavar='SERVICE', help=argparse.SUPPRESS)
    args = parse_arguments(parser, (argv or sys.argv)[1:])
    if args.serve:
        serve(args.serve)
        return
    if not 0.0 <= args.pause_ms <= 1000.0:
        parser.error(f'argument --pause-ms: {args.pause_ms}: must be from 0 to 1000')
    scenario = load_scenario(args.environment, 'params/gaits.yaml', 'params/sensor_base.yaml')
    rng = np.random.default_rng(1)
    designs = random_designs(rng, DESIGNS)
    seeds = rng.integers(0, 2**63, (DESIGNS, TRIALS), dtype=np.uint64)
    messages = scenario_messages(scenario)
    name = f'bench_roundtrip_{os.getpid()}'
    server = subprocess.Popen([sys.executable, '-m', 'servobot_ga.bench_roundtrip',
                               '--serve', name], preexec_fn=die_with_parent)
    rclpy.init(args=argv)
    node = rclpy.create_node(f'bench_roundtrip_{os.getpid()}')
    try:
        client = node.create_client(EvaluateDesigns, name)
        if not client.wait_for_service(timeout_sec=60.0):
            sys.exit('error: the round-trip server did not come up in 60 s')
        answers = ResponseWaitSet(node.context)
        medians = []
        for pause_s in (0.0, args.pause_ms / 1e3):
            times = []
            for _ in range(args.count + args.count // 10):
                time.sleep(pause_s)
                started = time.perf_counter()
                future = client.call_async(make_request(designs, seeds, scenario, messages))
                while not future.done():
                    answers.wait([client], 1.0)
                times.append(time.perf_counter() - started)
            times = times[args.count // 10:]  # the first ones warm the caches and DDS up
            medians.append(statistics.median(times) * 1e3)
            when = 'back to back' if not pause_s else f'after {args.pause_ms:g} ms pauses'
            print(f'round trip of a {DESIGNS}-design request, {when}: {medians[-1]:.3f} ms '
                  f'(median of {len(times)}; quartiles {np.percentile(times, 25) * 1e3:.3f}-'
                  f'{np.percentile(times, 75) * 1e3:.3f})', flush=True)
    finally:
        server.terminate()
        server.wait()
        node.destroy_node()
        rclpy.try_shutdown()
    print(f'back_to_back_ms={medians[0]:.3f} after_pause_ms={medians[1]:.3f}')


if __name__ == '__main__':
    main()
