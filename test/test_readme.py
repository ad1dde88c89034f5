"""
Every command block of the README is run by a test, or is a named exception.

A block is an indented code block of README.md; it is known by its first line.
When the README gains a block, add it to BLOCKS below with the tests that run
it (file::test), or to EXCEPTIONS with the reason no test can; a block in
neither fails this test, and so does an entry whose block is gone from the
README or whose test does not exist. Only what no test can run is an exception:
the paper-sized runs and protocols, the apt-only commands, and blocks that are
not commands.
"""

import ast

from harness import ROOT

# first line of the block -> the tests that run its commands (verbatim, or with only
# size-shrinking overrides that the test names)
BLOCKS = {
    '. scripts/env.sh        # or: source .venv/bin/activate && source install/setup.bash': [
        'test/test_coordinator.py::test_one_run_writes_every_output',
        'test/test_coordinator.py::test_two_workers_give_the_same_stats_as_one',
    ],
    'install/servobot_ga/lib/servobot_ga/coordinator --help    '
    '# or: ros2 run servobot_ga coordinator --help': [
        'test/test_coordinator.py::test_help_lists_every_parameter_and_starts_no_run',
    ],
    '# on every lab machine (same ROS_DOMAIN_ID)': [
        'test/test_multihost.py::test_three_hosts_give_the_one_host_result',
    ],
    'install/servobot_bridge/lib/servobot_bridge/bs2_emulator --link /tmp/servobot_tty \\': [
        'test/test_bridge.py::test_the_readmes_rehearsal_reaches_the_target',  # verbatim
        'test/test_bridge.py::test_corrupted_bytes_never_reach_the_topics_or_the_robot',
    ],
    'install/servobot_bridge/lib/servobot_bridge/recorder --ros-args -p bag_path:=bags/session1': [
        'test/test_bags.py::test_record_a_lockstep_session_and_replay_it',
    ],
    'install/servobot_ga/lib/servobot_ga/experiment --protocol paper    '
    '# ros2 run servobot_ga experiment --protocol paper': [
        'test/test_experiment.py::test_quick_protocol_end_to_end',  # the quick line
    ],
    'install/servobot_ga/lib/servobot_ga/experiment --protocol sensitivity --parallel 2          '
    '# ros2 run servobot_ga experiment --protocol sensitivity --parallel 2': [
        # the quick line, on two environments and three variations (size)
        'test/test_experiment.py::test_sensitivity_protocol_tiny_end_to_end',
    ],
    'install/servobot_ga/lib/servobot_ga/experiment --protocol family --parallel 2          '
    '# ros2 run servobot_ga experiment --protocol family --parallel 2': [
        # the quick line, on 3 family layouts and one hand-drawn environment (size)
        'test/test_experiment.py::test_family_protocol_tiny_end_to_end',
    ],
    'install/servobot_sim/lib/servobot_sim/make_arenas --seed 1 --count 20 --out '
    'params/environments/family': [
        'src/servobot_sim/test/test_arena_family.py::'
        'test_the_committed_files_are_what_the_readme_command_writes',
    ],
    'install/servobot_bridge/lib/servobot_bridge/gait_trial --ros-args -p '
    'bag_path:=bags/gait_trials': [
        # with walk_only and two gaits (size), poses from the emulator's events
        'test/test_robot_loop.py::test_fitting_emulated_trials_recovers_the_emulators_truth',
        'test/test_robot_loop.py::test_gait_trial_asks_for_poses_or_reads_them_and_records_a_bag',
    ],
    'install/servobot_bridge/lib/servobot_bridge/fit_gaits --trials bags/gait_trials.csv '
    '--out params/my_gaits.yaml': [
        'src/servobot_bridge/test/test_gait_fit.py::'
        'test_fit_gaits_writes_a_table_the_simulator_loads',
        'test/test_robot_loop.py::test_fitting_emulated_trials_recovers_the_emulators_truth',
    ],
    'install/servobot_bridge/lib/servobot_bridge/calibrate_lights --readings readings.csv '
    '--out params/my_lights.yaml': [
        'src/servobot_bridge/test/test_light_fit.py::test_cli_writes_a_table_the_bridge_loads',
        'test/test_robot_loop.py::'
        'test_calibrating_emulated_light_readings_recovers_the_emulators_truth',
    ],
    'install/servobot_ga/lib/servobot_ga/assess --design '
    'params/designs/evolved_open_arena.yaml \\': [
        'test/test_robot_loop.py::test_the_readmes_reassessment_numbers',  # verbatim
    ],
    # test_readme_commands.py runs these at TINY_RUN (a size: population, generations,
    # validation) with the run folders in the test's tmp dir instead of results/
    'scripts/evolve.sh -p generations:=50 -p run_name:=tour': [
        'test/test_readme_commands.py::test_the_tour',
    ],
    '. scripts/env.sh': [
        'test/test_readme_commands.py::test_the_tour',  # on the tour's run folder
    ],
    'scripts/evolve.sh      # the main job: the paper\'s experiment in one environment': [
        # the main job at TINY_RUN (the paper-sized run takes minutes of two cores); its
        # second line, scripts/test.sh, is the suite itself, what CI runs (.ci/run)
        'test/test_readme_commands.py::test_the_evolve_examples_and_the_live_simulation',
    ],
    'scripts/evolve.sh -p generations:=50 -p run_name:=quick': [
        'test/test_readme_commands.py::test_the_evolve_examples_and_the_live_simulation',
    ],
    'install/servobot_sim/lib/servobot_sim/simulator --ros-args \\': [
        # verbatim, on the main job's best_design.yaml (a TINY_RUN)
        'test/test_readme_commands.py::test_the_evolve_examples_and_the_live_simulation',
    ],
    'scripts/evolve.sh -p environment_file:=params/environments/open_arena.yaml '
    '-p generations:=150 \\': [
        'test/test_readme_commands.py::test_re_evolving_on_a_fitted_gait_table',
    ],
    'install/servobot_sim/lib/servobot_sim/bench_sim          '
    '# ros2 run servobot_sim bench_sim': [
        # each at a tiny size (BENCH_SIZES), its last line's format; D and E = a shipped
        # design and environment; bench_lab.sh's refusal where it has neither netem nor a TAP
        'test/test_readme_commands.py::test_the_benchmarks_print_their_figure_on_the_last_line',
    ],
    '# 1. what to build: which sensors to fit, headings, cones, light cutoffs': [
        # RUN = the tour's run, the robot's port = the emulator's pseudo-terminal
        'test/test_readme_commands.py::test_the_tour',
    ],
    'install/servobot_bridge/lib/servobot_bridge/bag_recover bags/session1   '
    '# -> bags/session1_recovered': [
        'test/test_bags.py::test_sigkill_loses_only_the_last_moments_and_recovers',
    ],
}

