"""
The paper's experiment and its future work, through the real distributed stack.

    ros2 run servobot_ga experiment --protocol paper     # 7 environments x 5 runs x 256 x 512
    ros2 run servobot_ga experiment --protocol quick     # a few generations, for a quick look
    ros2 run servobot_ga experiment --protocol sensitivity   # one open choice at a time
    ros2 run servobot_ga experiment --protocol family    # the random family and held-out layouts

Every run is a real coordinator process (with its local workers) writing its
own run folder under --out; a run that finished is kept, one that was
interrupted resumes from its checkpoint, so the command can be stopped and
started again at any time. After the runs it analyses the recorded outputs
and writes the report (results.md and its PNGs) into --report.

Experiments (--experiments, all by default):
  base        the paper: every environment x runs
  tall        future work (a): the same with tall obstacles that block light
  generality  future work (b): every environment's elite in every environment
  combined    future work (b): one evolution over all seven environments at once
  pairs       future work (c): the controller with 6 rules on pairs of sensors added
  sensitivity each variation of variations.py (one open choice changed) x environment x runs
  family      one run per layout of params/environments/family/
  held_out    no runs: elites assessed on params/environments/family_held_out/

The paper and quick protocols run the first five, the sensitivity protocols
(sensitivity, sensitivity_quick) the sensitivity experiment, the family
protocols (family, family_quick) base, combined, family and held_out.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
import os
import pathlib
import signal

from servobot_sim.cli import integer, parse_arguments

from servobot_ga.lab import variations
from servobot_ga.lab.experiment import Experiment
from servobot_ga.lab.protocols import DOCS_PROTOCOLS, EXPERIMENTS, PROTOCOLS


def _interrupt(_signum: int, _frame: object) -> None:
    # Once: a second signal (`timeout` signals the process and then its whole group, a
    # user presses Ctrl-C twice) would break into the stop of the coordinators, which
    # takes a second and keeps their checkpoints, with a traceback.
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, signal.SIG_IGN)
    raise KeyboardInterrupt  # Experiment.run_all stops its coordinators, checkpoints kept


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[1],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument('--protocol', choices=sorted(PROTOCOLS), default='quick')
    parser.add_argument('--out', default='results/experiment',
                        help='folder of the run folders (one per protocol)')
    parser.add_argument('--report', help='folder for results.md and its PNGs '
                        '(default: docs for the paper protocol, else <out>/<protocol>/report)')
    parser.add_argument('--params', default='params',
                        help='the parameter folder: its evolve.yaml, gaits.yaml and '
                        'environments/ (relative: from here, else $SERVOBOT_ROOT, else '
                        'the installed one)')
    parser.add_argument('--environments', help='comma-separated subset of the seven '
                        '(default: the protocol\'s)')
    parser.add_argument('--experiments', help=f'comma-separated subset of {EXPERIMENTS} '
                        '(default: the protocol\'s)')
    parser.add_argument('--variations', help='sensitivity: comma-separated subset of '
                        f'{", ".join(variations.BY_NAME)} (the defaults always run)')
    parser.add_argument('--runs', type=integer(1), help='base runs per environment (protocol '
                        'default); the other arms get at most as many')
    parser.add_argument('--family-layouts', type=integer(1), default=None,
                        help='family: evolve on only the first N layouts (default: all)')
    parser.add_argument('--parallel', type=integer(1), default=1,
                        help='coordinators running at once over one shared pool of workers '
                        '(default 1: one run at a time, each with its own local workers)')
    parser.add_argument('--pool-workers', type=integer(0),
                        help='workers the experiment starts for the shared pool (with '
                        '--parallel > 1 or --worker-group; default: one per core)')
    parser.add_argument('--worker-group', default='',
                        help='worker_group of the shared pool, for workers started elsewhere '
                        '(default: experiment_<pid>, private to this command)')
    parser.add_argument('--report-only', action='store_true',
                        help='only regenerate the report from the recorded outputs')
    args = parse_arguments(parser, argv)
    if args.pool_workers is not None and args.parallel == 1 and not args.worker_group:
        parser.error('--pool-workers is the shared pool\'s, which runs only with --parallel N '
                     '(N > 1) or --worker-group; with --parallel 1 each run starts its own '
                     'local workers (local_workers in the params folder\'s evolve.yaml)')
    if args.pool_workers is None:
        args.pool_workers = os.cpu_count() or 1
    if args.parallel > 1 and not args.pool_workers and not args.worker_group:
        parser.error('--pool-workers 0 with --parallel: the pool is private to this command '
                     '(no --worker-group), so no worker could join it; give --worker-group '
                     'NAME and start workers with -p worker_group:=NAME')
    os.environ.setdefault('PYTHONUNBUFFERED', '1')
    # Both explicitly: a job that a script starts in the background (`experiment ... &`)
    # inherits SIGINT ignored, and Python then never raises KeyboardInterrupt; SIGTERM
    # (kill, timeout) stops the runs as Ctrl-C does.
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _interrupt)
    experiment = Experiment(args)
    runs = experiment.plan() if args.report_only else experiment.run_all()
    missing = [r for r in runs if not r.finished()]
    if missing:
        raise SystemExit(f'error: {len(missing)} runs have no results yet, e.g. '
                         f'{missing[0].folder}; run without --report-only')
    from servobot_ga.lab.report import write_report
    report = pathlib.Path(args.report) if args.report else (
        pathlib.Path('docs') if args.protocol in DOCS_PROTOCOLS else experiment.root / 'report')
    path = write_report(experiment, runs, report)
    print(f'report: {path}')


if __name__ == '__main__':
    main()
