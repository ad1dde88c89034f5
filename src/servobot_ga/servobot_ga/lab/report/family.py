"""
The family protocol's report: evolution on random layouts, and generality on held-out ones.

- The family experiment evolves one run per layout of params/environments/family/;
  each validated elite is measured in its own layout (analysis.measure_run) and
  their fresh-start success is drawn as a histogram, with the hand-drawn Random
  layouts' specialists (the base runs at the same sizes) marked in it.
- The held-out question: the specialists of the seven hand-drawn environments,
  the combined evolution's elite and every family elite are assessed from fresh
  starts (GENERALITY_SEED) on each layout of params/environments/family_held_out/,
  which no evolution saw.
"""

from __future__ import annotations

import dataclasses
import pathlib
from typing import Dict, List, Sequence, TYPE_CHECKING

import numpy as np
from servobot_sim.model.sensor_base import SENSOR_NAMES

from servobot_ga.lab.report.analysis import (ASSESS_SEED, GENERALITY_SEED,
                                             generality_matrix, measure_run, RunMeasures)
from servobot_ga.lab.report.figures import plot_family_histograms, plot_matrix
from servobot_ga.lab.report.intervals import Interval, mean_interval
from servobot_ga.lab.report.reading import docs_link, read_run, RunRecord, Scenarios
from servobot_ga.lab.report.sensitivity import size_words, wall_time_sentence

if TYPE_CHECKING:
    from servobot_ga.lab.experiment import Experiment, Run

RANDOM_LAYOUTS = ('random_one', 'random_two', 'random_three')


@dataclasses.dataclass
class FamilyResult:
    """What the family report shows, measured."""

    family: List[RunMeasures]  # one per family run, in its own layout
    specialists: Dict[str, RunMeasures]  # hand-drawn environment -> its run, in its own
    combined_own: List[float]  # per combined run: mean success over the hand-drawn seven
    rows: List[str]  # designs assessed on the held-out layouts
    held_out: List[str]  # held-out layout names
    matrix: np.ndarray  # success share, rows x held-out layouts
    minutes: Dict[str, float]
    counts: Dict[str, int]


def _held_out_mean(values: np.ndarray) -> Interval:
    return mean_interval(list(values), 0.0, 1.0)


def measure_family(experiment: Experiment, runs: Sequence[Run], starts: int) -> FamilyResult:
    """Measure the family protocol's runs and assess its elites on the held-out layouts."""
    from servobot_ga.lab.protocols import HELD_OUT_FOLDER
    scenarios = Scenarios(experiment.params_dir)
    records: Dict[str, List[RunRecord]] = {}
    for run in runs:
        records.setdefault(run.experiment, []).append(read_run(run))
    family = [measure_run(r, scenarios, starts) for r in records.get('family', [])]
    base = sorted(records.get('base', []), key=lambda r: r.seed)
    specialists: Dict[str, RunRecord] = {}
    for record in base:  # the first run of each environment (the protocol has one)
        specialists.setdefault(record.label, record)
    measured = {env: measure_run(r, scenarios, starts) for env, r in specialists.items()}
    combined = sorted(records.get('combined', []), key=lambda r: r.seed)
    combined_own = []
    for record in combined:
        own = [scenarios.for_run(record, f) for f in record.environment_files]
        combined_own.append(float(generality_matrix([record.validated], own, starts).mean()))
    rows = ([f'specialist {env}' for env in specialists]
            + [f'all seven, seed {r.seed}' for r in combined]
            + [f'family {r.label}' for r in records.get('family', [])])
    designs = ([r.validated for r in specialists.values()] + [r.validated for r in combined]
               + [r.validated for r in records.get('family', [])])
    held_out_files = experiment.layout_files(HELD_OUT_FOLDER)
    reference = next(r for group in records.values() for r in group)
    columns = [scenarios.for_run(reference, str(path.resolve())) for path in held_out_files]
    matrix = generality_matrix(designs, columns, starts) if designs else np.zeros((0, 0))
    timings = experiment.timings()
    minutes: Dict[str, float] = {}
    counts: Dict[str, int] = {}
    for run in runs:
        key = str(run.folder.relative_to(experiment.root))
        minutes[run.experiment] = minutes.get(run.experiment, 0.0) + timings.get(key, 0) / 60
        counts[run.experiment] = counts.get(run.experiment, 0) + 1
    return FamilyResult(family, measured, combined_own, rows,
                        [path.stem for path in held_out_files], matrix, minutes, counts)


def _pct(share: float) -> str:
    return f'{100 * share:.0f}'


