"""
The README's commands that evolve, score, drive, deploy and benchmark, as written there.

Each test takes a command block of README.md by its first line (test_readme.py
lists which test runs which block) and runs its lines verbatim, with two kinds of
change only, each named where it is made:
- size: TINY_RUN (a population of 16 for 3 generations, 2 designs validated from
  10 starts) after a coordinator's own -p overrides (the last -p of a name wins),
  and tiny sizes for the benchmarks; the paper's sizes take minutes to hours;
- place: the repository's results/ (and the placeholders RUN, D, E, /dev/ttyUSB0)
  become the test's own folder, run and files, so a test never writes into the
  checkout.
"""

import json
import re
import shlex
import signal
import subprocess

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from harness import (executable, log_text, PARAMS, read_stats, ROOT, ros_env, spin_until,
                     wait_for)
from test_readme import readme_blocks

TINY_RUN = ['-p', 'population_size:=16', '-p', 'generations:=3',
            '-p', 'validation_top:=2', '-p', 'validation_starts:=10']
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def readme_commands(first_line: str, replace: dict = None) -> list:
    """
    Return the command lines of the README block that starts with first_line.

    Each is split as the shell does (continuations joined, comments dropped), after
    the text replacements `replace` (a place, never a size: see the module's text).
    """
    [block] = [b for b in readme_blocks((ROOT / 'README.md').read_text())
               if b[0] == first_line]
    text = '\n'.join(block).replace('\\\n', ' ')
    for old, new in (replace or {}).items():
        assert old in text, (old, text)
        text = text.replace(old, str(new))
    lines = (shlex.split(line, comments=True) for line in text.splitlines())
    return [words for words in lines if words]


def run_readme_line(procs, name, words, extra=(), timeout_s=300):
    """Run one README command line from the checkout to its end; return its output."""
    process = procs.start(name, [*words, *extra])
    process.wait(timeout=timeout_s)
    assert process.returncode == 0, log_text(process)
    return log_text(process)


def evolve(procs, tmp_path, name, words):
    """A README `scripts/evolve.sh ...` line at TINY_RUN, writing into tmp_path/results."""
    assert words[0] == 'scripts/evolve.sh'
    output = run_readme_line(procs, name, words,
                             [*TINY_RUN, '-p', f'output_dir:={tmp_path / "results"}'])
    assert 'validated design: reached the target from' in output, output
    return output


def assert_drives(procs, ros_node, simulator, controller):
    """Start a README simulator line, then its controller line, and see the robot walk."""
    from nav_msgs.msg import Path
    paths = []
    ros_node.create_subscription(Path, 'path', paths.append, LATCHED)
    procs.start('simulator', simulator)
    sim_controller = procs.start('controller', controller)
    assert spin_until(ros_node, lambda: paths and len(paths[-1].poses) >= 4, 60), \
        log_text(sim_controller)
    procs.stop_all()
    procs.running.clear()


def test_the_tour(procs, ros_node, tmp_path):
    """The first tour at TINY_RUN: evolve, assess, drive it, then deploy it on the emulator."""
    results = tmp_path / 'results'
    [tour] = readme_commands('scripts/evolve.sh -p generations:=50 -p run_name:=tour')
    evolve(procs, tmp_path, 'tour', tour)
    run = results / 'tour'
    assert [int(row['generation']) for row in read_stats(run)] == [0, 1, 2]
    for name in ('fitness.png', 'stats.csv', 'best_design.yaml', 'validated_design.yaml'):
        assert (run / name).stat().st_size > 0, name
    env_sh, assess, simulator, controller = readme_commands(
        '. scripts/env.sh', {'results/': f'{results}/'})
    # `. scripts/env.sh` then assess, in one shell as a user types them
    shell = subprocess.run(['bash', '-c', f'{shlex.join(env_sh)} && {shlex.join(assess)}'],
                           cwd=ROOT, env=ros_env(procs.domain_id), capture_output=True,
                           text=True, timeout=120)
    assert shell.returncode == 0, shell.stderr
    assert re.fullmatch(r'reached=\d+/100 mean_steps=\S+ fitness_pct=\S+ frozen_failed=\d+/\d+',
                        shell.stdout.splitlines()[-1]), shell.stdout
    assert_drives(procs, ros_node, simulator, controller)
    # The deploy block with RUN = tour, the robot's port = the emulator's pseudo-terminal.
    link = tmp_path / 'robot_tty'
    sheet, bridge, robot_controller = readme_commands(
        '# 1. what to build: which sensors to fit, headings, cones, light cutoffs',
        {'results/RUN/': f'{run}/', '--out sheet': f'--out {tmp_path / "sheet"}',
         'port:=/dev/ttyUSB0': f'port:={link}'})
    run_readme_line(procs, 'mounting_sheet', sheet)
    assert (tmp_path / 'sheet.png').stat().st_size > 0
    assert '| sensor |' in (tmp_path / 'sheet.md').read_text()
    events = tmp_path / 'events.jsonl'
    emulator = procs.start('emulator', [executable('servobot_bridge', 'bs2_emulator'),
                                        '--link', str(link), '--design',
                                        str(run / 'validated_design.yaml'),
                                        '--events', str(events)])
    wait_for(lambda: 'line ready' in log_text(emulator), 60, "the emulator's line")
    procs.start('bridge', bridge)
    procs.start('robot_controller', robot_controller)
    # a cycle whose gait came from the controller, through the bridge, walks a step
    wait_for(lambda: events.read_text().count('"walking": true') >= 3
             or emulator.poll() is not None, 90, 'three steps of the robot')
    emulator.send_signal(signal.SIGINT)
    assert emulator.wait(timeout=20) == 0, log_text(emulator)
    stats = json.loads(log_text(emulator).strip().splitlines()[-1])
    assert stats['steps'] >= 3 and stats['gait_frames_rejected'] == 0, stats


