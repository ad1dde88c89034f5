"""
Benchmark: how much of the kernel's speed the whole distributed stack keeps.

    ros2 run servobot_ga bench_stack [--generations 512] [--workers <cores>] [--repeats 3]
    ros2 run servobot_ga bench_unequal [--generations 512] [--slowdown 2] [--repeats 3]

bench_stack runs the paper-sized GA (256 x 3 trials x 300 steps, Central
Mountain, seed 1) over `--workers` local workers (default: one per core),
then replays the same run in this process, where it times the kernel alone
on one core on exactly the same work. The last line is
`stack_efficiency=<ratio>`: robot-steps per second of generation time,
divided by workers x the kernel's single-core robot-steps per second.

bench_unequal does the same with two workers of which one idles after each
request as long as it computed (`slowdown` 2: a machine at half speed). The
capacity of the pair is the kernel's single-core figure x (1 + 1/slowdown);
the last line is `unequal_efficiency=<ratio>`, generation throughput over that
capacity. Both runs must give the in-process run's statistics. Each repeat is
a distributed run and its in-process replay, advancing in turns `--segment`
generations at a time (the machine's speed drifts); the figure is the median
repeat's.

With `--evaluate-here` the coordinator is one of the `--workers` (the
coordinator's evaluate_here: a share scored in this process's own thread),
beside one worker process fewer; in bench_unequal it is the full-speed one.
"""

from __future__ import annotations

import os
import sys

from servobot_ga.bench_dispatch import arguments, DistributedRuns, median_pair, same_statistics


def _measure(args, argv, slowdowns=()):
    """Return [(distributed robot-steps/s, single-core kernel robot-steps/s)] and sameness."""
    rates = []
    same = True
    with DistributedRuns(args, argv, slowdowns) as runs:
        for repeat in range(args.repeats):
            local, remote = runs.pair()
            seconds, totals = remote.seconds, remote.totals
            single = local.totals.robot_steps / local.evaluator.compute_time_s
            same = same and same_statistics(local.ga.logbook, remote.ga.logbook)
            print(f'repeat {repeat + 1}: over {args.workers} workers '
                  f'({len(runs.dispatcher.helpers)} answered) {args.generations} generations '
                  f'in {seconds:.2f} s, {totals.robot_steps} robot-steps in '
                  f'{totals.generation_time_s:.2f} s of generation time = '
                  f'{totals.steps_per_s() / 1e6:.3f} M/s; the kernel alone on one core, '
                  f'same run in this process: {single / 1e6:.3f} M/s', flush=True)
            if not slowdowns:
                # With workers = cores the run's CPU seconds fit in cores x its wall time,
                # so the efficiency is at most the kernel's seconds (in process, on the same
                # work) over all the CPU seconds of the distributed run. (A slowed worker
                # idles, so bench_unequal has no such bound.)
                kernel_s = local.evaluator.compute_time_s
                if runs.cpu_s > 0:
                    print(f'CPU bound: the kernel alone needs {kernel_s:.2f} s of the '
                          f'{runs.cpu_s:.2f} s of CPU the distributed run used, a share of '
                          f'{kernel_s / runs.cpu_s:.3f}: with workers = cores the efficiency '
                          'cannot pass about that', flush=True)
                else:  # the processes' CPU time is counted in clock ticks (10 ms)
                    print('CPU bound: the run was too short for its CPU time to be counted',
                          flush=True)
            rates.append((totals.steps_per_s(), single))
    print(f'statistics identical to the in-process run in every repeat: {same}')
    return rates, same


def main(argv: list[str] | None = None) -> None:
    args = arguments(__doc__.splitlines()[1], argv, workers=os.cpu_count() or 1,
                     evaluate_here=True)
    rates, same = _measure(args, argv)
    efficiency = median_pair([(rate / (args.workers * single),) for rate, single in rates])[0]
    print(f'stack_efficiency={efficiency:.3f}')
    sys.exit(0 if same else 1)


def unequal_main(argv: list[str] | None = None) -> None:
    args = arguments('Benchmark: the whole stack with two workers, one of them slower '
                     '(--slowdown).', argv, workers=2, evaluate_here=True, slowdown=True)
    args.workers = 2
    slowdown = args.slowdown
    rates, same = _measure(args, argv, slowdowns=(slowdown,))
    share = 1.0 + 1.0 / slowdown  # the pair's capacity in single-core kernels
    efficiency, median_capacity = median_pair(
        [(rate / (single * share), single * share) for rate, single in rates])
    print(f'capacity of the two workers (median repeat): {median_capacity / 1e6:.3f} M '
          'robot-steps/s')
    print(f'unequal_efficiency={efficiency:.3f}')
    sys.exit(0 if same else 1)


if __name__ == '__main__':
    main()