def markdown(experiment: Experiment, d: FamilyResult, command: str, out: pathlib.Path) -> str:
    """Return family.md, to be written into out."""
    p = experiment.protocol
    layouts_png = docs_link(out, experiment.params_dir, 'environments/family.png')
    own = np.array([m.success for m in d.family])
    total = sum(d.minutes.values())
    lines = [
        '# A family of random arenas: evolution on 20 layouts, generality on held-out ones', '',
        f'Generated by `ros2 run servobot_ga experiment {command}` from the recorded run '
        'folders; do not edit by hand (`--report-only` regenerates it). Sizes: '
        f'**{p.population_size} individuals x {p.generations} generations** x {p.trials} '
        'trials, smaller than the paper\'s 256 x 512, '
        f'{size_words(experiment.args.protocol, 20)} '
        '(README, "A family of random arenas"); '
        f'{p.family_runs} run per family layout, {p.runs} run per hand-drawn environment (the '
        f'specialists) and {p.combined_runs} evolution over all seven at once, run k with seed '
        f'1000 + k. The layouts are `params/environments/family/` (`make_arenas --seed 1 '
        '--count 20`) and the held-out ones `params/environments/family_held_out/` '
        '(`--seed 2 --count 10`, never evolved on); see '
        f'[environments/family.png]({layouts_png}).', '',
        f'Every validated elite is measured from {p.assess_starts} fresh starts (seed '
        f'{ASSESS_SEED}) in its own layout, and from {p.assess_starts} other fresh starts '
        f'(seed {GENERALITY_SEED}) in each held-out layout, each start with freshly jittered '
        'obstacles; success is the share reaching the target.', '',
        wall_time_sentence(experiment, sum(d.counts.values()), total) + ' Summed per '
        'experiment: ' + ', '.join(f'{name} {d.counts[name]} runs {m:.1f} min'
                                   for name, m in d.minutes.items()) + '.', '',
        '## Fresh-start success of the elites evolved on the family', '',
        '![](family/histogram.png)', '']
    if len(own):
        lines += [
            f'Over the {len(own)} family layouts the validated elites reach the target from '
            f'{mean_interval(list(own), 0.0, 1.0).text()} % of fresh starts (mean [95 % CI] '
            f'over layouts; median {100 * float(np.median(own)):.0f} %, range '
            f'{_pct(own.min())}–{_pct(own.max())} %; {int((own < 0.1).sum())} below 10 %, '
            f'{int((own >= 0.9).sum())} at 90 % or more).', '']
    lines += ['Where the hand-drawn Random layouts fall among the family (their specialists, '
              'evolved at the same sizes):', '',
              '| hand-drawn layout | its specialist\'s success % | family elites with lower '
              'success | with higher |', '|---|---|---|---|']
    for env in RANDOM_LAYOUTS:
        if env in d.specialists:
            value = d.specialists[env].success
            lines.append(f'| {env} | {_pct(value)} | {int((own < value).sum())}/{len(own)} | '
                         f'{int((own > value).sum())}/{len(own)} |')
    lines += ['', '### Per family layout', '',
              '| family layout | success % | generation-0 best % | sensors on |',
              '|---|---|---|---|']
    for m in d.family:
        lines.append(f'| {m.label} | {_pct(m.success)} | {_pct(m.gen0_success)} | '
                     f'{", ".join(SENSOR_NAMES[k] for k in m.sensors) or "none"} |')
    lines += [
        '', '## Generality on the held-out layouts', '',
        'Each design (rows) assessed on each held-out layout (columns), % of fresh starts '
        'reaching the target. The specialists are the validated elites of the hand-drawn '
        'environments\' runs at these sizes; "all seven" the elite of the one evolution over '
        'all seven at once (its fitness the mean over the seven).', '',
        '![](family/held_out.png)', '',
        '| design | own environment(s) % | held-out mean % [95 % CI over layouts] | '
        'held-out min–max % |', '|---|---|---|---|']
    own_of = {f'specialist {env}': m.success for env, m in d.specialists.items()}
    own_of.update(zip([r for r in d.rows if r.startswith('all seven')], d.combined_own))
    own_of.update({f'family {m.label}': m.success for m in d.family})
    family_rows = []
    for row, values in zip(d.rows, d.matrix):
        if row.startswith('family '):
            family_rows.append(values)
            continue
        lines.append(f'| {row} | {_pct(own_of[row])} | {_held_out_mean(values).text()} | '
                     f'{_pct(values.min())}–{_pct(values.max())} |')
    if family_rows:
        per_elite = np.array([values.mean() for values in family_rows])
        lines.append(f'| the {len(family_rows)} family elites (mean of their held-out means, '
                     f'CI over elites) | {mean_interval(list(own), 0.0, 1.0).text()} | '
                     f'{mean_interval(list(per_elite), 0.0, 1.0).text()} | '
                     f'{_pct(per_elite.min())}–{_pct(per_elite.max())} (per elite) |')
    lines += ['', 'The "own environment" of the combined evolution is the mean over the seven '
              'hand-drawn environments; of a family elite, its own layout.', '']
    return '\n'.join(lines)


def write_family_report(experiment: Experiment, runs: Sequence[Run], out: pathlib.Path,
                        command: str) -> pathlib.Path:
    """Measure the family protocol's runs; write out/family.md and out/family/*.png."""
    figures = out / 'family'
    figures.mkdir(parents=True, exist_ok=True)
    d = measure_family(experiment, runs, experiment.protocol.assess_starts)
    marks = {env: d.specialists[env].success for env in RANDOM_LAYOUTS if env in d.specialists}
    others = {row: float(values.mean()) for row, values in zip(d.rows, d.matrix)
              if not row.startswith('family ')}
    family_held_out = [float(values.mean()) for row, values in zip(d.rows, d.matrix)
                       if row.startswith('family ')]
    plot_family_histograms([m.success for m in d.family], marks, family_held_out, others,
                           figures / 'histogram.png')
    plot_matrix(100.0 * d.matrix, d.rows, d.held_out, figures / 'held_out.png',
                'generality: elites on held-out random layouts', xlabel='held-out layout',
                ylabel='design')
    path = out / 'family.md'
    path.write_text(markdown(experiment, d, command, out))
    return path
