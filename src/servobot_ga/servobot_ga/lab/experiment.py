"""
An experiment's runs: planned from its protocol, each run as a coordinator process.

A run that finished is kept, one that was interrupted resumes from its
checkpoint. The experiment command (experiment_command.py) runs the plan and
then writes the report (report/), which reads the runs through Experiment and
Run.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import time
from typing import Any, TYPE_CHECKING

import yaml
from servobot_sim.cli import cli_error
from servobot_sim.model.paths import resolve

from servobot_ga.lab import variations
from servobot_ga.lab.protocols import EXPERIMENTS, FAMILY_FOLDER, PAIR_RULES, PROTOCOLS, RUN_COUNTS
from servobot_ga.run.folder import RunFolder

# How an interrupted experiment resumes; its coordinators say so too (in place of their
# own advice, resume:=true, which the experiment gives them itself).
RESUME_HINT = 'run the same command again to resume'

if TYPE_CHECKING:
    from servobot_sim.evaluate_designs.local_workers import LocalWorkers


def coordinator_executable() -> list[str]:
    """Return the command of the coordinator (what `ros2 run servobot_ga coordinator` runs)."""
    here = pathlib.Path(sys.argv[0]).resolve().parent
    candidate = here / 'coordinator'
    if candidate.exists():
        return [str(candidate)]
    return [sys.executable, '-m', 'servobot_ga.coordinator_node']


@dataclasses.dataclass
class Run:
    """One coordinator run of the experiment."""

    experiment: str
    label: str
    seed: int
    environment_files: list
    folder: pathlib.Path
    pair_rules: int = 0
    variation: str = ''  # sensitivity: the variation's name
    parameters: tuple = ()  # further coordinator parameters (name, value)
    gaits_file: str = ''  # empty: the params folder's gaits.yaml

    @property
    def files(self) -> RunFolder:
        """Return the run folder's files, named where the coordinator writes them."""
        return RunFolder(self.folder)

    def finished(self) -> bool:
        return self.files.validated_design.exists()


