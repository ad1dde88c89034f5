"""
What the runs show, measured by effect: fresh-start success, knock-outs, what decides steps.

Every measure of a run comes from its recorded designs, re-simulated here
from fresh starts (ASSESS_SEED; the coordinator validated with the run's own
seed, so these starts are new to the design it picked):

- success: the share of fresh starts from which the validated elite reaches
  the target (the primary measure), beside the generation-0 best's;
- the IR knock-out: success with the IR sensors switched off, minus success
  as evolved;
- per step of the re-simulated trials, the rule that decided and whether a
  tactile sensor touched, split by the trial's outcome.

Summaries over runs are means with 95 % intervals (intervals.py).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Dict, List, Optional, Sequence, TYPE_CHECKING

import numpy as np
from servobot_sim.model.design import DesignBatch
from servobot_sim.model.fitness import trial_fitness
from servobot_sim.model.sensor_base import (KIND_INFRARED, KIND_ULTRAVIOLET, NUM_SENSORS,
                                            SENSOR_KINDS, SENSOR_NAMES)
from servobot_sim.model.trial_trace import PAIR_RULE, trace_trial, TrialTrace

from servobot_ga.lab.report.intervals import (Interval, mean_interval, paired_difference,
                                              welch_difference)
from servobot_ga.lab.report.reading import RunRecord, Scenarios
from servobot_ga.run.validation import assess, fresh_starts

if TYPE_CHECKING:
    from servobot_sim.model.evaluation import Scenario

ASSESS_SEED = 424242  # the report's fresh starts
GENERALITY_SEED = 434343  # other fresh starts, for designs picked by their ASSESS_SEED success
FORWARD_UV_MAJORITY = 0.5  # a forward UV rule deciding more than this share of steps
WALL_FOLLOWING_CONTACT = 0.25  # tactile contact in at least this share of steps
PAPER_BAND_PCT = (80.0, 90.0)  # the paper: successful agents "among 80% to 90% fit"
IR_SENSORS = np.flatnonzero(SENSOR_KINDS == KIND_INFRARED)
UV_SENSORS = np.flatnonzero(SENSOR_KINDS == KIND_ULTRAVIOLET)
DEFAULT_RULE_NAME = 'default'


def without_sensors(designs: DesignBatch, sensors: Sequence[int]) -> DesignBatch:
    """Return a copy of designs with the given sensors switched off (their rules never fire)."""
    enabled = designs.enabled.copy()
    enabled[:, list(sensors)] = False
    return dataclasses.replace(designs, enabled=enabled)


def forward_uv_sensors(designs: DesignBatch, spread_deg: np.ndarray, index: int = 0) -> List[int]:
    """
    Return the enabled UV sensors whose cone covers the robot's forward axis.

    A cone covers it when the sensor's heading is within half its spread of 0°,
    whichever edge the sensor is mounted on.
    """
    found = []
    for k in UV_SENSORS:
        heading = (float(designs.heading_deg[index, k]) + 180.0) % 360.0 - 180.0
        if designs.enabled[index, k] and abs(heading) <= spread_deg[k] / 2.0:
            found.append(int(k))
    return found


def rule_name(rule: int) -> str:
    if rule == PAIR_RULE:
        return 'a pair rule'
    return SENSOR_NAMES[rule] if rule < NUM_SENSORS else DEFAULT_RULE_NAME


def decided_share(traces: Sequence[TrialTrace], rules: Sequence[int]) -> float:
    """Share of the traces' steps decided by one of `rules` (nan without steps)."""
    steps = sum(t.steps for t in traces)
    if steps == 0:
        return math.nan
    return sum(int(np.isin(t.rules, list(rules)).sum()) for t in traces) / steps


def contact_share(traces: Sequence[TrialTrace]) -> float:
    """Share of the traces' steps with an enabled tactile sensor in contact (nan without steps)."""
    steps = sum(t.steps for t in traces)
    return sum(int(t.touching.sum()) for t in traces) / steps if steps else math.nan


