"""
The GA coordinator: evolves ServoBot designs, scoring each generation on workers.

    ros2 run servobot_ga coordinator --ros-args --params-file params/evolve.yaml

The generation loop runs in `Coordinator.run`, outside any callback; the
Dispatcher spins the executor while the workers' answers come in.

Ctrl-C and SIGTERM only set a flag (ros_util.install_stop_request): rclpy's own
handlers shut the context down at the signal, under whatever rcl call was
running (a publish, a log line, a service call), which then failed with
RCLError. The Dispatcher reads the flag between its waits (each at most 0.1 s)
and raises ros_util.Stopped; main checkpoints the last finished generation.
"""

from __future__ import annotations

import concurrent.futures
import math
import os
import pathlib
import sys
import time

from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from servobot_msgs.msg import GenerationStats
from servobot_sim.design_message import design_to_msg
from servobot_sim.evaluate_designs.client import Dispatcher, NoWorkersError
from servobot_sim.evaluate_designs.local_workers import LocalWorkers
from servobot_sim.model.config import ConfigError
from servobot_sim.model.evaluation import load_scenario
from servobot_sim.model.fitness import FitnessSettings
from servobot_sim.ros_util import (check_stop, declare, help_asked,
                                   LATCHED, reject_unknown_parameters, shut_down_ros,
                                   start_ros, stop_raising, Stopped)

from servobot_ga.evolution import GASettings, GeneticAlgorithm
from servobot_ga.genome import decode, GenomeLayout
from servobot_ga.run.folder import RunFolder
from servobot_ga.run.loop import evolve, kernel_rate, RunTotals
from servobot_ga.run.parameters import checked, help_text, PARAMETERS, run_folder_name
from servobot_ga.run.validation import validate_population


