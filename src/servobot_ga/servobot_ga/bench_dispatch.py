"""
Benchmark: the coordinator's dispatch overhead against the same work in one process.

    ros2 run servobot_ga bench_dispatch [--generations 512] [--workers 1]

Runs the paper-sized GA (256 individuals x 3 trials, Central Mountain) twice
from the same seed, through the coordinator's run loop: in this process with
the kernel, then through the coordinator's Dispatcher over `--workers` local
worker processes on the ROS domain. With one worker the difference is the
dispatch overhead itself (request building, serialisation, DDS, spinning);
the two runs must give identical statistics. The last line is
`in_process_s=<n> distributed_s=<n> overhead_pct=<n>`.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import os
import sys
import tempfile
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from servobot_sim.bench_sim import tiny_scenario_and_designs
from servobot_sim.evaluate_designs.client import Dispatcher
from servobot_sim.evaluate_designs.local_workers import LocalWorkers
from servobot_sim.model.evaluation import load_scenario

from servobot_ga.evolution import GASettings, GeneticAlgorithm
from servobot_ga.generation import evaluate_in_process
from servobot_ga.run.loop import Evaluator, evolve, InProcess, RunTotals


def arguments(description: str, argv: list[str] | None,
              workers: int = 1) -> argparse.Namespace:
    """Parse the options every dispatch benchmark shares."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument('--environment', default='params/environments/central_mountain.yaml')
    parser.add_argument('--generations', type=int, default=512)
    parser.add_argument('--population', type=int, default=256)
    parser.add_argument('--workers', type=int, default=workers)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--batches-per-worker', type=int, default=1)
    parser.add_argument('--min-chunk-designs', type=int, default=8)
    parser.add_argument('--slowdown', type=float, default=2.0,
                        help='bench_unequal: how many times slower the slow worker is')
    args, _ = parser.parse_known_args(rclpy.utilities.remove_ros_args(argv or sys.argv)[1:])
    args.scenario = load_scenario(args.environment, 'params/gaits.yaml',
                                  'params/sensor_base.yaml')
    args.settings = GASettings(population_size=args.population, generations=args.generations)
    return args


def timed_run(args: argparse.Namespace,
              evaluator: Evaluator) -> tuple[float, list[dict], RunTotals]:
    """Run the benchmark's GA with evaluator; return (seconds, logbook, RunTotals)."""
    ga = GeneticAlgorithm(args.settings, args.seed)
    max_fitness = args.scenario.fitness.max_fitness(args.scenario.max_steps)
    started = time.perf_counter()
    totals = evolve(ga, args.scenario, args.seed, evaluator, max_fitness)
    return time.perf_counter() - started, ga.logbook, totals


def in_process_run(args: argparse.Namespace) -> tuple[float, list[dict], RunTotals, float]:
    """Run in this process; return (seconds, logbook, totals, kernel-only seconds)."""
    evaluate_in_process(*tiny_scenario_and_designs())  # compile before timing
    evaluator = InProcess()
    seconds, logbook, totals = timed_run(args, evaluator)
    return seconds, logbook, totals, evaluator.compute_time_s


def distributed_run(args: argparse.Namespace, argv: list[str] | None,
                    slowdowns: Sequence[float] = ()) -> tuple[float, list[dict], RunTotals, int]:
    """
    Run over args.workers local workers; return (seconds, logbook, totals, workers used).

    slowdowns: the `slowdown` parameter of the first workers (benchmarks of unequal workers).
    """
    rclpy.init(args=argv)
    node = rclpy.create_node(f'bench_dispatch_{os.getpid()}')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    log_dir = tempfile.mkdtemp(prefix='bench_dispatch_')
    workers = LocalWorkers(args.workers, log_dir, f'bench{os.getpid()}', slowdowns=slowdowns)
    try:
        dispatcher = Dispatcher(node, executor, batches_per_worker=args.batches_per_worker,
                                min_chunk_designs=args.min_chunk_designs,
                                worker_group=workers.group,
                                dead_services=workers.dead_services)
        dispatcher.wait_for_workers(args.workers, 60)
        pids = [os.getpid()] + [p.pid for p in workers.processes]
        cpu = [cpu_seconds(pid) for pid in pids]
        seconds, logbook, totals = timed_run(args, dispatcher)
        args.requests = dispatcher.requests
        cpu = [cpu_seconds(pid) - before for pid, before in zip(pids, cpu)]
        print(f'CPU time per generation: coordinator {cpu[0] / args.generations * 1e3:.1f} '
              f'ms, workers {sum(cpu[1:]) / args.generations * 1e3:.1f} ms; kernel '
              f'{dispatcher.compute_time_s / args.generations * 1e3:.1f} ms')
        return seconds, logbook, totals, len(dispatcher.helpers)
    finally:
        workers.close()
        node.destroy_node()
        rclpy.try_shutdown()


def cpu_seconds(pid: int) -> float:
    """Return the CPU time (user + system) process pid has used so far."""
    with open(f'/proc/{pid}/stat') as handle:
        fields = handle.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def same_statistics(a: Sequence[dict], b: Sequence[dict]) -> bool:
    return [r['best'] for r in a] == [r['best'] for r in b] and \
        [r['mean'] for r in a] == [r['mean'] for r in b]


def main(argv: list[str] | None = None) -> None:
    args = arguments(__doc__.splitlines()[1], argv)
    in_process_s, local_log, _, _ = in_process_run(args)
    print(f'in process: {args.generations} generations in {in_process_s:.2f} s')
    distributed_s, remote_log, _, _ = distributed_run(args, argv)
    same = same_statistics(local_log, remote_log)
    print(f'distributed over {args.workers} worker(s): {distributed_s:.2f} s; '
          f'statistics identical to the in-process run: {same}')
    overhead = 100.0 * (distributed_s - in_process_s) / in_process_s
    print(f'{args.requests / args.generations:.1f} requests per generation: '
          f'{(distributed_s - in_process_s) / args.requests * 1e3:.2f} ms of overhead per '
          'request')
    print(f'in_process_s={in_process_s:.2f} distributed_s={distributed_s:.2f} '
          f'overhead_pct={overhead:.1f}')
    sys.exit(0 if same else 1)


if __name__ == '__main__':
    main()
