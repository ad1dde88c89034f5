"""
Benchmark: robot-steps per second of the batch simulator on one core.

    ros2 run servobot_sim bench_sim [--designs 256] [--trials 3] [--repeats 5]

Scores a paper-sized generation (256 random designs x 3 trials x up to 300
steps in Central Mountain) several times and prints the best rate; the last
line is `robot_steps_per_s=<n> peak_rss_mb=<n> cpu_robot_steps_per_s=<n>`. The
first rate is per second of wall time, the figure to quote on a quiet core; the
last is per second of this process's CPU time, which a busy machine disturbs
less (it still slows a shared core's caches).
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import dataclasses
import resource
import time

import numpy as np

from servobot_sim.cli import integer, parse_arguments
from servobot_sim.model.arena import Arena, load_arena
from servobot_sim.model.design import DesignBatch
from servobot_sim.model.evaluation import evaluate_designs, Scenario
from servobot_sim.model.gaits import load_gait_table
from servobot_sim.model.paths import resolve
from servobot_sim.model.sensor_base import load_sensor_base, NUM_RULES, NUM_SENSORS


def random_designs(rng: np.random.Generator, n: int, max_range_cm: float = 434.0,
                   choices: int = 32) -> DesignBatch:
    """Return n uniformly random designs, as a random initial population decodes to."""
    return DesignBatch(
        enabled=rng.random((n, NUM_SENSORS)) < 0.5,
        heading_deg=rng.integers(0, 512, (n, NUM_SENSORS)) * (360.0 / 512),
        range_cm=(rng.integers(0, choices, (n, NUM_SENSORS)) + 1) * (max_range_cm / choices),
        rule_gait=rng.integers(0, 16, (n, NUM_RULES)))


def tiny_scenario_and_designs() -> tuple[DesignBatch, np.ndarray, Scenario]:
    """Return a file-free one-robot problem, used to compile the kernel before real work."""
    from servobot_sim.model.gaits import GaitTable
    from servobot_sim.model.sensor_base import SensorBase
    arena = Arena(name='warm_up', width_cm=300.0, height_cm=300.0,
                  obstacles=np.array([[100.0, 100.0, 130.0, 130.0]]),
                  ir_lights=np.array([[150.0, 280.0]]), uv_lights=np.array([[270.0, 160.0]]),
                  occluding_obstacles=True, start_xy=(40.0, 150.0), start_jitter_cm=10.0,
                  target_xy=(270.0, 160.0), success_radius_cm=20.0)
    gaits = GaitTable(np.tile([5.0, 0.0, 10.0, 1.0, 0.5, 3.0], (16, 1)))
    base = SensorBase(30.0, np.zeros((NUM_SENSORS, 2)), np.full(NUM_SENSORS, 30.0), 10.0,
                      434.0, 32)
    designs = random_designs(np.random.default_rng(0), 1)
    designs.enabled[:] = True
    scenario = Scenario(arena, gaits, base, trials=1, max_steps=5)
    return designs, np.zeros((1, 1), dtype=np.uint64), scenario


def compile_kernel() -> None:
    """
    Compile every kernel function, the batch ones and the live simulator's, or load them.

    numba keeps what it compiled in its cache beside kernel.py (install/'s copy),
    so the first process after a build pays it (about 40 s of one core here) and
    later ones load it (about 1 s); scripts/setup.sh calls this after a build.
    """
    from servobot_sim.model.live import LiveRobot
    designs, seeds, scenario = tiny_scenario_and_designs()
    evaluate_designs(designs, seeds, scenario)
    robot = LiveRobot(designs, scenario, 0)
    robot.sense()
    robot.step(0)


def add_batch_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of a paper-sized batch benchmark (bench_sim's, bench_lockstep's)."""
    parser.add_argument('--environment', default='params/environments/central_mountain.yaml',
                        help='environment YAML')
    parser.add_argument('--gaits', default='params/gaits.yaml', help='gait table YAML')
    parser.add_argument('--sensor-base', default='params/sensor_base.yaml',
                        help='sensor base YAML')
    parser.add_argument('--designs', type=integer(1), default=256, help='random designs a batch')
    parser.add_argument('--trials', type=integer(1), default=3, help='trials per design')
    parser.add_argument('--max-steps', type=integer(1), default=300, help='step limit of a trial')
    parser.add_argument('--seed', type=integer(0), default=1,
                        help='seed of the designs and trials')
    parser.add_argument('--collision-response', default='slide',
                        help='slide, turn_in_place or reject')


def batch_scenario(args: argparse.Namespace) -> Scenario:
    """Return the scenario of add_batch_arguments' options (the arena not yet jittered)."""
    return Scenario(load_arena(resolve(args.environment)),
                    load_gait_table(resolve(args.gaits)),
                    load_sensor_base(resolve(args.sensor_base)),
                    trials=args.trials, max_steps=args.max_steps,
                    collision_response=args.collision_response)


def random_batch(rng: np.random.Generator, scenario: Scenario,
                 designs: int) -> tuple[DesignBatch, np.ndarray, Scenario]:
    """Return one benchmark batch: random designs, their trials' seeds, a jittered arena."""
    batch = random_designs(rng, designs)
    seeds = rng.integers(0, 2**63, (designs, scenario.trials), dtype=np.uint64)
    arena = scenario.arena.jittered(rng)
    return batch, seeds, dataclasses.replace(scenario, arena=arena)


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    add_batch_arguments(parser)
    parser.add_argument('--repeats', type=integer(1), default=5,
                        help='batches scored; the best rate is the figure')
    args = parse_arguments(parser, argv)
    scenario = batch_scenario(args)
    rng = np.random.default_rng(args.seed)
    started = time.perf_counter()
    evaluate_designs(*tiny_scenario_and_designs())
    print(f'kernel ready in {time.perf_counter() - started:.2f} s (numba compile or cache load)')
    best = best_cpu = 0.0
    for repeat in range(args.repeats):
        batch = random_batch(rng, scenario, args.designs)
        started = time.perf_counter()
        cpu_started = time.process_time()
        result = evaluate_designs(*batch)
        elapsed = time.perf_counter() - started
        cpu = time.process_time() - cpu_started
        rate = result.robot_steps / elapsed
        best = max(best, rate)
        best_cpu = max(best_cpu, result.robot_steps / cpu if cpu > 0 else 0.0)
        print(f'repeat {repeat}: {args.designs} designs x {args.trials} trials, '
              f'{result.robot_steps} robot-steps in {elapsed * 1000:.1f} ms = {rate:,.0f}/s, '
              f'{int(result.trial_success.sum())} trials reached the target')
    peak_rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f'robot_steps_per_s={best:.0f} peak_rss_mb={peak_rss_mb:.1f} '
          f'cpu_robot_steps_per_s={best_cpu:.0f}')


if __name__ == '__main__':
    main()
