"""The report's analysis on small synthetic inputs: intervals, knock-out, forward UV, verdicts."""

import math

import numpy as np
import pytest
from servobot_sim.model.design import DesignBatch
from servobot_sim.model.trial_trace import TrialTrace

from servobot_ga.lab.report import analysis, claims
from servobot_ga.lab.report.intervals import (difference_words, mean_interval, paired_difference,
                                              t_critical, welch_difference)

SPREAD = np.full(12, 30.0)


def test_t_critical_values():
    assert t_critical(1) == 12.706
    assert t_critical(4) == 2.776
    assert t_critical(4.9) == 2.776  # a Welch df is rounded down: a wider interval
    assert t_critical(45) == 2.021
    assert math.isnan(t_critical(0.5))


def test_mean_interval_by_hand():
    value = mean_interval([0.1, 0.2, 0.3])
    half = 4.303 * 0.1 / math.sqrt(3)
    assert value.mean == pytest.approx(0.2)
    assert (value.low, value.high) == pytest.approx((0.2 - half, 0.2 + half))
    assert value.n == 3
    clipped = mean_interval([0.0, 0.0, 0.3], 0.0, 1.0)
    assert clipped.low == 0.0 and clipped.high < 1.0


def test_mean_interval_of_one_and_none():
    one = mean_interval([0.4])
    assert one.mean == 0.4 and math.isnan(one.low) and one.n == 1
    assert one.text() == '40'
    assert mean_interval([]).n == 0 and mean_interval([]).text() == '–'
    assert mean_interval([math.nan, 0.5]).n == 1  # runs without a value are left out


def test_welch_difference_by_hand():
    a, b = [0.5, 0.7, 0.6], [0.2, 0.3, 0.1, 0.2]
    value = welch_difference(a, b)
    va, vb = np.var(a, ddof=1) / 3, np.var(b, ddof=1) / 4
    df = (va + vb) ** 2 / (va ** 2 / 2 + vb ** 2 / 3)
    half = t_critical(df) * math.sqrt(va + vb)
    assert value.mean == pytest.approx(0.6 - 0.2)
    assert (value.low, value.high) == pytest.approx((0.4 - half, 0.4 + half))
    assert difference_words(value) == 'higher'
    assert difference_words(welch_difference(b, a)) == 'lower'
    assert difference_words(welch_difference([0.2, 0.6], [0.3, 0.5])) == 'no clear difference'


def test_paired_difference_uses_the_pairs():
    # Each run gains 0.1: a clear gain although the runs differ a lot.
    value = paired_difference([0.2, 0.5, 0.9], [0.1, 0.4, 0.8])
    assert value.mean == pytest.approx(0.1) and value.low == pytest.approx(0.1)
    with pytest.raises(ValueError):
        paired_difference([0.1], [0.1, 0.2])


def one_design(enabled, heading=None):
    mask = np.zeros((1, 12), dtype=bool)
    mask[0, list(enabled)] = True
    return DesignBatch(mask, np.array([heading if heading is not None else [0.0] * 12]),
                       np.full((1, 12), 200.0), np.full((1, 13), 7))


def test_without_sensors_switches_off_only_those():
    design = one_design([0, 4, 5, 8])
    off = analysis.without_sensors(design, analysis.IR_SENSORS)
    assert np.flatnonzero(off.enabled[0]).tolist() == [0, 8]
    assert np.flatnonzero(design.enabled[0]).tolist() == [0, 4, 5, 8]  # unchanged


def test_forward_uv_is_the_heading_whichever_edge():
    heading = [0.0] * 12
    heading[8], heading[9], heading[10], heading[11] = 20.0, 180.0, 0.0, 350.0
    design = one_design([8, 9, 10, 11], heading)
    # front at 20° is outside its 15° half spread; right faces back; rear at 0° and left
    # at -10° both cover the forward axis.
    assert analysis.forward_uv_sensors(design, SPREAD) == [10, 11]
    assert analysis.forward_uv_sensors(one_design([9], heading), SPREAD) == []
    assert analysis.forward_uv_sensors(one_design([4], [0.0] * 12), SPREAD) == []  # IR


