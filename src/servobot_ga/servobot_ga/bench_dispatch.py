"""
Benchmark: the coordinator's dispatch overhead against the same work in one process.

    ros2 run servobot_ga bench_dispatch [--generations 512] [--workers 1]

Runs the paper-sized GA (256 individuals x 3 trials, Central Mountain) twice
from the same seed: in this process with evaluate_designs, then through the
coordinator's Dispatcher over `--workers` local worker processes on the ROS
domain. With one worker the difference is the dispatch overhead itself
(request building, serialisation, DDS, spinning); the two runs must give
identical statistics. The last line is
`in_process_s=<n> distributed_s=<n> overhead_pct=<n>`.
"""

import argparse
import os
import sys
import tempfile
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from servobot_sim.bench_sim import tiny_scenario_and_designs
from servobot_sim.evaluation import load_scenario

from servobot_ga.dispatch import Dispatcher
from servobot_ga.evolution import GASettings, GeneticAlgorithm
from servobot_ga.generation import evaluate_in_process, run_generation
from servobot_ga.local_workers import LocalWorkers


def evolve(settings, scenario, seed, evaluate):
    ga = GeneticAlgorithm(settings, seed)
    max_fitness = scenario.fitness.max_fitness(scenario.max_steps)
    started = time.perf_counter()
    while not ga.done:
        run_generation(ga, scenario, seed, evaluate, max_fitness)
    return time.perf_counter() - started, ga.logbook


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--environment', default='params/environments/central_mountain.yaml')
    parser.add_argument('--generations', type=int, default=512)
    parser.add_argument('--population', type=int, default=256)
    parser.add_argument('--workers', type=int, default=1)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--batches-per-worker', type=int, default=2)
    args, _ = parser.parse_known_args(rclpy.utilities.remove_ros_args(argv or sys.argv)[1:])
    scenario = load_scenario(args.environment, 'params/gaits.yaml', 'params/sensor_base.yaml')
    settings = GASettings(population_size=args.population, generations=args.generations)

    evaluate_in_process(*tiny_scenario_and_designs())  # compile before timing
    in_process_s, local_log = evolve(settings, scenario, args.seed, evaluate_in_process)
    print(f'in process: {args.generations} generations in {in_process_s:.2f} s')

    rclpy.init(args=argv)
    node = rclpy.create_node(f'bench_dispatch_{os.getpid()}')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    log_dir = tempfile.mkdtemp(prefix='bench_dispatch_')
    workers = LocalWorkers(args.workers, log_dir, f'bench{os.getpid()}')
    try:
        dispatcher = Dispatcher(node, executor, batches_per_worker=args.batches_per_worker)
        deadline = time.monotonic() + 60
        while len(dispatcher.ready_workers()) < args.workers and time.monotonic() < deadline:
            dispatcher.discover(force=True)
            executor.spin_once(timeout_sec=0.1)
        distributed_s, remote_log = evolve(settings, scenario, args.seed, dispatcher.evaluate)
    finally:
        workers.close()
        node.destroy_node()
        rclpy.try_shutdown()
    same = [r['best'] for r in local_log] == [r['best'] for r in remote_log] and \
        [r['mean'] for r in local_log] == [r['mean'] for r in remote_log]
    print(f'distributed over {args.workers} worker(s): {distributed_s:.2f} s; '
          f'statistics identical to the in-process run: {same}')
    overhead = 100.0 * (distributed_s - in_process_s) / in_process_s
    print(f'in_process_s={in_process_s:.2f} distributed_s={distributed_s:.2f} '
          f'overhead_pct={overhead:.1f}')
    sys.exit(0 if same else 1)


if __name__ == '__main__':
    main()