# first line of the block -> why no test runs it
EXCEPTIONS = {
    'colcon build && source install/setup.bash':
        'needs ROS 2 Jazzy from apt (/opt/ros/jazzy, the ros2 command): not on these '
        'machines',
    'gen 128/511  best 83.3%  mean 38.6%  successes 95/256  18.45 gen/s  21 s left':
        'a line the coordinator prints, not a command',
    'layouts=20 candidates=1517 rejected: light=14 overlap=1109 start=297 target=66 '
    'unreachable=11': 'a line make_arenas prints, not a command',
    'T(W) = C / W + o + s (W - 1),   speed-up S(W) = (C + o) / T(W)': 'a formula, not a command',
}
# The paper protocol's line of the experiment block is an exception too (the full
# protocol, about an hour); the block is listed above for its quick line.


def readme_blocks(text: str) -> list:
    """Return the indented code blocks of a markdown text, each as a list of lines."""
    blocks, current, blank_before = [], [], True
    for line in text.splitlines():
        if line.startswith('    ') and (current or blank_before):
            current.append(line[4:])
        elif current:
            blocks.append(current)
            current = []
        blank_before = not line.strip()
    return blocks + ([current] if current else [])


def test_blocks_are_found_like_a_markdown_reader_does():
    text = 'Text\n\n    first --x \\\n        -y\n    second\n\n1. item\n   more\n\n    third\n'
    assert readme_blocks(text) == [['first --x \\', '    -y', 'second'], ['third']]


def existing_tests() -> set:
    found = set()
    for path in sorted([*(ROOT / 'test').glob('test_*.py'),
                        *(ROOT / 'src').glob('*/test/test_*.py')]):
        tree = ast.parse(path.read_text())
        found |= {f'{path.relative_to(ROOT)}::{node.name}' for node in tree.body
                  if isinstance(node, ast.FunctionDef) and node.name.startswith('test_')}
    return found


def test_every_readme_block_is_run_by_a_test_or_named():
    firsts = [block[0] for block in readme_blocks((ROOT / 'README.md').read_text())]
    listed = {**BLOCKS, **EXCEPTIONS}
    assert len(listed) == len(BLOCKS) + len(EXCEPTIONS)  # disjoint
    unlisted = [first for first in firsts if first not in listed]
    assert not unlisted, f'README blocks that no test runs (add them to {__file__}): {unlisted}'
    gone = [first for first in listed if first not in firsts]
    assert not gone, f'entries of {__file__} whose README block is gone: {gone}'
    tests = existing_tests()
    missing = [t for ts in BLOCKS.values() for t in ts if t not in tests]
    assert not missing, f'covering tests that do not exist: {missing}'
    assert all(BLOCKS.values())