def trace(rules, touching=None, success=True):
    rules = np.array(rules)
    touching = np.zeros(len(rules), bool) if touching is None else np.array(touching)
    return TrialTrace(success, rules, touching, np.zeros((len(rules) + 1, 3)))


def test_decided_and_contact_shares():
    traces = [trace([10, 10, 12, 0], [0, 0, 0, 1]), trace([10, 12], [1, 1])]
    assert analysis.decided_share(traces, [10]) == pytest.approx(3 / 6)
    assert analysis.decided_share(traces, [10, 12]) == pytest.approx(5 / 6)
    assert analysis.contact_share(traces) == pytest.approx(3 / 6)
    assert analysis.top_rule(traces) == (10, pytest.approx(0.5))
    assert math.isnan(analysis.decided_share([], [10]))
    assert analysis.top_rule([])[0] is None


def test_in_band_share_reads_the_second_half():
    stats = [{'best_pct': p, 'best_successes': s} for p, s in
             [(50, 0), (95, 3), (60, 0), (85, 3), (88, 3), (70, 2), (92, 3)]]
    mean, share = analysis.in_band_share(stats, trials=3)
    # the second half is the last 4 rows; elites with 3 of 3 successes: 85, 88, 92
    assert mean == pytest.approx((85 + 88 + 92) / 3)
    assert share == pytest.approx(2 / 3)


def measures(label='double_ridge', seed=1000, **values):
    defaults = dict(
        experiment='base', label=label, seed=seed, starts=100, success=0.8, gen0_success=0.1,
        ir_off_success=0.8, ir_on=0, failed_frozen=0.0, forward_uv=[8],
        forward_uv_share=0.7, contact_success=0.05, contact_failed=0.3, top_rule=8,
        top_rule_share=0.7, success_fitness_pct=85.0, final_elite_pct=85.0,
        final_mean_pct=50.0, overall_elite_pct=80.0, overall_mean_pct=45.0,
        second_half_elite_pct=85.0, second_half_in_band=1.0, sensors=[8], pair_rules_on=0)
    defaults.update(values)
    return analysis.RunMeasures(**defaults)


def arm(label, successes, **values):
    return [measures(label, 1000 + k, success=s, **{
        key: (v[k] if isinstance(v, list) else v) for key, v in values.items()})
        for k, s in enumerate(successes)]


def test_knockout_effect_is_paired():
    runs = arm('single_left_ridge', [0.6, 0.8, 0.9], ir_off_success=[0.3, 0.55, 0.6], ir_on=1)
    effect = analysis.knockout_effect(runs)
    assert effect.mean == pytest.approx(-(0.3 + 0.25 + 0.3) / 3)
    assert effect.below(0.0)
    assert runs[0].ir_effect == pytest.approx(-0.3)


def test_compare_uses_the_common_seeds():
    base = arm('central_mountain', [0.2, 0.3, 0.25, 0.9, 0.95])
    other = arm('central_mountain', [0.6, 0.7, 0.65])
    value = analysis.compare(base, other)
    assert value.n == 3
    assert value.mean == pytest.approx(0.65 - 0.25)  # base seeds 1000-1002 only


def test_claim_ir_verdicts():
    no_ir = {'double_ridge': arm('double_ridge', [0.8, 0.7, 0.9])}
    assert claims.claim_ir(no_ir).verdict == claims.HOLDS
    # noise around zero is no use of IR
    noisy = {'central_mountain': arm('central_mountain', [0.5, 0.6, 0.7],
                                     ir_off_success=[0.45, 0.66, 0.69], ir_on=1)}
    assert claims.claim_ir(noisy).verdict == claims.HOLDS
    used = dict(no_ir, single_left_ridge=arm('single_left_ridge', [0.6, 0.8, 0.9],
                                             ir_off_success=[0.3, 0.55, 0.6], ir_on=1))
    claim = claims.claim_ir(used)
    assert claim.verdict == claims.DIFFERS and 'single_left_ridge' in claim.evidence
    # One run has no interval: a 40-point drop is no evidence either way, not a "holds"
    one = {'central_mountain': arm('central_mountain', [0.9], ir_off_success=[0.5], ir_on=1),
           'double_ridge': arm('double_ridge', [0.8, 0.7, 0.9])}
    claim = claims.claim_ir(one)
    assert claim.verdict == claims.NOT_TESTABLE and 'One run in central_mountain' \
        in claim.evidence, claim.evidence
    # ... unless another environment clearly uses IR
    assert claims.claim_ir(dict(one, single_left_ridge=used['single_left_ridge'])).verdict \
        == claims.DIFFERS