def top_rule(traces: Sequence[TrialTrace]) -> tuple:
    """(rule, share) of the rule that decided most of the traces' steps; (None, nan) if none."""
    if not traces:
        return None, math.nan
    rules = np.concatenate([t.rules for t in traces])
    values, counts = np.unique(rules, return_counts=True)
    best = int(np.argmax(counts))
    return int(values[best]), float(counts[best] / len(rules))


def in_band_share(stats: List[dict], trials: int,
                  band: tuple[float, float] = PAPER_BAND_PCT) -> tuple:
    """
    Read a logbook as the paper reads its Fig. 4.

    In the second half of a run, take the generations whose elite reached the
    target in all its trials; return (their mean elite %, their share within band).
    """
    half = len(stats) // 2
    pct = np.array([r['best_pct'] for r in stats[half:] if r['best_successes'] >= trials])
    if len(pct) == 0:
        return math.nan, math.nan
    return float(pct.mean()), float(((pct >= band[0]) & (pct <= band[1])).mean())


@dataclasses.dataclass
class RunMeasures:
    """Everything the report says about one run; shares are 0-1."""

    experiment: str
    label: str
    seed: int
    starts: int
    success: float  # validated elite, fresh starts
    gen0_success: float  # generation 0's best, the same starts (nan: not recorded)
    ir_off_success: float  # validated elite with its IR sensors off
    ir_on: int  # IR sensors switched on in the validated elite
    failed_frozen: float  # share of failed fresh-start trials that end frozen (nan: none failed)
    forward_uv: List[int]  # UV sensors whose cone covers the forward axis
    forward_uv_share: float  # their rules' share of the steps of successful trials
    contact_success: float  # tactile contact, share of steps of successful trials
    contact_failed: float  # the same in failed trials
    top_rule: Optional[int]  # the rule deciding most steps of successful trials
    top_rule_share: float
    success_fitness_pct: float  # mean fitness of the successful fresh-start trials, % of max
    final_elite_pct: float  # in-run (3 trials), last generation
    final_mean_pct: float
    overall_elite_pct: float  # in-run, mean over all generations
    overall_mean_pct: float
    second_half_elite_pct: float  # see in_band_share
    second_half_in_band: float
    sensors: List[int]  # enabled sensors of the validated elite
    pair_rules_on: int

    @property
    def ir_effect(self) -> float:
        """Knock-out effect: success with IR off minus success as evolved (negative: IR used)."""
        return self.ir_off_success - self.success

    @property
    def uses_forward_uv(self) -> bool:
        return bool(self.forward_uv) and self.forward_uv_share > FORWARD_UV_MAJORITY


def success_share(designs: DesignBatch, scenario: Scenario, starts: int, seed: int) -> float:
    result = assess(designs, scenario, starts, seed)
    return result.reached / result.starts