def test_the_evolve_examples_and_the_live_simulation(procs, ros_node, tmp_path):
    """The main job and its two -p examples at TINY_RUN; the live simulation of its best."""
    results = tmp_path / 'results'
    [main_job, _] = readme_commands(
        "scripts/evolve.sh      # the main job: the paper's experiment in one environment")
    evolve(procs, tmp_path, 'main_job', main_job)
    quick, double_ridge = readme_commands(
        'scripts/evolve.sh -p generations:=50 -p run_name:=quick')
    evolve(procs, tmp_path, 'quick', quick)
    evolve(procs, tmp_path, 'double_ridge', double_ridge)
    # A run folder is named <environment>_seed<seed> unless run_name is set.
    assert sorted(p.name for p in results.iterdir()) == [
        'central_mountain_seed1', 'double_ridge_seed1', 'quick']
    params = (results / 'double_ridge_seed1' / 'params.yaml').read_text()
    assert 'environment_file: params/environments/double_ridge.yaml' in params
    simulator, controller = readme_commands(
        'install/servobot_sim/lib/servobot_sim/simulator --ros-args \\',
        {'results/': f'{results}/'})
    assert_drives(procs, ros_node, simulator, controller)


def test_re_evolving_on_a_fitted_gait_table(procs, tmp_path):
    """The README's re-evolution on a gait table at TINY_RUN, then its assessment."""
    results = tmp_path / 'results'
    evolution, assess = readme_commands(
        'scripts/evolve.sh -p environment_file:=params/environments/open_arena.yaml '
        '-p generations:=150 \\', {'results/': f'{results}/'})
    evolve(procs, tmp_path, 'evolution', evolution)
    params = (results / 'open_arena_robot_gaits' / 'params.yaml').read_text()
    assert 'gaits_file: params/examples/gaits_straight_20pct_slower.yaml' in params
    output = run_readme_line(procs, 'assess', assess)
    assert re.match(r'reached=\d+/100 mean_steps=', output.splitlines()[-1]), output


# benchmark -> size-shrinking options (the defaults are the paper's sizes: minutes each)
BENCH_SIZES = {
    'bench_sim': ['--designs', '16', '--repeats', '1'],
    'bench_lockstep': ['--designs', '16', '--generations', '4', '--segment', '2'],
    'bench_dispatch': ['--generations', '2', '--population', '16'],
    'bench_stack': ['--generations', '2', '--population', '16'],
    'bench_unequal': ['--generations', '2', '--population', '16'],
    'bench_roundtrip': ['--count', '20'],
    'bench_lab.sh': ['2', '16'],  # generations, population
}
BENCH_LAST_LINES = {
    'bench_sim': r'robot_steps_per_s=\d+ peak_rss_mb=\S+ .*',
    'bench_lockstep': r'lockstep_efficiency=\d+\.\d{3} kernel_cpu_ratio=\d+\.\d{3}',
    'bench_dispatch': r'in_process_s=\S+ distributed_s=\S+ overhead_pct=\S+',
    'bench_stack': r'stack_efficiency=\d+\.\d{3}',
    'bench_unequal': r'unequal_efficiency=\d+\.\d{3}',
    'bench_roundtrip': r'back_to_back_ms=\d+\.\d{3} after_pause_ms=\d+\.\d{3}',
    'bench_lab.sh':
        r'plain_s=\S+ delayed_s=\S+ netem_overhead_pct=\S+ method=(netem|userspace_hub)',
}


def test_the_benchmarks_print_their_figure_on_the_last_line(procs, tmp_path):
    commands = readme_commands(
        'install/servobot_sim/lib/servobot_sim/bench_sim          '
        '# ros2 run servobot_sim bench_sim',
        {'--design D --environment E':
         f'--design {PARAMS / "designs" / "evolved_open_arena.yaml"} '
         f'--environment {PARAMS / "environments" / "open_arena.yaml"}'})
    *benches, assess = commands
    for words in benches:
        if words[0] == 'sudo':  # this test runs as root (test_multihost.py needs it too)
            words = words[1:]
        name = words[0].rsplit('/', 1)[1]
        process = procs.start(name, [*words, *BENCH_SIZES[name]])
        process.wait(timeout=300)
        output = log_text(process)
        if name == 'bench_lab.sh' and 'no netem qdisc' in output:
            # a kernel without sch_netem and without /dev/net/tun: its one-line refusal
            assert process.returncode == 2 and 'Traceback' not in output, output
            continue
        assert process.returncode == 0, output
        assert re.fullmatch(BENCH_LAST_LINES[name], output.strip().splitlines()[-1]), output
        if name == 'bench_dispatch':  # the Scaling section's o, measured two ways
            assert len(re.findall(r'^fixed cost of a generation over the workers .*: '
                                  r'-?\d+\.\d\d ms .*, -?\d+\.\d % of a generation',
                                  output, re.M)) == 2, output
    output = run_readme_line(procs, 'assess', assess)
    assert re.match(r'reached=\d+/100 mean_steps=', output.splitlines()[-1]), output