class Coordinator(Node):
    """Declare and check every parameter, then evolve in run()."""

    def __init__(self):
        super().__init__('coordinator')
        self.p = self._declare_parameters()
        p = self.p
        self.settings = GASettings(
            population_size=p['population_size'], generations=p['generations'],
            elitism=p['elitism'], crossover_rate=p['crossover_rate'],
            rule_mutation_rate=p['rule_mutation_rate'],
            mutation_rate_after_success=p['mutation_rate_after_success'],
            mutation_rate_before_success=p['mutation_rate_before_success'])
        self.settings.validate('coordinator parameters')
        fitness = FitnessSettings(
            sensor_off_weight=p['sensor_off_weight'], time_weight=p['time_weight'],
            goal_bonus=p['goal_bonus'], distance_weight=p['distance_weight'],
            failure_reference_cm=p['failure_reference_cm'],
            trial_combine=p['trial_combine'], rule_priority=p['rule_priority'])
        self.scenarios = [load_scenario(path, p['gaits_file'], p['sensor_base_file'], fitness,
                                        p['trials'], p['max_steps'], p['collision_response'])
                          for path in [p['environment_file']] + p['extra_environment_files']
                          if path]
        self.scenario = self.scenarios[0]
        base = self.scenario.sensor_base
        self.layout = GenomeLayout(max_light_range_cm=base.max_light_range_cm,
                                   pair_rules=p['pair_rules'])
        if base.light_range_choices != 2 ** self.layout.range_bits:
            raise ConfigError(p['sensor_base_file'], 'light_range_choices',
                              base.light_range_choices,
                              f'the genome encodes {2 ** self.layout.range_bits} choices')
        self.max_fitness = fitness.max_fitness(p['max_steps'])
        run_name = run_folder_name(p, self.scenario.arena.name)
        self.run_name = run_name
        self.folder = RunFolder(pathlib.Path(p['output_dir']).expanduser() / run_name)
        self.plotter = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix='plot')
        self.plotting: concurrent.futures.Future | None = None
        self.folder.create(p['resume'], p)
        self.ga = GeneticAlgorithm(self.settings, p['seed'], self.layout)
        if p['resume']:
            self.ga.load_state_dict(self.folder.load_checkpoint())
            if self.ga.generation > p['generations']:
                # It would only redo the validation, and leave stats.csv longer than the run.
                raise ConfigError('coordinator parameters', 'generations', p['generations'],
                                  f'the run being resumed has done {self.ga.generation} '
                                  'generations; give at least as many (more extends it)')
            self.folder.write_stats(self.ga.logbook)
            self.get_logger().info(f'resumed {self.folder.path} at generation '
                                   f'{self.ga.generation} of {p["generations"]}')
            started_for = self.folder.resumed_params.get('generations')
            if started_for is not None and started_for != p['generations']:
                # Allowed (it extends a run), but a resume that forgot its -p generations
                # would otherwise go on to the default without a word.
                self.get_logger().warning(f'the run had generations {started_for}; it goes '
                                          f'on to {p["generations"]}')
            if self.ga.done:
                self.get_logger().info('the run has done all its generations: only its '
                                       'validation runs again')
        else:
            self.checkpoint()  # generation 0: a run killed before its first one can resume
        self.stats_pub = self.create_publisher(GenerationStats, 'generation_stats', LATCHED)
        self.executor_ = SingleThreadedExecutor()
        self.executor_.add_node(self)
        self.last_problem = None  # the latest generation's, for the kernel's figure at the end
        self.local_workers = LocalWorkers(p['local_workers'], str(self.folder.path), run_name) \
            if p['local_workers'] else None
        self.dispatcher = Dispatcher(
            self, self.executor_, p['request_timeout_s'], p['no_worker_timeout_s'],
            p['batches_per_worker'], min_chunk_designs=p['min_chunk_designs'],
            verify_fraction=p['verify_fraction'], worker_group=p['worker_group'],
            private_group=self.local_workers.group if self.local_workers else None,
            dead_services=self.local_workers.dead_services if self.local_workers else None,
            seed=p['seed'], evaluate_here=p['evaluate_here'])

    def _declare_parameters(self):
        # The schema and its checks are run/parameters.py's; declare() enforces the ranges.
        values = checked({entry.name: declare(self, entry.name, entry.default,
                                              entry.description, entry.lo, entry.hi)
                          for entry in PARAMETERS})
        reject_unknown_parameters(self)  # before the run folder or any worker exists
        return values

    def run(self) -> None:
        """Evolve until the last generation; checkpoint as configured."""
        log = self.get_logger()
        names = ', '.join(s.arena.name for s in self.scenarios)
        log.info(f'evolving {self.settings.population_size} x {self.settings.generations} '
                 f'in {names}, output in {self.folder.path}')
        if self.p['min_workers']:
            found = self.dispatcher.wait_for_workers(self.p['min_workers'],
                                                     self.p['no_worker_timeout_s'])
            if not found:  # none for no_worker_timeout_s: the first generation would wait
                raise self.dispatcher.no_workers_error()  # as long again before it stops
            short = found < self.p['min_workers']  # the run goes on with fewer
            (log.warning if short else log.info)(
                f'{found} worker{"s" if found != 1 else ""} ready (waited for '
                f'{self.p["min_workers"]}' + (f' for {self.p["no_worker_timeout_s"]:g} s'
                                              if short else '') + ')')
        if self.p['evaluate_here']:
            log.info('evaluate_here: this coordinator scores a share of every generation '
                     'itself, so it does not wait for workers and never stops for lack of them')
        self.started = time.monotonic()
        self.last_progress = -math.inf
        self.first_generation, self.first_done = self.ga.generation, None
        # The generations after the last one in which a worker answered for the first
        # time: the efficiency's, as the ones before ran on fewer workers (or waited).
        self.steady, self.steady_after, self.workers_seen = RunTotals(), None, 0
        totals = evolve(self.ga, self.scenarios, self.p['seed'], self.dispatcher,
                        self.max_fitness, self._after_generation)
        log.info(f'finished in {time.monotonic() - self.started:.1f} s; best design in '
                 f'{self.folder.best_design}')
        check_stop()
        self._log_efficiency(totals)
        if self.p['validation_top']:
            check_stop()
            self.validate()

    def _log_efficiency(self, totals):
        # As bench_stack: robot-steps per second of generation time over workers x the
        # kernel's single-core rate, measured on the run's own kind of work (its last
        # generation, scored again here once the workers are idle). The generations up to
        # the last one in which a worker answered for the first time ran on fewer workers
        # or waited for them to start (seconds, against milliseconds of work): left out.
        if self.last_problem is None:
            return  # no generation run by this process
        workers = max(1, len(self.dispatcher.helpers))
        every = f'all {workers} workers' if workers > 1 else 'the worker'
        counted = self.steady
        what = f'from generation {self.steady_after + 1}, the first after {every} had answered'
        if not counted.generations:
            counted, what = totals, 'every generation, the first one of each worker included'
        problem = self.last_problem
        with stop_raising():  # computed here, with no rcl call under way
            single = kernel_rate(problem.designs, problem.seeds, problem.scenario)
        # Every worker that answered counts for the whole run: one that left meanwhile
        # lowers the figure, so the line says how many were left.
        left = len(self.dispatcher.helpers & self.dispatcher.present())
        at_end = f' ({left} at the end)' if left != workers else ''
        rate = counted.steps_per_s()
        self.get_logger().info(
            f'stack efficiency {rate / (workers * single):.2f}: '
            f'{rate / 1e6:.2f} M robot-steps/s of generation time over {counted.generations} '
            f'generation{"s" if counted.generations != 1 else ""} ({what}) on {workers} '
            f'worker{"s" if workers != 1 else ""}{at_end}, '
            'against '
            f'{single / 1e6:.2f} M/s of the kernel on one core (the last generation scored '
            'again in this process, best of 3)')

    def _after_generation(self, record, problem):
        # Runs while the workers compute the next generation. With workers = cores its
        # CPU time is taken from them, so the costly parts (a log line costs rclpy an
        # inspect of the caller, best_design.yaml a YAML dump) are kept to one per
        # progress_period_s, plus every checkpoint and the last generation.
        generation = record['generation'] + 1
        last = generation == self.settings.generations
        checkpoint = generation % self.p['checkpoint_every'] == 0 or last
        now = time.monotonic()
        report = checkpoint or now - self.last_progress >= self.p['progress_period_s']
        self._publish(record, problem, report)
        self.last_problem = problem
        if self.first_done is None:
            # The rate counts from the end of the first generation, which waits for workers.
            self.first_done, self.first_generation = now, generation
        if len(self.dispatcher.helpers) > self.workers_seen:
            self.workers_seen = len(self.dispatcher.helpers)
            self.steady, self.steady_after = RunTotals(), record['generation']
        else:
            self.steady.add(record)
        if report:
            self.last_progress = now
            eta = ''
            if now > self.first_done and generation > self.first_generation:
                rate = (generation - self.first_generation) / (now - self.first_done)
                left = (self.settings.generations - generation) / rate
                eta = f'  {rate:.2f} gen/s  {left:.0f} s left'
            # Numbered from 0, as stats.csv numbers them.
            self.get_logger().info(
                f'gen {record["generation"]}/{self.settings.generations - 1}  '
                f'best {record["best_pct"]:.1f}%  mean {record["mean_pct"]:.1f}%  '
                f'successes {record["successes"]}/{self.settings.population_size}{eta}')
        if checkpoint:
            self.checkpoint()
        if generation % self.p['plot_every'] == 0 or last:
            self._plot(self.ga.logbook[:generation], last)

    def _plot(self, logbook, last):
        # fitness.png takes matplotlib about 0.1 s, several generations' time: drawn in
        # the plot thread, the generation loop collects its answers meanwhile. A plot due
        # while the last one is being drawn is skipped; the last generation's is waited for.
        drawing = self.plotting
        if drawing is not None and (last or drawing.done()):
            self.plotting = None
            error = drawing.exception()
            if error is not None:
                self.get_logger().warning(f'fitness.png not written: {error!r}')
        if self.plotting is None:
            self.plotting = self.plotter.submit(self.folder.write_plot, logbook, self.run_name)
        if last:
            self.plotting.result()
            self.plotting = None

    def validate(self) -> None:
        # The best distinct designs of the last evaluated generation, by their fitness.
        genomes = self.ga.evaluated_population
        if genomes is None:
            return
        with stop_raising():  # computed here, with no rcl call under way
            index, result = validate_population(genomes, self.layout, self.scenario,
                                                self.p['validation_top'],
                                                self.p['validation_starts'], self.p['seed'],
                                                self.ga.evaluated_fitness)
        self.folder.write_validated_design(decode(genomes[index:index + 1], self.layout), {
            'run': self.run_name, 'reached': result.reached, 'starts': result.starts,
            'mean_steps': round(result.mean_steps, 2),
            'fitness_pct': round(result.fitness_pct, 3),
            'environment': self.p['environment_file'],
            'rule_priority': self.p['rule_priority'],
            'collision_response': self.p['collision_response']})
        self.get_logger().info(
            f'validated design: reached the target from {result.reached}/{result.starts} '
            f'fresh starts ({result.fitness_pct:.1f}% of the maximum on average): '
            f'{self.folder.validated_design}')

    def _publish(self, record, problem, write_design=True):
        # The elite, already decoded with its generation (problem.designs).
        designs = problem.designs[self.ga.current_best_index]
        self.folder.append_stats(record)
        if write_design:
            self.folder.write_best_design(designs, {
                'run': self.run_name, 'generation': record['generation'],
                'fitness': record['best'], 'fitness_pct': round(record['best_pct'], 3),
                'trials_reached_target': record['best_successes'],
                'environment': self.p['environment_file'],
                'rule_priority': self.p['rule_priority'],
                'collision_response': self.p['collision_response']})
        msg = GenerationStats()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.run_id = self.run_name
        msg.generation = record['generation']
        msg.best_fitness = record['best']
        msg.mean_fitness = record['mean']
        msg.std_fitness = record['std']
        msg.min_fitness = record['min']
        msg.max_possible_fitness = float(self.max_fitness)
        msg.successes = record['successes']
        msg.best_design = design_to_msg(designs)
        msg.robot_steps = record['robot_steps']
        msg.wall_time_s = record['wall_time_s']
        msg.message = record.get('message', '')
        self.stats_pub.publish(msg)

    def checkpoint(self) -> None:
        self.folder.save_checkpoint(self.ga.state_dict())

    def close(self) -> None:
        self.plotter.shutdown(wait=True)
        self.dispatcher.close()
        if self.local_workers is not None:
            self.local_workers.close()
            self.local_workers = None