class Experiment:
    """Plan the runs and run what is missing (the command then writes the report)."""

    def __init__(self, args):
        self.args = args
        self.protocol = PROTOCOLS[args.protocol]
        if args.runs:
            # --runs sets the base runs; no other arm gets more than it has.
            counts = {field: min(getattr(self.protocol, field), args.runs)
                      for field in RUN_COUNTS.values()}
            self.protocol = dataclasses.replace(self.protocol, **dict(counts, runs=args.runs))
        self.root = pathlib.Path(args.out) / args.protocol
        # Found as the nodes find theirs (cwd, $SERVOBOT_ROOT, installed), so that the
        # command runs from any directory.
        self.params_dir = resolve(args.params)
        self.environments = args.environments.split(',') if args.environments \
            else self.protocol.environments
        self.experiments = args.experiments.split(',') if args.experiments \
            else self.protocol.experiments
        for name in self.experiments:
            if name not in EXPERIMENTS:
                cli_error(f'unknown experiment {name!r} (one of {", ".join(EXPERIMENTS)})')
        try:
            self.variations = variations.select(getattr(args, 'variations', None))
        except ValueError as error:
            cli_error(f'--variations: {error}')
        self.timings_path = self.root / 'timings.json'
        self.elapsed_path = self.root / 'elapsed.json'
        self.group = args.worker_group or f'experiment_{os.getpid()}'

    def environment_file(self, name: str, tall: bool = False,
                         variation: variations.Variation | None = None) -> str:
        source = self.params_dir / 'environments' / f'{name}.yaml'
        if not source.exists():
            known = sorted(f.stem for f in source.parent.glob('*.yaml'))
            cli_error(f'environment {name!r}: no file {source} (one of {", ".join(known)})')
        if variation is not None and variation.changes_environment:
            data = variations.environment_data(variation, yaml.safe_load(source.read_text()))
            return self._derived(pathlib.Path('environments') / variation.name / f'{name}.yaml',
                                 data)
        if not tall:
            return str(source.resolve())
        # Tall obstacles: the same layout with occluding_obstacles: true.
        data = yaml.safe_load(source.read_text())
        data['name'] = f'{name}_tall'
        data['title'] = f'{data.get("title", name)} (tall obstacles)'
        data['occluding_obstacles'] = True
        return self._derived(pathlib.Path('environments') / f'{name}_tall.yaml', data)

    def gaits_file(self, variation: variations.Variation) -> str:
        """Return the gait file a variation runs with (written when it scales the gaits)."""
        source = self.params_dir / 'gaits.yaml'
        if not variation.changes_gaits:
            return str(source.resolve())
        data = variations.gait_data(variation, yaml.safe_load(source.read_text()))
        return self._derived(pathlib.Path('gaits') / f'{variation.name}.yaml', data)

    def _derived(self, relative, data):
        """Write a derived parameter file under the protocol's folder (when it changed)."""
        target = self.root / relative
        target.parent.mkdir(parents=True, exist_ok=True)
        text = yaml.safe_dump(data, sort_keys=False)
        if not target.exists() or target.read_text() != text:
            target.write_text(text)
        return str(target.resolve())

    def layout_files(self, folder: str) -> list[pathlib.Path]:
        """Return the environment files of a layout folder (params/environments/<folder>/)."""
        files = sorted((self.params_dir / 'environments' / folder).glob('*.yaml'))
        if not files:
            raise SystemExit(f'error: no environment files in '
                             f'{self.params_dir / "environments" / folder}')
        return files

    def plan(self) -> list[Run]:
        """
        Return the runs in the order they are run.

        Seed-major, so that a protocol stopped early has the same runs in every
        environment: the base experiment first, then the tall-obstacle and
        pair-rule arms alternately seed by seed (the compared arms stay equal),
        then the combined evolution.
        """
        wanted = [e for e in ('base', 'tall', 'pairs') if e in self.experiments
                  or (e == 'base' and 'generality' in self.experiments)]
        runs = []
        for k in range(self.protocol.runs):
            runs += [self._run('base', env, k) for env in self.environments
                     if 'base' in wanted]
        for k in range(max(self.protocol.tall_runs, self.protocol.pairs_runs)):
            for experiment in ('tall', 'pairs'):
                if experiment in wanted and k < getattr(self.protocol,
                                                        RUN_COUNTS[experiment]):
                    runs += [self._run(experiment, env, k) for env in self.environments]
        if 'combined' in self.experiments:
            files = [self.environment_file(env) for env in self.environments]
            for k in range(self.protocol.combined_runs):
                runs.append(Run('combined', 'all_seven', 1000 + k, files,
                                self.root / 'combined' / f'run{k}'))
        if 'family' in self.experiments:
            for k in range(self.protocol.family_runs):
                runs += [Run('family', path.stem, 1000 + k, [str(path.resolve())],
                             self.root / 'family' / path.stem / f'run{k}')
                         for path in self.layout_files(FAMILY_FOLDER)[:self.args.family_layouts]]
        if 'sensitivity' in self.experiments:
            # Seed-major, then variation by variation: stopped early, every variation
            # has the same seeds.
            for k in range(self.protocol.runs):
                for variation in self.variations:
                    runs += [self._variation_run(variation, env, k)
                             for env in self.environments]
        return runs

    def _variation_run(self, variation, env, k):
        return Run('sensitivity', env, 1000 + k,
                   [self.environment_file(env, variation=variation)],
                   self.root / 'sensitivity' / variation.name / env / f'run{k}',
                   variation=variation.name, parameters=variation.parameters,
                   gaits_file=self.gaits_file(variation))

    def _run(self, experiment, env, k):
        return Run(experiment, env, 1000 + k, [self.environment_file(env, experiment == 'tall')],
                   self.root / experiment / env / f'run{k}',
                   PAIR_RULES if experiment == 'pairs' else 0)

    def command(self, run: Run) -> list[str]:
        p = self.protocol
        extra = '[' + ', '.join(run.environment_files[1:]) + ']' if len(
            run.environment_files) > 1 else "['']"
        resume = run.files.checkpoint.exists()
        gaits = run.gaits_file or str((self.params_dir / 'gaits.yaml').resolve())
        return coordinator_executable() + [
            '--ros-args', '--params-file', str(self.params_dir / 'evolve.yaml'),
            '-p', f'gaits_file:={gaits}',
            '-p', f'environment_file:={run.environment_files[0]}',
            '-p', f'extra_environment_files:={extra}',
            '-p', f'output_dir:={run.folder.parent}', '-p', f'run_name:={run.folder.name}',
            '-p', f'seed:={run.seed}', '-p', f'population_size:={p.population_size}',
            '-p', f'generations:={p.generations}', '-p', f'trials:={p.trials}',
            '-p', f'resume:={"true" if resume else "false"}',
            '-p', f'validation_starts:={p.assess_starts}',
            '-p', f'pair_rules:={run.pair_rules}',
            # fitness.png once at the end: the report draws its own figures
            '-p', f'plot_every:={p.generations}',
            '--log-level', 'warn'] + [
                word for name, value in run.parameters for word in ('-p', f'{name}:={value}')
        ] + self.pool_parameters()

    def pool_parameters(self) -> list[str]:
        """Return the coordinator's parameters when runs share the experiment's pool."""
        if self.args.parallel <= 1 and not self.args.worker_group:
            return []
        return ['-p', 'local_workers:=0', '-p', f'worker_group:={self.group}',
                '-p', 'min_workers:=1']

    def timings(self) -> dict[str, float]:
        if self.timings_path.exists():
            return json.loads(self.timings_path.read_text())
        return {}

    def record_time(self, run: Run, seconds: float) -> None:
        timings = self.timings()
        key = str(run.folder.relative_to(self.root))
        timings[key] = timings.get(key, 0.0) + seconds
        self.timings_path.parent.mkdir(parents=True, exist_ok=True)
        self.timings_path.write_text(json.dumps(timings, indent=1, sort_keys=True))

    def elapsed(self) -> dict[str, Any]:
        """Return the wall clock of the commands that ran runs: {'seconds', 'commands'}."""
        if self.elapsed_path.exists():
            return json.loads(self.elapsed_path.read_text())
        return {'seconds': 0.0, 'commands': 0}

    def record_elapsed(self, seconds: float) -> None:
        elapsed = self.elapsed()
        elapsed = {'seconds': elapsed['seconds'] + seconds, 'commands': elapsed['commands'] + 1}
        self.elapsed_path.parent.mkdir(parents=True, exist_ok=True)
        self.elapsed_path.write_text(json.dumps(elapsed, indent=1))

    def run_all(self) -> list[Run]:
        runs = self.plan()
        todo = [r for r in runs if not r.finished()]
        print(f'{len(runs)} run{"" if len(runs) == 1 else "s"} planned, '
              f'{len(runs) - len(todo)} already finished, '
              f'{len(todo)} to run ({self.args.protocol} protocol: '
              f'{self.protocol.population_size} x {self.protocol.generations})', flush=True)
        started = time.monotonic()
        pool = self.start_pool() if todo else None
        if todo and self.pool_parameters() and pool is None:
            print(f'the runs wait for workers of group {self.group} started elsewhere: '
                  f'{self.worker_command()}', flush=True)
        elif todo and pool is not None:
            print(f'the runs share a pool of {self.args.pool_workers} local workers, group '
                  f'{self.group} (workers elsewhere join it: {self.worker_command()})',
                  flush=True)
        queue = list(todo)
        running: dict[subprocess.Popen, tuple[Run, float]] = {}  # Popen -> (run, started at)
        done = 0
        try:
            while queue or running:
                while queue and len(running) < max(1, self.args.parallel):
                    run = queue.pop(0)
                    if run.folder.exists() and not run.files.checkpoint.exists():
                        shutil.rmtree(run.folder)  # it died before its first checkpoint
                    run.folder.parent.mkdir(parents=True, exist_ok=True)
                    running[subprocess.Popen(self.command(run), env=dict(
                        os.environ, SERVOBOT_RESUME_HINT=RESUME_HINT))] = (run, time.monotonic())
                time.sleep(0.2)
                for process in [p for p in running if p.poll() is not None]:
                    run, t0 = running.pop(process)
                    self.record_time(run, time.monotonic() - t0)
                    if process.returncode != 0:
                        print(f'error: the coordinator for {run.folder} exited with '
                              f'{process.returncode}{self.advice(process.returncode)}',
                              file=sys.stderr, flush=True)
                        # Its code, as the coordinator's (3: no worker); a signal's: 1.
                        raise SystemExit(process.returncode if process.returncode > 0 else 1)
                    if not run.finished():  # stopped by a signal of its own, checkpoint kept
                        raise SystemExit(f'interrupted: the coordinator for {run.folder} '
                                         f'stopped early; {RESUME_HINT}')
                    done += 1
                    elapsed = time.monotonic() - started
                    left = elapsed / done * (len(todo) - done)
                    print(f'[{done}/{len(todo)}] {run.experiment} {run.label} seed {run.seed}: '
                          f'{time.monotonic() - t0:.1f} s; {elapsed / 60:.1f} min so far, '
                          f'about {left / 60:.1f} min left', flush=True)
        except KeyboardInterrupt:
            # One write, the newline in it (its coordinators write to the same terminal).
            sys.stdout.write(f'interrupted: {RESUME_HINT}\n')
            sys.stdout.flush()
            raise SystemExit(130)
        finally:
            for process, (run, t0) in running.items():
                process.send_signal(signal.SIGINT)
            for process, (run, t0) in running.items():
                process.wait()
                self.record_time(run, time.monotonic() - t0)
            if pool is not None:
                pool.close()
            if todo:
                self.record_elapsed(time.monotonic() - started)
        return runs

    def worker_command(self) -> str:
        """Return the command that starts a worker of the runs' group, in both installs."""
        group = f'--ros-args -p worker_group:={self.group}'
        return (f'install/servobot_sim/lib/servobot_sim/worker {group}, or ros2 run '
                f'servobot_sim worker {group}')

    def advice(self, code: int) -> str:
        """Say what to do about a coordinator exit code 3 (no worker), in this command's terms."""
        if code != 3:
            return ''
        if self.pool_parameters():  # the runs share the experiment's pool
            where = (f'start workers of group {self.group} ({self.worker_command()}), or '
                     'give --pool-workers N')
        else:  # each run starts its own local workers
            where = 'start workers, or give local_workers > 0 in the params folder\'s evolve.yaml'
        return f' (no worker): {where}; then {RESUME_HINT}'

    def start_pool(self) -> LocalWorkers | None:
        """Start the shared pool's local workers (None when runs do not share a pool)."""
        if not self.pool_parameters() or not self.args.pool_workers:
            return None
        from servobot_sim.evaluate_designs.local_workers import LocalWorkers
        self.root.mkdir(parents=True, exist_ok=True)
        return LocalWorkers(self.args.pool_workers, str(self.root), 'pool', group=self.group)
