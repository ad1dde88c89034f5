"""
The paper's five claims, each with a verdict from the measured runs.

A verdict is 'holds', 'differs' or 'not testable', and always comes with the
per-environment numbers it rests on. The thresholds that turn numbers into
words are named here and printed in the report.
"""

import dataclasses
import math
from typing import Dict, List, Sequence

from servobot_ga.lab.report.analysis import (FORWARD_UV_MAJORITY, improvement_over_gen0, interval,
                                             knockout_effect, PAPER_BAND_PCT, RunMeasures,
                                             WALL_FOLLOWING_CONTACT)
from servobot_ga.lab.report.intervals import Interval

HOLDS, DIFFERS, NOT_TESTABLE = 'holds', 'differs', 'not testable'
FAILED_SUCCESS = 0.10  # "failed to find the target": elites succeed from < 10 % of fresh starts
PAPER_TOLERANCE_PCT = 5.0  # a paper percentage is matched within this many points
ALMOST_ALL = 0.9  # "almost all": at least this share
PAPER_RANDOM_TWO = {'mean': 27.29, 'elite': 43.6}
FORWARD_UV_ENVIRONMENTS = ('double_ridge', 'random_three')
WALL_FOLLOWING_ENVIRONMENTS = ('central_mountain', 'single_left_ridge')

Arms = Dict[str, List[RunMeasures]]


@dataclasses.dataclass
class Claim:
    """One claim of the paper: its words, our verdict and the numbers behind it."""

    title: str
    paper: str
    verdict: str
    evidence: str
    summary: str = ''  # the numbers behind the verdict in a few words (a table cell)


def _short(env: str) -> str:
    """'central_mountain' -> 'CM': an environment's initials, for table cells."""
    return ''.join(word[0].upper() for word in env.split('_'))


def _verdict(results: Sequence[bool], unknown: Sequence[str] = ()) -> str:
    """DIFFERS when a result is against the claim; else NOT_TESTABLE while any is unknown."""
    if not all(results):
        return DIFFERS
    return NOT_TESTABLE if unknown else HOLDS


def _no_interval(value: Interval) -> bool:
    """Whether a difference has no interval (fewer than two runs), so no side is clear."""
    return value.n < 2 or math.isnan(value.low)


def _unknown_note(unknown: Sequence[str]) -> str:
    return (f' One run in {", ".join(unknown)}: no interval, so no verdict there; the claim '
            'needs at least two runs of each environment.' if unknown else '')


def claim_success(base: Arms) -> Claim:
    """1. Every environment but Random Two evolves success; Random Two fails."""
    paper = ('"In all of the niche environments, except for Random Two, the GA evolved '
             'effective solutions and improved the fitness of the agents. [...] In Random '
             'Two, the agents failed to find the Target point over 512 generations."')
    title = 'All environments but Random Two evolve success'
    others = [e for e in base if e != 'random_two']
    if 'random_two' not in base or not others or all(
            improvement_over_gen0(base[e]).n == 0 for e in others):
        return Claim(title, paper, NOT_TESTABLE,
                     'Needs Random Two, another environment and the generation-0 best.')
    parts, results, short, unknown = [], [], [], []
    for env in others:
        gain = improvement_over_gen0(base[env])
        evolved = gain.above(0.0)
        if _no_interval(gain):
            unknown.append(env)
        else:
            results.append(evolved)
        short.append(f'{_short(env)} {interval(base[env], "success").text()} % '
                     f'(gain {gain.points()})')
        parts.append(f'{env} {interval(base[env], "gen0_success").text()} → '
                     f'{interval(base[env], "success").text()} % ({gain.points()} '
                     'points, '
                     + ('evolved' if evolved else 'one run: no interval' if gain.n < 2
                        else 'no clear gain') + ')')
    r2 = interval(base['random_two'], 'success')
    failed = r2.mean < FAILED_SUCCESS
    results.append(failed)
    evidence = (
        'Fresh-start success of the generation-0 best → the validated elite, mean '
        f'[95 % CI] over runs, and the paired gain: {"; ".join(parts)}. Random Two: '
        f'{interval(base["random_two"], "gen0_success").text()} → {r2.text()} % '
        + ('(fails: below ' if failed else '(does not fail: not below ')
        + f'{100 * FAILED_SUCCESS:.0f} %).' + _unknown_note(unknown))
    summary = '; '.join(short + [f'{_short("random_two")} {r2.text()} %'])
    return Claim(title, paper, _verdict(results, unknown), evidence, summary)


