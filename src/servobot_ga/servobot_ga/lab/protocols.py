"""
The experiment's protocols: the sizes of each, and the names of its experiments and layouts.

Plain data, read by the experiment (experiment.py plans and runs it) and by
its report (report/): neither imports the other for these.
"""

from __future__ import annotations

import dataclasses


ENVIRONMENTS = ('central_mountain', 'double_ridge', 'single_left_ridge', 'single_right_ridge',
                'random_one', 'random_two', 'random_three')
PAPER_EXPERIMENTS = ('base', 'tall', 'generality', 'combined', 'pairs')
EXPERIMENTS = PAPER_EXPERIMENTS + ('sensitivity', 'family', 'held_out')
SENSITIVITY_ENVIRONMENTS = ('central_mountain', 'double_ridge', 'random_two')
FAMILY_FOLDER = 'family'  # params/environments/<this>/: the layouts evolved on
HELD_OUT_FOLDER = 'family_held_out'  # layouts evolution never sees
PAIR_RULES = 6


@dataclasses.dataclass(frozen=True)
class Protocol:
    """
    Sizes of one protocol.

    Run k of every experiment has seed 1000 + k. A comparison (tall obstacles
    or pair rules against the base experiment) uses the seeds both arms have,
    so both arms have the same number of runs: tall_runs and pairs_runs base
    runs are compared with as many tall or pair-rule runs.
    """

    population_size: int
    generations: int
    runs: int  # base experiment, per environment (the paper: 5)
    tall_runs: int  # tall obstacles, per environment
    pairs_runs: int  # pair-rule controller, per environment
    combined_runs: int  # one evolution over all seven (7 times the work of a run)
    trials: int = 3
    assess_starts: int = 100
    experiments: tuple = PAPER_EXPERIMENTS  # what the protocol runs by default
    environments: tuple = ENVIRONMENTS  # hand-drawn environments (the default subset)
    family_runs: int = 0  # family experiment, per layout
    report_name: str = 'results'  # <report>/<this>.md, figures in <report>/<this>/


PROTOCOLS = {
    # Tall and pair-rule arms have 3 runs (against the first 3 base runs) and the
    # combined evolution 2: about 55 minutes on an idle 2-core machine at the
    # earlier runs' times (base ~0.5 min a run, pairs ~0.9, combined ~3.5); see
    # the README's Experiments section for what it took here.
    'paper': Protocol(population_size=256, generations=512, runs=5, tall_runs=3,
                      pairs_runs=3, combined_runs=2),
    'quick': Protocol(population_size=24, generations=6, runs=2, tall_runs=2,
                      pairs_runs=1, combined_runs=1, assess_starts=20),
    # SIZES_SENSITIVITY: 13 configurations x 3 environments x 3 runs = 117 runs, sized
    # to fit about 35 minutes of this 2-core machine (README, "Sensitivity").
    'sensitivity': Protocol(population_size=128, generations=128, runs=3, tall_runs=0,
                            pairs_runs=0, combined_runs=0, experiments=('sensitivity',),
                            environments=SENSITIVITY_ENVIRONMENTS, report_name='sensitivity'),
    'sensitivity_quick': Protocol(population_size=8, generations=2, runs=1, tall_runs=0,
                                  pairs_runs=0, combined_runs=0, assess_starts=10,
                                  experiments=('sensitivity',),
                                  environments=SENSITIVITY_ENVIRONMENTS,
                                  report_name='sensitivity'),
    # SIZES_FAMILY: 20 family runs, 7 specialists and one combined evolution (seven
    # times a run's work), sized to fit about 20 minutes (README, "A family").
    'family': Protocol(population_size=128, generations=128, runs=1, tall_runs=0, pairs_runs=0,
                       combined_runs=1, family_runs=1,
                       experiments=('base', 'combined', 'family', 'held_out'),
                       report_name='family'),
    'family_quick': Protocol(population_size=8, generations=2, runs=1, tall_runs=0,
                             pairs_runs=0, combined_runs=1, family_runs=1, assess_starts=10,
                             experiments=('base', 'combined', 'family', 'held_out'),
                             report_name='family'),
}
DOCS_PROTOCOLS = ('paper', 'sensitivity', 'family')  # their reports go to docs/ by default
RUN_COUNTS = {'base': 'runs', 'tall': 'tall_runs', 'pairs': 'pairs_runs',
              'combined': 'combined_runs', 'family': 'family_runs', 'sensitivity': 'runs'}
