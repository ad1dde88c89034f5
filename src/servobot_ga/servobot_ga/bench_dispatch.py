"""
Benchmark: the coordinator's dispatch overhead against the same work in one process.

    ros2 run servobot_ga bench_dispatch [--generations 512] [--workers 1] [--repeats 3]

Runs the paper-sized GA (256 individuals x 3 trials, Central Mountain) from the
same seed through the coordinator's run loop, in pairs: in this process with
the kernel, then through the coordinator's Dispatcher over `--workers` local
worker processes on the ROS domain (started once). With one worker the
difference is the dispatch overhead itself (request building, serialisation,
DDS, spinning); every run must give identical statistics. The machine's speed
drifts (here by up to 1.8x over minutes, and by 10-20 % between two runs of
ten seconds each), so the two runs of a pair advance in turns, `--segment`
generations at a time (each continues its own GA, so both are still one
512-generation run), and the figure is the median pair's. The last line is
`in_process_s=<n> distributed_s=<n> overhead_pct=<n>`, of the median pair.

Before it, two `fixed cost` lines: what a generation costs over the workers
beyond the same batch in this process when it has almost no kernel work (the
population's designs at `max_steps` 1), back to back and after pauses as long
as a generation's kernel: the part of a generation's cost that does not grow
with its work (the Scaling section's o). It is not a floor for overhead_pct:
a run builds a request's scenario part and writes its output while the
workers compute, which these batches do not.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import dataclasses
import os
import re
import statistics
import sys
import tempfile
import time

import numpy as np
import rclpy
from rclpy.executors import SingleThreadedExecutor
from servobot_sim.bench_sim import random_designs, tiny_scenario_and_designs
from servobot_sim.cli import integer, parse_arguments
from servobot_sim.evaluate_designs.client import Dispatcher
from servobot_sim.evaluate_designs.local_workers import LocalWorkers
from servobot_sim.model.evaluation import load_scenario

from servobot_ga.evolution import GASettings, GeneticAlgorithm
from servobot_ga.generation import evaluate_in_process
from servobot_ga.run.loop import Evaluator, evolve, InProcess, RunTotals


def arguments(description: str, argv: list[str] | None, workers: int = 1,
              evaluate_here: bool = False, slowdown: bool = False) -> argparse.Namespace:
    """Parse a dispatch benchmark's options; --evaluate-here and --slowdown where asked."""
    parser = argparse.ArgumentParser(description=description,
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument('--environment', default='params/environments/central_mountain.yaml',
                        help='environment YAML of the GA run')
    parser.add_argument('--generations', type=integer(1), default=512, help='generations of a run')
    parser.add_argument('--population', type=integer(2), default=256, help='designs a generation')
    parser.add_argument('--workers', type=integer(1), default=workers,
                        help='local worker processes started for the benchmark' + (
                            ' (with --evaluate-here: the workers, this process one of them)'
                            if evaluate_here else ''))
    parser.add_argument('--seed', type=integer(0), default=1, help='the GA run\'s seed')
    parser.add_argument('--repeats', type=integer(1), default=3,
                        help='pairs of runs (over the workers, and the same run in this '
                             'process); the figure is the median pair\'s')
    parser.add_argument('--segment', type=integer(1), default=32,
                        help='generations each run of a pair advances in its turn')
    parser.add_argument('--batches-per-worker', type=integer(1), default=1,
                        help='the Dispatcher\'s requests per worker and generation')
    parser.add_argument('--min-chunk-designs', type=integer(1), default=8,
                        help='the Dispatcher\'s smallest request, in designs')
    if evaluate_here:  # not bench_dispatch's: its in-process run is its one worker's yardstick
        parser.add_argument('--evaluate-here', action='store_true',
                            help='this process scores a share of each generation itself, as '
                                 'one of the --workers (the coordinator\'s evaluate_here)')
    if slowdown:
        parser.add_argument('--slowdown', type=float, default=2.0,
                            help='how many times slower the slow worker is')
    parser.set_defaults(evaluate_here=False)  # for the benchmarks without the option
    args = parse_arguments(parser, (argv or sys.argv)[1:])
    if args.evaluate_here and args.workers < 2:
        parser.error('--evaluate-here makes this process one of --workers, so it needs '
                     '--workers 2 or more (one worker process at least)')
    args.scenario = load_scenario(args.environment, 'params/gaits.yaml',
                                  'params/sensor_base.yaml')
    args.settings = GASettings(population_size=args.population, generations=args.generations)
    # The node's name: the command's (bench_stack_<pid>, ...), in a node name's letters.
    args.node_name = re.sub(r'\W|^(?=\d)', '_', parser.prog.removesuffix('.py')) or 'bench'
    return args


class Segmented:
    """One GA run advanced a segment at a time; its seconds and totals summed over segments."""

    def __init__(self, args: argparse.Namespace, evaluator: Evaluator):
        self.args, self.evaluator = args, evaluator
        self.ga = GeneticAlgorithm(args.settings, args.seed)
        self.seconds = 0.0
        self.totals = RunTotals()

    def advance(self, stop: int) -> None:
        """Run on to generation `stop` (the run's settings but for where it ends)."""
        scenario = self.args.scenario
        self.ga.settings = dataclasses.replace(self.ga.settings, generations=stop)
        started = time.perf_counter()
        totals = evolve(self.ga, scenario, self.args.seed, self.evaluator,
                        scenario.fitness.max_fitness(scenario.max_steps))
        self.seconds += time.perf_counter() - started
        for field in dataclasses.fields(RunTotals):
            setattr(self.totals, field.name,
                    getattr(self.totals, field.name) + getattr(totals, field.name))


class DistributedRuns:
    """
    Local workers and a Dispatcher over them, for paired runs of the benchmark's GA.

        with DistributedRuns(args, argv) as runs:
            in_process, distributed = runs.pair()

    slowdowns: the `slowdown` parameter of the first workers (benchmarks of unequal workers).
    """

    def __init__(self, args: argparse.Namespace, argv: list[str] | None,
                 slowdowns: Sequence[float] = ()):
        self.args, self.argv, self.slowdowns = args, argv, slowdowns

    def __enter__(self) -> DistributedRuns:
        rclpy.init(args=self.argv)
        self.node = rclpy.create_node(f'{self.args.node_name}_{os.getpid()}')
        executor = SingleThreadedExecutor()
        executor.add_node(self.node)
        log_dir = tempfile.mkdtemp(prefix='bench_dispatch_')
        processes = self.args.workers - self.args.evaluate_here
        self.workers = LocalWorkers(processes, log_dir, f'bench{os.getpid()}',
                                    slowdowns=self.slowdowns)
        self.dispatcher = Dispatcher(self.node, executor,
                                     batches_per_worker=self.args.batches_per_worker,
                                     min_chunk_designs=self.args.min_chunk_designs,
                                     worker_group=self.workers.group,
                                     dead_services=self.workers.dead_services,
                                     evaluate_here=self.args.evaluate_here)
        self.dispatcher.wait_for_workers(processes, 60)
        evaluate_in_process(*tiny_scenario_and_designs())  # compile before timing
        return self

    def __exit__(self, *exc: object) -> None:
        self.workers.close()
        self.node.destroy_node()
        rclpy.try_shutdown()

    def pair(self) -> tuple[Segmented, Segmented]:
        """
        Run the GA in this process and over the workers, in turns; return both runs.

        Prints the CPU each side spent per generation of the distributed run.
        """
        d, args = self.dispatcher, self.args
        local, remote = Segmented(args, InProcess()), Segmented(args, d)
        pids = [os.getpid()] + [p.pid for p in self.workers.processes]
        cpu = [0.0] * len(pids)
        requests, compute_s, send_s = d.requests, d.compute_time_s, d.send_time_s
        d.spreads_s.clear()
        d.shares.clear()
        for stop in range(args.segment, args.generations + args.segment, args.segment):
            stop = min(stop, args.generations)
            local.advance(stop)
            before = [cpu_seconds(pid) for pid in pids]
            remote.advance(stop)
            cpu = [total + cpu_seconds(pid) - at
                   for total, pid, at in zip(cpu, pids, before)]
        g = args.generations
        self.requests = d.requests - requests
        self.cpu_s = sum(cpu)  # every process of the distributed run: coordinator and workers
        share = ' (its share of the kernel included)' if args.evaluate_here else ''
        print(f'CPU time per generation: coordinator{share} {cpu[0] / g * 1e3:.1f} ms, workers '
              f'{sum(cpu[1:]) / g * 1e3:.1f} ms; kernel in the workers '
              f'{(d.compute_time_s - compute_s) / g * 1e3:.1f} ms, in this process '
              f'{local.evaluator.compute_time_s / g * 1e3:.1f} ms; building and sending a '
              f'request: {(d.send_time_s - send_s) / max(self.requests, 1) * 1e3:.2f} ms')
        if d.spreads_s:
            names = sorted({name for share in d.shares for name in share})
            designs = ', '.join(
                f'{name.split("/")[-2] if "/" in name else name} '
                f'{statistics.median(s.get(name, 0) for s in d.shares):g}' for name in names)
            print(f'answers of a generation: {statistics.median(d.spreads_s) * 1e3:.2f} ms from '
                  f'the first to the last (median); designs per worker (median): {designs}')
        return local, remote

    def fixed_cost(self, local: Segmented, count: int = 200) -> None:
        """
        Print what a generation costs over the workers beyond its kernel, when it has almost none.

        The population's designs at max_steps 1, through the Dispatcher and in this
        process, in pairs; the difference is the cost a generation pays whatever its
        work. Measured back to back (the processes' caches and CPUs warm) and after
        a pause as long as a generation's kernel in `local`, the in-process run of a
        pair (the processes wait as in a run), each as a share of `local`'s seconds
        per generation.
        """
        args = self.args
        generation_s = local.seconds / args.generations
        kernel_s = local.evaluator.compute_time_s / args.generations
        rng = np.random.default_rng(args.seed)
        scenario = dataclasses.replace(args.scenario, max_steps=1)
        designs = random_designs(rng, args.population)
        seeds = rng.integers(0, 2**63, (args.population, scenario.trials), dtype=np.uint64)
        problem = [(designs, seeds, scenario)]
        for pause_s, when in ((0.0, 'back to back'),
                              (kernel_s, f'after {kernel_s * 1e3:.1f} ms pauses')):
            costs = []
            for _ in range(count):
                timings = {}
                # The two sides in random order, so that neither always goes first.
                for side in ('here', 'there')[::rng.choice((1, -1))]:
                    time.sleep(pause_s)
                    started = time.perf_counter()
                    if side == 'here':
                        evaluate_in_process(designs, seeds, scenario)
                    else:
                        self.dispatcher.evaluate_all(problem)
                    timings[side] = time.perf_counter() - started
                costs.append(timings['there'] - timings['here'])
            cost = statistics.median(costs)
            print(f'fixed cost of a generation over the workers ({args.population} designs at '
                  f'max_steps 1, {when}): {cost * 1e3:.2f} ms (median of {count}; quartiles '
                  f'{np.percentile(costs, 25) * 1e3:.2f}-{np.percentile(costs, 75) * 1e3:.2f}), '
                  f'{100 * cost / generation_s:.1f} % of a generation in this process',
                  flush=True)


def median_pair(pairs: Sequence[tuple]) -> tuple:
    """Return the pair (of tuples whose first entry is the figure) with the median figure."""
    return sorted(pairs, key=lambda pair: pair[0])[(len(pairs) - 1) // 2]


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
    pairs = []
    same = True
    with DistributedRuns(args, argv) as runs:
        for repeat in range(args.repeats):
            local, remote = runs.pair()
            in_process_s, distributed_s = local.seconds, remote.seconds
            same = same and same_statistics(local.ga.logbook, remote.ga.logbook)
            overhead = 100.0 * (distributed_s - in_process_s) / in_process_s
            per_request = (distributed_s - in_process_s) / runs.requests * 1e3
            print(f'pair {repeat + 1}: {args.generations} generations in {in_process_s:.2f} s '
                  f'in process, {distributed_s:.2f} s over {args.workers} worker(s): '
                  f'{overhead:.1f} %, {runs.requests / args.generations:.1f} requests per '
                  f'generation, {per_request:.2f} ms of overhead per request', flush=True)
            pairs.append((overhead, in_process_s, distributed_s, local))
        overhead, in_process_s, distributed_s, local = median_pair(pairs)
        runs.fixed_cost(local)
    print(f'statistics identical to the in-process run in every pair: {same}')
    print(f'in_process_s={in_process_s:.2f} distributed_s={distributed_s:.2f} '
          f'overhead_pct={overhead:.1f}')
    sys.exit(0 if same else 1)


if __name__ == '__main__':
    main()