def claim_random_two(base: Arms) -> Claim:
    """2. Random Two's mean and elite fitness, in-run, over all generations."""
    paper = ('"The fitness of the average individual in this case is approximately 27.29%, '
             'while the average fitness of the elites is 43.6%."')
    title = 'Random Two: mean ≈ 27.3 %, elites ≈ 43.6 %'
    if 'random_two' not in base:
        return Claim(title, paper, NOT_TESTABLE, 'Random Two was not run.')
    runs = base['random_two']
    mean = interval(runs, 'overall_mean_pct', share=False)
    elite = interval(runs, 'overall_elite_pct', share=False)
    close = [abs(mean.mean - PAPER_RANDOM_TWO['mean']) <= PAPER_TOLERANCE_PCT,
             abs(elite.mean - PAPER_RANDOM_TWO['elite']) <= PAPER_TOLERANCE_PCT]
    evidence = (f'In-run fitness (3 trials), averaged over all generations, mean [95 % CI] '
                f'over {mean.n} runs: population mean {mean.text(1, 1)} %, elite '
                f'{elite.text(1, 1)} % (matched when within {PAPER_TOLERANCE_PCT:.0f} points '
                'of the paper\'s value).')
    return Claim(title, paper, _verdict(close), evidence,
                 f'mean {mean.text(1, 1)} %, elite {elite.text(1, 1)} %')


def claim_band(base: Arms) -> Claim:
    """3. Successful elites of the second half score 80-90 %."""
    paper = ('"almost all of the successful agents in the latter half of the evolution were '
             'among 80% to 90% fit."')
    title = 'Successful agents score 80–90 % in the second half'
    parts, results, short = [], [], []
    for env, runs in base.items():
        share = interval(runs, 'second_half_in_band')
        if share.n == 0:
            parts.append(f'{env}: no generation with an elite succeeding in all its trials')
            short.append(f'{_short(env)} –')
            continue
        holds = share.mean >= ALMOST_ALL
        results.append(holds)
        short.append(f'{_short(env)} {share.text()} % in band')
        parts.append(
            f'{env}: elite {interval(runs, "second_half_elite_pct", share=False).text(1, 1)} %,'
            f' {share.text()} % of those generations within 80–90 %; fresh-start successful '
            f'trials {interval(runs, "success_fitness_pct", share=False).text(1, 1)} %')
    if not results:
        return Claim(title, paper, NOT_TESTABLE, '; '.join(parts) + '.', '; '.join(short))
    evidence = (
        'Second half of each run, generations whose elite reached the target in all its '
        f'trials (in-run fitness, mean [95 % CI] over runs; "almost all" = at least '
        f'{100 * ALMOST_ALL:.0f} % within {PAPER_BAND_PCT[0]:.0f}–{PAPER_BAND_PCT[1]:.0f} %), '
        'and beside it the mean fitness of the validated elite\'s successful fresh-start '
        f'trials: {"; ".join(parts)}. The gait speeds were set so that this claim holds '
        '(see "What was calibrated"): it is not independent evidence.')
    return Claim(title, paper, _verdict(results), evidence, '; '.join(short))