def test_claim_success_verdicts():
    base = {'double_ridge': arm('double_ridge', [0.8, 0.7, 0.9]),
            'random_two': arm('random_two', [0.0, 0.02, 0.05], gen0_success=0.0)}
    assert claims.claim_success(base).verdict == claims.HOLDS
    passable = dict(base, random_two=arm('random_two', [0.3, 0.4, 0.2], gen0_success=0.0))
    assert claims.claim_success(passable).verdict == claims.DIFFERS
    # no gain over what random designs of generation 0 already do
    flat = dict(base, double_ridge=arm('double_ridge', [0.5, 0.6, 0.4],
                                       gen0_success=[0.55, 0.5, 0.45]))
    assert claims.claim_success(flat).verdict == claims.DIFFERS
    unknown = dict(base, double_ridge=arm('double_ridge', [0.8, 0.7], gen0_success=math.nan))
    assert claims.claim_success(unknown).verdict == claims.NOT_TESTABLE
    # one run of an environment: its gain has no interval, so no verdict (it said "differs")
    one = dict(base, central_mountain=arm('central_mountain', [0.9], gen0_success=0.0))
    claim = claims.claim_success(one)
    assert claim.verdict == claims.NOT_TESTABLE and 'One run in central_mountain' \
        in claim.evidence, claim.evidence
    assert claims.claim_success(dict(one, random_two=passable['random_two'])).verdict \
        == claims.DIFFERS


def test_claim_random_two_tolerance():
    close = {'random_two': arm('random_two', [0.0] * 3, overall_mean_pct=[26.0, 28.0, 27.0],
                               overall_elite_pct=[42.0, 45.0, 44.0])}
    assert claims.claim_random_two(close).verdict == claims.HOLDS
    far = {'random_two': arm('random_two', [0.0] * 3, overall_elite_pct=[30.0, 31.0, 33.0],
                             overall_mean_pct=27.0)}
    assert claims.claim_random_two(far).verdict == claims.DIFFERS
    assert claims.claim_random_two({}).verdict == claims.NOT_TESTABLE


def test_claim_band_and_strategies():
    base = {'double_ridge': arm('double_ridge', [0.8] * 3),
            'random_three': arm('random_three', [0.8] * 3, forward_uv_share=[0.7, 0.3, 0.6]),
            'central_mountain': arm('central_mountain', [0.6] * 3,
                                    contact_success=[0.3, 0.4, 0.2]),
            'single_left_ridge': arm('single_left_ridge', [0.6] * 3, contact_success=0.5)}
    assert claims.claim_strategies(base).verdict == claims.HOLDS
    assert claims.claim_band(base).verdict == claims.HOLDS
    base['random_three'] = arm('random_three', [0.8] * 3, forward_uv=[[]] * 3)
    assert claims.claim_strategies(base).verdict == claims.DIFFERS
    base['central_mountain'] = arm('central_mountain', [0.6] * 3, second_half_in_band=0.5)
    assert claims.claim_band(base).verdict == claims.DIFFERS
    empty = {'random_two': arm('random_two', [0.0], second_half_in_band=math.nan)}
    assert claims.claim_band(empty).verdict == claims.NOT_TESTABLE
    assert claims.claim_strategies(empty).verdict == claims.NOT_TESTABLE


def test_differences_of_shares_stay_within_100_points():
    wide = paired_difference([0.0, 1.0], [0.5, 0.5])
    assert wide.low == -1.0 and wide.high == 1.0
    assert welch_difference([0.0, 1.0], [0.5, 0.4]).low == -1.0
    assert difference_words(welch_difference([0.4], [0.1])) == 'no interval (one run)'