def measure_run(record: RunRecord, scenarios: Scenarios, starts: int,
                seed: int = ASSESS_SEED) -> RunMeasures:
    """Re-simulate a run's designs from `starts` fresh starts and measure them."""
    scenario = scenarios.for_run(record)
    design = record.validated
    traces = [trace_trial(design, start_scenario, trial_seed)
              for start_scenario, trial_seed in fresh_starts(scenario, starts, seed)]
    batch = assess(design, scenario, starts, seed)
    if batch.reached != sum(t.success for t in traces):  # the replay must be the batch
        raise RuntimeError(f'{record.folder}: the replay reached the target from '
                           f'{sum(t.success for t in traces)} of the starts, the batch '
                           f'evaluation from {batch.reached}')
    success = batch.reached / starts
    won = [t for t in traces if t.success]
    lost = [t for t in traces if not t.success]
    ir_on = int(design.enabled[0, IR_SENSORS].sum())
    ir_off = success_share(without_sensors(design, list(IR_SENSORS)), scenario, starts, seed) \
        if ir_on else success
    gen0 = success_share(record.gen0, scenario, starts, seed) \
        if record.gen0 is not None else math.nan
    forward = forward_uv_sensors(design, scenario.sensor_base.spread_deg)
    rule, rule_share = top_rule(won)
    sensors_off = NUM_SENSORS - int(design.enabled[0].sum())
    won_fitness = trial_fitness(scenario.fitness, sensors_off, True,
                                np.array([t.steps for t in won]), 0.0, scenario.max_steps)
    best = scenario.fitness.max_fitness(scenario.max_steps)
    trials = int(record.params.get('trials', 3))
    band_mean, band_share = in_band_share(record.stats, trials)
    stats = record.stats
    return RunMeasures(
        experiment=record.experiment, label=record.label, seed=record.seed, starts=starts,
        success=success, gen0_success=gen0, ir_off_success=ir_off, ir_on=ir_on,
        failed_frozen=batch.frozen / batch.failed if batch.failed else math.nan,
        forward_uv=forward, forward_uv_share=decided_share(won, forward),
        contact_success=contact_share(won), contact_failed=contact_share(lost),
        top_rule=rule, top_rule_share=rule_share,
        success_fitness_pct=(100.0 * float(np.mean(won_fitness)) / best if won
                             else math.nan),
        final_elite_pct=stats[-1]['best_pct'], final_mean_pct=stats[-1]['mean_pct'],
        overall_elite_pct=float(np.mean([r['best_pct'] for r in stats])),
        overall_mean_pct=float(np.mean([r['mean_pct'] for r in stats])),
        second_half_elite_pct=band_mean, second_half_in_band=band_share,
        sensors=[int(k) for k in np.flatnonzero(design.enabled[0])],
        pair_rules_on=int((design.pair_rules[0, :, 0] >= 0).sum()))


def interval(runs: Sequence[RunMeasures], field: str, share: bool = True) -> Interval:
    """Mean and interval over runs of a field; clipped to 0-1 (a share) or 0-100 (a %)."""
    values = [float(getattr(r, field)) for r in runs]
    return mean_interval(values, 0.0, 1.0 if share else 100.0)


def knockout_effect(runs: Sequence[RunMeasures]) -> Interval:
    """IR off minus as evolved, over the same runs and starts (paired)."""
    return paired_difference([r.ir_off_success for r in runs], [r.success for r in runs])


def improvement_over_gen0(runs: Sequence[RunMeasures]) -> Interval:
    """Return validated elite minus generation-0 best, paired by run (nan runs left out)."""
    pairs = [(r.success, r.gen0_success) for r in runs if not math.isnan(r.gen0_success)]
    if not pairs:
        return Interval(math.nan, math.nan, math.nan, 0)
    evolved, baseline = zip(*pairs)
    return paired_difference(evolved, baseline)


def common_seeds(a: Sequence[RunMeasures], b: Sequence[RunMeasures]) -> tuple:
    """Return the runs of a and of b with the seeds both have (equal numbers of runs)."""
    seeds = {r.seed for r in a} & {r.seed for r in b}
    return ([r for r in a if r.seed in seeds], [r for r in b if r.seed in seeds])


def compare(base: Sequence[RunMeasures], other: Sequence[RunMeasures],
            field: str = 'success') -> Interval:
    """Mean of other minus mean of base over the seeds both have (Welch's interval)."""
    base, other = common_seeds(base, other)
    return welch_difference([getattr(r, field) for r in other],
                            [getattr(r, field) for r in base])


def generality_matrix(designs: Sequence[DesignBatch], scenarios: Sequence,
                      starts: int, seed: int = GENERALITY_SEED) -> np.ndarray:
    """Share of fresh starts reaching the target of each design (row) in each scenario."""
    return np.array([[success_share(d, s, starts, seed) for s in scenarios] for d in designs])


def by_label(runs: Sequence[RunMeasures]) -> Dict[str, List[RunMeasures]]:
    out: Dict[str, List[RunMeasures]] = {}
    for run in runs:
        out.setdefault(run.label, []).append(run)
    return out