def claim_ir(base: Arms) -> Claim:
    """4. No evolved agent uses IR: knocking IR out does not lower success."""
    paper = ('"none of the evolved agents used the IR light as a possible way point [...] '
             'the infra red stimulus was not used at all to successfully navigate to the '
             'target point."')
    title = 'No evolved agent uses IR'
    parts, using, short, unknown = [], [], [], []
    for env, runs in base.items():
        effect = knockout_effect(runs)
        on = sum(r.ir_on > 0 for r in runs)
        if _no_interval(effect):
            unknown.append(env)
        elif effect.below(0.0):
            using.append(env)
        short.append(f'{_short(env)} {effect.points()}')
        parts.append(f'{env} {effect.points()} ({on}/{len(runs)} elites with IR on)')
    if using:
        finding = f' Switching IR off clearly lowers success in {", ".join(using)}.'
    elif len(unknown) == len(base):
        finding = ''
    else:
        finding = (' In no environment' + (' with an interval' if unknown else '')
                   + ' does switching IR off clearly lower success.')
    evidence = ('IR knock-out: fresh-start success with the IR sensors switched off minus '
                'success as evolved, same starts, percentage points, mean [95 % CI] over '
                f'runs: {"; ".join(parts)}.' + finding + _unknown_note(unknown))
    return Claim(title, paper, _verdict([not using], unknown), evidence,
                 'IR off: ' + '; '.join(short))


def claim_strategies(base: Arms) -> Claim:
    """5. Forward UV in Double Ridge and Random Three; wall following in CM and SLR."""
    paper = ('"Wherever there was a clear path to the Target Point the GA evolved agents '
             'that took the direct approach. This can be seen in Double Ridge and Random '
             'Three. In both cases, the main sensor is the UV light sensor which is mounted '
             'heading forward. [...] In Central Mountain and Single Left Ridge, the agent '
             'then used a wall following strategy to find the Target Point."')
    title = 'Forward UV in Double Ridge and Random Three; wall following in Central Mountain ' \
        'and Single Left Ridge'
    needed = FORWARD_UV_ENVIRONMENTS + WALL_FOLLOWING_ENVIRONMENTS
    if not any(e in base for e in needed):
        return Claim(title, paper, NOT_TESTABLE, 'None of these environments was run.')
    parts, results, short = [], [], []
    for env in FORWARD_UV_ENVIRONMENTS:
        if env not in base:
            continue
        runs = base[env]
        count = sum(r.uses_forward_uv for r in runs)
        results.append(2 * count > len(runs))
        short.append(f'{_short(env)} {count}/{len(runs)} forward UV')
        parts.append(f'{env}: {count}/{len(runs)} elites steer by a forward UV sensor (its '
                     f'rule decides {interval(runs, "forward_uv_share").text()} % of the steps '
                     'of successful trials)')
    for env in WALL_FOLLOWING_ENVIRONMENTS:
        if env not in base:
            continue
        runs = base[env]
        contact = interval(runs, 'contact_success')
        results.append(contact.mean >= WALL_FOLLOWING_CONTACT)
        short.append(f'{_short(env)} contact {contact.text()} %')
        parts.append(f'{env}: tactile contact in {contact.text()} % of the steps of '
                     f'successful trials ({interval(runs, "contact_failed").text()} % in '
                     'failed ones)')
    evidence = (
        'A forward UV sensor: an enabled UV sensor whose cone covers the forward axis '
        '(heading within half its spread of 0°, on any edge) and whose rule decides more than '
        f'{100 * FORWARD_UV_MAJORITY:.0f} % of the steps of successful trials, counted when '
        'most runs have one. Wall following: an enabled tactile sensor in contact in at least '
        f'{100 * WALL_FOLLOWING_CONTACT:.0f} % of the steps of successful trials (mean over '
        f'runs). {"; ".join(parts)}.')
    return Claim(title, paper, _verdict(results), evidence, '; '.join(short))


def paper_claims(base: Arms) -> List[Claim]:
    return [claim_success(base), claim_random_two(base), claim_band(base), claim_ir(base),
            claim_strategies(base)]