def done(node: Coordinator) -> str:
    """Count the generations done, for a message (the GA's counter, the next one's index)."""
    count = node.ga.generation
    return f'{count} generation{"" if count == 1 else "s"}'


def resume_hint() -> str:
    """
    Say how to go on from a checkpoint.

    The advice is resume:=true, or $SERVOBOT_RESUME_HINT where a command that runs
    coordinators resumes them itself (experiment).
    """
    return os.environ.get('SERVOBOT_RESUME_HINT') or \
        'to resume, run the same command with -p resume:=true added'


def interrupted(node: Coordinator | None) -> int:
    """Checkpoint after Ctrl-C or SIGTERM and say how to resume; return the exit code."""
    if node is not None:
        node.checkpoint()
        print(f'interrupted: checkpoint after {done(node)} in '
              f'{node.folder.checkpoint}; {resume_hint()}', file=sys.stderr)
    return 0  # a stop the user asked for, with nothing lost, is a clean exit


def main(args: list[str] | None = None) -> None:
    argv = sys.argv if args is None else args
    if help_asked(argv):
        print(help_text())  # and start no run
        sys.exit(0)
    start_ros(args)  # from now on a signal is never rclpy's or Python's KeyboardInterrupt
    node: Coordinator | None = None
    code = 0
    try:
        node = Coordinator()
        node.run()
    except Stopped:
        code = interrupted(node)
    except NoWorkersError as error:
        assert node is not None  # raised by node.run()
        node.checkpoint()
        print(f'error: {error}; checkpoint after {done(node)} in '
              f'{node.folder.checkpoint}; {resume_hint()}', file=sys.stderr)
        code = 3
    except ValueError as error:
        print(f'error: {error}', file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.close()
        shut_down_ros(node)
    sys.exit(code)


if __name__ == '__main__':
    main()
