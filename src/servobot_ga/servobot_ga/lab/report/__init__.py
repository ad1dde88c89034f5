"""
An experiment's report: results.md and its PNGs, computed from the recorded run folders.

Split by job: reading.py reads run folders; analysis.py re-simulates and
measures (intervals.py holds the statistics, claims.py the verdicts);
figures.py draws; document.py writes the markdown. Nothing in the report is
edited by hand: running the experiment command again regenerates it.
"""

from __future__ import annotations

import pathlib
from typing import Dict, List, Sequence

from servobot_ga.lab.experiment import Experiment, Run
from servobot_ga.lab.plots import plot_fitness_runs
from servobot_ga.lab.protocols import PROTOCOLS, RUN_COUNTS
from servobot_ga.lab.report.analysis import (ASSESS_SEED, by_label, generality_matrix, measure_run,
                                             RunMeasures)
from servobot_ga.lab.report.claims import paper_claims
from servobot_ga.lab.report.document import markdown, ReportData
from servobot_ga.lab.report.figures import plot_matrix, plot_paths, plot_success
from servobot_ga.lab.report.family import write_family_report
from servobot_ga.lab.report.reading import read_run, RunRecord, Scenarios
from servobot_ga.lab.report.sensitivity import write_sensitivity_report

__all__ = ['write_report']


def _ordered(arms: Dict[str, List[RunMeasures]], environments: List[str]):
    return {env: arms[env] for env in environments if env in arms}


def _command(args) -> str:
    """Return the experiment command's arguments that decide what the report holds."""
    words = [f'--protocol {args.protocol}']
    for option in ('runs', 'environments', 'experiments', 'variations', 'family_layouts'):
        if getattr(args, option, None):
            words.append(f'--{option.replace("_", "-")} {getattr(args, option)}')
    return ' '.join(words)


def write_report(experiment: Experiment, runs: Sequence[Run],
                 out: str | pathlib.Path) -> pathlib.Path:
    """
    Analyse the planned runs and write the protocol's report into out.

    The paper protocols write results.md (figures in results/), the sensitivity
    protocols sensitivity.md (report/sensitivity.py), the family protocols
    family.md (report/family.py).
    """
    out = pathlib.Path(out)
    if 'sensitivity' in experiment.experiments:
        return write_sensitivity_report(experiment, runs, out, _command(experiment.args))
    if 'family' in experiment.experiments:
        return write_family_report(experiment, runs, out, _command(experiment.args))
    figures = out / 'results'
    figures.mkdir(parents=True, exist_ok=True)
    scenarios = Scenarios(experiment.params_dir)
    envs = list(experiment.environments)
    starts = experiment.protocol.assess_starts
    records: Dict[str, List[RunRecord]] = {}
    for run in runs:
        records.setdefault(run.experiment, []).append(read_run(run))
    measured = {name: _ordered(by_label([measure_run(r, scenarios, starts) for r in group]),
                               envs)
                for name, group in records.items() if name != 'combined'}
    base = measured.get('base', {})
    first = {r.label: r for r in sorted(records.get('base', []), key=lambda r: r.seed)}
    best = {}
    for env, arm in base.items():
        winner = max(arm, key=lambda m: (m.success, -m.seed))
        best[env] = next(r for r in records['base'] if r.label == env and r.seed == winner.seed)
    for name, suffix, words in (('base', '', ''), ('tall', '_tall', ' (tall)'),
                                ('pairs', '_pairs', ' (pair rules)')):
        for env in envs:
            group = [r for r in records.get(name, []) if r.label == env]
            if group:
                plot_fitness_runs([r.stats for r in group],
                                  figures / f'fitness_{env}{suffix}.png',
                                  env.replace('_', ' ') + words)
    for env, record in best.items():
        plot_paths(record.validated, scenarios.for_run(record), figures / f'paths_{env}.png',
                   env.replace('_', ' ') + f' (seed {record.seed})', ASSESS_SEED)
    if base:
        plot_success(base, figures / 'success.png', 'fresh-start success per environment')
    combined = sorted(records.get('combined', []), key=lambda r: r.seed)
    matrix, rows = None, []
    if 'generality' in experiment.experiments and len(best) == len(envs):
        designs = [best[env].validated for env in envs] + [r.validated for r in combined]
        rows = list(envs) + [f'all seven, seed {r.seed}' for r in combined]
        columns = [scenarios.for_run(first[env]) for env in envs]
        matrix = 100.0 * generality_matrix(designs, columns, starts)
        plot_matrix(matrix, rows, envs, figures / 'generality.png',
                    'generality: elites in every environment')
        if combined:
            plot_fitness_runs([r.stats for r in combined], figures / 'fitness_combined.png',
                              'all seven at once')
    timings = experiment.timings()
    minutes: Dict[str, float] = {}
    counts: Dict[str, int] = {}
    for run in runs:  # the planned runs only: a folder may hold extra ones
        key = str(run.folder.relative_to(experiment.root))
        minutes[run.experiment] = minutes.get(run.experiment, 0.0) + timings.get(key, 0) / 60
        counts[run.experiment] = counts.get(run.experiment, 0) + 1
    any_record = next(iter(first.values()), None) or next(
        r for group in records.values() for r in group)
    data = ReportData(
        command=_command(experiment.args), protocol_name=experiment.args.protocol,
        protocol=experiment.protocol,
        run_counts_per_arm={name: getattr(experiment.protocol, RUN_COUNTS[name])
                            for name in RUN_COUNTS if name in records},
        # of the arms planned (--experiments may choose a few): a cut is fewer runs of those
        protocol_counts={name: getattr(PROTOCOLS[experiment.args.protocol], RUN_COUNTS[name])
                         for name in RUN_COUNTS if name in counts},
        environments=[e for e in envs if e in base], collision_response=str(
            any_record.params.get('collision_response', 'reject')),
        base=base, tall=measured.get('tall', {}), pairs=measured.get('pairs', {}),
        claims=paper_claims(base), matrix=matrix, matrix_rows=rows,
        combined_runs=len(combined), minutes=minutes, run_counts=counts,
        recorded=(len(timings), sum(timings.values()) / 60),
        ir_lamps={env: scenarios.for_run(first[env]).arena.ir_lights.tolist()
                  for env in envs if env in first},
        companions={name: (out / f'{name}.md').exists() for name in ('sensitivity', 'family')})
    path = out / 'results.md'
    path.write_text(markdown(data))
    return path
