"""
Benchmark: what this machine's cores give a generational GA with no dispatch at all.

    ros2 run servobot_sim bench_lockstep [--processes 2] [--generations 128]

The ceiling of issue 16's stack efficiency on this machine. A generation is a
bench_sim batch (256 random designs x 3 trials x up to 300 steps, Central
Mountain), scored two ways in turns of `--segment` generations: whole, in this
process, with the other cores idle (the single-core figure); and in lockstep,
cut into `--processes` equal parts that as many forked processes score at once,
each generation starting when the last part of the one before is in, as a
generational GA's workers do. The parts go and come back over pipes, a few
tens of microseconds: no ROS, no messages, no GA. So the lockstep's time is the
kernels' alone, with what running them side by side costs them and the wait
for a generation's slowest part.

The last line is `lockstep_efficiency=<ratio> kernel_cpu_ratio=<ratio>`: the
lockstep's robot-steps per second over processes x the single-core figure, and
the lockstep's kernel CPU seconds over the single-core run's on the same work
(above 1: the kernels run slower side by side). With `--processes` = cores, a
stack's efficiency cannot beat the first figure, whatever its dispatch.
Results must equal the single-core run's (exit 1 otherwise).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import multiprocessing
from multiprocessing.connection import Connection
import os
import sys
import time

import numpy as np

from servobot_sim.bench_sim import (add_batch_arguments, batch_scenario, random_batch,
                                    tiny_scenario_and_designs)
from servobot_sim.cli import integer, parse_arguments
from servobot_sim.model.design import DesignBatch
from servobot_sim.model.evaluation import evaluate_designs, Scenario

Batch = tuple[DesignBatch, np.ndarray, Scenario]


def part_of(batch: Batch, part: int, parts: int) -> Batch:
    """Return part `part` of `parts` near-equal parts of a batch's designs (and their seeds)."""
    designs, seeds, scenario = batch
    size, extra = divmod(len(designs), parts)
    lo = part * size + min(part, extra)  # np.array_split's cut: the first `extra` one larger
    hi = lo + size + (part < extra)
    return designs[lo:hi], seeds[lo:hi], scenario


def score(batch: Batch) -> tuple[np.ndarray, int, float]:
    """Score a batch; return its fitness, robot-steps and the kernel's CPU seconds."""
    started = time.thread_time()
    result = evaluate_designs(*batch)
    return result.fitness, result.robot_steps, time.thread_time() - started


def serve_parts(batches: Sequence[Batch], part: int, parts: int, line: Connection) -> None:
    """Score this process's part of each generation the pipe names (a lockstep process)."""
    while (generation := line.recv()) is not None:
        line.send(score(part_of(batches[generation], part, parts)))


class Lockstep:
    """Forked processes that score a generation's parts at once; `with`-able."""

    def __init__(self, batches: Sequence[Batch], processes: int):
        context = multiprocessing.get_context('fork')  # the batches and the loaded kernel
        self.lines, self.processes = [], []
        for part in range(processes):
            here, there = context.Pipe()
            process = context.Process(target=serve_parts, args=(batches, part, processes, there),
                                      daemon=True)
            process.start()
            self.lines.append(here)
            self.processes.append(process)

    def __enter__(self) -> Lockstep:
        return self

    def __exit__(self, *exc: object) -> None:
        for line in self.lines:
            line.send(None)
        for process in self.processes:
            process.join(10)

    def score(self, generation: int) -> tuple[np.ndarray, int, float]:
        """Score a generation in parts at once: fitness, robot-steps, the parts' CPU seconds."""
        for line in self.lines:
            line.send(generation)
        answers = [line.recv() for line in self.lines]
        return (np.concatenate([fitness for fitness, _, _ in answers]),
                sum(steps for _, steps, _ in answers), sum(cpu for _, _, cpu in answers))


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    add_batch_arguments(parser)
    parser.add_argument('--processes', type=integer(1, 64), default=os.cpu_count() or 1,
                        help='processes scoring a generation\'s parts at once (by default '
                             'this machine\'s cores)')
    parser.add_argument('--generations', type=integer(1), default=128,
                        help='generations, each scored both ways')
    parser.add_argument('--segment', type=integer(1), default=16,
                        help='generations a turn (the machine\'s speed drifts)')
    args = parse_arguments(parser, argv)
    cores = os.cpu_count() or 1
    if args.processes > cores:
        print(f'note: {args.processes} processes on {cores} cores take turns, so the figure '
              'is not what these cores give a stack', flush=True)
    scenario = batch_scenario(args)
    rng = np.random.default_rng(args.seed)
    batches = [random_batch(rng, scenario, args.designs) for _ in range(args.generations)]
    evaluate_designs(*tiny_scenario_and_designs())  # compile or load before the fork
    wall = {'single': 0.0, 'lockstep': 0.0}
    cpu = dict(wall)
    steps = {'single': 0, 'lockstep': 0}
    same = True
    with Lockstep(batches, args.processes) as lockstep:
        for segment, first in enumerate(range(0, args.generations, args.segment)):
            generations = range(first, min(first + args.segment, args.generations))
            fitness: dict[str, list[np.ndarray]] = {}
            ways = ('single', 'lockstep') if segment % 2 == 0 else ('lockstep', 'single')
            for way in ways:  # in turns, each way first every other segment
                fitness[way] = []
                started = time.perf_counter()
                for generation in generations:
                    scores, robot_steps, seconds = (
                        score(batches[generation]) if way == 'single'
                        else lockstep.score(generation))
                    fitness[way].append(scores)
                    steps[way] += robot_steps
                    cpu[way] += seconds
                wall[way] += time.perf_counter() - started
            same = same and all(np.array_equal(a, b) for a, b in
                                zip(fitness['single'], fitness['lockstep']))
    single = steps['single'] / wall['single']
    print(f'single core: {steps["single"]} robot-steps in {wall["single"]:.2f} s = '
          f'{single / 1e6:.3f} M/s; kernel CPU {cpu["single"]:.2f} s')
    rate = steps['lockstep'] / wall['lockstep']
    print(f'lockstep over {args.processes} processes: {wall["lockstep"]:.2f} s = '
          f'{rate / 1e6:.3f} M/s; kernel CPU {cpu["lockstep"]:.2f} s, '
          f'{cpu["lockstep"] / cpu["single"]:.2f} times the single core\'s on the same work '
          f'(above 1: the kernels run slower side by side) ({args.generations} generations '
          f'of {args.designs} designs, in turns of {args.segment})')
    print(f'results identical to the single-core run: {same}')
    print(f'lockstep efficiency: {rate / 1e6:.3f} / ({args.processes} x {single / 1e6:.3f}) '
          'M/s, the ceiling of a stack\'s efficiency on this many of these cores')
    print(f'lockstep_efficiency={rate / (args.processes * single):.3f} '
          f'kernel_cpu_ratio={cpu["lockstep"] / cpu["single"]:.3f}')
    sys.exit(0 if same and steps['single'] == steps['lockstep'] else 1)


if __name__ == '__main__':
    main()
